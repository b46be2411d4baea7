"""The model table (``runtime.models``): a generated model's entry points called by address.

Every declared entry point (``sartmd_sym.entry_points``) has a wrapper in every generated model
and a caller in the runtime; called through the table it gives the model's own function's
numbers bit for bit; the kernels are compiled once for every model (one overload of the loop
serves two models); and the loop's stamp reads no generated model, so a model's change
invalidates no kernel."""

from __future__ import annotations

import inspect
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from sartmd_sym import generated
from sartmd_sym.entry_points import ENTRY_POINTS, PREFIX, EntryPoint
from sartmd_sym.runtime import integrator as core
from sartmd_sym.runtime import models


def test_every_entry_point_has_a_wrapper_in_every_model_and_a_caller():
    for ep in ENTRY_POINTS:
        caller = getattr(models, ep.name).py_func
        wanted = ["m"] + [a for a, _ in ep.arguments() if a != "L"]
        assert list(inspect.signature(caller).parameters) == wanted, ep.name
        for name in generated.MODELS:
            wrapper = getattr(getattr(generated, name), PREFIX + ep.name)
            assert list(inspect.signature(wrapper).parameters) == [a for a, _ in ep.arguments()], (name, ep.name)
    assert models.Model._fields == tuple(ep.name for ep in ENTRY_POINTS)


def test_an_entry_point_checks_itself():
    with pytest.raises(ValueError, match="returns"):
        EntryPoint("f", "int", ("t:f8",))
    with pytest.raises(ValueError, match="kind"):
        EntryPoint("f", "f8", ("x:NQ",))
    with pytest.raises(ValueError, match="no argument L"):
        EntryPoint("f", "void", ("x:NX,L",))
    with pytest.raises(ValueError, match="repeated"):
        EntryPoint("f", "f8", ("t:f8", "t:f8"))


@njit
def _through(mt, t, x, u, p, Mo, Fo, a, s, X, U, P, OUT, FA):
    out = np.empty(x.shape[0])
    models.rhs_out(mt, t, x, u, p, out)
    models.mass_forcing(mt, t, x, u, p, Mo, Fo)
    models.rhs_lanes(mt, t, X, U, P, OUT)
    models.actuator_force_lanes(mt, t, X, U, P, FA)
    return (out, models.actuator_force(mt, t, x, u, p), models.actuator_force_at(mt, t, x, u, p, a),
            models.device_mass(mt, s, p), models.device_damping(mt, s, 0.3, p),
            models.natural_frequency(mt, s, p), models.tunable_for_frequency(mt, 9.0, p, 0.5, 2.0))


@pytest.mark.parametrize("name", ["primary_sdof", "sartmd_2dof_inertial", "tmdi_3dof_floor"])
def test_calls_by_address_equal_the_model_functions_bit_for_bit(name):
    module = getattr(generated, name)
    n, nu, n_p = len(module.COORDS), len(module.INPUTS), len(module.PARAMS)
    rng = np.random.default_rng(7)
    x, u, p = rng.uniform(0.1, 1.0, 2 * n), rng.uniform(0.1, 1.0, nu), rng.uniform(0.5, 2.0, n_p)
    a, L = rng.uniform(0.1, 1.0, n), 5
    X, U, P = (rng.uniform(0.1, 1.0, (2 * n, L)), rng.uniform(0.1, 1.0, (nu, L)),
               rng.uniform(0.5, 2.0, (n_p, L)))
    Mo, Fo, OUT, FA = np.zeros((n, n)), np.zeros(n), np.zeros((2 * n, L)), np.zeros(L)
    mt = models.table(generated.MODEL_IDS[name])
    out, f, f_at, mass, damping, omega, s = _through(mt, 0.25, x, u, p, Mo, Fo, a, 1.2, X, U, P, OUT, FA)
    assert out.tobytes() == module.rhs(0.25, x, u, p).tobytes()
    assert Mo.tobytes() == module.mass_matrix(0.25, x, u, p).tobytes()
    assert Fo.tobytes() == module.forcing(0.25, x, u, p).tobytes()
    assert f == module.actuator_force(0.25, x, u, p)
    assert f_at == module.actuator_force_at(0.25, x, u, p, a)
    for lane in range(L):
        assert OUT[:, lane].tobytes() == module.rhs(0.25, X[:, lane].copy(), U[:, lane].copy(),
                                                    P[:, lane].copy()).tobytes()
        assert FA[lane] == module.actuator_force(0.25, X[:, lane].copy(), U[:, lane].copy(), P[:, lane].copy())
    if module.DEVICE is None:
        assert np.isnan([mass, damping, omega, s]).all()
    else:
        assert mass == module.device_mass(1.2, p) and damping == module.device_damping(1.2, 0.3, p)
        assert omega == module.natural_frequency(1.2, p)
        assert s == module.tunable_for_frequency(9.0, p, 0.5, 2.0) or (np.isnan(s) and np.isnan(
            module.tunable_for_frequency(9.0, p, 0.5, 2.0)))


def test_a_strided_array_is_refused_while_the_caller_is_typed():
    mt = models.table(generated.MODEL_IDS["primary_sdof"])
    x = np.zeros((2, 2))
    with pytest.raises(Exception, match="C-contiguous"):
        _through(mt, 0.0, x[:, 0], np.zeros(3), np.ones(3), np.zeros((1, 1)), np.zeros(1), np.zeros(1), 1.0,
                 np.zeros((2, 3)), np.zeros((3, 3)), np.ones((3, 3)), np.zeros((2, 3)), np.zeros(3))


def test_one_compiled_loop_runs_every_model():
    """Two models (the bare host and the paper's device) run by one overload of the loop, and
    their results are those of this process's runs."""
    code = textwrap.dedent("""
        import json
        from sartmd_sym.config import config_from_dict, paper_case_dict, with_overrides
        from sartmd_sym.runtime import integrator as core
        from sartmd_sym.runtime.simulate import simulate, uncontrolled
        cfg = with_overrides(config_from_dict(paper_case_dict()), {"simulation.t_end": 0.5})
        a, b = simulate(cfg, record=False), simulate(uncontrolled(cfg), record=False)
        assert a.model != b.model
        print(json.dumps([len(core._loop_args.overloads), a.stats, b.stats]))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=900,
                         env=dict(os.environ))
    assert out.returncode == 0, out.stderr[-2000:]
    import json

    from sartmd_sym.config import config_from_dict, paper_case_dict, with_overrides
    from sartmd_sym.runtime.simulate import simulate, uncontrolled

    overloads, a, b = json.loads(out.stdout.splitlines()[-1])
    assert overloads == 1
    cfg = with_overrides(config_from_dict(paper_case_dict()), {"simulation.t_end": 0.5})
    assert a == simulate(cfg, record=False).stats
    assert b == simulate(uncontrolled(cfg), record=False).stats


def test_the_loops_stamp_reads_no_generated_model(monkeypatch):
    """A model's change leaves every kernel's cache valid: the stamp the loop is checked against
    is built from the runtime's and the compiled-in kinds' sources only."""
    read = []
    real = Path.read_bytes
    monkeypatch.setattr(Path, "read_bytes", lambda self: (read.append(self.name), real(self))[1])
    assert core._source_stamp() == core.SOURCE_STAMP
    assert read and not set(read) & {f"{name}.py" for name in generated.MODELS}
    assert {"tuners.py", "excitations.py", "statistics.py", "models.py"} <= set(read)
