"""sartmd_sym: energies → Lagrange → verified equations → Numba right-hand sides → simulations
of the semiactive rolling tuned mass damper (SARTMD)."""

# Before anything imports Numba: a read-only install still gets a writable Numba cache.
from sartmd_sym.runtime.numba_cache import ensure_writable_cache as _ensure_writable_cache

_ensure_writable_cache()
