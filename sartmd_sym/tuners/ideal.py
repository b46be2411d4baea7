"""The ideal tuner: the excitation's true frequency at every controller sample (an excitation
kind whose frequency is known), the bound a real tracker is measured against."""

from __future__ import annotations

import math

from sartmd_sym.schema import TunerSpec
from sartmd_sym.tuners._shared import OFF_TUNE, SAMPLE_RATE, every_sample, jit, no_state, nothing, per_sample

FIELDS = (SAMPLE_RATE, *OFF_TUNE)


@jit
def update(cp, x, k, s, f_true):
    """``f_true`` (Hz) when it is known and positive, else NaN."""
    return f_true if f_true > 0.0 else math.nan


KIND = TunerSpec(name="ideal", title="tunes to the true excitation frequency", fields=FIELDS, updates=True,
                 needs_frequency=True, measures=False, size=no_state, init=nothing, update=update,
                 samples_per_update=every_sample, n_updates=per_sample)
