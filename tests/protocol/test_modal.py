"""Tests of gcons_control.protocol.modal: modal_stability over sigma(L-hat), L_G, L."""

import json
import warnings

import numpy as np
import pytest
import scipy.sparse as sp

from gcons_control.exceptions import DenseTooLargeError
from gcons_control.graph.generators import random_equitable_network
from gcons_control.graph.network import ClusteredNetwork
from gcons_control.paper.example import paper_network
from gcons_control.protocol.closedloop import error_system
from gcons_control.protocol.design import consensus_gain, coupling_bounds
from gcons_control.protocol.modal import ModalStability, modal_stability
from tests.references import (
    assert_same_spectrum,
    random_consensusable_network,
    ref_forest_size,
    ref_quotient_laplacian,
    union_modes,
)

OSC_A = np.array([[0.0, 1.0], [-1.0, 0.0]])
OSC_B = np.array([[0.0], [1.0]])
OSC_K = consensus_gain(OSC_A, OSC_B)[0]


def nonzero_by_count(M, count):
    """Eigenvalues of M without the `count` of smallest modulus (brute force)."""
    ev = np.linalg.eigvals(M)
    return ev[np.argsort(np.abs(ev))[count:]]


@pytest.mark.filterwarnings("ignore::gcons_control.exceptions.HurwitzWarning")
@pytest.mark.parametrize("seed", range(5))
def test_error_system_spectrum_is_union_of_modal_poles(seed):
    net, rng = random_consensusable_network(seed)
    n = 3
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, 2))
    K = rng.standard_normal((2, n))
    d = 0.9
    ms = modal_stability(A, B, K, net, d)
    err = error_system(A, B, K, net, d)
    ev = np.linalg.eigvals(err.A)
    assert_same_spectrum(ev, ms.all_poles())
    assert ms.is_stable == bool(np.all(ev.real < 0))
    assert ms.abscissa == pytest.approx(ev.real.max(), abs=1e-8)
    assert ms.method == "dense" and ms.complete


def test_complex_modes_use_real_realization_and_exact_pairing():
    # a random network whose L-hat has complex eigenvalues
    for seed in range(50):
        net, rng = random_consensusable_network(seed)
        lhat = np.linalg.eigvals(np.asarray(net.reduced_laplacian))
        if np.any(np.abs(lhat.imag) > 1e-3):
            break
    else:  # pragma: no cover
        pytest.skip("no complex L-hat spectrum found")
    # LAPACK on a real matrix: real eigenvalues exactly real, pairs exact
    upper = np.sort_complex(lhat[lhat.imag > 0])
    lower = np.sort_complex(np.conj(lhat[lhat.imag < 0]))
    np.testing.assert_array_equal(upper, lower)
    d = 0.8
    ms = modal_stability(OSC_A, OSC_B, OSC_K, net, d)
    assert ms.conjugate_pair.sum() == upper.size
    assert ms.n_modes == np.count_nonzero(lhat.imag == 0) + upper.size
    assert ms.all_poles().size == 2 * lhat.size
    for lam, pair, poles, hur in zip(ms.eigenvalues, ms.conjugate_pair, ms.poles,
                                     ms.hurwitz):
        M = OSC_A - d * lam * OSC_B @ OSC_K
        expected = np.linalg.eigvals(M)
        if pair:
            assert lam.imag > 0 and poles.size == 4
            expected = np.concatenate([expected, expected.conj()])
        else:
            assert lam.imag == 0 and poles.size == 2
        assert_same_spectrum(poles, expected, rtol=1e-10)
        assert hur == bool(np.max(np.linalg.eigvals(M).real)
                           < -1e-12 * np.linalg.norm(M, 2))


def test_modes_laplacian_and_quotient_zero_modes_by_count():
    net, rng = random_consensusable_network(7)
    A = rng.standard_normal((2, 2))
    d = 1.1
    W = np.asarray(net.adjacency)
    L = np.asarray(net.laplacian)
    Lq = ref_quotient_laplacian(W, [list(c) for c in net.cluster_positions])
    f = ref_forest_size(W)
    f_q = ref_forest_size(Lq * (Lq < 0) * -1.0)
    ms_l = modal_stability(A, OSC_B, OSC_K, net, d, modes="laplacian")
    ms_q = modal_stability(A, OSC_B, OSC_K, net, d, modes="quotient")
    ms_r = modal_stability(A, OSC_B, OSC_K, net, d, modes="reduced")
    assert ms_l.n_zero == f and ms_q.n_zero == f_q and ms_r.n_zero == 0
    BK = OSC_B @ OSC_K
    assert_same_spectrum(ms_l.all_poles(), union_modes(A, BK, d, nonzero_by_count(L, f)))
    assert_same_spectrum(ms_q.all_poles(), union_modes(A, BK, d, nonzero_by_count(Lq, f_q)))
    # Lemma 2: sigma(L) = sigma(L_G) U sigma(L-hat); poles split accordingly
    assert_same_spectrum(
        ms_l.all_poles(), np.concatenate([ms_q.all_poles(), ms_r.all_poles()]))


@pytest.mark.parametrize("system", ["oscillator", "three-state"])
def test_closed_loop_poles_are_modes_plus_f_copies_of_A(system):
    """The n L poles of (4): the laplacian modes and, for the f zero
    eigenvalues left out, f copies of sigma(A)."""
    if system == "oscillator":
        A, B, K = OSC_A, OSC_B, OSC_K
    else:
        A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-0.5, -1.0, 0.2]])
        B = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
        K = consensus_gain(A, B)[0]
    net = random_equitable_network(3, [4, 5, 6], seed=3)
    lap = net.laplacian
    lap = lap.toarray() if sp.issparse(lap) else np.asarray(lap)
    M = np.kron(np.eye(lap.shape[0]), A) - 0.9 * np.kron(lap, B @ K)
    ms = modal_stability(A, B, K, net, 0.9, modes="laplacian")
    ours = np.concatenate([ms.all_poles()] + [np.linalg.eigvals(A)] * ms.n_zero)
    assert_same_spectrum(ours, np.linalg.eigvals(M))


def test_sparse_method_is_partial_and_honest():
    net = random_equitable_network(5, 30, seed=11)
    E = error_system(OSC_A, OSC_B, OSC_K, net, 1.0)
    dense = modal_stability(OSC_A, OSC_B, OSC_K, net, 1.0)
    assert dense.complete and dense.method == "dense"
    assert dense.abscissa == pytest.approx(np.linalg.eigvals(E.A).real.max(), abs=1e-8)
    part = modal_stability(OSC_A, OSC_B, OSC_K, net, 1.0, method="sparse")
    assert not part.complete and part.method == "sparse"
    assert "partial" in str(part) and part.to_dict()["complete"] is False
    assert part.n_modes < dense.n_modes
    # a subset of the modes: the abscissa is a lower bound, and with the
    # Riccati gain the smallest real parts decide (eq. (18)), so it is exact
    assert part.abscissa <= dense.abscissa + 1e-8
    assert part.abscissa == pytest.approx(dense.abscissa, abs=1e-6)
    lap = modal_stability(OSC_A, OSC_B, OSC_K, net, 1.0, modes="laplacian",
                          method="sparse")
    full = modal_stability(OSC_A, OSC_B, OSC_K, net, 1.0, modes="laplacian")
    assert lap.n_zero == full.n_zero == net.spanning_forest_size()
    assert lap.abscissa == pytest.approx(full.abscissa, abs=1e-6) and lap.abscissa < 0


def test_modes_and_method_invalid():
    with pytest.raises(ValueError, match="modes"):
        modal_stability(OSC_A, OSC_B, OSC_K, paper_network(), 1.0, modes="full")
    with pytest.raises(ValueError, match="method"):
        modal_stability(OSC_A, OSC_B, OSC_K, paper_network(), 1.0, method="arpack")
    with pytest.raises(TypeError, match="zero_tol"):
        modal_stability(OSC_A, OSC_B, OSC_K, paper_network(), 1.0, zero_tol=1e-8)


def test_dense_limit():
    net = random_equitable_network(4, 30, seed=1)
    with pytest.raises(DenseTooLargeError, match="method='sparse'"):
        modal_stability(OSC_A, OSC_B, OSC_K, net, 1.0, method="dense", dense_limit=50)


def test_paper_example_modes():
    net = paper_network()
    b = coupling_bounds(net)
    ms = modal_stability(OSC_A, OSC_B, OSC_K, net, b.group)
    assert ms.is_stable and ms.n_modes == 5 and not ms.conjugate_pair.any()
    # sigma(L-hat) of the paper: 1.6 -+ sqrt(0.26), 1.2 (twice), 2
    np.testing.assert_allclose(
        ms.eigenvalues.real, [1.6 - np.sqrt(0.26), 1.2, 1.2, 2.0, 1.6 + np.sqrt(0.26)],
        rtol=1e-7)
    assert modal_stability(OSC_A, OSC_B, OSC_K, net, b.pattern,
                           modes="laplacian").is_stable


def test_not_consensusable_keeps_the_zero_mode():
    W = np.zeros((4, 4))
    W[2, 0] = W[3, 1] = 1.0
    W[3, 2] = 0.5
    net = ClusteredNetwork(W, [(0, 1), (2, 3)], convention="in")
    ms = modal_stability(OSC_A, OSC_B, OSC_K, net, 100.0)
    # Lemma 1: f = 2, f_G = 1, so L-hat has exactly one zero eigenvalue
    assert ms.n_zero == 1 and not ms.is_stable
    assert ms.critical_eigenvalue == 0
    np.testing.assert_allclose(np.sort_complex(ms.poles[0]),
                               np.sort_complex(np.linalg.eigvals(OSC_A)), atol=1e-12)
    # the zero mode is exactly A: Hurwitz iff A is
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert modal_stability(-np.eye(2), OSC_B, OSC_K, net, 100.0).is_stable


def _stability_threshold(A, B, K, net, lo=1e-4, hi=10.0, iters=60):
    """Smallest delta with all reduced modes Hurwitz (bisection)."""
    assert modal_stability(A, B, K, net, hi).is_stable
    assert not modal_stability(A, B, K, net, lo).is_stable
    for _ in range(iters):
        mid = np.sqrt(lo * hi)
        if modal_stability(A, B, K, net, mid).is_stable:
            hi = mid
        else:
            lo = mid
    return hi


def test_threshold_below_group_bound_and_unstable_below():
    # agent with a real unstable eigenvalue: real modes can be destabilised
    A = np.array([[0.5, 1.0], [0.0, 1.0]])
    B = np.array([[0.0], [1.0]])
    K, _, _ = consensus_gain(A, B)
    net = paper_network()
    b = coupling_bounds(net)
    d_star = _stability_threshold(A, B, K, net)
    assert d_star <= b.group  # the bound (17) is sufficient
    below = modal_stability(A, B, K, net, 0.9 * d_star)
    assert not below.is_stable and below.abscissa > 0
    assert below.critical_eigenvalue.real == pytest.approx(1.6 - np.sqrt(0.26), rel=1e-7)
    assert modal_stability(A, B, K, net, 1.1 * d_star).is_stable
    err = error_system(A, B, K, net, 0.9 * d_star)
    assert np.max(np.linalg.eigvals(err.A).real) > 0


def test_modal_str_and_dict():
    net, _ = random_consensusable_network(2)
    ms = modal_stability(OSC_A, OSC_B, OSC_K, net, 0.5)
    assert isinstance(ms, ModalStability)
    s = str(ms)
    assert "Hurwitz" in s and "reduced" in s
    d = json.loads(json.dumps(ms.to_dict()))
    assert d["is_stable"] == ms.is_stable and d["method"] == "dense"
    assert len(d["poles"]) == ms.n_modes
    with pytest.raises(Exception):
        ms.delta = 3.0
    ms_l = modal_stability(OSC_A, OSC_B, OSC_K, net, 0.5, modes="laplacian")
    assert "zero eigenvalue" in str(ms_l)


def test_hurwitz_margin_is_relative_to_the_mode_matrix():
    # A - d*lambda*BK with abscissa exactly 0 is not Hurwitz, whatever tol
    net = paper_network()
    ms = modal_stability([[0.0]], [[1.0]], [[0.0]], net, 1.0)
    assert not ms.is_stable and not ms.hurwitz.any()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        modal_stability(OSC_A, OSC_B, OSC_K, net, 1.0, tol=0.0)
    # scalar agent a = 1, bk = 1: the mode 1 - d*lambda has abscissa
    # 1 - d*lambda and norm |1 - d*lambda|; Hurwitz iff d*lambda > 1
    lam_min = 1.6 - np.sqrt(0.26)
    d0 = 1.0 / lam_min
    assert not modal_stability([[1.0]], [[1.0]], [[1.0]], net, d0 * (1 - 1e-9)).is_stable
    assert modal_stability([[1.0]], [[1.0]], [[1.0]], net, d0 * (1 + 1e-9)).is_stable
    # a margin larger than 1 can never be met (abscissa >= -||M||)
    assert not modal_stability([[1.0]], [[1.0]], [[1.0]], net, 10.0, tol=1.0).is_stable


@pytest.mark.filterwarnings("ignore::gcons_control.exceptions.HurwitzWarning")
def test_sparse_route_finds_an_interior_critical_mode():
    """A gain for which A - sigma BK is unstable only for sigma in
    (0.338, 0.995): the critical eigenvalues of L-hat are interior (neither
    of smallest real part nor of largest modulus); the sparse route's
    abscissa is still that of the error system (brute force)."""
    A = np.array([[-0.1, 1.0], [-1.0, -0.1]])
    B = np.eye(2)
    K = np.array([[0.0, 3.0], [-1.0, 0.0]])
    net = random_equitable_network(12, 10, seed=0)
    d = 0.25
    E = error_system(A, B, K, net, d).A
    brute = np.linalg.eigvals(E).real.max()
    ms = modal_stability(A, B, K, net, d, method="sparse", progress=False)
    assert ms.abscissa == pytest.approx(brute, abs=1e-9) and not ms.is_stable
    lam = np.linalg.eigvals(np.asarray(net.reduced_laplacian))
    crit = ms.critical_eigenvalue
    by_re = np.sort(lam.real)
    by_mod = np.sort(abs(lam))
    assert by_re[6] < crit.real < by_re[-7] and abs(crit) < by_mod[-7]


def test_sparse_route_progress_flag():
    net = random_equitable_network(5, 12, seed=1)
    with pytest.raises(TypeError, match="progress"):
        modal_stability(OSC_A, OSC_B, OSC_K, net, 1.0, method="sparse", progress="no")
    ms = modal_stability(OSC_A, OSC_B, OSC_K, net, 1.0, method="sparse", progress=False)
    assert ms.method == "sparse" and ms.dt == 0 and not ms.discrete
