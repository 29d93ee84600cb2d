"""The error margin of each eigenvalue behind every Hurwitz and Schur decision.

``gcons_control._stability.eigenvalue_margins`` gives each eigenvalue
``mu_i`` of the balanced matrix (LAPACK's balancing without permutation,
here ``scipy.linalg.matrix_balance``) the margin ``100 eps ||M||_F / s_i``,
``s_i = |y_i^H x_i| / (||y_i|| ||x_i||)`` its reciprocal condition number
(left and right eigenvectors from ``scipy.linalg.eig``), and caps it for a
cluster of ``k`` computed eigenvalues at ``100 eps^(1/k) ||M||_F``
(Hoelder).  The first-order margin is recomputed here on non-normal
matrices whose eigenvalues have different condition numbers.
"""

import numpy as np
import pytest
import scipy.linalg as sla

from gcons_control import _stability

EPS = np.finfo(float).eps


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("m", [4, 7])
def test_margins_are_scipys_condition_numbers(seed, m):
    rng = np.random.default_rng(seed)
    # X diag(-1 .. -m) X^-1 with two nearly parallel eigenvectors: a
    # non-normality no diagonal scaling removes
    X = rng.standard_normal((m, m))
    X[:, 1] = X[:, 0] + 0.01 * rng.standard_normal(m)
    M = X @ np.diag(-np.arange(1.0, m + 1)) @ np.linalg.inv(X)
    Mb, _ = sla.matrix_balance(M, permute=False)
    w, vl, vr = sla.eig(Mb, left=True, right=True)
    s = np.abs(np.sum(vl.conj() * vr, axis=0)) / (
        np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0))
    assert s.max() / s.min() > 2.0                       # condition numbers differ
    expected = 100 * EPS * np.linalg.norm(Mb) / s
    mu, got = _stability.eigenvalue_margins(M[None])
    order = [int(np.argmin(abs(mu[0] - x))) for x in w]
    np.testing.assert_allclose(mu[0][order], w, rtol=1e-10)
    np.testing.assert_allclose(got[0][order], expected, rtol=1e-6)
