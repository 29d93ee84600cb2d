"""gcons_control.graph.equitable: Assumption 1 (is_equitable, check_equitable)
and coarsest_equitable_refinement.

Assumption 1 (external equitable partition, EEP): every node of cluster i
has the same total in-weight from every other cluster j != i, compared per
pair relative to the largest of those in-weights.  Convention: ``A[l, k]``
is the weight of the edge k -> l (row l = in-weights).
"""

import contextlib
import itertools
import warnings

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gcons_control.graph.equitable as ref
from gcons_control.exceptions import (
    ParameterError,
    ClusteringError,
    GconsError,
    GconsWarning,
    ParameterTypeError,
    NotEquitableError,
)
from gcons_control.graph import equitable
from gcons_control.graph.equitable import coarsest_equitable_refinement as cer
from gcons_control.graph.network import ClusteredNetwork
from tests.references import (
    PROPERTY_SETTINGS,
    REF_CASES,
    equitable_lifts,
    non_equitable_W,
    ref_is_equitable,
)


# ---------------------------------------------------------------------------
# independent reference implementation (dense, brute force)
# ---------------------------------------------------------------------------
def set_partitions(items):
    """All set partitions of the list ``items`` (Bell(len(items)) of them)."""
    if not items:
        yield []
        return
    first, rest = items[0], items[1:]
    for p in set_partitions(rest):
        for i in range(len(p)):
            yield p[:i] + [[first] + p[i]] + p[i + 1:]
        yield [[first]] + p


def is_eep(A, blocks, rtol=0.0):
    """Assumption 1 straight from its statement (dense, i != j only): the
    in-weights of cluster i's nodes from cluster j spread by at most ``rtol``
    times the largest of them."""
    A = np.asarray(A, dtype=float).copy()
    np.fill_diagonal(A, 0.0)
    blocks = [list(b) for b in blocks]
    onehot = np.zeros((A.shape[0], len(blocks)))
    for j, bj in enumerate(blocks):
        onehot[bj, j] = 1.0
    S = A @ onehot                      # S[l, j]: in-weight of l from cluster j
    for i, bi in enumerate(blocks):
        hi = S[bi].max(axis=0)
        spread = hi - S[bi].min(axis=0)
        spread[i] = 0.0                 # own cluster: unconstrained
        if np.any(spread > rtol * hi):
            return False
    return True


def as_blocks(labels):
    labels = np.asarray(labels)
    return [np.flatnonzero(labels == c).tolist() for c in np.unique(labels)]


def labels_of(clusters, n):
    """One label per node from a tuple of clusters (independent of the code)."""
    lab = np.full(n, -1)
    for c, members in enumerate(clusters):
        lab[list(members)] = c
    assert (lab >= 0).all()
    return lab


def as_setpart(clusters):
    return frozenset(frozenset(int(v) for v in c) for c in clusters)


def refines(fine, coarse):
    """Every block of ``fine`` lies inside a block of ``coarse``."""
    return all(any(f <= c for c in coarse) for f in fine)


def brute_force_coarsest(A, blocks, rtol=0.0):
    """The coarsest EEP refining ``blocks``, by enumeration; asserts it is
    unique and that every EEP refining ``blocks`` refines it."""
    eeps = []
    for combo in itertools.product(*[list(set_partitions(list(b))) for b in blocks]):
        cand = [c for part in combo for c in part]
        if is_eep(A, cand, rtol):
            eeps.append(as_setpart(cand))
    assert eeps, "the all-singleton partition is always an EEP"
    fewest = min(len(e) for e in eeps)
    best = [e for e in eeps if len(e) == fewest]
    assert len(best) == 1, f"coarsest EEP not unique: {best}"
    assert all(refines(e, best[0]) for e in eeps)
    return best[0]


@contextlib.contextmanager
def small_rounds(threshold):
    """Force (0) or forbid (huge) the pure-Python small-round path."""
    old = ref._SMALL_ROUND
    ref._SMALL_ROUND = threshold
    try:
        yield
    finally:
        ref._SMALL_ROUND = old


def random_case(rng, n, weights=(1.0, 2.0, 0.5, 3.0)):
    A = rng.choice(weights, size=(n, n)) * (rng.random((n, n)) < rng.uniform(0.15, 0.9))
    np.fill_diagonal(A, 0.0)
    labels = rng.integers(0, rng.integers(1, n + 1), size=n)
    return A, labels


# ---------------------------------------------------------------------------
# hypothesis strategy: small weighted digraphs with many ties
# ---------------------------------------------------------------------------
@st.composite
def small_graphs(draw, max_n=6):
    n = draw(st.integers(1, max_n))
    vals = draw(st.lists(st.sampled_from([0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 0.5, 3.0]),
                         min_size=n * n, max_size=n * n))
    A = np.array(vals).reshape(n, n)
    np.fill_diagonal(A, 0.0)
    labels = np.array(draw(st.lists(st.integers(-2, 3), min_size=n, max_size=n)))
    return A, labels


HYP = settings(max_examples=150, deadline=None,
               suppress_health_check=[HealthCheck.too_slow])


# ---------------------------------------------------------------------------
# Assumption 1 on a network (the per-pair rule)
# ---------------------------------------------------------------------------
class TestAssumption1:
    def test_equitable_examples(self, ref_case):
        net = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        assert net.is_equitable()
        net.check_equitable()          # does not raise

    def test_violation_names_every_pair(self):
        W = non_equitable_W()
        net = ClusteredNetwork(W, [[0, 1], [2, 3, 4]])
        assert not net.is_equitable()
        with pytest.raises(NotEquitableError) as info:
            net.check_equitable()
        exc = info.value
        assert isinstance(exc, ValueError)
        assert sorted(exc.pairs) == [(0, 1), (1, 0)]
        by_pair = {(v["i"], v["j"]): v for v in exc.violations}
        v01, v10 = by_pair[(0, 1)], by_pair[(1, 0)]
        assert v01["nodes"] == [0, 1]
        np.testing.assert_allclose(v01["in_weights"], [0.2, 0.0])
        assert v10["nodes"] == [2, 3, 4]
        np.testing.assert_allclose(v10["in_weights"], [0.5, 0.5, 0.9])
        assert v10["spread"] == pytest.approx(0.4)
        # the tolerance and each pair's scale (the largest in-weight) are reported
        assert exc.tol == 1e-9
        assert v01["scale"] == pytest.approx(0.2) and v10["scale"] == pytest.approx(0.9)
        msg = str(exc)
        for token in ("i=0, j=1", "i=1, j=0", "0.2", "0.9", "2: 0.5", "4: 0.9",
                      "eep_tol=1e-09", "scale 0.9", "coarsest_equitable_refinement"):
            assert token in msg, token
        with pytest.raises(NotEquitableError):
            net.is_consensusable()

    def test_violation_uses_node_names(self):
        G = nx.DiGraph()
        G.add_weighted_edges_from([("a", "b", 1), ("b", "a", 1), ("c", "d", 1),
                                   ("d", "c", 1), ("a", "c", 0.5), ("a", "d", 0.7)])
        net = ClusteredNetwork.from_networkx(G, [["a", "b"], ["c", "d"]])
        with pytest.raises(NotEquitableError) as info:
            net.check_equitable()
        (v,) = info.value.violations
        assert (v["i"], v["j"]) == (1, 0) and v["nodes"] == ["c", "d"]
        np.testing.assert_allclose(v["in_weights"], [0.5, 0.7])
        assert "c: 0.5" in str(info.value) and "d: 0.7" in str(info.value)

    def test_intra_cluster_weights_unconstrained(self):
        # unequal intra-cluster in-degrees do not violate Assumption 1
        W = np.zeros((4, 4))
        W[0, 1] = 5.0
        W[1, 0] = 0.1
        W[2, 0] = W[3, 1] = 1.0
        assert ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in").is_equitable()

    @pytest.mark.parametrize("scale", [1e-12, 1e-6, 1.0, 1e6, 1e12])
    def test_scale_invariant_verdict(self, scale):
        ok = ClusteredNetwork(REF_CASES[2].W * scale, REF_CASES[2].clusters, convention="in")
        bad = ClusteredNetwork(non_equitable_W() * scale, [[0, 1], [2, 3, 4]], convention="in")
        assert ok.is_equitable() and not bad.is_equitable()
        # a perturbation relative to the pair's own in-weights (node 4 and 5
        # hear 0.3 * scale from C0): below eep_tol passes, above fails
        W = REF_CASES[2].W * scale
        tol = 1e-9
        for factor, verdict in ((0.3, True), (3.0, False)):
            V = W.copy()
            V[4, 0] += factor * tol * 0.3 * scale       # node 4 hears more from C0
            net = ClusteredNetwork(V, REF_CASES[2].clusters, convention="in")
            assert net.is_equitable() is verdict, (scale, factor)
            assert ref_is_equitable(V, REF_CASES[2].clusters, tol) is verdict

    def test_heavy_edge_elsewhere_neither_masks_nor_creates(self):
        # C2 = {2, 3} hears .01 and .02 from C0 = {0}; a
        # 1e8 edge inside C3 = {4, 5} must not hide it
        W = np.zeros((6, 6))
        W[2, 0], W[3, 0] = .01, .02
        W[2, 1] = W[3, 1] = .01
        W[4, 5] = W[5, 4] = 1e8
        W[4, 0] = W[5, 0] = 1
        net = ClusteredNetwork(W, [[0], [1], [2, 3], [4, 5]])
        assert not net.is_equitable()
        with pytest.raises(NotEquitableError) as info:
            net.check_equitable()
        assert info.value.pairs == [(2, 0)]
        assert info.value.violations[0]["scale"] == pytest.approx(0.02)
        # the same light network made equitable stays equitable next to 1e8
        # edges, also with rounding noise of the heavy in-weights
        V = W.copy()
        V[3, 0] = .01
        V[4, 0], V[5, 0] = 1e8, 1e8 * (1 + 4e-16)
        assert ClusteredNetwork(V, [[0], [1], [2, 3], [4, 5]], convention="in").is_equitable()
        V[3, 0] = .01 * (1 + 1e-7)                      # 1e-7 relative: a violation
        assert not ClusteredNetwork(V, [[0], [1], [2, 3], [4, 5]], convention="in").is_equitable()

    def test_user_tolerance(self):
        W = REF_CASES[0].W.copy()
        W[2, 0] += 1e-4                         # node 2 hears 0.5001, node 3 0.5
        assert not ClusteredNetwork(W, [[0, 1], [2, 3]]).is_equitable()
        loose = ClusteredNetwork(W, [[0, 1], [2, 3]], eep_tol=1e-3, convention="in")
        assert loose.eep_tol == 1e-3 and loose.is_equitable()
        assert not ClusteredNetwork(W, [[0, 1], [2, 3]], eep_tol=1e-5).is_equitable()
        exact = ClusteredNetwork(REF_CASES[0].W, [[0, 1], [2, 3]], eep_tol=0, convention="in")
        assert exact.is_equitable()

    def test_module_functions(self, small_W):
        net = ClusteredNetwork(small_W, [[0, 3], [1, 2]])
        assert equitable.is_equitable(net) is False
        with pytest.raises(NotEquitableError) as info:
            equitable.check_equitable(net)
        # node 0 hears 1 from {1, 2}, node 3 hears 0.5 + 1
        by_pair = {(v["i"], v["j"]): v for v in info.value.violations}
        np.testing.assert_allclose(by_pair[(0, 1)]["in_weights"], [1.0, 1.5])

    def test_many_violations_message_is_bounded(self):
        # 30 clusters of 2 each hearing unequally from the next one
        n = 60
        W = np.zeros((n, n))
        for c in range(30):
            a, b = 2 * c, 2 * c + 1
            W[a, b] = W[b, a] = 1
            d = (2 * c + 2) % n
            W[a, d] = 0.5
        net = ClusteredNetwork(W, [[2 * c, 2 * c + 1] for c in range(30)], convention="in")
        with pytest.raises(NotEquitableError) as info:
            net.check_equitable()
        assert len(info.value.violations) == 30
        assert "more pair(s)" in str(info.value)

    @PROPERTY_SETTINGS
    @given(equitable_lifts())
    def test_lifts_are_equitable_and_perturbation_breaks(self, lift):
        net = ClusteredNetwork(lift.W, lift.clusters, convention="in")
        assert net.is_equitable()
        lab = lift.labels
        inter = np.argwhere((lift.W > 0) & (lab[:, None] != lab[None, :]))
        if inter.size == 0:
            return
        l, k = inter[0]
        i, j = lab[l], lab[k]
        if len(lift.clusters[i]) < 2:
            return                     # a singleton cluster cannot be unequal
        V = lift.W.copy()
        V[l, k] += 0.05
        bad = ClusteredNetwork(V, lift.clusters, convention="in")
        assert not bad.is_equitable()
        with pytest.raises(NotEquitableError) as info:
            bad.check_equitable()
        assert (i, j) in info.value.pairs


# ---------------------------------------------------------------------------
# agreement with brute force
# ---------------------------------------------------------------------------
@HYP
@given(small_graphs())
def test_matches_brute_force_hypothesis(case):
    A, labels = case
    expected = brute_force_coarsest(A, as_blocks(labels))
    for threshold in (0, 10**9):   # vectorised rounds / pure-Python rounds
        with small_rounds(threshold):
            assert as_setpart(cer(A, labels)) == expected


@pytest.mark.parametrize("seed", range(4))
def test_matches_brute_force_seven_nodes(seed):
    rng = np.random.default_rng(seed)
    for _ in range(6):
        A, labels = random_case(rng, 7)
        if seed == 0:
            labels = np.zeros(7, dtype=int)   # start from one cluster
        expected = brute_force_coarsest(A, as_blocks(labels))
        for threshold in (0, 10**9):
            with small_rounds(threshold):
                assert as_setpart(cer(A, labels)) == expected
                assert as_setpart(cer(sp.csr_array(A), labels)) == expected


# ---------------------------------------------------------------------------
# structural properties
# ---------------------------------------------------------------------------
@HYP
@given(small_graphs(max_n=7))
def test_refines_input_is_eep_and_idempotent(case):
    A, labels = case
    start = as_setpart(as_blocks(labels))
    out = cer(A, labels)
    assert refines(as_setpart(out), start)
    assert is_eep(A, out)
    assert cer(A, out) == out
    assert cer(A, labels_of(out, A.shape[0])) == out


@HYP
@given(small_graphs(max_n=7), st.randoms(use_true_random=False))
def test_invariant_under_node_relabelling(case, rnd):
    A, labels = case
    n = A.shape[0]
    p = np.array(rnd.sample(range(n), n))        # new node i is old node p[i]
    B = A[np.ix_(p, p)]
    out = as_setpart(cer(A, labels))
    out_perm = cer(B, labels[p])
    back = frozenset(frozenset(int(p[v]) for v in c) for c in out_perm)
    assert back == out


@HYP
@given(small_graphs(max_n=7), st.randoms(use_true_random=False))
def test_independent_of_label_values_and_cluster_order(case, rnd):
    A, labels = case
    base = cer(A, labels)
    uniq = np.unique(labels)
    new_vals = rnd.sample(range(-50, 50), uniq.size)
    relabelled = np.array([new_vals[np.searchsorted(uniq, x)] for x in labels])
    assert cer(A, relabelled) == base
    blocks = as_blocks(labels)
    rnd.shuffle(blocks)
    blocks = [rnd.sample(b, len(b)) for b in blocks]
    assert cer(A, blocks) == base
    strings = [f"c{x}" for x in labels]
    assert cer(A, strings) == base


@HYP
@given(equitable_lifts() if equitable_lifts is not None else st.nothing(), st.data())
def test_lifts_are_fixed_and_merged_lifts_are_sandwiched(lift, data):
    # an EEP is its own coarsest refinement; after merging clusters the
    # result refines the merge and is refined by the lift (which is an EEP
    # refining the merge)
    P = as_setpart(lift.clusters)
    assert as_setpart(cer(lift.W, lift.clusters)) == P
    N = len(lift.clusters)
    merge = data.draw(st.lists(st.integers(0, N - 1), min_size=N, max_size=N))
    merged = [sum((lift.clusters[i] for i in range(N) if merge[i] == g), [])
              for g in sorted(set(merge))]
    out = as_setpart(cer(lift.sparse(), merged))
    assert refines(out, as_setpart(merged)) and refines(P, out)
    assert out == brute_force_coarsest(lift.W, merged, rtol=1e-9) \
        if lift.n <= 7 else is_eep(lift.W, out, rtol=1e-9)


def test_numbering_by_first_appearance():
    rng = np.random.default_rng(3)
    for _ in range(50):
        A, labels = random_case(rng, 9)
        clusters = cer(A, labels[::-1])
        lab = labels_of(clusters, 9)
        assert lab[0] == 0
        assert np.all(lab <= np.maximum.accumulate(np.r_[-1, lab[:-1]]) + 1)
        assert clusters == tuple(tuple(np.flatnonzero(lab == c).tolist())
                                 for c in range(lab.max() + 1))
        assert all(type(v) is int for c in clusters for v in c)


def test_vectorised_and_python_rounds_agree_on_larger_graphs():
    rng = np.random.default_rng(11)
    for n in (30, 80, 200):
        for _ in range(5):
            # sparse integer weights: many ties, nontrivial refinements
            A, labels = random_case(rng, n, weights=(1.0, 2.0))
            A *= rng.random((n, n)) < 3.0 / n
            outs = []
            for threshold in (0, 16, 10**9):
                with small_rounds(threshold):
                    outs.append(cer(A, labels))
            assert outs[0] == outs[1] == outs[2]
            assert is_eep(A, outs[0])


def test_exact_grouping_fallback_agrees_with_hash():
    rng = np.random.default_rng(5)
    for _ in range(100):
        m = int(rng.integers(1, 60))
        rows = rng.integers(0, 12, m)
        codes = rng.integers(0, 6, m)
        key = rows * 10 + codes
        _, idx = np.unique(key, return_index=True)     # distinct (row, code) pairs
        rows, codes = rows[idx], codes[idx]
        n1, p1 = ref._group_code_sets(rows, codes)
        n2, p2 = ref._group_code_sets(rows, codes, exact=True)
        assert np.array_equal(n1, n2)
        sets = {int(v): frozenset(codes[rows == v].tolist()) for v in n1}
        for a, b in itertools.combinations(range(n1.size), 2):
            same = sets[int(n1[a])] == sets[int(n1[b])]
            assert (p1[a] == p1[b]) == same
            assert (p2[a] == p2[b]) == same


def test_hash_collision_falls_back_to_exact(monkeypatch):
    monkeypatch.setattr(ref, "_mix64", lambda x: np.zeros(x.shape, dtype=np.uint64))
    rng = np.random.default_rng(8)
    with small_rounds(0):
        for _ in range(20):
            A, labels = random_case(rng, 6)
            assert as_setpart(cer(A, labels)) == brute_force_coarsest(A, as_blocks(labels))


# ---------------------------------------------------------------------------
# explicit cases
# ---------------------------------------------------------------------------
def test_trivial_cases():
    A = np.zeros((4, 4))
    assert cer(A, [0, 1, 0, 1]) == ((0, 2), (1, 3))         # no edges: unchanged
    P = np.diag(np.ones(4), -1)                              # path 0 -> 1 -> ... -> 4
    assert cer(P, [0] * 5) == ((0, 1, 2, 3, 4),)             # one cluster is an EEP
    assert cer(P, [[i] for i in range(5)]) == tuple((i,) for i in range(5))
    assert cer(np.zeros((1, 1)), [0]) == ((0,),)
    with pytest.raises(ClusteringError, match="partition is required"):
        cer(P)                                               # required for an adjacency


def test_values_are_cancellation_free():
    # node 0 hears 1e16 from node 1 (same cluster) and 1 from node 2; node 1
    # hears 1 from node 0 and 1 from node 3: both hear 1 from {2, 3, 4}.
    # deg(0) - w(0, {0, 1}) would be (1e16 + 1) - 1e16 = 0 in floating point
    A = np.zeros((5, 5))
    A[0, 1], A[1, 0] = 1e16, 1.0
    A[0, 2] = A[1, 3] = 1.0
    A[2, 0] = A[3, 0] = A[4, 0] = 1.0
    part = [[0, 1], [2, 3, 4]]
    assert is_eep(A, part)
    for threshold in (0, 10**9):
        with small_rounds(threshold):
            for c in (1e-12, 1.0, 1e12):
                assert cer(A * c, part, eep_tol=0) == ((0, 1), (2, 3, 4))


def test_heavy_edge_elsewhere_splits_the_light_cluster():
    # a relative rule per pair, not a global in-degree scale
    W = np.zeros((6, 6))
    W[2, 0], W[3, 0] = .01, .02
    W[2, 1] = W[3, 1] = .01
    W[4, 5] = W[5, 4] = 1e8
    W[4, 0] = W[5, 0] = 1
    part = [[0], [1], [2, 3], [4, 5]]
    expected = brute_force_coarsest(W, part, rtol=1e-9)
    assert expected == as_setpart([[0], [1], [2], [3], [4, 5]])
    for threshold in (0, 10**9):
        with small_rounds(threshold):
            assert as_setpart(cer(W, part)) == expected


def test_pieces_of_a_split_cluster_count_against_each_other():
    # Path 0 -> 1 -> 2 -> 3 -> 4 -> 5 with {0} separated.  Node 1 hears 1
    # from {0}; the rest hear 0, so {1} splits off; then node 2 hears 1 from
    # the new cluster {1} although that edge was intra-cluster before, ...
    P = np.diag(np.ones(5), -1)
    assert cer(P, [[0], [1, 2, 3, 4, 5]]) == tuple((i,) for i in range(6))
    # a "one round only" view ignoring edges inside the original clusters
    # would stop at {0}, {1}, {2, 3, 4, 5}
    assert not is_eep(P, [[0], [1], [2, 3, 4, 5]])


def test_intra_cluster_weights_are_unconstrained():
    # edge 0 -> 1 inside cluster {0, 1}: a full equitable partition would
    # split {0, 1}; Assumption 1 does not
    A = np.zeros((3, 3))
    A[1, 0] = 5.0
    A[0, 2] = A[1, 2] = 1.0
    assert cer(A, [[0, 1], [2]]) == ((0, 1), (2,))
    assert cer(A, [[0, 1, 2]]) == ((0, 1, 2),)


def test_cycle_and_complete_graph():
    n = 6
    C = np.roll(np.eye(n), 1, axis=0)                        # cycle k -> k+1
    assert cer(C, [0, 1, 0, 1, 0, 1]) == ((0, 2, 4), (1, 3, 5))
    assert cer(C, [0, 0, 1, 0, 0, 1]) == ((0, 3), (1, 4), (2, 5))
    K = np.ones((n, n)) - np.eye(n)
    for labels in ([0, 1, 2, 0, 1, 2], [0, 0, 0, 0, 1, 1], [0, 1, 1, 1, 1, 1]):
        assert as_setpart(cer(K, labels)) == as_setpart(as_blocks(labels))


def test_weights_matter_both_directions():
    # (a) weighted: node 0 hears 2 from {2,3,4} via one edge, node 1 hears
    # 1 + 1 via two edges -> equitable.  Counting edges splits {0, 1}.
    A = np.zeros((5, 5))
    A[0, 2] = 2.0
    A[1, 3] = A[1, 4] = 1.0
    part = [[0, 1], [2, 3, 4]]
    assert cer(A, part) == ((0, 1), (2, 3, 4))
    assert cer((A > 0).astype(float), part) == ((0,), (1,), (2, 3, 4))
    # (b) one edge each, but weights 1 and 3: counting edges keeps {0, 1},
    # the weights split it.
    B = np.zeros((4, 4))
    B[0, 2] = 1.0
    B[1, 3] = 3.0
    part = [[0, 1], [2, 3]]
    assert cer(B, part) == ((0,), (1,), (2, 3))
    assert cer((B > 0).astype(float), part) == ((0, 1), (2, 3))
    for M, q in ((A, [[0, 1], [2, 3, 4]]), (B, [[0, 1], [2, 3]])):
        assert as_setpart(cer(M, q)) == brute_force_coarsest(M, q)


def test_float_sums_within_tolerance():
    A = np.zeros((5, 5))
    A[0, 2], A[0, 3] = 0.1, 0.2          # 0.30000000000000004
    A[1, 4] = 0.3
    part = [[0, 1], [2, 3, 4]]
    assert 0.1 + 0.2 != 0.3
    assert cer(A, part) == ((0, 1), (2, 3, 4))
    assert cer(A, part, eep_tol=0) == ((0,), (1,), (2, 3, 4))
    assert cer(A, part, eep_tol=1e-12) == ((0, 1), (2, 3, 4))
    # the tolerance is relative to the compared in-weights: any scale
    for c in (1e-12, 1e6, 1e12):
        assert cer(A * c, part) == ((0, 1), (2, 3, 4))
    A2 = A.copy()
    A2[1, 4] = 0.3 + 1e-6
    assert cer(A2, part) == ((0,), (1,), (2, 3, 4))
    assert cer(A2, part, eep_tol=1e-3) == ((0, 1), (2, 3, 4))


def test_rounding_in_many_paths_is_absorbed():
    # 40 nodes each hear a total of 1 from cluster {40..79}, summed in
    # different orders from different numbers of edges
    rng = np.random.default_rng(2)
    n = 80
    A = np.zeros((n, n))
    for l in range(40):
        k = int(rng.integers(1, 12))
        w = rng.random(k)
        A[l, rng.choice(np.arange(40, n), k, replace=False)] = w / w.sum()
    part = [list(range(40)), list(range(40, n))]
    assert cer(A, part) == (tuple(range(40)), tuple(range(40, n)))
    assert len(cer(A, part, eep_tol=0)) > 2


def test_chained_values_at_tolerance_level_warn():
    tol = 1e-3
    A = np.zeros((4, 4))
    A[0, 3], A[1, 3], A[2, 3] = 1.0, 1.0006, 1.0012    # gaps < tol, spread > tol
    with pytest.warns(GconsWarning, match="tolerance"):
        out = cer(A, [[0, 1, 2], [3]], eep_tol=tol)
    assert out == ((0, 1, 2), (3,))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert cer(A, [[0, 1, 2], [3]]) == ((0,), (1,), (2,), (3,))


def test_self_loops_are_ignored():
    A = np.zeros((5, 5))
    A[0, 2] = 2.0
    A[1, 3] = A[1, 4] = 1.0
    L = A + np.diag([7.0, 0.0, 1.0, 0.0, 2.0])
    part = [[0, 1], [2, 3, 4]]
    assert cer(L, part) == cer(A, part)
    assert cer(sp.csr_array(L), part) == cer(A, part)


def test_sparse_dense_and_input_types_agree():
    rng = np.random.default_rng(4)
    for _ in range(20):
        A, labels = random_case(rng, 12)
        ref_out = cer(A, labels)
        assert cer(sp.csr_matrix(A), labels) == ref_out
        assert cer(sp.coo_array(A), labels) == ref_out
        assert cer(sp.csc_array(A), list(labels)) == ref_out
        assert cer(A.tolist(), tuple(labels)) == ref_out
        assert cer(A.astype(np.float32).astype(float), labels) == ref_out


def test_duplicate_sparse_entries_are_summed():
    rows = np.array([0, 0, 1])
    cols = np.array([2, 2, 3])
    A = sp.coo_array((np.array([1.0, 1.0, 2.0]), (rows, cols)), shape=(4, 4))
    assert cer(A, [[0, 1], [2, 3]]) == ((0, 1), (2, 3))


def test_inputs_not_mutated():
    rng = np.random.default_rng(6)
    A, labels = random_case(rng, 10)
    A[0, 0] = 3.0
    S = sp.csr_array(A)
    copies = (A.copy(), S.copy(), labels.copy())
    blocks = as_blocks(labels)
    blocks_copy = [list(b) for b in blocks]
    cer(A, labels)
    cer(S, blocks)
    assert np.array_equal(A, copies[0])
    assert (S != copies[1]).nnz == 0 and S.has_canonical_format == copies[1].has_canonical_format
    assert np.array_equal(labels, copies[2])
    assert blocks == blocks_copy


# ---------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("adj, match", [
    (np.ones((2, 3)), "square"),
    (np.ones(3), "2-D"),
    (np.array([[0.0, np.nan], [1.0, 0.0]]), "NaN"),
    (np.array([[0.0, np.inf], [1.0, 0.0]]), "NaN or infinite"),
    (np.array([[0.0, -1.0], [1.0, 0.0]]), "negative"),
    (np.array([[0, 1j], [1, 0]]), "real"),
    (sp.csr_array(np.array([[0.0, -1.0], [1.0, 0.0]])), "negative"),
    (np.zeros((0, 0)), "at least one"),
])
def test_bad_adjacency(adj, match):
    with pytest.raises(ParameterError, match=match) as info:
        cer(adj, None)
    assert "adjacency" in str(info.value)


@pytest.mark.parametrize("part, match", [
    ([0, 1, 0], "one label per agent"),
    ([[0, 1], [1, 2, 3]], "more than one"),
    ([[0, 1], [3]], r"miss node\(s\) \[2\]"),
    ([[0, 1], [2, 3, 4]], "do not exist"),
    ([[0, 1], [], [2, 3]], "empty"),
    ([[0, 1.5], [2, 3]], "integer"),
    ([[0, 1], 2, 3], "mixes"),
    ([], "empty"),
    ("abcd", "sequence"),
    (5, "sequence"),
    ({0: 1}, "mapping"),
])
def test_bad_partition(part, match):
    with pytest.raises(ClusteringError, match=match) as info:
        cer(np.eye(4)[::-1].copy(), part)
    assert "partition" in str(info.value)
    assert isinstance(info.value, (GconsError, ValueError))


def test_partition_forms_and_wrong_types():
    C = np.roll(np.eye(4), 1, axis=0)
    assert cer(C, np.array([[0, 2], [1, 3]])) == ((0, 2), (1, 3))
    assert cer(C, np.array([True, False, True, False])) == ((0, 2), (1, 3))
    assert cer(C, [0.5, 1.5, 0.5, 1.5]) == ((0, 2), (1, 3))     # hashable labels
    assert cer(C, (range(0, 4, 2), range(1, 4, 2))) == ((0, 2), (1, 3))
    with pytest.raises(ParameterTypeError, match="adjacency"):
        cer(None)
    with pytest.raises(ParameterError, match="adjacency"):
        cer([[0, 1], [1]])


def test_bad_tol():
    A = np.ones((3, 3))
    with pytest.raises(ValueError, match="eep_tol"):
        cer(A, eep_tol=-1.0)
    with pytest.raises(ValueError, match="eep_tol"):
        cer(A, eep_tol=np.nan)
    with pytest.raises(TypeError, match="eep_tol"):
        cer(A, eep_tol="1e-9")


def test_validation_before_work_on_large_input(monkeypatch):
    # a bad partition is reported without running the refinement
    monkeypatch.setattr(ref, "_refine", lambda *a: pytest.fail("ran refinement"))
    with pytest.raises(ClusteringError):
        cer(sp.random(1000, 1000, density=0.01, format="csr"), [0] * 999)


# ---------------------------------------------------------------------------
# the network layer
# ---------------------------------------------------------------------------
def test_result_is_equitable_for_clustered_network():
    rng = np.random.default_rng(9)
    for n in (5, 9, 40):
        for _ in range(10):
            A, labels = random_case(rng, n)
            out = cer(A, labels)
            net = ClusteredNetwork(A, out, allow_trivial=True, convention="in")
            assert net.is_equitable()
            net.check_equitable()
            # the lead's check and the brute-force statement agree
            assert is_eep(A, out)


def test_network_in_network_out():
    A = np.zeros((5, 5))
    A[0, 2] = 2.0
    A[1, 3] = 1.0
    A[4, 0] = 1.0
    net = ClusteredNetwork(A, [[0, 1], [2, 3, 4]], eep_tol=1e-6)
    assert not net.is_equitable()
    out = cer(net)
    assert out == ((0,), (1,), (2, 3), (4,))          # one return type: clusters
    fixed = net.with_clusters(out)
    assert fixed.is_equitable() and fixed.eep_tol == net.eep_tol
    assert cer(net, [[0, 1, 2, 3, 4]]) == ((0, 1, 2, 3, 4),)
    assert cer(net.adjacency, net.labels) == out       # same as for the adjacency
    # the network's eep_tol is the default
    B = np.zeros((5, 5))
    B[0, 2], B[0, 3], B[1, 4] = 0.1, 0.2, 0.3 + 1e-8
    loose = ClusteredNetwork(B, [[0, 1], [2, 3, 4]], eep_tol=1e-6)
    assert cer(loose) == ((0, 1), (2, 3, 4))
    assert cer(loose, eep_tol=1e-12) == ((0,), (1,), (2, 3, 4))


def test_network_with_node_names():
    import networkx as nx

    G = nx.DiGraph()
    G.add_weighted_edges_from([("s", "a", 2.0), ("t", "b", 1.0), ("u", "b", 1.0),
                               ("a", "b", 5.0)])
    net = ClusteredNetwork.from_networkx(G, [["a", "b"], ["s", "t", "u"]])
    order = list(G.nodes)                         # s, a, t, b, u
    assert net.is_equitable()
    out = cer(net)                                    # a named network: node names
    assert {frozenset(c) for c in out} == {frozenset("ab"), frozenset("stu")}
    # with_clusters takes the names as they are (numbered by first appearance: s first)
    assert net.with_clusters(out).clusters == (('s', 't', 'u'), ('a', 'b'))
    split = cer(net, [["a", "b", "s"], ["t", "u"]])   # names accepted
    # b hears 2 from {t, u}, a and s hear 0; the edge s -> a stays internal
    assert {frozenset(c) for c in split} == {frozenset("as"), frozenset("b"),
                                             frozenset("tu")}
    # numbered by first appearance in node order s, a, t, b, u; nodes in that order
    assert split == (("s", "a"), ("t", "u"), ("b",))
    assert net.with_clusters(split).is_equitable()
    assert order == ["s", "a", "t", "b", "u"]


def test_paper_network_is_its_own_refinement():
    from gcons_control.paper.example import paper_network

    for sparse in (False, True):
        net = paper_network(sparse=sparse)
        assert cer(net) == net.clusters
        # merging C1 and C2 is refined back into the paper's clusters
        merged = [list(net.clusters[0]) + list(net.clusters[1])] + \
            [list(c) for c in net.clusters[2:]]
        assert as_setpart(cer(net, merged)) == as_setpart(net.clusters)
        # the bare matrix has no names: its nodes are the positions
        pos = net.cluster_positions
        merged = [list(pos[0]) + list(pos[1])] + [list(c) for c in pos[2:]]
        assert as_setpart(cer(net.adjacency, merged)) == as_setpart(pos)


# ---------------------------------------------------------------------------
# scale
# ---------------------------------------------------------------------------
def planted_eep(rng, n_clusters, size, inter_per_node, intra_edges):
    """A sparse graph whose clustering ``labels`` is an EEP: every node of
    cluster i receives ``m`` edges of weight ``w_ij`` from cluster j for a
    few random j; intra-cluster edges are random (unconstrained)."""
    n = n_clusters * size
    labels = np.repeat(np.arange(n_clusters), size)
    rows, cols, vals = [], [], []
    for shift in range(1, inter_per_node + 1):
        # pair (i, j = i + shift): weight depends on i so merged pairs split
        j_of = (np.arange(n_clusters) + shift) % n_clusters
        w_of = 0.5 + rng.random(n_clusters)
        m = 2
        tgt = np.repeat(np.arange(n), m)
        src = j_of[labels[tgt]] * size + rng.integers(0, size, tgt.size)
        rows.append(tgt)
        cols.append(src)
        vals.append(np.repeat(w_of[labels] / m, m))
    t = rng.integers(0, n, intra_edges)
    s = labels[t] * size + rng.integers(0, size, intra_edges)
    rows.append(t)
    cols.append(s)
    vals.append(rng.random(intra_edges))
    A = sp.csr_array((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                     shape=(n, n))
    return A, labels


@pytest.mark.slow
def test_scale_planted_partition_1e5_nodes_1e6_edges():
    rng = np.random.default_rng(0)
    A, planted = planted_eep(rng, n_clusters=1000, size=100, inter_per_node=3,
                             intra_edges=400_000)
    assert A.shape == (100_000, 100_000) and A.nnz > 900_000
    start = planted // 2                      # clusters merged in pairs
    out = cer(A, start)
    assert not ClusteredNetwork(A, start, self_loops="ignore").is_equitable()
    assert as_setpart(out) == as_setpart(as_blocks(planted))
    assert ClusteredNetwork(A, out, self_loops="ignore").is_equitable()


@pytest.mark.slow
def test_scale_random_graph_shatters():
    rng = np.random.default_rng(1)
    n, m = 100_000, 1_000_000
    A = sp.csr_array((rng.integers(1, 4, m).astype(float),
                      (rng.integers(0, n, m), rng.integers(0, n, m))), shape=(n, n))
    out = cer(A, rng.integers(0, 2, n))
    assert len(out) > n // 2
    assert ClusteredNetwork(A, out, self_loops="ignore", allow_trivial=True).is_equitable()


def test_long_chain_many_rounds():
    n = 20_000                                # n refinement rounds
    P = sp.diags_array(np.ones(n - 1), offsets=-1, format="csr")
    start = np.ones(n, dtype=int)
    start[0] = 0
    assert cer(P, start) == tuple((i,) for i in range(n))
    # a cycle with one marked node: same, the mark propagates around
    C = P + sp.csr_array(([1.0], ([0], [n - 1])), shape=(n, n))
    assert cer(C, start) == tuple((i,) for i in range(n))


# --------------------------------------------------------------------------
# the networkx-convention hint: a transposed matrix is named
# --------------------------------------------------------------------------
def _row_sums_equal(W, clusters):
    """Assumption 1 by brute force: every node of C_i, the same total
    in-weight (row l of W) from each other cluster C_j."""
    for i, Ci in enumerate(clusters):
        for j, Cj in enumerate(clusters):
            if i != j:
                s = W[np.ix_(Ci, Cj)].sum(axis=1)
                if np.ptp(s) > 1e-12 * max(s.max(), 1e-300):
                    return False
    return True


def test_transposed_matrix_gets_the_networkx_hint():
    import networkx as nx
    # C0 = {0, 1} hears C1 = {2, 3} evenly (row sums 1 and 1); C1 hears
    # nodes 0, 1 unevenly by column, so W^T fails and W passes
    W = np.array([[0, 0, 1., 0], [0, 0, .5, .5], [2., 0, 0, 0], [2., 0, 0, 0]])
    C = [[0, 1], [2, 3]]
    assert _row_sums_equal(W, C) and not _row_sums_equal(W.T, C)
    G = nx.DiGraph()
    G.add_weighted_edges_from((k, l, W[l, k]) for l, k in zip(*np.nonzero(W)))
    M = nx.to_numpy_array(G, nodelist=range(4))          # networkx: M[k, l] is k -> l
    np.testing.assert_array_equal(M, W.T)
    with pytest.raises(NotEquitableError) as info:
        ClusteredNetwork(M, C).check_equitable()
    assert info.value.transposed
    msg = str(info.value)
    assert "networkx" in msg and "transpose" in msg and "from_networkx" in msg
    # the same graph read with from_networkx is equitable
    assert ClusteredNetwork.from_networkx(G, {0: 0, 1: 0, 2: 1, 3: 1}).is_equitable()


def test_no_transpose_hint_when_the_transpose_fails_too():
    W = np.array([[0, 1, 0], [1, 0, 0], [.5, 0, 0]])
    C = [[0], [1, 2]]
    assert not _row_sums_equal(W, C) and not _row_sums_equal(W.T, C)
    with pytest.raises(NotEquitableError) as info:
        ClusteredNetwork(W, C).check_equitable()
    assert not info.value.transposed and "networkx" not in str(info.value)


def test_violation_message_uses_the_cluster_names():
    W = np.array([[0, 1, 0], [1, 0, 0], [.5, 0, 0]])
    net = ClusteredNetwork(W, ["lead", "team", "team"])
    with pytest.raises(NotEquitableError, match="cluster 'team' receive from cluster 'lead'"):
        net.check_equitable()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cluster_in_weights_equals_dense_product(seed):
    # M = W H against the dense product, with labels in no particular order,
    # a non-canonical input (duplicates, unsorted columns) and the caller's
    # buffers left as they were
    rng = np.random.default_rng(seed)
    n, N = 60, 7
    labels = rng.integers(0, N, n)
    labels[:N] = np.arange(N)
    rows, cols = rng.integers(0, n, 400), rng.integers(0, n, 400)
    vals = rng.uniform(0.1, 2.0, 400)
    # CSR buffers by row only: columns unsorted, duplicate (l, k) entries kept
    by_row = np.argsort(rows, kind="stable")
    indptr = np.r_[0, np.cumsum(np.bincount(rows, minlength=n))]
    W_raw = sp.csr_array((vals[by_row], cols[by_row], indptr), shape=(n, n))
    assert not W_raw.has_canonical_format
    perm = rng.permutation(vals.size)
    before = [a.copy() for a in (W_raw.data, W_raw.indices, W_raw.indptr)]
    H = np.zeros((n, N))
    H[np.arange(n), labels] = 1.0
    dense = sp.coo_array((vals, (rows, cols)), shape=(n, n)).toarray()
    for Win in (W_raw, sp.coo_array((vals[perm], (rows[perm], cols[perm])), shape=(n, n))):
        M = equitable.cluster_in_weights(Win, labels, N)
        assert M.has_canonical_format
        np.testing.assert_allclose(M.toarray(), dense @ H, rtol=1e-14, atol=0)
        assert np.all(M.data > 0)
    for a, b in zip(before, (W_raw.data, W_raw.indices, W_raw.indptr)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("c", [1, 2, 3, 4, 8, 10])
def test_cluster_in_weights_of_equal_clusters_in_order(c):
    # clusters of c nodes in node order (node k in cluster k // c, read by a
    # division or a shift): the dense product W H, and the network's pairs
    # equal to those of the same network with its nodes shuffled
    rng = np.random.default_rng(c)
    N = 12
    n = N * c
    labels = np.arange(n) // c
    W = sp.random_array((n, n), density=0.2, random_state=rng, format="csr")
    W.setdiag(0)
    W.eliminate_zeros()
    H = np.zeros((n, N))
    H[np.arange(n), labels] = 1.0
    M = equitable.cluster_in_weights(W, labels, N, sorted_labels=True, run_length=c)
    assert M.has_canonical_format
    np.testing.assert_allclose(M.toarray(), W.toarray() @ H, rtol=1e-14, atol=0)
    net = ClusteredNetwork(W, labels, allow_trivial=True)
    p = rng.permutation(n)
    shuffled = ClusteredNetwork(W[p][:, p], labels[p], allow_trivial=True)
    assert not equitable.is_identity(shuffled.cluster_order)
    for a, b in zip(net.csr.pair_in_weights, shuffled.csr.pair_in_weights):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=0)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_pair_extremes_equal_brute_force(seed):
    # smallest and largest in-weight per pair (i, j != i) against loops over
    # the dense W H, nodes numbered cluster by cluster (seed 0, 1) or not
    rng = np.random.default_rng(seed)
    n, N = 40, 6
    labels = np.sort(rng.integers(0, N, n)) if seed < 2 else rng.integers(0, N, n)
    labels[rng.permutation(n)[:N]] = np.arange(N)
    W = sp.random_array((n, n), density=0.15, random_state=rng, format="csr")
    W.setdiag(0)
    W.eliminate_zeros()
    net = ClusteredNetwork(W, labels)
    M = equitable.cluster_in_weights(net.csr.adjacency, net.labels, net.n_clusters)
    gi, gj, vmin, vmax = equitable.pair_in_weights(M, net.labels, net.cluster_order,
                                                   net.cluster_sizes)[:4]
    Md = M.toarray()
    ref = {}
    for i in range(N):
        rows = np.flatnonzero(net.labels == i)
        for j in range(N):
            col = Md[rows, j]
            if i != j and np.any(col > 0):
                ref[(i, j)] = (col.min(), col.max())
    got = {(a, b): (lo, hi) for a, b, lo, hi in zip(gi.tolist(), gj.tolist(),
                                                     vmin.tolist(), vmax.tolist())}
    assert got.keys() == ref.keys()
    for k, (lo, hi) in ref.items():
        assert got[k] == pytest.approx((lo, hi), rel=1e-14, abs=0)


def test_run_reductions_equal_numpy_reduceat_to_the_bit():
    # the per-pair in-weights (min, max, sum) of clusters of one size come
    # from strided passes: equal, bit for bit and sign of zero, to reduceat
    from gcons_control._components import run_extremes
    rng = np.random.default_rng(3)
    for c in range(1, 18):
        for kind in ("spread", "zeros", "negative zeros"):
            v = rng.random(c * 200) * 10.0 ** rng.integers(-6, 6, c * 200)
            if kind == "zeros":
                v[rng.random(v.size) < 0.3] = 0.0
            elif kind == "negative zeros":
                v[:] = -0.0
            for starts in (np.arange(0, v.size, c), np.r_[0, np.sort(rng.choice(
                    np.arange(1, v.size), size=min(v.size - 1, 150), replace=False))]):
                lo, hi, total = run_extremes(v, starts, sums=True)
                ref_sum = np.add.reduceat(v, starts)
                assert np.array_equal(total, ref_sum)
                assert np.array_equal(np.signbit(total), np.signbit(ref_sum))
                assert np.array_equal(lo, np.minimum.reduceat(v, starts))
                assert np.array_equal(hi, np.maximum.reduceat(v, starts))


def test_stable_order_is_numpy_stable_argsort():
    from gcons_control._components import stable_order
    rng = np.random.default_rng(4)
    for x in (np.repeat(np.arange(50), 3), rng.integers(0, 20, 400), np.zeros(5, np.intp),
              rng.integers(0, 300, 500), rng.integers(0, 70000, 500), rng.integers(0, 2, 50).astype(bool),
              np.arange(7)[::-1], np.array([2])):
        np.testing.assert_array_equal(stable_order(x), np.argsort(x, kind="stable"))


def test_pair_in_weights_leaves_its_input_alone():
    rng = np.random.default_rng(5)
    W = sp.random_array((30, 30), density=0.2, random_state=rng, format="csr")
    W.setdiag(0)
    W.eliminate_zeros()
    labels = np.repeat(np.arange(6), 5)                  # nodes already cluster by cluster
    net = ClusteredNetwork(W, labels)
    M = equitable.cluster_in_weights(net.csr.adjacency, net.labels, net.n_clusters,
                                     sorted_labels=True)
    np.testing.assert_array_equal(M.toarray(), equitable.cluster_in_weights(
        net.csr.adjacency, net.labels, net.n_clusters).toarray())
    before = (M.data.copy(), M.indices.copy(), M.indptr.copy())
    pairs = equitable.pair_in_weights(M, net.labels, net.cluster_order, net.cluster_sizes)
    for a, b in zip((M.data, M.indices, M.indptr), before):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(pairs, net.csr.pair_in_weights):
        np.testing.assert_array_equal(a, b)
