"""Kanai–Tajimi ground acceleration: seeded filtered white noise, drawn when the run is prepared
(`kanai_tajimi_record` at 1 / dt over the run) and interpolated as a record.

``e`` = [sample rate (Hz)]; the draw is ``rec``.
"""

from __future__ import annotations

import math

import numpy as np

from sartmd_sym.excitations import record
from sartmd_sym.excitations._shared import POSITIVE
from sartmd_sym.schema import REQUIRED, ExcitationSpec, Field

FIELDS = (
    Field("excitation", "omega_g", "float", "rad/s", "Kanai-Tajimi ground (soil) frequency omega_g.",
          default=REQUIRED, **POSITIVE),
    Field("excitation", "zeta_g", "float", "-", "Kanai-Tajimi ground damping ratio zeta_g.",
          default=REQUIRED, **POSITIVE),
    Field("excitation", "s0", "float", "m^2/s^3",
          "Two-sided PSD s0 of the bedrock white noise, per rad/s; the ground acceleration's PSD is "
          "s0 (omega_g^4 + 4 zeta_g^2 omega_g^2 w^2) / ((omega_g^2 - w^2)^2 + 4 zeta_g^2 omega_g^2 w^2), "
          "sampled at 1 / simulation.dt over t_end.", default=REQUIRED, **POSITIVE),
    Field("excitation", "seed", "int", "-", "Seed of the Kanai-Tajimi sample's random phases.", default=0, lo=0.0),
    Field("excitation", "envelope", "str", "-",
          "Envelope of the Kanai-Tajimi sample: 'none' (stationary) or 'jennings' ((t/t1)^2 up to t1, 1 up "
          "to t2, exp(-decay (t - t2)) after).", default="none", choices=("none", "jennings")),
    Field("excitation", "t1", "float", "s", "End of the Jennings envelope's rise.", **POSITIVE),
    Field("excitation", "t2", "float", "s", "End of the Jennings envelope's plateau, >= t1.", **POSITIVE),
    Field("excitation", "decay", "float", "1/s", "Decay rate of the Jennings envelope after t2.", **POSITIVE),
)


def kanai_tajimi_record(omega_g, zeta_g, s0, seed, fs, duration, envelope="none", t1=0.0, t2=0.0,
                        decay=0.0):
    """A seeded sample of Kanai–Tajimi ground acceleration (m/s²) at ``fs`` Hz over ``duration`` s:
    soil frequency ``omega_g`` (rad/s), damping ratio ``zeta_g`` (-), bedrock white-noise PSD
    ``s0``, random phases from ``seed``, and the ``envelope`` ("none" or "jennings", with its
    times ``t1``, ``t2`` in s and ``decay`` in 1/s).

    Stationary part: white noise of two-sided PSD ``s0`` (m²/s³, per rad/s) through the soil
    filter (Kanai 1957, Tajimi 1960), so that the two-sided PSD of ẍ_g is

        S(ω) = s0 (ω_g⁴ + 4 ζ_g² ω_g² ω²) / ((ω_g² − ω²)² + 4 ζ_g² ω_g² ω²),

    drawn by the spectral representation (Shinozuka & Deodatis 1991) with the one-sided
    G = 2 S: ẍ_g(t_j) = Σ_k √(2 G(ω_k) Δω) cos(ω_k t_j + φ_k), ω_k = k Δω on (0, π fs), φ_k
    uniform on [0, 2π) from ``seed``, summed by an inverse real FFT of length m ≥ 2n (the
    sample is one period of the sum, so it does not repeat within the record). Its variance is
    ∫ S dω over the band. ``envelope = "jennings"`` multiplies by the shape of Jennings et al.
    (1968): (t/t1)² for t < t1, 1 up to t2, exp(−decay (t − t2)) after.

    Returns float64[n], n = round(duration fs) + 1 samples at t_k = k/fs.
    """
    n = int(round(duration * fs)) + 1
    m = 1
    while m < 2 * n:  # FFT length: the record is one period of the spectral sum, >= twice as long
        m *= 2
    dw = 2.0 * math.pi * fs / m
    w = dw * np.arange(m // 2 + 1)
    wg2 = omega_g * omega_g
    two = 2.0 * zeta_g * omega_g * w
    S = s0 * (wg2 * wg2 + two * two) / ((wg2 - w * w) ** 2 + two * two)
    amp = np.sqrt(2.0 * (2.0 * S) * dw)  # one-sided G = 2 S
    amp[0] = 0.0
    amp[-1] = 0.0
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, m // 2 + 1)
    # irfft(X)[j] = (2/m) Re Σ_{0<k<m/2} X_k e^{2πi kj/m} when X_0 = X_{m/2} = 0, and
    # ω_k t_j = 2π kj/m: the cosine sum is (m/2) irfft(A e^{iφ})
    a = np.fft.irfft(amp * np.exp(1j * phase), m)[:n] * (m / 2.0)
    if envelope == "jennings":
        t = np.arange(n) / fs
        env = np.where(t < t1, (t / t1) ** 2 if t1 > 0 else 1.0,
                       np.where(t <= t2, 1.0, np.exp(-decay * (t - t2))))
        a = a * env
    return np.ascontiguousarray(a)


def draw(ex, dt: float, t_end: float) -> tuple[np.ndarray, float]:
    """The run's sample of the section ``ex`` at 1 / ``dt`` over ``t_end`` (s), and its rate (Hz)."""
    rec = kanai_tajimi_record(ex.omega_g, ex.zeta_g, ex.s0, ex.seed, 1.0 / dt, t_end, envelope=ex.envelope,
                              t1=ex.t1 or 0.0, t2=ex.t2 or 0.0, decay=ex.decay or 0.0)
    return rec, 1.0 / dt


def load(values: dict, ctx) -> dict:
    """The Jennings envelope needs its three parameters, t2 >= t1."""
    if values["envelope"] == "jennings":
        for key in ("t1", "t2", "decay"):
            if values[key] is None:
                raise ctx.error(key, f"missing: envelope = 'jennings' needs excitation.{key}")
        if values["t2"] < values["t1"]:
            raise ctx.error("t2", f"must be >= excitation.t1 = {ctx.num(values['t1'])} s (got {ctx.num(values['t2'])})")
    return values


KINDS = (ExcitationSpec(name="kanai_tajimi", title="seeded filtered white noise, the ground's acceleration",
                        fields=FIELDS, is_base=True, frequency_known=False, is_broadband=True, is_random=True,
                        pack=record.pack, value=record.value, record=draw, load=load),)
