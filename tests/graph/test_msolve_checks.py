"""The backward-error checks of the M-matrix solver, on inputs where they must fire.

Entry point: ``gcons_control.graph._msolve.msolve`` (the solver behind
Theorem 3's final states).  Each test names the check it exercises; the
backward error ``||b - M x||_inf / (||M||_inf ||x||_inf + ||b||_inf)`` is
recomputed here with numpy.
"""

import numpy as np
import pytest
import scipy.sparse as sp

from gcons_control.exceptions import ConvergenceError
from gcons_control.graph._msolve import msolve

from tests.references import SOLVE_RTOL, ref_backward_error as _backward_error


def _cycle(n, eps):
    """``(1 + eps) I - P``, P the cyclic shift: a strongly connected
    nonsingular M-matrix on which Jacobi-BiCGSTAB converges slowly."""
    P = sp.csr_array((np.ones(n), (np.arange(n), (np.arange(n) + 1) % n)), shape=(n, n))
    return sp.csr_array((1.0 + eps) * sp.eye_array(n) - P)


@pytest.mark.parametrize("eps", [0.03, 0.05])
def test_iterative_block_meets_the_backward_error_target(eps):
    # one block of 300 rows (above DIRECT_BLOCK): BiCGSTAB's sweeps pass
    # through backward errors of 1e-7 .. 1e-10 before reaching (or, for
    # eps = 0.03, not reaching) 1e-12; only an answer at 1e-12 may come back
    M = _cycle(300, eps)
    b = np.random.default_rng(0).standard_normal(300)
    x = msolve(M, b, progress=False)
    assert _backward_error(M, x, b) <= SOLVE_RTOL
    np.testing.assert_allclose(x, np.linalg.solve(M.toarray(), b), rtol=1e-9)


def test_failing_preconditioner_is_a_convergence_error():
    # the singular Laplacian of a 300-cycle (not an M-matrix msolve accepts):
    # BiCGSTAB cannot converge, the incomplete LU is singular; the check
    # must raise, naming the block
    M = _cycle(300, 0.0)
    b = np.random.default_rng(1).standard_normal(300)
    with pytest.raises(ConvergenceError, match="strongly connected block of 300") as info:
        msolve(M, b, what="test solve", progress=False)
    assert info.value.block_size == 300 and info.value.residual > SOLVE_RTOL


def test_direct_run_backward_error_check_fires():
    # 50 blocks [[1e-18, 1], [1, 1]] (a run of 100 rows, solved by SuperLU
    # without pivoting): not an M-matrix, elimination is unstable and the
    # check must say so instead of returning the inaccurate x
    M = sp.block_diag([np.array([[1e-18, 1.0], [1.0, 1.0]])] * 50, format="csr")
    b = np.ones(100)
    with pytest.raises(ConvergenceError, match="direct solve") as info:
        msolve(M, b, progress=False)
    assert info.value.block_size == 100 and info.value.residual > SOLVE_RTOL


def test_direct_run_on_an_m_matrix_is_accurate():
    # the same shape with an M-matrix passes the check
    M = sp.block_diag([np.array([[2.0, -1.0], [-1.0, 2.0]])] * 50, format="csr")
    b = np.arange(100.0)
    x = msolve(M, b, progress=False)
    assert _backward_error(M, x, b) <= SOLVE_RTOL
