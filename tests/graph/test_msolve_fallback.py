"""The ILU-GMRES fallback of the M-matrix solver and its backward-error check.

Entry point: ``gcons_control.graph._msolve.msolve``.  A strongly connected
block above ``DIRECT_BLOCK`` rows is solved by Jacobi-BiCGSTAB, then, if
that misses the backward-error target ``SOLVE_RTOL``, by restarted GMRES
with an incomplete-LU preconditioner; the answer of either is returned
only at the target.  The iteration limits are lowered here (module
constants) so that BiCGSTAB fails and GMRES stops short of the target or
reaches it; the backward error ``||b - M x||_inf / (||M||_inf ||x||_inf +
||b||_inf)`` is recomputed with numpy and the solution compared with a
dense LAPACK solve.
"""

import numpy as np
import pytest
import scipy.sparse as sp

from gcons_control.exceptions import ConvergenceError
from gcons_control.graph import _msolve
from gcons_control.graph._msolve import msolve

from tests.references import SOLVE_RTOL, ref_backward_error as _backward_error


def _random_m_matrix(n=1500, eps=1e-3):
    """``L + eps I``, L the Laplacian of a random digraph with a Hamiltonian
    cycle (one strong component of ``n`` rows) and about three random
    in-edges per node: a nonsingular M-matrix whose LU factors fill in far
    beyond the incomplete factor's limit, so ILU-GMRES needs several
    restart cycles."""
    W = sp.random(n, n, density=3.0 / n, random_state=1, format="csr")
    P = sp.csr_array((np.ones(n), (np.arange(n), (np.arange(n) + 1) % n)), shape=(n, n))
    W = sp.csr_array(W + P)
    W.setdiag(0)
    W.eliminate_zeros()
    L = sp.diags_array(np.asarray(W.sum(axis=1)).ravel()) - W
    return sp.csr_array(L + eps * sp.eye_array(n))


@pytest.fixture
def system():
    M = _random_m_matrix()
    b = np.random.default_rng(0).standard_normal(M.shape[0])
    return M, b


def test_fallback_short_of_the_target_is_a_convergence_error(system, monkeypatch):
    # BiCGSTAB limited to one iteration per sweep, GMRES to 2 cycles of
    # restart 10 (three times): GMRES ends near 1e-11, short of 1e-12; the
    # check must raise rather than return that answer
    M, b = system
    monkeypatch.setattr(_msolve, "_BICGSTAB_ITER", 1)
    monkeypatch.setattr(_msolve, "_MAX_CYCLES", 2)
    monkeypatch.setattr(_msolve, "_RESTART", 10)
    with pytest.raises(ConvergenceError, match="after ILU-GMRES") as info:
        msolve(M, b, what="test solve", progress=False)
    assert info.value.block_size == M.shape[0]
    assert info.value.residual > SOLVE_RTOL


def test_fallback_at_the_target_is_returned(system, monkeypatch):
    # BiCGSTAB limited as above, GMRES with its own limits: the fallback's
    # answer meets the target and agrees with a dense solve
    M, b = system
    monkeypatch.setattr(_msolve, "_BICGSTAB_ITER", 1)
    x = msolve(M, b, progress=False)
    assert _backward_error(M, x, b) <= SOLVE_RTOL
    np.testing.assert_allclose(x, np.linalg.solve(M.toarray(), b), rtol=1e-8)
