"""The one Gaussian elimination of the project (no SymPy): the frame loop
(``runtime.integrator._frame_rhs``) calls it on the device's block, and the generated models of
more than two coordinates embed its text (``codegen.numba_module.GAUSS_SOLVE``, so a generated
module stays self-contained). It lives in the runtime, which never imports codegen; codegen reads
this file's text. The text from the decorator to the end of this file is what codegen emits: edit
it here only, then ``make derive``.
"""

from numba import njit


@njit(cache=True)
def _gauss_solve(A, b):
    """Solve A y = b in place (b becomes y); partial pivoting. A is destroyed. A call, not inlined
    into its callers' IR: inlined three levels deep (loop, dispatch, model) its loop-carried
    names trip Numba's IR-scope check (NumbaIRAssumptionWarning)."""
    n = b.shape[0]
    for col in range(n):
        piv = col
        best = abs(A[col, col])
        for r in range(col + 1, n):
            if abs(A[r, col]) > best:
                best = abs(A[r, col])
                piv = r
        if piv != col:
            for c in range(n):
                A[col, c], A[piv, c] = A[piv, c], A[col, c]
            b[col], b[piv] = b[piv], b[col]
        inv = 1.0 / A[col, col]
        for r in range(col + 1, n):
            f = A[r, col] * inv
            if f != 0.0:
                for c in range(col, n):
                    A[r, c] -= f * A[col, c]
                b[r] -= f * b[col]
    for r in range(n - 1, -1, -1):
        acc = b[r]
        for c in range(r + 1, n):
            acc -= A[r, c] * b[c]
        b[r] = acc / A[r, r]
