"""The model table: a generated model's entry points as addresses the kernels call.

The kernels are compiled once for every model. What differs between models — the right-hand
side, the actuator's load, the device's tuning law, each an entry of
`sartmd_sym.entry_points.ENTRY_POINTS` — reaches them in a :class:`Model` record of function
addresses (:func:`table`), and the kernels call through it (:func:`rhs_out` and its siblings
below, each a direct call of the address with the arrays' data pointers). A model's own code is
its generated module's ``c_<name>`` wrappers, compiled as C callbacks (``numba.cfunc``, cached
on disk next to that module) the first time a process runs the model: a new or changed model
costs the compile of its own few functions, and no other model's or kernel's cache changes.

The wrappers use NumPy's error model (a zero divisor gives inf or NaN, which the loops report as
a blow-up) and read the leading entries of each array (`sartmd_sym.entry_points`): the kernels
pass C-contiguous arrays, which the callers check while they are typed.
"""

from __future__ import annotations

import functools
from collections import namedtuple

import numba
from llvmlite import ir
from numba import njit, types
from numba.core.errors import TypingError
from numba.extending import intrinsic

from sartmd_sym import generated
from sartmd_sym.entry_points import ENTRY_POINTS, PREFIX
from sartmd_sym.runtime.numba_cache import noting_compile

#: A model's entry points: the address (int64) of each compiled ``c_<name>``, by name.
Model = namedtuple("Model", [ep.name for ep in ENTRY_POINTS])

_F8P = types.CPointer(types.float64)
_KINDS = {"f8": types.float64, "i8": types.int64}
_RETURNS = {"f8": types.float64, "void": types.void}


def signature(ep) -> numba.core.typing.Signature:
    """The C signature of entry point ``ep``: float64 and int64 scalars, float64 pointers."""
    return _RETURNS[ep.returns](*(_KINDS.get(kind, _F8P) for _, kind in ep.arguments()))


@functools.lru_cache(maxsize=None)
def _compiled(model: str) -> tuple:
    """The compiled C callbacks of ``model``'s entry points (kept for the process: the code a
    table's addresses point at must outlive every call)."""
    module = getattr(generated, model)
    return noting_compile(f"model {model}", lambda: tuple(
        numba.cfunc(signature(ep), cache=True, error_model="numpy")(getattr(module, PREFIX + ep.name))
        for ep in ENTRY_POINTS))


def table(model_id: int) -> Model:
    """The :class:`Model` of ``generated.MODELS[model_id]``: its entry points compiled (or loaded
    from the cache) the first time, then their addresses."""
    return Model(*(c.address for c in _compiled(generated.MODELS[model_id])))


# --------------------------------------------------------------------------- calling an address

def _pointer_or_value(context, builder, ty, value):
    if isinstance(ty, types.Array):
        return context.make_array(ty)(context, builder, value=value).data
    return value


def _caller(returns: str):
    """An intrinsic ``call(address, args)`` of a C function returning ``returns`` at ``address``
    (int64) with the tuple ``args``: floats and ints as they are, C-contiguous float64 arrays as
    their data pointers."""

    @intrinsic
    def call(typingctx, address, args):
        if not isinstance(address, types.Integer):
            raise TypingError("models.call: the address must be an integer")
        for ty in args.types:
            if isinstance(ty, types.Array):
                if ty.dtype != types.float64 or ty.layout != "C":
                    raise TypingError(f"models.call: arrays must be C-contiguous float64, not {ty}")
            elif not isinstance(ty, (types.Float, types.Integer)):
                raise TypingError(f"models.call: cannot pass {ty}")
        sig = _RETURNS[returns](address, args)

        def codegen(context, builder, signature, llargs):
            addr, packed = llargs
            values, arg_types = [], []
            for i, ty in enumerate(signature.args[1].types):
                v = builder.extract_value(packed, i)
                if isinstance(ty, types.Float):
                    v = context.cast(builder, v, ty, types.float64)
                    ty = types.float64
                elif isinstance(ty, types.Integer):
                    v = context.cast(builder, v, ty, types.int64)
                    ty = types.int64
                values.append(_pointer_or_value(context, builder, ty, v))
                arg_types.append(values[-1].type)
            ret = ir.VoidType() if returns == "void" else ir.DoubleType()
            fn = builder.inttoptr(addr, ir.FunctionType(ret, arg_types).as_pointer())
            out = builder.call(fn, values)
            return context.get_dummy_value() if returns == "void" else out

        return sig, codegen

    return call


_call_void = _caller("void")
_call_f8 = _caller("f8")


@njit(inline="always")
def rhs_out(m, t, x, u, p, out):
    """dx/dt of model ``m`` (a :class:`Model`) into the first 2n entries of ``out``."""
    _call_void(m.rhs_out, (t, x, u, p, out))


@njit(inline="always")
def rhs_lanes(m, t, x, u, p, out):
    """dx/dt of model ``m`` for every lane (column) of the (entry, L) arrays into ``out``."""
    _call_void(m.rhs_lanes, (t, x, u, p, out, x.shape[1]))


@njit(inline="always")
def mass_forcing(m, t, x, u, p, Mo, Fo):
    """M (into ``Mo``, n x n) and F (into ``Fo``) of model ``m``."""
    _call_void(m.mass_forcing, (t, x, u, p, Mo, Fo))


@njit(inline="always")
def actuator_force(m, t, x, u, p):
    """The load on the tunable's input of model ``m`` (N)."""
    return _call_f8(m.actuator_force, (t, x, u, p))


@njit(inline="always")
def actuator_force_at(m, t, x, u, p, a):
    """``actuator_force`` at given accelerations ``a`` = q'' (N)."""
    return _call_f8(m.actuator_force_at, (t, x, u, p, a))


@njit(inline="always")
def actuator_force_lanes(m, t, x, u, p, out):
    """``actuator_force`` of every lane into ``out`` (one per lane)."""
    _call_void(m.actuator_force_lanes, (t, x, u, p, out, x.shape[1]))


@njit(inline="always")
def device_mass(m, s, p):
    """The device's effective mass M̄(s) (kg; NaN without a device)."""
    return _call_f8(m.device_mass, (s, p))


@njit(inline="always")
def device_damping(m, s, sdot, p):
    """The device's effective damping C̄(s, ṡ) (N s/m; NaN without a device)."""
    return _call_f8(m.device_damping, (s, sdot, p))


@njit(inline="always")
def natural_frequency(m, s, p):
    """The device's natural frequency at tunable input s (rad/s; NaN without a device)."""
    return _call_f8(m.natural_frequency, (s, p))


@njit(inline="always")
def tunable_for_frequency(m, omega, p, s_lo, s_hi):
    """The tunable input for the frequency ``omega`` (rad/s; NaN without a device)."""
    return _call_f8(m.tunable_for_frequency, (omega, p, s_lo, s_hi))
