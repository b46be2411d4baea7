"""The zero-crossing tuner: the frequency from the mean interval between the zero crossings of
the measured ``signal`` over the last ``window`` samples, the cheapest tracker used on hardware.

Every ``hop`` samples it reads the last min(count, window) samples y_0..y_(n-1) (oldest first). A
crossing lies between y_i and y_(i+1) when exactly one of them is negative; its instant, linearly
interpolated, is ``tau = i + y_i / (y_i - y_(i+1))`` samples. Both directions count, each half a
period, so with c >= 2 crossings from tau_first to tau_last the estimate is

    f = sample_rate (c - 1) / (2 (tau_last - tau_first))   (Hz);

with fewer than two crossings there is no estimate. Its state: the ring buffer of the last
``window`` samples (floats) and the count of samples pushed (one integer).
"""

from __future__ import annotations

import math

from sartmd_sym.schema import TunerSpec
from sartmd_sym.tuners._shared import HOP, OFF_TUNE, SAMPLE_RATE, SIGNAL, WINDOW, WINDOW_CONTROL, every_hop, jit

FIELDS = (SIGNAL, SAMPLE_RATE, WINDOW, HOP, *OFF_TUNE)


def fill(tuner, ctx) -> dict:
    """The control record's window and hop."""
    return dict(window=tuner.window, hop=tuner.hop)


def n_updates(tuner, n_samples: int) -> int:
    """At most one estimate every ``hop`` samples."""
    return n_samples // tuner.hop + 1


@jit
def size(cp):
    """The ring buffer and the count."""
    return max(cp.window, 1), 1


@jit
def init(cp, x, k):
    """An empty buffer."""
    for i in range(x.shape[0]):
        x[i] = 0.0
    k[0] = 0


@jit
def crossing_frequency(x, count, window, sample_rate):
    """The estimate (Hz) from the last min(count, window) samples of the ring buffer ``x``
    (module docstring); NaN with fewer than two crossings."""
    n = min(count, window)
    start = count - n
    crossings = 0
    first = 0.0
    last = 0.0
    prev = x[start % window]
    for i in range(1, n):
        cur = x[(start + i) % window]
        if (prev < 0.0) != (cur < 0.0):
            tau = (i - 1) + prev / (prev - cur)
            if crossings == 0:
                first = tau
            last = tau
            crossings += 1
        prev = cur
    if crossings < 2 or not last > first:
        return math.nan
    return sample_rate * (crossings - 1) / (2.0 * (last - first))


@jit
def update(cp, x, k, s, f_true):
    """``s`` into the buffer; the estimate every ``hop`` samples, else NaN."""
    window = max(cp.window, 1)
    count = k[0]
    x[count % window] = s
    count += 1
    k[0] = count
    if count % cp.hop != 0:
        return math.nan
    return crossing_frequency(x, count, window, 1.0 / (cp.sample_every * cp.dt))


KIND = TunerSpec(name="zero_crossing", title="tunes to the frequency of the zero crossings of signal",
                 fields=FIELDS, updates=True, needs_frequency=False, measures=True, size=size, init=init,
                 update=update, samples_per_update=every_hop, n_updates=n_updates, control=WINDOW_CONTROL,
                 fill=fill)
