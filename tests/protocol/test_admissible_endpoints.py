"""Endpoints of the exact coupling sets at relative precision 1e-10.

The truth is found independently here: a scan of the spectral radius of
each mode ``A - delta lambda BK`` (or, for the network, of the whole error
system (9), ``I (x) A - delta L-hat (x) BK``, dense) over a log grid of
``delta``, each sign change of ``radius - 1`` bisected to round-off with
``np.linalg.eigvals``.  The agents are 4 integrators in a chain sampled by
``control.c2d`` with poles placed at 0.2, 0.4, 0.6 +- 0.3j, whose Stein
pencil gives its candidate crossings only to about 1e-5 at ``h = 0.03``:
the endpoints must come out refined.
"""

import control
import numpy as np
import pytest

from gcons_control import ClusteredNetwork, admissible_coupling, mode_coupling_set

RTOL = 1e-10


def _agent(h):
    Ac = np.diag(np.ones(3), 1)
    Bc = np.zeros((4, 1))
    Bc[3, 0] = 1.0
    sysd = control.c2d(control.ss(Ac, Bc, np.eye(4), 0), h)
    K = control.place(sysd.A, sysd.B, [0.2, 0.4, 0.6 + 0.3j, 0.6 - 0.3j])
    return np.asarray(sysd.A), np.asarray(sysd.B), np.asarray(K)


def _truth(radius, lo=1e-3, hi=1e3, n=1200):
    """Open intervals where ``radius(d) < 1``, endpoints bisected."""
    d = np.logspace(np.log10(lo), np.log10(hi), n)
    inside = np.array([radius(x) < 1.0 for x in d])
    ends = []
    for k in np.flatnonzero(inside[1:] != inside[:-1]):
        a, b = d[k], d[k + 1]
        fa = inside[k]
        for _ in range(200):
            m = 0.5 * (a + b)
            if not a < m < b:
                break
            if (radius(m) < 1.0) == fa:
                a = m
            else:
                b = m
        ends.append(0.5 * (a + b))
    assert not inside[0] and not inside[-1]      # the set is bounded here
    return list(zip(ends[::2], ends[1::2]))


def _assert_same(intervals, truth):
    assert len(intervals) == len(truth)
    for (lo, hi), (tlo, thi) in zip(intervals, truth):
        assert lo == pytest.approx(tlo, rel=RTOL)
        assert hi == pytest.approx(thi, rel=RTOL)


@pytest.mark.parametrize("h", [0.1, 0.03])
def test_mode_set_endpoints(h):
    A, B, K = _agent(h)
    truth = _truth(lambda d: np.abs(np.linalg.eigvals(A - d * B @ K)).max())
    assert len(truth) == 1 and truth[0][0] == pytest.approx(0.511512, rel=1e-5)
    _assert_same(mode_coupling_set(A, B, K, 1.0, dt=h).set.intervals, truth)


def test_network_group_set_endpoints():
    h = 0.03
    A, B, K = _agent(h)
    W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]], float)
    net = ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")
    L = np.diag(W.sum(axis=1)) - W
    Lhat = L[np.ix_([1, 3], [1, 3])] - L[np.ix_([0, 2], [1, 3])]   # eqs. (10)-(13)
    def E(d):                                                       # error system (9)
        return np.kron(np.eye(2), A) - d * np.kron(Lhat, B @ K)

    truth = _truth(lambda d: np.abs(np.linalg.eigvals(E(d))).max(), lo=1e-2, hi=1e2)
    res = admissible_coupling(A, B, K, net, dt=h, progress=False)
    _assert_same(res.group.set.intervals, truth)
