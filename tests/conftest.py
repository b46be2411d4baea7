from pathlib import Path

import numpy as np
import pytest

#: The files that take longest on a cold Numba cache (each compiles several models' kernels, or
#: runs in a fresh copy of the repository whose cache starts empty), longest first. Under
#: ``pytest -n auto --dist loadfile`` they are handed out first, so no worker is left with one of
#: them when the others are done; every other file keeps its place after them.
LONGEST_FIRST = (
    "test_readme.py",
    "test_extension_walks.py",
    "test_install.py",
    "test_notebooks.py",
    "test_device_matrix.py",
    "test_frames.py",
    "test_lanes.py",
    "test_buildings.py",
    "test_compare.py",
    "test_pendulum.py",
    "test_inerter_and_stiffness_devices.py",
    "test_reliability.py",
)


def pytest_collection_modifyitems(config, items):
    missing = [name for name in LONGEST_FIRST if not (Path(__file__).parent / name).exists()]
    if missing:  # a renamed file would silently lose its place
        raise pytest.UsageError(f"tests/conftest.py LONGEST_FIRST names no file: {missing}")
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    order = {}
    for item in items:  # a file's place: its rank in LONGEST_FIRST, else its collection order
        order.setdefault(item.path.name, (rank.get(item.path.name, len(rank)), len(order)))
    items.sort(key=lambda item: order[item.path.name])  # stable: a file's tests keep their order


@pytest.fixture(scope="session")
def derived():
    """Every model derived once per test session (SymPy)."""
    from sartmd_sym.derivations.energies import all_models
    from sartmd_sym.symbolic.lagrange import derive_all

    return derive_all(all_models())


@pytest.fixture
def rng():
    return np.random.default_rng(1234)
