"""The sparse routes of modal_stability where a wrong variant answers differently.

Each test is built so that a plausible one-line bug in the route it covers
changes the answer: ARPACK on L_G missing (or keeping) a zero eigenvalue,
the sparse-plus-rank-N form of L-hat losing its rank-N term, the Krylov
iteration on L-hat returning a zero eigenvalue as a mode, the final
eigenpair residual check not firing.  Expected values come from numpy
eigenvalues of matrices the tests build themselves from the paper's
formulas (L, L_G, L-hat of eqs. (7), (10)-(13), the closed loop (4) and the
error system (9)), never from the package's dense route alone.
"""

import control
import numpy as np
import pytest
import scipy.sparse as sp

from gcons_control import ClusteredNetwork, random_equitable_network
from gcons_control.exceptions import ConvergenceError
from gcons_control.protocol import modal
from gcons_control.protocol.modal import modal_stability

#: an unstable agent (abscissa +0.05) with its Riccati gain: the mode of a
#: small eigenvalue of L_G or L-hat is unstable for small delta
AU = np.array([[0.05, 1.0], [-1.0, 0.05]])
BU = np.array([[0.0], [1.0]])
KU = control.care(AU, BU, np.eye(2))[2]


def _dense(M):
    return np.asarray(M.toarray() if sp.issparse(M) else M, dtype=float)


def _matrices(net):
    """``L``, ``L_G`` and ``L-hat`` from their definitions (eqs. (3), (7), (10)-(13))."""
    W = _dense(net.adjacency)
    L = np.diag(W.sum(axis=1)) - W
    clusters = [np.asarray(c) for c in net.cluster_positions]
    N = len(clusters)
    LG = np.zeros((N, N))
    for i, ci in enumerate(clusters):
        for j, cj in enumerate(clusters):
            if i != j:
                LG[i, j] = -W[ci[0], cj].sum()      # -alpha_ij, eq. (6)
        LG[i, i] = -LG[i].sum()
    rep = {int(c.min()) for c in clusters}
    rep_of = {int(k): int(c.min()) for c in clusters for k in c}
    nr = np.array(sorted(set(range(W.shape[0])) - rep))
    Lhat = L[np.ix_(nr, nr)] - L[np.ix_([rep_of[k] for k in nr], nr)]
    return L, LG, Lhat


def _mode_abscissa(lams, delta):
    """max Re of the poles of A - delta lambda BK over the given eigenvalues."""
    return max(np.linalg.eigvals(AU - delta * lam * BU @ KU).real.max() for lam in lams)


def test_representatives_are_first_members():
    # _matrices takes the smallest member of each cluster as its representative
    net = random_equitable_network(6, 3, seed=0)
    assert [int(r) for r in net.representatives] == [int(min(c)) for c in net.cluster_positions]


def test_quotient_arpack_keeps_the_critical_eigenvalue():
    # ARPACK's 'SR' run on L_G alone misses the zero here; removing a zero by
    # count then deleted lambda = 0.2451, the critical mode
    net = random_equitable_network(30, 2, seed=1)
    delta = 0.1965
    L, LG, _ = _matrices(net)
    # truth 1: the full closed loop (4), np.linalg.eigvals
    full = np.linalg.eigvals(np.kron(np.eye(L.shape[0]), AU) - delta * np.kron(L, BU @ KU))
    # the f_G = 1 zero of L_G and the f = 1 zero of L have the mode A (Re 0.05);
    # every other pole is a nonzero mode's
    re = np.sort(full.real)[::-1]
    assert np.allclose(re[:2], 0.05)
    truth = re[2]
    assert truth > 0.0                              # unstable: ~ +0.0149
    assert truth == pytest.approx(0.0149334, abs=1e-6)
    # truth 2: the quotient's nonzero eigenvalues, one mode each
    lg = np.linalg.eigvals(LG)
    lg = lg[np.argsort(np.abs(lg))][1:]
    assert _mode_abscissa(lg, delta) == pytest.approx(truth, rel=1e-9)
    for method in ("dense", "sparse"):
        ms = modal_stability(AU, BU, KU, net, delta, modes="quotient", method=method,
                             progress=False)
        assert not ms.is_stable
        assert ms.abscissa == pytest.approx(truth, rel=1e-8)
        assert ms.n_zero == 1
    assert ms.method == "sparse" and not ms.complete
    assert np.min(np.abs(ms.eigenvalues - np.min(lg.real))) < 1e-8


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_quotient_arpack_several_roots_no_zero_mode(seed):
    # several root components: f_G zeros, each of which ARPACK would find on
    # L_G itself; none may come back as a mode (its mode is A, unstable)
    net = random_equitable_network(40, 2, n_roots=4, seed=seed)
    _, LG, _ = _matrices(net)
    lg = np.linalg.eigvals(LG)
    lg = lg[np.argsort(np.abs(lg))]
    assert np.abs(lg[:4]).max() < 1e-12 and np.abs(lg[4]) > 1e-3
    nonzero = lg[4:]
    delta = 5.0 / np.min(nonzero.real)          # every nonzero mode Hurwitz
    assert _mode_abscissa(nonzero, delta) < 0
    ms = modal_stability(AU, BU, KU, net, delta, modes="quotient", method="sparse",
                         progress=False)
    assert ms.n_zero == 4
    assert ms.is_stable
    assert np.min(np.abs(ms.eigenvalues)) > 1e-3 * np.max(np.abs(nonzero))
    # each returned value is a nonzero eigenvalue of L_G, the smallest-real
    # ones among them
    for lam in ms.eigenvalues:
        assert np.min(np.abs(nonzero - lam)) <= 1e-8 * np.abs(nonzero).max()
    smallest = np.sort(nonzero.real)[:3]
    for x in smallest:
        assert np.min(np.abs(ms.eigenvalues.real - x)) <= 1e-8 * np.abs(nonzero).max()
    assert ms.abscissa == pytest.approx(_mode_abscissa(nonzero, delta), rel=1e-8)


def test_quotient_arpack_small_quotient_every_nonzero_eigenvalue():
    # N = 9 clusters, three root components (a slow 3-cycle of clusters and
    # two single clusters): ARPACK's Krylov space is the whole space, so on
    # L_G itself it would return the three zeros; every nonzero eigenvalue
    # is asked for, the cycle's among the smallest
    Q = np.zeros((9, 9))
    Q[0, 2] = Q[1, 0] = Q[2, 1] = 0.05
    Q[5, 0], Q[5, 3], Q[6, 4], Q[6, 5] = 1.0, 0.5, 2.0, 0.7
    Q[7, 6], Q[8, 7], Q[8, 3] = 1.3, 0.45, 0.9
    net = random_equitable_network(None, 2, quotient=Q, seed=0)
    _, LG, _ = _matrices(net)
    lg = np.linalg.eigvals(LG)
    lg = lg[np.argsort(np.abs(lg))][3:]
    assert np.abs(lg).min() > 1e-2
    expected = np.sort_complex(lg[lg.imag >= 0])        # one per conjugate pair
    delta = 1.0
    ms = modal_stability(AU, BU, KU, net, delta, modes="quotient", method="sparse",
                         progress=False)
    assert ms.method == "sparse" and ms.n_zero == 3
    got = np.sort_complex(ms.eigenvalues)
    assert got.size == expected.size
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
    assert ms.abscissa == pytest.approx(_mode_abscissa(lg, delta), rel=1e-8)


def test_quotient_arpack_only_zeros():
    # every eigenvalue of L_G is zero (no inter-cluster edge): no mode at all
    W = np.zeros((20, 20))
    for i in range(0, 20, 2):
        W[i, i + 1] = W[i + 1, i] = 1.0
    net = ClusteredNetwork(W, [[i, i + 1] for i in range(0, 20, 2)])
    ms = modal_stability(AU, BU, KU, net, 1.0, modes="quotient", method="sparse",
                         progress=False)
    assert ms.n_modes == 0 and ms.n_zero == 10 and ms.is_stable


def _rank_n_network():
    """Representatives that hear their whole cluster: L-hat's fill-in is large,
    so the sparse route applies it as ``L~ - R Gamma``; three roots."""
    net0 = random_equitable_network(12, 30, inter_degree=1, intra_degree=1, n_roots=3,
                                    seed=5)
    W = _dense(net0.adjacency).copy()
    for c in net0.cluster_positions:
        r = min(c)
        for k in c:
            if k != r:
                W[r, k] += 0.3
    return ClusteredNetwork(W, [list(c) for c in net0.cluster_positions])


def test_operator_route_needs_its_rank_n_term():
    net = _rank_n_network()
    Lh, _ = modal._reduced_matrix(net)
    assert not sp.issparse(Lh)                   # the sparse-plus-rank-N operator
    _, _, Lhat = _matrices(net)
    ev = np.linalg.eigvals(Lhat)
    nr = np.asarray(net.nonrepresentatives)
    L = np.diag(_dense(net.adjacency).sum(1)) - _dense(net.adjacency)
    # without the rank-N term the spectrum is far from L-hat's
    assert np.linalg.eigvals(L[np.ix_(nr, nr)]).real.min() < 0.1 * ev.real.min()
    for factor in (0.6, 3.0):
        delta = factor * 0.5 / ev.real.min()
        err = (np.kron(np.eye(Lhat.shape[0]), AU) - delta * np.kron(Lhat, BU @ KU))
        truth = np.linalg.eigvals(err).real.max()       # the error system (9)
        ms = modal_stability(AU, BU, KU, net, delta, method="sparse", progress=False)
        assert ms.method == "sparse"
        assert ms.abscissa == pytest.approx(truth, rel=1e-7, abs=1e-9)
        assert ms.is_stable == (truth < 0)


@pytest.mark.parametrize("shape", [(4, 3, 1), (40, 5, 2)])
def test_reduced_zeros_never_modes_of_the_laplacian(shape):
    # root clusters without internal edges: f > f_G, so L-hat has f - f_G
    # zeros; their mode is A (unstable), left out of modes="laplacian"
    N, s, seed = shape
    net = random_equitable_network(N, s, ensure_cluster_spanning_trees=False,
                                   intra_degree=0, n_roots=2, seed=seed)
    L, _, Lhat = _matrices(net)
    lam = np.linalg.eigvals(L)
    f = net.zero_eigenvalue_count()
    lam = lam[np.argsort(np.abs(lam))]
    assert np.abs(lam[:f]).max() < 1e-12 and np.abs(lam[f]) > 1e-3
    zh = np.linalg.eigvals(Lhat)
    n_zh = int(np.sum(np.abs(zh) < 1e-12))
    assert n_zh == f - 2 and n_zh >= 2
    delta = 5.0 / np.min(lam[f:].real)
    truth = _mode_abscissa(lam[f:], delta)
    assert truth < 0
    ms = modal_stability(AU, BU, KU, net, delta, modes="laplacian", method="sparse",
                         progress=False)
    assert ms.method == "sparse" and ms.is_stable
    assert ms.abscissa == pytest.approx(truth, rel=1e-8)
    assert np.min(np.abs(ms.eigenvalues)) > 1e-3
    red = modal_stability(AU, BU, KU, net, delta, modes="reduced", method="sparse",
                          progress=False)
    # the zeros of L-hat are kept for "reduced", once, exactly 0: mode A
    assert np.count_nonzero(red.eigenvalues == 0) == 1
    assert np.min(np.abs(red.eigenvalues[red.eigenvalues != 0])) > 1e-3
    assert not red.is_stable and red.abscissa == pytest.approx(0.05, rel=1e-12)


def test_final_eigenpair_residual_check_fires(monkeypatch):
    # a loose convergence target stops the iteration with inaccurate Ritz
    # pairs: the residual check on L-hat must refuse them
    net = random_equitable_network(100, 5, seed=4)
    monkeypatch.setattr(modal, "OPERATOR_ARPACK_TOL", 1e-1)
    with pytest.raises(ConvergenceError, match="eigenpair residual"):
        modal_stability(AU, BU, KU, net, 0.3, method="sparse", progress=False)


def test_arpack_no_convergence_is_a_convergence_error(monkeypatch):
    import scipy.sparse.linalg as spla

    def fails(*args, **kwargs):
        raise spla.ArpackNoConvergence("no convergence", np.zeros(0), np.zeros((0, 0)))

    net = random_equitable_network(30, 2, seed=1)
    monkeypatch.setattr(modal.spla, "eigs", fails)
    with pytest.raises(ConvergenceError, match="ARPACK"):
        modal_stability(AU, BU, KU, net, 0.2, modes="quotient", method="sparse",
                        progress=False)
