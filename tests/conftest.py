import numpy as np
import pytest


@pytest.fixture(scope="session")
def derived():
    """Every model derived once per test session (SymPy)."""
    from sartmd_sym.derivations.energies import all_models
    from sartmd_sym.symbolic.lagrange import derive_all

    return derive_all(all_models())


@pytest.fixture
def rng():
    return np.random.default_rng(1234)
