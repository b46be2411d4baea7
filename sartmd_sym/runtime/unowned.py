"""Views that own nothing (a null meminfo): the one sharp tool of the compiled kernels.

The kernels' hot loops pass their work arrays through inlined helpers (the RK4 stages, the
actuator, the statistics); every copy of an owning array reference costs a pair of atomic
reference counts, a copy of a :func:`view_unowned` view a null test. The price is the caller's:

- only a kernel's prologue makes such views, of arrays it allocated itself (or received) and
  keeps alive to its end with :func:`keep_alive` (``tests/test_unowned.py`` checks the call sites);
- a view is never returned, stored, or handed to Python: the kernel returns and writes the owning
  arrays (a returned view would be read after its buffer is freed).

Tested on the Numba versions ``pyproject.toml`` pins. Under ``NUMBA_DISABLE_JIT=1`` (the kernels
run as Python) :func:`view_unowned` is the identity: a NumPy array has no meminfo to drop.
"""

from __future__ import annotations

import numba
from numba import njit, types
from numba.extending import intrinsic

__all__ = ["view_unowned", "keep_alive"]


@intrinsic
def _view_unowned(typingctx, arr):
    """The compiled view: ``arr``'s data, shape and strides with a null meminfo and no parent."""
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, sig, args):
        src = context.make_array(sig.args[0])(context, builder, value=args[0])
        dst = context.make_array(sig.return_type)(context, builder)
        context.populate_array(dst, data=src.data, shape=src.shape, strides=src.strides,
                               itemsize=src.itemsize, meminfo=None, parent=None)
        return dst._getvalue()

    return arr(arr), codegen


def _identity(arr):
    """``view_unowned`` without the JIT: the array itself."""
    return arr


#: ``view_unowned(arr)``: a view of ``arr`` that owns nothing (compiled code only; the identity
#: under ``NUMBA_DISABLE_JIT``). The caller keeps ``arr`` alive (:func:`keep_alive`) for as long
#: as the view is used.
view_unowned = _identity if numba.config.DISABLE_JIT else _view_unowned


@njit(cache=True)
def keep_alive(*arrays):
    """A use of ``arrays`` (the owners of :func:`view_unowned` views) at the end of a kernel: none
    is freed before this call."""
    return len(arrays)
