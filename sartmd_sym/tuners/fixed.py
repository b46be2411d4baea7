"""The fixed tuner: no estimate; the command is ``value`` from the start (the control record's
``s_fixed``), a passive device at that setting."""

from __future__ import annotations

import math

from sartmd_sym.schema import REQUIRED, Field, TunerSpec
from sartmd_sym.tuners._shared import POSITIVE, TUNABLE, every_sample, jit, no_state, nothing, per_sample

FIELDS = (
    Field("tuner", "value", "float", TUNABLE,
          "Constant value of the tunable input commanded by the fixed tuner, within the device's tunable range.",
          default=REQUIRED, **POSITIVE),
)


@jit
def update(cp, x, k, s, f_true):
    """No estimate, ever."""
    return math.nan


KIND = TunerSpec(name="fixed", title="holds the tunable at value", fields=FIELDS, updates=False,
                 needs_frequency=False, measures=False, size=no_state, init=nothing, update=update,
                 samples_per_update=every_sample, n_updates=per_sample)
