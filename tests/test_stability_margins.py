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


def test_defective_pair_margin_is_the_holder_cap():
    # X J X^-1 with J a 2 x 2 Jordan block at -1 beside -3 (X random: no
    # diagonal scaling makes it normal): the pair comes out about 1e-7 apart
    # with a first-order margin (scipy's condition numbers) above the cap
    # 100 sqrt(eps) ||M||_F of a cluster of two, which is then its margin;
    # the simple eigenvalue -3 keeps its first-order margin
    rng = np.random.default_rng(1)
    X = rng.standard_normal((3, 3))
    M = X @ np.array([[-1.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -3.0]]) @ np.linalg.inv(X)
    Mb, _ = sla.matrix_balance(M, permute=False)
    w, vl, vr = sla.eig(Mb, left=True, right=True)
    s = np.abs(np.sum(vl.conj() * vr, axis=0)) / (
        np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0))
    first = 100 * EPS * np.linalg.norm(Mb) / s
    cap = 100 * np.sqrt(EPS) * np.linalg.norm(Mb)
    pair = np.flatnonzero(abs(w + 1.0) < 1e-4)
    assert pair.size == 2 and abs(w[pair[0]] - w[pair[1]]) < cap
    assert first[pair].min() > 1.2 * cap
    mu, got = _stability.eigenvalue_margins(M[None])
    order = [int(np.argmin(abs(mu[0] - x))) for x in w]
    got = got[0][order]
    np.testing.assert_allclose(got[pair], [cap, cap], rtol=1e-12)
    single = np.flatnonzero(abs(w + 3.0) < 1e-4)
    np.testing.assert_allclose(got[single], first[single], rtol=1e-3)
