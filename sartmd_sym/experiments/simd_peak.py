"""``python -m sartmd_sym.experiments.simd_peak``: this CPU's SIMD FMA rate on one thread.

A Numba kernel runs 16 chained FMAs on every element of a float64 array that fits in L1; the
chains of different elements are independent, so LLVM vectorizes the element loop and the
out-of-order core keeps both FMA ports busy. Prints one JSON line: the best GFLOP/s of a few
runs and whether the kernel's assembly holds ``vfmadd`` on zmm (AVX-512) / ymm registers.
`sartmd_sym.experiments.bench` runs it in a subprocess with ``NUMBA_CPU_FEATURES`` ending in
``-prefer-256-bit`` (LLVM's default for these CPUs is 256-bit vectors), and once as is.
"""

from __future__ import annotations

import json
import re
import sys
import time

import numba
import numpy as np

N_ELEMENTS = 512  # 4 KiB: in L1
N_FMA = 16  # chained FMAs per element and pass


@numba.njit(fastmath=True)
def fma_kernel(a, b, c, n):
    """``n`` passes of `N_FMA` chained ``x = x*b + c`` over every element of ``a`` (in place)."""
    for _ in range(n):
        for i in range(a.size):
            x = a[i]
            for _ in range(N_FMA):  # a constant trip count: LLVM unrolls it fully
                x = x * b + c
            a[i] = x
    return a[0]


def measure(repeat: int = 3, passes: int = 20000) -> dict:
    """Best GFLOP/s over ``repeat`` runs and the registers the FMAs use."""
    a = np.ones(N_ELEMENTS)
    fma_kernel(a, 0.999999, 1e-9, 1)
    asm = "\n".join(fma_kernel.inspect_asm().values())
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fma_kernel(a, 0.999999, 1e-9, passes)
        best = min(best, time.perf_counter() - t0)
    return {"gflops": 2 * N_FMA * N_ELEMENTS * passes / best / 1e9,
            "zmm": bool(re.search(r"vfmadd\w*\s[^\n]*zmm", asm)),
            "ymm": bool(re.search(r"vfmadd\w*\s[^\n]*ymm", asm))}


if __name__ == "__main__":
    print(json.dumps(measure(int(sys.argv[1]) if len(sys.argv) > 1 else 3)))
