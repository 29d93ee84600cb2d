"""gcons_control.graph.spectral: sigma(L), sigma(L_G), sigma(L-hat) by
strong-component blocks with the zeros of Lemma 1 set exactly, the zero
counts (combinatorial and the algebraic cross-check), min Re lambda(L-hat)
(bound (17)), lambda_underline (bound (23)), SpectralValue as a number, the
dense (LAPACK) and sparse (ARPACK) routes and the error paths.

Reference values: hand computation (tests.references.REF_CASES), numpy.linalg on the
reference matrices of tests/references.py, networkx for forest sizes.
"""

import json
import pickle
import warnings

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from gcons_control import ClusteredNetwork
from gcons_control.exceptions import (
    ConvergenceError,
    DenseTooLargeError,
    GconsWarning,
    NotEquitableError,
    ParameterError,
)
from gcons_control.graph.spectral import (
    SpectralValue,
    eigenvalues,
    lambda_underline,
    min_re_reduced_eigenvalue,
    zero_eigenvalue_count,
)
from gcons_control.paper.example import paper_network
from tests.references import (
    REF_CASES,
    large_equitable_sparse,
    non_equitable_W,
    random_digraph,
    random_equitable_lift,
    ref_forest_size,
    ref_laplacian,
    ref_quotient_laplacian,
    ref_reduced_laplacian,
    spectra_match,
    split_root_sparse,
)


def ref_lambda_underline(W, rtol=1e-9):
    """eq. (23) straight from sigma(L): least real part of a nonzero eigenvalue
    (a test-side threshold on well-scaled reference networks)."""
    L = ref_laplacian(W)
    ev = np.linalg.eigvals(L)
    nz = ev[np.abs(ev) > rtol * max(1.0, np.abs(L).max())]
    return nz.real.min() if nz.size else np.inf


# ---------------------------------------------------------------------------
# full spectra
# ---------------------------------------------------------------------------
class TestSpectra:
    def test_reference_cases(self, ref_case):
        net = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        ev = eigenvalues(net)
        spectra_match(ev, ref_case.spectrum, 1e-12)
        union = np.r_[eigenvalues(net, "quotient"), eigenvalues(net, "reduced")]
        spectra_match(union, ref_case.spectrum, 1e-12)                 # Lemma 2
        assert np.all(np.diff(ev.real) >= 0)                           # sorted by Re
        assert eigenvalues(net, "quotient").size == len(ref_case.clusters)
        assert eigenvalues(net, "reduced").size == ref_case.W.shape[0] - len(ref_case.clusters)
        # the zeros are exactly zero, as many as Lemma 1 says
        assert np.count_nonzero(ev == 0) == ref_case.forest
        assert np.count_nonzero(eigenvalues(net, "quotient") == 0) == ref_case.quotient_forest
        assert np.count_nonzero(eigenvalues(net, "reduced") == 0) \
            == ref_case.forest - ref_case.quotient_forest
        nz = eigenvalues(net, nonzero=True)
        spectra_match(nz, [x for x in ref_case.spectrum if x != 0], 1e-12)

    def test_random_lift_against_numpy(self):
        lift = random_equitable_lift(np.random.default_rng(2), [3, 2, 4, 1, 2],
                                     quotient_density=0.5, intra_density=0.6)
        for A in (lift.W, lift.sparse()):
            net = ClusteredNetwork(A, lift.clusters, convention="in")
            spectra_match(eigenvalues(net),
                          np.linalg.eigvals(ref_laplacian(lift.W)), 1e-8)
            spectra_match(eigenvalues(net, "quotient"),
                          np.linalg.eigvals(ref_quotient_laplacian(lift.W, lift.clusters)), 1e-8)
            spectra_match(eigenvalues(net, "reduced"),
                          np.linalg.eigvals(ref_reduced_laplacian(lift.W, lift.clusters)), 1e-8)

    def test_heavy_and_light_parts_apart(self):
        # L-hat's eigenvalues are exactly 3e-3 and 2e8
        W = np.zeros((4, 4))
        W[0, 1] = W[1, 0] = 1e8
        W[2, 3] = W[3, 2] = W[2, 0] = W[3, 1] = 1e-3
        net = ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")
        np.testing.assert_allclose(eigenvalues(net, "reduced").real, [3e-3, 2e8], rtol=1e-12)
        # sigma(L) = {0, 2e8} u {1e-3, 3e-3} (hand: the light block is
        # [[2e-3, -1e-3], [-1e-3, 2e-3]])
        np.testing.assert_allclose(eigenvalues(net).real,
                                   [0, 1e-3, 3e-3, 2e8], rtol=1e-12, atol=0)
        assert eigenvalues(net)[0] == 0

    def test_not_equitable(self):
        net = ClusteredNetwork(non_equitable_W(), [[0, 1], [2, 3, 4]], convention="in")
        spectra_match(eigenvalues(net),
                      np.linalg.eigvals(ref_laplacian(non_equitable_W())), 1e-12)
        with pytest.raises(NotEquitableError):
            eigenvalues(net, "reduced")
        with pytest.raises(NotEquitableError):
            min_re_reduced_eigenvalue(net)

    def test_all_singletons_empty_reduced_spectrum(self, small_W):
        net = ClusteredNetwork(small_W, [[0], [1], [2], [3]], allow_trivial=True, convention="in")
        assert eigenvalues(net, "reduced").shape == (0,)
        v = min_re_reduced_eigenvalue(net)
        assert v.value == np.inf and np.isnan(v.eigenvalue.real)

    def test_which_by_hand(self):
        # W of the docstring: L, L_G and L-hat built by hand from eqs. (3),
        # (7) and (10)-(13); the clusters {0, 1}, {2, 3}, representatives 0, 2
        W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
        L = np.diag(W.sum(1)) - W
        LG = np.array([[0.0, 0.0], [-0.5, 0.5]])     # alpha_21 = 0.5
        # L-hat = L[nonrep, nonrep] - 1 L[rep, nonrep] per cluster (Lemma 2):
        # rows/columns {1, 3}
        Lhat = np.array([[L[1, 1] - L[0, 1], L[1, 3] - L[0, 3]],
                         [L[3, 1] - L[2, 1], L[3, 3] - L[2, 3]]])
        net = ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")
        for which, M in (("laplacian", L), ("quotient", LG), ("reduced", Lhat)):
            spectra_match(eigenvalues(net, which), np.linalg.eigvals(M), 1e-12)
            spectra_match(eigenvalues(net, which=which), np.linalg.eigvals(M), 1e-12)
        spectra_match(eigenvalues(net), np.linalg.eigvals(L), 1e-12)
        spectra_match(eigenvalues(net, "quotient", nonzero=True), [0.5], 1e-12)
        for bad in ("Laplacian", "L", None, 0):
            with pytest.raises(ParameterError, match="which"):
                eigenvalues(net, bad)
        import gcons_control
        for old in ("laplacian_eigenvalues", "quotient_eigenvalues", "reduced_eigenvalues"):
            assert not hasattr(gcons_control, old)

    def test_returned_arrays_are_fresh(self, small_W):
        net = ClusteredNetwork(small_W, [[0, 1], [2, 3]], convention="in")
        ev = eigenvalues(net)
        ev[:] = 7
        assert eigenvalues(net)[0] == 0


# ---------------------------------------------------------------------------
# zero-eigenvalue counts (Lemma 1(b))
# ---------------------------------------------------------------------------
class TestZeroCounts:
    @pytest.mark.parametrize("scale", [1e-12, 1e-6, 1.0, 1e6, 1e12])
    def test_scale_invariant(self, scale):
        case = REF_CASES[2]            # two roots: 2 zero eigenvalues
        net = ClusteredNetwork(case.W * scale, case.clusters, convention="in")
        for method in ("combinatorial", "algebraic"):
            assert zero_eigenvalue_count(net, method=method) == 2
            assert zero_eigenvalue_count(net, which="quotient", method=method) == 2
            assert zero_eigenvalue_count(net, which="reduced", method=method) == 0

    def test_combinatorial_is_exact_where_a_threshold_is_not(self):
        # a tiny eigenvalue next to a heavy one: the combinatorial count and
        # the algebraic one (relative to each block) both say 1 zero
        W = np.zeros((4, 4))
        W[0, 1] = W[1, 0] = 1e8
        W[2, 3] = W[3, 2] = W[2, 0] = W[3, 1] = 1e-3
        net = ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")
        assert net.spanning_forest_size() == 1 == ref_forest_size(W)
        assert net.zero_eigenvalue_count() == 1
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            assert net.zero_eigenvalue_count(method="algebraic") == 1
        # a global threshold (1e-8 x max in-degree) would call 3 of them zero
        ev = np.linalg.eigvals(ref_laplacian(W))
        assert np.sum(np.abs(ev) <= 1e-8 * W.sum(axis=1).max()) == 3

    def test_algebraic_disagreement_is_reported(self):
        # an eigenvalue 1e-6 relative to its block: zero only for a loose zero_tol
        W = np.zeros((4, 4))
        W[0, 1] = W[1, 0] = 1.0
        W[2, 3] = W[3, 2] = 1.0
        W[2, 0] = W[3, 1] = 1e-6
        net = ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")
        assert net.zero_eigenvalue_count() == 1
        assert net.zero_eigenvalue_count(method="algebraic") == 1
        with pytest.warns(GconsWarning, match="disagrees with Lemma 1"):
            assert net.zero_eigenvalue_count(method="algebraic", zero_tol=1e-3) == 2

    def test_reduced_counts_and_errors(self):
        W, clusters = split_root_sparse(0, 40, 3)
        net = ClusteredNetwork(W, clusters)
        assert ref_forest_size(W) - 1 == 2
        assert zero_eigenvalue_count(net, which="reduced") == 2
        assert zero_eigenvalue_count(net, which="reduced", method="algebraic") == 2
        with pytest.raises(ParameterError, match="which"):
            zero_eigenvalue_count(net, which="adjacency")
        with pytest.raises(ParameterError, match="method"):
            zero_eigenvalue_count(net, method="dense")
        with pytest.raises(ParameterError, match="zero_tol"):
            zero_eigenvalue_count(net, zero_tol=1e-3)
        with pytest.raises(NotEquitableError):
            zero_eigenvalue_count(ClusteredNetwork(non_equitable_W(), [[0, 1], [2, 3, 4]], convention="in"),
                                  which="reduced")

    def test_many_sources(self):
        # 40 isolated sources feeding one cluster: multiplicity 40 (Krylov
        # methods alone cannot see the multiplicity of a repeated eigenvalue)
        n = 44
        W = np.zeros((n, n))
        W[40:, :40] = 0.25
        W[40, 41] = W[41, 42] = W[42, 43] = W[43, 40] = 1.0
        net = ClusteredNetwork(sp.csr_array(W), [0] * 40 + [1] * 4)
        assert net.spanning_forest_size() == 40 == ref_forest_size(W)
        assert net.zero_eigenvalue_count() == 40
        assert net.zero_eigenvalue_count(method="algebraic") == 40
        assert np.count_nonzero(eigenvalues(net) == 0) == 40

    def test_large_strong_components(self, monkeypatch):
        # two disjoint strongly connected 1600-node digraphs: exactly 2 zeros
        rng = np.random.default_rng(0)
        blocks = []
        for _ in range(2):
            m = 1600
            r = np.r_[np.arange(m), rng.integers(0, m, m)]
            c = np.r_[(np.arange(m) + 1) % m, rng.integers(0, m, m)]
            ok = r != c
            blocks.append(sp.csr_array((rng.uniform(0.5, 2, ok.sum()), (r[ok], c[ok])),
                                       shape=(m, m)))
        W = sp.block_diag(blocks, format="csr")
        net = ClusteredNetwork(W, (np.arange(3200) % 2).tolist(), eep_tol=1e6)
        assert net.spanning_forest_size() == 2 == net.zero_eigenvalue_count()
        # the algebraic cross-check forms each block densely, under the limit
        import gcons_control._routes as core
        monkeypatch.setattr(core, "DENSE_LIMIT", 1000)
        with pytest.raises(DenseTooLargeError, match="method='combinatorial'") as info:
            net.zero_eigenvalue_count(method="algebraic")
        assert "1600 x 1600" in str(info.value)


# ---------------------------------------------------------------------------
# min Re lambda(L-hat) and lambda_underline
# ---------------------------------------------------------------------------
class TestMinRe:
    def test_reference_cases(self, ref_case):
        net = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        v = min_re_reduced_eigenvalue(net)
        assert isinstance(v, SpectralValue) and v.source == "reduced"
        assert v.method == ("dense" if ref_case.consensusable else "combinatorial")
        assert v.value == pytest.approx(ref_case.min_re_hat, abs=1e-12)
        lam = lambda_underline(net)
        assert lam.value == pytest.approx(ref_case.lambda_under, rel=1e-12)
        # numpy's eig of L is accurate to eps ||L|| on a simple eigenvalue but
        # only to about sqrt(eps) ||L|| on a defective one (the chain's 0.5 is a
        # 2 x 2 Jordan block); the hand value above is held to 1e-12
        scale = np.abs(ref_laplacian(ref_case.W)).sum(axis=1).max()
        assert lam.value == pytest.approx(ref_lambda_underline(ref_case.W),
                                          abs=4 * np.sqrt(np.finfo(float).eps) * scale)

    def test_zero_is_reported_as_zero(self):
        # not consensusable: the answer of Lemma 2 is exactly 0, not +-1e-17
        for case in REF_CASES[3:]:
            v = min_re_reduced_eigenvalue(ClusteredNetwork(case.W, case.clusters, convention="in"))
            assert v.value == 0.0 and v.eigenvalue == 0 and v.method == "combinatorial"

    @pytest.mark.parametrize("method", ["dense", "sparse"])
    def test_zero_not_skipped_large(self, method):
        W, clusters = split_root_sparse(0, 40, 3)
        net = ClusteredNetwork(W, clusters)
        assert net.is_equitable() and not net.is_consensusable()
        v = min_re_reduced_eigenvalue(net, method=method)
        assert v.value == 0.0 and v.method == "combinatorial"     # never skipped
        # lambda_underline does skip the zeros: it equals the dense reference
        ref = ref_lambda_underline(W)
        lam = lambda_underline(net, method=method)
        assert lam.value == pytest.approx(ref, rel=1e-8)
        assert lam.source in ("quotient", "reduced")           # Lemma 2, zeros deflated

    def test_heavy_and_light_parts(self):
        # min Re lambda(L-hat) = 3e-3 next to a 2e8 eigenvalue
        W = np.zeros((4, 4))
        W[0, 1] = W[1, 0] = 1e8
        W[2, 3] = W[3, 2] = W[2, 0] = W[3, 1] = 1e-3
        net = ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")
        assert net.is_consensusable()
        assert min_re_reduced_eigenvalue(net) == pytest.approx(3e-3, rel=1e-12)
        # hand: sigma(L_G) = {0, 1e-3}, sigma(L-hat) = {3e-3, 2e8}
        lam = lambda_underline(net)
        assert lam == pytest.approx(1e-3, rel=1e-12) and lam.source == "quotient"

    def test_paper_values(self):
        for sparse in (False, True):
            net = paper_network(sparse=sparse)
            assert round(min_re_reduced_eigenvalue(net).value, 4) == 1.0901
            assert round(lambda_underline(net).value, 4) == 0.2
            assert 1 / (2 * lambda_underline(net)) == pytest.approx(2.5)
            assert 1 / (2 * min_re_reduced_eigenvalue(net)) == pytest.approx(0.4587, abs=1e-4)

    def test_lambda_underline_not_equitable_uses_L(self):
        rng = np.random.default_rng(4)
        W = random_digraph(rng, 9, 0.3)
        net = ClusteredNetwork(W, [[0, 1, 2], [3, 4, 5], [6, 7, 8]])
        assert not net.is_equitable()
        lam = lambda_underline(net)
        assert lam.source == "laplacian"
        assert lam.value == pytest.approx(ref_lambda_underline(W), rel=1e-10)

    @pytest.mark.parametrize("seed", range(3))
    def test_sparse_matches_dense_medium(self, seed):
        W, clusters = large_equitable_sparse(seed, 30, 3, ring=True)
        net = ClusteredNetwork(W, clusters)
        Wd = W.toarray()
        Lh = ref_reduced_laplacian(Wd, clusters)
        ref = np.linalg.eigvals(Lh).real.min()
        for method in ("dense", "sparse"):
            v = min_re_reduced_eigenvalue(net, method=method)
            assert v.method == method
            assert v.value == pytest.approx(ref, rel=1e-8)
            lam = lambda_underline(net, method=method)
            assert lam.value == pytest.approx(ref_lambda_underline(Wd), rel=1e-8)
        assert min_re_reduced_eigenvalue(net, method="sparse").residual < 1e-8

    def test_dense_vs_sparse_large(self):
        # one strongly connected quotient: L-hat is one 400 x 400 block
        W, clusters = large_equitable_sparse(1, 200, 3, ring=True)
        net = ClusteredNetwork(W, clusters)
        assert net.is_equitable() and net.is_consensusable()
        ms, ls = (min_re_reduced_eigenvalue(net, method="sparse"),
                  lambda_underline(net, method="sparse"))
        md, ld = (min_re_reduced_eigenvalue(net, method="dense"),
                  lambda_underline(net, method="dense"))
        assert ms.method == "sparse" and md.method == "dense"
        assert ms.value > 0 and ls.value > 0
        assert abs(ms.value - md.value) <= 1e-8 * md.value
        assert abs(ls.value - ld.value) <= 1e-8 * ld.value
        assert ls.value <= ms.value + 1e-12          # lambda_ <= min Re lambda(L-hat)
        assert 0 < ms.residual <= 1e-6 * 4 * net.max_in_degree
        # auto picks ARPACK above 1500 rows of a block only
        assert min_re_reduced_eigenvalue(net).method == "dense"

    def test_invalid_method(self, small_W):
        net = ClusteredNetwork(small_W, [[0, 1], [2, 3]], convention="in")
        for f in (min_re_reduced_eigenvalue, lambda_underline):
            with pytest.raises(ValueError, match="method"):
                f(net, method="lanczos")


class TestSpectralValue:
    def test_is_a_number(self, small_W):
        v = lambda_underline(ClusteredNetwork(small_W, [[0, 1], [2, 3]], convention="in"))
        assert isinstance(v, float) and float(v) == v.value == 0.5
        assert 1 / (2 * v) == 1.0 and type(1 / (2 * v)) is float
        assert v < 1 and v + 1 == 1.5 and np.isclose(v, 0.5)
        assert v.eigenvalue == 0.5 and v.method == "dense" and v.source == "quotient"
        assert "SpectralValue(0.5" in repr(v) and "source='quotient'" in repr(v)
        back = pickle.loads(pickle.dumps(v))
        assert back == v and back.source == v.source and back.eigenvalue == v.eigenvalue
        d = v.to_dict()
        json.dumps(d)
        assert d == {"value": 0.5, "eigenvalue": [0.5, 0.0], "method": "dense",
                     "residual": 0.0, "source": "quotient"}
        with pytest.raises(AttributeError):
            v.source = "x"


# ---------------------------------------------------------------------------
# error paths
# ---------------------------------------------------------------------------
class TestErrors:
    def test_dense_too_large(self, monkeypatch):
        case = REF_CASES[0]                      # strongly connected: one 4 x 4 block
        net = ClusteredNetwork(case.W, case.clusters, convention="in")
        bad = ClusteredNetwork(non_equitable_W(), [[0, 1], [2, 3, 4]], convention="in")   # one 5 x 5 block
        calls = [
            (lambda: eigenvalues(net, dense_limit=3), "4 x 4"),
            (lambda: eigenvalues(bad, dense_limit=4), "5 x 5"),
            (lambda: lambda_underline(bad, method="dense", dense_limit=4), "5 x 5"),
            (lambda: eigenvalues(net, "reduced", dense_limit=1), "2 x 2"),
            (lambda: min_re_reduced_eigenvalue(net, method="dense", dense_limit=1), "2 x 2"),
            (lambda: lambda_underline(net, method="dense", dense_limit=1), "2 x 2"),
            (lambda: net.lemma2_transform(dense_limit=3), "4 x 4"),
            (lambda: net.final_state_matrix(dense_limit=3), "4 x 4"),
        ]
        for call, size in calls:
            with pytest.raises(DenseTooLargeError) as info:
                call()
            msg = str(info.value)
            assert size in msg and "dense_limit" in msg and "instead" in msg
            assert isinstance(info.value, ValueError)
        with pytest.raises(DenseTooLargeError, match="method='sparse'"):
            eigenvalues(net, "reduced", dense_limit=1)
        # blocks, not the whole matrix: the chain case has 2 x 2 blocks only
        chain = ClusteredNetwork(REF_CASES[1].W, REF_CASES[1].clusters, convention="in")
        assert eigenvalues(chain, dense_limit=2).size == 6
        # the global limit guards the dense L-hat property
        import gcons_control._routes as core
        monkeypatch.setattr(core, "DENSE_LIMIT", 1)
        with pytest.raises(DenseTooLargeError, match="reduced_laplacian_operator"):
            ClusteredNetwork(case.W, case.clusters, convention="in").reduced_laplacian

    def test_arpack_no_convergence(self, monkeypatch):
        W, clusters = large_equitable_sparse(2, 30, 3, ring=True)   # one 60-row block
        net = ClusteredNetwork(W, clusters)
        calls = []

        def fail(*args, **kwargs):
            calls.append(kwargs)
            raise spla.ArpackNoConvergence("no convergence", np.zeros(0), np.zeros((0, 0)))

        monkeypatch.setattr(spla, "eigs", fail)
        with pytest.raises(ConvergenceError) as info:
            min_re_reduced_eigenvalue(net, method="sparse")
        assert isinstance(info.value, RuntimeError)
        assert "ARPACK" in str(info.value) and "method='dense'" in str(info.value)
        assert len(calls) == 3                    # three attempts, growing ncv
        assert calls[0]["ncv"] < calls[-1]["ncv"]
        with pytest.raises(ConvergenceError):
            lambda_underline(net, method="sparse")
        # the dense path does not touch ARPACK
        assert min_re_reduced_eigenvalue(net, method="dense").value > 0

    def test_bad_residual_is_convergence_error(self, monkeypatch):
        W, clusters = large_equitable_sparse(2, 10, 3, ring=True)
        net = ClusteredNetwork(W, clusters)

        def garbage(op, k=6, **kwargs):
            n = op.shape[0]
            return np.full(k, 1.0 + 0j), np.ones((n, k), complex)

        monkeypatch.setattr(spla, "eigs", garbage)
        with pytest.raises(ConvergenceError, match="residual"):
            min_re_reduced_eigenvalue(net, method="sparse")


def test_auto_respects_dense_limit():
    # method="auto" switches to ARPACK when a dense block would exceed dense_limit
    W, clusters = large_equitable_sparse(4, 20, 3, ring=True)      # one 40-row block
    net = ClusteredNetwork(W, clusters)
    dense = min_re_reduced_eigenvalue(net, method="dense")
    auto = min_re_reduced_eigenvalue(net, dense_limit=10)
    assert dense.method == "dense" and auto.method == "sparse"
    assert auto.value == pytest.approx(dense.value, rel=1e-8)
    lam = lambda_underline(net, dense_limit=10)
    assert lam.value == pytest.approx(lambda_underline(net, method="dense").value, rel=1e-8)
    with pytest.raises(DenseTooLargeError):
        min_re_reduced_eigenvalue(net, method="dense", dense_limit=10)


def test_sparse_route_deflates_a_source_block_by_brauer():
    # lambda_underline on L's blocks with ARPACK: the source block's zero
    # must not be returned; a 40-node strongly connected source ring
    rng = np.random.default_rng(3)
    n = 40
    W = np.zeros((n + 2, n + 2))
    W[np.arange(1, n), np.arange(n - 1)] = rng.uniform(0.5, 2, n - 1)
    W[0, n - 1] = 1.0
    W[n, 0] = W[n + 1, 1] = 0.7                        # two listeners
    net = ClusteredNetwork(sp.csr_array(W), [0, 1] * (n // 2) + [2, 3])
    assert not net.is_equitable()
    lam = lambda_underline(net, method="sparse")
    assert lam.method == "sparse" and lam.source == "laplacian"
    assert lam.value == pytest.approx(ref_lambda_underline(W), rel=1e-8)


def test_deflation_by_count_per_block():
    # the numerical core's rule: in each block the `count` eigenvalues nearest
    # 0 are the zeros (ties by position), whatever their size
    from gcons_control._grouping import deflate_zeros, deflate_zeros_grouped

    ev = np.array([1.0, -1e-3, 5e-9, 3.0, -2e-9, 0.0])
    groups = np.array([0, 0, 1, 1, 1, 2])
    zero = deflate_zeros_grouped(ev, groups, [1, 2, 0])
    assert np.flatnonzero(zero).tolist() == [1, 2, 4]
    assert deflate_zeros_grouped([2.0, 2.0], [0, 0], [1]).tolist() == [True, False]
    z, other = deflate_zeros(ev, 2)
    assert z.tolist() == [4, 5] and other.tolist() == [0, 1, 2, 3]
    with pytest.raises(ParameterError, match="cannot deflate 3"):
        deflate_zeros_grouped(ev, groups, [3, 0, 0])
