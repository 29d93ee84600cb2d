"""analyze(net) -> GroupConsensusReport; sparse networks are never densified on
the analysis path; the graph layer does not import control or matplotlib."""

import json

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given

from gcons_control import ClusteredNetwork, analyze
from gcons_control.graph.analysis import GroupConsensusReport
from gcons_control.paper.example import paper_network
from tests.references import (
    PROPERTY_SETTINGS,
    REF_CASES,
    equitable_lifts,
    large_equitable_sparse,
    non_equitable_W,
    ref_is_equitable,
    ref_unspanned,
    split_root_sparse,
)


# ---------------------------------------------------------------------------
# report contents
# ---------------------------------------------------------------------------
class TestReport:
    def test_reference_cases(self, ref_case):
        net = ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in")
        rep = analyze(net)
        assert isinstance(rep, GroupConsensusReport)
        n = ref_case.W.shape[0]
        assert rep.n_agents == n and rep.n_clusters == len(ref_case.clusters)
        assert rep.n_edges == np.count_nonzero(ref_case.W)
        assert rep.cluster_sizes == [len(c) for c in ref_case.clusters]
        assert rep.equitable is True and rep.eep_violations == []
        assert rep.spanning_forest_size == ref_case.forest
        assert rep.quotient_spanning_forest_size == ref_case.quotient_forest
        assert rep.zero_eigenvalue_count == ref_case.forest                # Lemma 1(b)
        assert rep.quotient_zero_eigenvalue_count == ref_case.quotient_forest
        assert rep.algebraic_zero_counts == {
            "laplacian": ref_case.forest, "quotient": ref_case.quotient_forest,
            "reduced": ref_case.forest - ref_case.quotient_forest}
        assert rep.cluster_names == list(range(len(ref_case.clusters)))
        assert rep.cluster_spanning_trees is ref_case.cluster_spanning
        assert rep.unspanned_clusters == list(ref_case.unspanned)
        assert rep.theorem1 is (ref_case.forest == ref_case.quotient_forest)
        assert rep.theorem2 is ref_case.cluster_spanning
        assert rep.proposition1_holds is True
        assert rep.consensusable is ref_case.consensusable
        assert sorted(map(tuple, rep.reaches["reaches"])) == list(ref_case.reaches)
        assert rep.reaches["common"] == list(ref_case.common)
        bad = sorted(tuple(rep.reaches["reaches"][p]) for p in rep.reaches_without_single_root)
        assert bad == sorted(ref_case.reaches[p] for p in ref_case.no_single_root)
        assert rep.min_re_reduced == pytest.approx(ref_case.min_re_hat, abs=1e-9)
        assert rep.lambda_underline == pytest.approx(ref_case.lambda_under, abs=1e-9)
        assert rep.spectral_method == ("dense" if ref_case.consensusable
                                       else "combinatorial")
        if ref_case.consensusable:
            assert rep.final_state_groups == [list(g) for g in ref_case.final_groups]
            assert rep.group_bound == pytest.approx(1 / (2 * ref_case.min_re_hat))
            assert rep.pattern_bound == pytest.approx(1 / (2 * ref_case.lambda_under))
            assert rep.reasons == [] or all("weakly" in r for r in rep.reasons)
        else:
            assert rep.final_state_groups is None
            assert rep.group_bound is None and rep.pattern_bound is None

    def test_weak_connectivity_reported(self):
        case = REF_CASES[4]                    # two disjoint 2-cycles
        rep = analyze(ClusteredNetwork(case.W, case.clusters))
        assert rep.weakly_connected is False
        assert any("weakly connected" in r for r in rep.reasons)
        rep = analyze(ClusteredNetwork(REF_CASES[0].W, REF_CASES[0].clusters, convention="in"))
        assert rep.weakly_connected is True

    def test_paper_example(self):
        rep = analyze(paper_network())
        assert rep.consensusable and rep.equitable and rep.cluster_spanning_trees
        assert rep.final_state_groups == [["C1", "C2", "C4"], ["C3"], ["C5"]]
        assert round(rep.min_re_reduced, 4) == 1.0901
        assert round(rep.lambda_underline, 4) == 0.2
        assert rep.group_bound == pytest.approx(0.4587, abs=1e-4)
        assert rep.pattern_bound == pytest.approx(2.5)
        assert rep.spanning_forest_size == rep.quotient_spanning_forest_size == 2
        assert sorted(map(tuple, rep.reaches["reaches"])) == [("C1", "C2", "C4", "C5"), ("C3", "C5")]
        assert rep.reaches["common"] == ["C5"]

    def test_spectral_quantities_off(self):
        rep = analyze(paper_network(), spectral_quantities=False)
        assert rep.min_re_reduced is None and rep.lambda_underline is None
        assert rep.algebraic_zero_counts is None and rep.group_bound is None
        # the zero counts are Lemma 1's, always available
        assert rep.zero_eigenvalue_count == rep.quotient_zero_eigenvalue_count == 2
        assert rep.consensusable is True and rep.final_state_groups == [["C1", "C2", "C4"], ["C3"], ["C5"]]
        assert "-" in str(rep)

    def test_str_is_a_table_with_verdict(self):
        text = str(analyze(paper_network()))
        lines = text.splitlines()
        assert len(lines) > 10
        row = next(l for l in lines if l.startswith("group consensusable"))
        assert row.split()[-1] == "yes"
        for token in ("Assumption 1", "Lemma 1", "Theorem 1", "Theorem 2",
                      "Proposition 1", "1.0901", "0.2", "2.5"):
            assert token in text, token
        # aligned: every table row has its value starting in one common column
        assert set(lines[1]) == {"="}
        table = lines[2:lines.index("")] if "" in lines else lines[2:]
        width = max(map(len, table))
        common = [c for c in range(2, width)
                  if all(len(l) > c and l[c - 2:c] == "  " and l[c] != " " for l in table)]
        assert common, table
        bad = str(analyze(ClusteredNetwork(REF_CASES[3].W, REF_CASES[3].clusters, convention="in")))
        row = next(l for l in bad.splitlines() if l.startswith("group consensusable"))
        assert row.split()[-1] == "no"
        assert "Why not group consensusable" in bad

    def test_to_dict_json(self, ref_case):
        rep = analyze(ClusteredNetwork(ref_case.W, ref_case.clusters, convention="in"))
        d = rep.to_dict()
        text = json.dumps(d)
        back = json.loads(text)
        assert back["consensusable"] == ref_case.consensusable
        assert back["spanning_forest_size"] == ref_case.forest
        assert json.loads(rep.to_json()) == back

        def plain(x):
            if isinstance(x, dict):
                return all(isinstance(k, str) and plain(v) for k, v in x.items())
            if isinstance(x, list):
                return all(plain(v) for v in x)
            return x is None or type(x) in (bool, int, float, str)
        assert plain(d)

    def test_to_dict_json_infinite_values(self, small_W):
        # all singletons: L-hat is empty, min Re lambda(L-hat) = inf
        rep = analyze(ClusteredNetwork(small_W, [[0], [1], [2], [3]], allow_trivial=True, convention="in"))
        assert rep.min_re_reduced == np.inf
        d = json.loads(json.dumps(rep.to_dict(), allow_nan=False))
        assert d["min_re_reduced"] in ("inf", None)

    def test_reasons_not_consensusable(self):
        case = REF_CASES[3]                     # C0 internally split
        rep = analyze(ClusteredNetwork(case.W, case.clusters, convention="in"))
        assert rep.consensusable is False
        text = " ".join(rep.reasons)
        assert "clusters [0] cannot be spanned" in text
        assert "Theorem 1" in text and "Theorem 2" in text
        assert "2 trees" in text and "quotient" in text
        assert "V_0" in text and "2 root components" in text      # which reach
        case = REF_CASES[4]
        text = " ".join(analyze(ClusteredNetwork(case.W, case.clusters)).reasons)
        assert "clusters [0, 1] cannot be spanned" in text

    def test_algebraic_disagreement_is_a_reason(self):
        # a zero_tol far too loose makes the algebraic count disagree: reported
        W = np.zeros((4, 4))
        W[0, 1] = W[1, 0] = W[2, 3] = W[3, 2] = 1.0
        W[2, 0] = W[3, 1] = 1e-6
        net = ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")
        assert analyze(net).algebraic_zero_counts["laplacian"] == 1
        rep = analyze(net, zero_tol=1e-3)
        assert rep.zero_eigenvalue_count == 1
        assert rep.algebraic_zero_counts["laplacian"] == 2
        assert any("algebraic count" in r and "Lemma 1" in r for r in rep.reasons)
        assert "algebraic check: 2" in str(rep)

    def test_cluster_names_and_type_errors(self, small_W):
        rep = analyze(ClusteredNetwork(small_W, ["b", "b", "a", "a"], convention="in"))
        assert rep.cluster_names == ["b", "a"]            # first appearance
        from gcons_control.exceptions import ParameterTypeError
        with pytest.raises(ParameterTypeError, match="ClusteredNetwork"):
            analyze(small_W)
        import networkx as nx
        with pytest.raises(ParameterTypeError, match="from_networkx"):
            analyze(nx.DiGraph([(0, 1)]))

    def test_reasons_not_equitable(self):
        W = non_equitable_W()
        rep = analyze(ClusteredNetwork(W, [[0, 1], [2, 3, 4]]))
        assert rep.equitable is False
        assert sorted(map(tuple, rep.eep_violations)) == [(0, 1), (1, 0)]
        assert rep.consensusable is None and rep.theorem1 is None
        assert rep.quotient_spanning_forest_size is None and rep.reaches is None
        assert rep.min_re_reduced is None
        assert any("Assumption 1 fails" in r and "[0, 1]" in r for r in rep.reasons)
        row = next(l for l in str(rep).splitlines() if l.startswith("Assumption 1"))
        assert row.split()[-1] == "no"
        json.dumps(rep.to_dict())

    def test_suggested_clusters(self):
        W = non_equitable_W()
        clusters = [[0, 1], [2, 3, 4]]
        rep = analyze(ClusteredNetwork(W, clusters))
        sug = rep.suggested_clusters
        assert sug is not None
        assert sorted(v for c in sug for v in c) == list(range(5))          # a partition
        for c in sug:                                                       # refines
            assert any(set(c) <= set(o) for o in clusters)
        assert ref_is_equitable(W, sug)
        assert any("refinement" in r for r in rep.reasons)
        assert analyze(ClusteredNetwork(W, clusters),
                       suggest_refinement=False).suggested_clusters is None

    @PROPERTY_SETTINGS
    @given(equitable_lifts())
    def test_random_lifts(self, lift):
        rep = analyze(ClusteredNetwork(lift.W, lift.clusters, convention="in"))
        unspanned = ref_unspanned(lift.W, lift.clusters)
        assert rep.proposition1_holds is True
        assert rep.consensusable is (not unspanned)
        assert rep.unspanned_clusters == list(unspanned)
        assert rep.zero_eigenvalue_count == rep.spanning_forest_size
        assert rep.quotient_zero_eigenvalue_count == rep.quotient_spanning_forest_size
        assert rep.algebraic_zero_counts["laplacian"] == rep.zero_eigenvalue_count
        assert rep.algebraic_zero_counts["quotient"] == rep.quotient_zero_eigenvalue_count
        assert (rep.min_re_reduced > 0) is rep.consensusable
        if not rep.consensusable:
            assert rep.min_re_reduced == 0.0
            assert rep.reaches_without_single_root            # Lemma 6
        json.dumps(rep.to_dict())


# ---------------------------------------------------------------------------
# sparse input is never densified on the analysis path
# ---------------------------------------------------------------------------
@pytest.fixture
def no_large_dense(monkeypatch):
    """Fail on toarray()/todense() of any sparse matrix with both sides > 1500."""
    import scipy.sparse._base as base
    import scipy.sparse._compressed as comp
    import scipy.sparse._coo as coo
    import scipy.sparse._lil as lil

    seen = []

    def guard(orig):
        def wrapper(self, *args, **kwargs):
            seen.append(self.shape)
            if len(self.shape) == 2 and min(self.shape) > 1500:
                raise AssertionError(f"dense {self.shape} formed from a sparse matrix")
            return orig(self, *args, **kwargs)
        return wrapper

    for cls in (base._spbase, comp._cs_matrix, coo._coo_base, lil._lil_base):
        for name in ("toarray", "todense"):
            if name in cls.__dict__:
                monkeypatch.setattr(cls, name, guard(cls.__dict__[name]))
    return seen


class TestSparseNotDensified:
    def test_guard_works(self, no_large_dense):
        with pytest.raises(AssertionError, match="dense"):
            sp.eye_array(2000, format="csr").toarray()
        sp.eye_array(20, format="csc").toarray()

    @pytest.mark.parametrize("n_roots", [1, 3])
    def test_analyze_combinatorial(self, no_large_dense, n_roots):
        W, clusters = large_equitable_sparse(5, 2000, 3, n_roots=n_roots)
        net = ClusteredNetwork(W, clusters)
        rep = analyze(net, spectral_quantities=False)
        assert rep.equitable and rep.consensusable
        assert rep.spanning_forest_size == rep.quotient_spanning_forest_size == n_roots
        assert len(rep.final_state_groups) >= n_roots
        str(rep)
        json.dumps(rep.to_dict())

    def test_analyze_with_arpack(self, no_large_dense):
        # a strongly connected quotient: L-hat is one 4000-row block (ARPACK)
        W, clusters = large_equitable_sparse(6, 2000, 3, ring=True)
        rep = analyze(ClusteredNetwork(W, clusters), spectral_quantities=True)
        assert rep.spectral_method == "sparse"
        assert rep.min_re_reduced > 0 and rep.lambda_underline > 0
        assert rep.lambda_underline <= rep.min_re_reduced + 1e-12
        assert rep.zero_eigenvalue_count == rep.spanning_forest_size == 1
        assert rep.quotient_zero_eigenvalue_count == 1
        assert rep.algebraic_zero_counts is None        # blocks too large to check

    def test_analyze_small_blocks_stay_dense(self, no_large_dense):
        # an acyclic quotient of 2000 clusters of 3: every block is small, so
        # the spectral quantities come from LAPACK per block, exactly
        W, clusters = large_equitable_sparse(6, 2000, 3)
        rep = analyze(ClusteredNetwork(W, clusters), spectral_quantities=True)
        assert rep.spectral_method == "dense"
        assert rep.algebraic_zero_counts == {"laplacian": 1, "quotient": 1, "reduced": 0}
        assert rep.lambda_underline <= rep.min_re_reduced + 1e-12

    def test_analyze_not_consensusable_large(self, no_large_dense):
        W, clusters = split_root_sparse(7, 2000, 3)
        rep = analyze(ClusteredNetwork(W, clusters), spectral_quantities=True)
        assert rep.consensusable is False and rep.unspanned_clusters == [0]
        assert rep.min_re_reduced == 0.0
        assert rep.zero_eigenvalue_count == rep.spanning_forest_size == 3

    def test_too_large_to_densify(self, no_large_dense):
        # 90 000 agents: a dense L would need 65 GB
        W, clusters = large_equitable_sparse(8, 30_000, 3, n_roots=2)
        rep = analyze(ClusteredNetwork(W, clusters))       # default: no spectra
        assert rep.n_agents == 90_000 and rep.consensusable
        assert rep.min_re_reduced is None




class TestReportInTheUsersNames:
    """Clusters and nodes by the names given, "yes"/"no"."""

    NAMES = ["alpha", "bravo", "charlie", "delta", "echo"]

    def named(self, W=None):
        net = paper_network()
        W = np.asarray(net.adjacency) if W is None else W
        labels = [self.NAMES[int(c)] for c in net.labels]
        return ClusteredNetwork(W, labels, nodes=[f"n{v}" for v in range(10)], convention="in")

    def test_groups_reaches_by_name(self):
        rep = analyze(self.named())
        # the paper's Theorem 3 groups {C1, C2, C4} {C3} {C5}, by name
        assert rep.final_state_groups == [["alpha", "bravo", "delta"], ["charlie"], ["echo"]]
        assert rep.reaches["common"] == ["echo"]
        assert rep.cluster_names == self.NAMES
        text = str(rep)
        assert "{alpha, bravo, delta} {charlie} {echo}" in text
        d = json.loads(rep.to_json())
        assert d["reaches"]["exclusive"] == [["alpha", "bravo", "delta"], ["charlie"]]

    def test_violations_and_refinement_by_name(self):
        W = np.asarray(paper_network().adjacency).copy()
        nz = np.argwhere(W > 0)
        l, k = next((l, k) for l, k in nz if paper_network().labels[l] != paper_network().labels[k])
        W[l, k] *= 3.0                       # one inter-cluster edge heavier
        rep = analyze(self.named(W))
        assert not rep.equitable
        for i, j in rep.eep_violations:
            assert i in self.NAMES and j in self.NAMES
        assert all(isinstance(v, str) and v.startswith("n")
                   for c in rep.suggested_clusters for v in c)
        text = str(rep)
        assert "not determined" in text
        assert not any(line.rstrip().endswith("  -") for line in text.splitlines())
        assert "Why not group consensusable:" in text
