"""The projector-row rule of asymptotic_pattern, just inside and just outside.

Two root clusters 0, 1 and two followers 2, 3 that hear both roots: the
zero eigenvalue's projector has the follower rows ``(p_i, 1 - p_i, 0, 0)``
with ``p_i`` the share of root 0 in follower i's in-weight (the final
state of a follower is that convex combination of the roots'), and unit
root rows, so the largest row norm is 1 and the two follower rows are
``sqrt(2) |p_2 - p_3|`` apart -- known by hand.  For a large delta every
nonzero mode decays and only the zero eigenvalue persists.  The followers
are one group exactly when that distance is within ``group_tol``, at every
scale of the weights (``c W`` with ``delta / c``).
"""

import control
import numpy as np
import pytest

from gcons_control import ClusteredNetwork, asymptotic_pattern

A = np.array([[0.0, 1.0], [-1.0, 0.0]])
B = np.array([[0.0], [1.0]])
K = control.care(A, B, np.eye(2))[2]


def _network(gap, c):
    """Clusters of two agents (mutual intra edges): roots {0, 1}, {2, 3};
    followers {4, 5}, {6, 7} with root-0 shares 0.3 and 0.3 + gap / sqrt(2)."""
    p = [0.3, 0.3 + gap / np.sqrt(2.0)]
    total = [1.0, 1.7]                           # distinct nonzero eigenvalues
    W = np.zeros((8, 8))
    for k in range(0, 8, 2):
        W[k, k + 1] = W[k + 1, k] = c
    for first, pi, si in zip((4, 6), p, total):
        for row in (first, first + 1):
            W[row, 0] = c * si * pi
            W[row, 2] = c * si * (1.0 - pi)
    return ClusteredNetwork(W, [[0, 1], [2, 3], [4, 5], [6, 7]])


@pytest.mark.parametrize("c", [1e-6, 1.0, 1e6])
@pytest.mark.parametrize("group_tol", [None, 1e-5])
@pytest.mark.parametrize("factor, merged", [(0.5, True), (2.0, False)])
def test_projector_rows_inside_and_outside(c, group_tol, factor, merged):
    tol = 1e-7 if group_tol is None else group_tol         # the documented default
    net = _network(factor * tol, c)
    pat = asymptotic_pattern(A, B, K, net, 20.0 / c, group_tol=group_tol)
    assert int(np.count_nonzero(pat.persisting)) == 1     # only lambda = 0
    expected = ((0,), (1,), (2, 3)) if merged else ((0,), (1,), (2,), (3,))
    assert pat.groups == expected
    # the projector rows are the hand-computed shares
    P = pat.persisting_projector
    share = P[2:, 0].real
    assert share[0] == pytest.approx(0.3, abs=1e-12)
    assert share[1] - share[0] == pytest.approx(factor * tol / np.sqrt(2.0), rel=1e-6)
