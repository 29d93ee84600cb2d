"""The merge-mode rule of asymptotic_pattern, just inside and just outside.

Two root clusters 0, 1 and two followers 2, 3 with the same share ``p`` of
root 0 in their in-weight (so the persisting projector, of the zero
eigenvalue, has equal follower rows: one group ``(2, 3)``), in-weights
``s2 = 1``, ``s3 = 1 + eta`` from the roots and ``e = 0.5`` from each other.
The decaying modes are the eigenvalues of the follower block ``S = [[s2 + e,
-e], [-e, s3 + e]]`` (the root rows of L_G are zero, so every decaying right
eigenvector vanishes on the roots), computed here in closed form: the
smaller one, ``lambda_1``, has the right eigenvector ``(e, s2 + e -
lambda_1)``, whose two entries differ by about ``eta / (2 e)`` relative to
the larger.  The group's merge mode is the slowest decaying mode whose
follower rows differ by more than ``group_tol`` times the larger: ``lambda_1``
when that relative difference is above ``group_tol``, else ``lambda_2`` (whose
eigenvector has entries of opposite signs).  Which mode decays slower is
read from ``numpy.linalg.eigvals`` of ``A - delta lambda BK``.  Pinned at
half and twice the tolerance, at every scale of the weights (``c W`` with
``delta / c``).
"""

import control
import numpy as np
import pytest

from gcons_control import ClusteredNetwork, asymptotic_pattern

A = np.array([[0.0, 1.0], [-1.0, 0.0]])
B = np.array([[0.0], [1.0]])
K = control.care(A, B, np.eye(2))[2]
P_SHARE, E, DELTA = 0.3, 0.5, 0.5


def _eta_for(rel):
    """``eta`` giving a relative difference ``rel`` between the entries of
    lambda_1's eigenvector: ``rel = 1 - (s2 + e - lambda_1) / e`` solved
    for ``s3`` (exact, from ``(a - lambda)(b - lambda) = e^2``)."""
    a = 1.0 + E
    lam1 = a - E * (1.0 - rel)                  # s2 + e - lambda_1 = e (1 - rel)
    b = lam1 + E * E / (a - lam1)
    return b - E - 1.0


def _network(eta, c):
    """Clusters of two agents (mutual intra edges of weight c)."""
    W = np.zeros((8, 8))
    for k in range(0, 8, 2):
        W[k, k + 1] = W[k + 1, k] = c
    for first, s, other in ((4, 1.0, 6), (6, 1.0 + eta, 4)):
        for row in (first, first + 1):
            W[row, 0] = c * s * P_SHARE
            W[row, 2] = c * s * (1.0 - P_SHARE)
            W[row, other] = c * E               # all of the other follower's weight
    return ClusteredNetwork(W, [[0, 1], [2, 3], [4, 5], [6, 7]])


def _follower_modes(eta):
    """Closed-form eigenvalues of S and lambda_1's relative entry difference."""
    a, b = 1.0 + E, 1.0 + eta + E
    mid, rad = 0.5 * (a + b), np.hypot(0.5 * (a - b), E)
    lam1, lam2 = mid - rad, mid + rad
    v = np.array([E, a - lam1])
    return lam1, lam2, abs(v[0] - v[1]) / np.abs(v).max()


def _rate(g):
    return -np.linalg.eigvals(A - g * B @ K).real.max()


@pytest.mark.parametrize("c", [1e-6, 1.0, 1e6])
@pytest.mark.parametrize("group_tol", [None, 1e-5])
@pytest.mark.parametrize("factor", [0.5, 2.0])
def test_merge_mode_inside_and_outside(c, group_tol, factor):
    tol = 1e-7 if group_tol is None else group_tol          # the documented default
    eta = _eta_for(factor * tol)
    lam1, lam2, rel = _follower_modes(eta)
    assert rel == pytest.approx(factor * tol, rel=1e-6)
    assert 0 < _rate(DELTA * lam1) < _rate(DELTA * lam2)   # lambda_1 decays slower
    net = _network(eta, c)
    pat = asymptotic_pattern(A, B, K, net, DELTA / c, group_tol=group_tol)
    assert pat.groups == ((0,), (1,), (2, 3))
    g = pat.groups.index((2, 3))
    expected = lam1 if factor > 1 else lam2
    assert pat.merge_eigenvalues[g].real / c == pytest.approx(expected, rel=1e-9)
    assert pat.merge_rates[g] == pytest.approx(_rate(DELTA * expected), rel=1e-8)
