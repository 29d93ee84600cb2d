"""Theorem 3's final states at many reaches: the sparse factors, the solves
with sparse right-hand sides, groups by sparse rows, the summarised report.

Expected values: brute force (the groups of a network of pairs counted from
its construction: every root cluster alone, followers by their distinct
normalised in-weights), dense numpy solves of eq. (24b) and of the left
null vectors, networkx components for the row grouping, and
``lim expm(-L t)`` from null spaces.
"""

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp
from tests.references import (
    PROPERTY_SETTINGS,
    multi_root_lifts,
    ref_alpha,
    ref_laplacian,
    ref_reaches,
)
from hypothesis import given
from scipy.linalg import null_space

from gcons_control import ClusteredNetwork, analyze
from gcons_control._grouping import group_close
from gcons_control.exceptions import (
    ConvergenceError,
    DenseTooLargeError,
    ParameterError,
    ParameterTypeError,
)
from gcons_control.graph import _msolve, final_states


# ---------------------------------------------------------------------------
# the shape: root pairs, followers hearing two roots
# ---------------------------------------------------------------------------
def pairs_network(n_roots, n_followers, seed, ratios=(1.0, 2.0, 0.5)):
    """Clusters of 2 (a bidirected pair); clusters ``n_roots..`` each hear two
    random roots p, q with weights 1 and r (r from ``ratios``).  Returns W
    (dense), the labels and the followers' (p, q, r)."""
    rng = np.random.default_rng(seed)
    N = n_roots + n_followers
    W = np.zeros((2 * N, 2 * N))
    for c in range(N):
        W[2 * c, 2 * c + 1] = W[2 * c + 1, 2 * c] = 1.0
    follow = []
    for f in range(n_roots, N):
        p, q = rng.choice(n_roots, size=2, replace=False).tolist()
        r = float(rng.choice(ratios))
        for k in (0, 1):
            W[2 * f + k, 2 * p + k] = 1.0
            W[2 * f + k, 2 * q + k] = r
        follow.append((p, q, r))
    return W, np.repeat(np.arange(N), 2), follow


def brute_force_groups(n_roots, follow):
    """Root clusters alone; a follower of p (weight 1) and q (weight r) ends
    at (x_p + r x_q) / (1 + r): followers with the same weights on the same
    roots (in either order) share a group."""
    groups = {("root", p): [p] for p in range(n_roots)}
    for k, (p, q, r) in enumerate(follow):
        key = tuple(sorted([(p, 1.0 / (1.0 + r)), (q, r / (1.0 + r))]))
        key = tuple((a, round(w, 12)) for a, w in key)
        groups.setdefault(key, []).append(n_roots + k)
    return tuple(sorted(tuple(sorted(g)) for g in groups.values()))


@pytest.mark.parametrize("bfs_work", [None, 0], ids=["auto", "levels"])
def test_groups_equal_the_brute_force_count(bfs_work, monkeypatch):
    if bfs_work is not None:              # the DAG-level route of the reaches
        monkeypatch.setattr(final_states, "_BFS_WORK", bfs_work)
    W, lab, follow = pairs_network(60, 150, seed=1)
    net = ClusteredNetwork(sp.csr_array(W), lab)
    got = final_states.final_state_groups(net, progress=False)
    ref = brute_force_groups(60, follow)
    assert got == ref
    assert len(got) < 60 + 150          # some followers do share a state
    rep = analyze(net, progress=False)
    assert rep.final_state_groups == [list(g) for g in ref]


@pytest.mark.parametrize("bfs_work", [None, 0], ids=["auto", "levels"])
def test_array_forms_equal_the_tuples_and_brute_force(bfs_work, monkeypatch):
    # groups and reaches as (flat, offsets) arrays: the brute-force groups,
    # the brute-force reaches (networkx), read-only where they are cached;
    # the report's named lists built from them
    if bfs_work is not None:
        monkeypatch.setattr(final_states, "_BFS_WORK", bfs_work)
    W, lab, follow = pairs_network(25, 60, seed=7)
    net = ClusteredNetwork(sp.csr_array(W), lab)
    flat, ptr = final_states.final_state_groups(net, outputs="arrays", progress=False)
    got = tuple(tuple(flat[a:b].tolist()) for a, b in zip(ptr[:-1], ptr[1:]))
    assert got == brute_force_groups(25, follow)
    assert not flat.flags.writeable and not ptr.flags.writeable
    assert final_states.final_state_groups(net, progress=False) == got
    r = net.reaches()
    reaches, _, _ = ref_reaches(ref_alpha(W, [[2 * c, 2 * c + 1] for c in range(85)]))
    for kind in ("reaches", "exclusive", "roots"):
        flat, ptr = r.sets(kind)
        sets = [flat[a:b].tolist() for a, b in zip(ptr[:-1], ptr[1:])]
        assert sets == [list(x) for x in getattr(r, kind)]
    flat, ptr = r.sets("reaches")
    assert sorted(tuple(sorted(flat[a:b].tolist())) for a, b in zip(ptr[:-1], ptr[1:])) \
        == reaches
    # roots: each root pair alone; followers are the common part
    assert r.roots == tuple((p,) for p in range(25))
    assert r.common == tuple(range(25, 85))
    assert r.sets("common")[0].tolist() == list(range(25, 85))
    with pytest.raises(ParameterError, match="kind"):
        r.sets("groups")
    with pytest.raises(ParameterError, match="outputs"):
        final_states.final_state_groups(net, outputs="lists", progress=False)
    rep = analyze(ClusteredNetwork(sp.csr_array(W), lab), progress=False)
    assert rep.final_state_groups == [list(g) for g in got]
    assert rep.reaches["roots"] == [[p] for p in range(25)]
    assert rep.reaches["common"] == list(range(25, 85))


def test_report_lists_carry_the_cluster_names():
    # named clusters: every set in the report by name, built from the arrays
    W, lab, follow = pairs_network(4, 6, seed=2)
    names = [f"c{i}" for i in range(10)]
    net = ClusteredNetwork(sp.csr_array(W), [names[i] for i in lab])
    rep = analyze(net, progress=False)
    idx = {n: i for i, n in enumerate(net.cluster_names)}
    ref = brute_force_groups(4, follow)
    got = sorted(tuple(sorted(idx[x] for x in g)) for g in rep.final_state_groups)
    assert got == sorted(ref)
    assert all(isinstance(x, str) for g in rep.final_state_groups for x in g)
    assert sorted(idx[x] for x in rep.reaches["common"]) == list(range(4, 10))


def test_sparse_factors_match_eq_24b_by_numpy(monkeypatch):
    # many reaches: U from -L_F^-1 L_FR U_R (dense numpy), V from the null
    # spaces of the root pairs; the sparse U has one entry per reach upstream
    monkeypatch.setattr(final_states, "_BFS_WORK", 0)
    W, lab, _ = pairs_network(12, 20, seed=4, ratios=(0.3, 1.0, 3.0))
    net = ClusteredNetwork(W, lab, convention="in")
    U, V = final_states.final_state_factors(net, sparse=True, progress=False)
    assert sp.issparse(U) and sp.issparse(V)
    L = ref_laplacian(W)
    n, m = L.shape[0], 12
    R, F = np.arange(24), np.arange(24, n)
    Ur = np.zeros((24, m))
    Ur[R, lab[R]] = 1.0
    Uf = -np.linalg.solve(L[np.ix_(F, F)], L[np.ix_(F, R)] @ Ur)
    np.testing.assert_allclose(U.toarray(), np.vstack([Ur, Uf]), atol=1e-13)
    assert U.nnz == 24 + 2 * 2 * 20              # roots 1, followers 2 reaches each
    Vr = np.zeros((n, m))
    for p in range(m):
        S = [2 * p, 2 * p + 1]
        nu = null_space(L[np.ix_(S, S)].T)[:, 0]
        Vr[S, p] = nu / nu.sum()
    np.testing.assert_allclose(V.toarray(), Vr, atol=1e-14)
    assert not U.data.flags.writeable and not V.data.flags.writeable
    Ud, Vd = final_states.final_state_factors(net, progress=False)
    np.testing.assert_array_equal(Ud, U.toarray())
    np.testing.assert_array_equal(Vd, V.toarray())


@PROPERTY_SETTINGS
@given(multi_root_lifts())
def test_sparse_factors_pattern_is_the_reaches(lift):
    # U's nonzeros are exactly the (cluster, reach) memberships (brute force
    # with networkx), and U V^T is lim expm(-L t) from null spaces
    net = ClusteredNetwork(lift.W, lift.clusters, convention="in")
    U, V = final_states.final_state_factors(net, sparse=True, progress=False)
    reaches, _, _ = ref_reaches(ref_alpha(lift.W, lift.clusters))
    got = sorted(tuple(sorted(r)) for r in net.reaches().reaches)
    assert got == reaches
    r = net.reaches()
    Ub = final_states._weights(net, False)
    member = np.zeros((net.n_clusters, r.n_reaches), bool)
    for p, reach in enumerate(r.reaches):
        member[list(reach), p] = True
    assert np.array_equal(Ub.toarray() > 0, member)
    L = ref_laplacian(lift.W)
    Rn, Ln = null_space(L), null_space(L.T)
    Pi = Rn @ np.linalg.solve(Ln.T @ Rn, Ln.T)
    np.testing.assert_allclose((U @ V.T).toarray(), Pi, atol=1e-10)


def test_dense_factors_guard_and_keyword():
    W, lab, _ = pairs_network(30, 10, seed=0)
    net = ClusteredNetwork(W, lab, convention="in")
    with pytest.raises(DenseTooLargeError, match="sparse=True"):
        final_states.final_state_factors(net, dense_limit=20, progress=False)  # 80 x 30 > 400
    U, _ = final_states.final_state_factors(net, sparse=True, dense_limit=20, progress=False)
    assert U.shape == (80, 30)
    with pytest.raises(ParameterTypeError, match="sparse"):
        final_states.final_state_factors(net, sparse="yes")


def test_isolated_pairs_every_cluster_its_own_group():
    n = 400
    W = sp.csr_array((np.ones(2 * n), (np.r_[0:2 * n:2, 1:2 * n:2],
                                        np.r_[1:2 * n:2, 0:2 * n:2])), shape=(2 * n, 2 * n))
    net = ClusteredNetwork(W, np.repeat(np.arange(n), 2))
    assert final_states.final_state_groups(net, progress=False) == tuple((i,) for i in range(n))
    U, V = final_states.final_state_factors(net, sparse=True, progress=False)
    assert U.nnz == 2 * n and V.nnz == 2 * n
    np.testing.assert_allclose(V.toarray().sum(axis=0), 1.0)
    np.testing.assert_allclose(V.data, 0.5)


def test_batched_null_vectors_of_small_sources():
    # source components of sizes 2-6 with random weights: the batched solve
    # against numpy's null space, one stack per size
    rng = np.random.default_rng(3)
    blocks, sizes = [], [2, 3, 3, 5, 6, 6, 6]
    off = 0
    n = sum(sizes) + 2
    W = np.zeros((n, n))
    for s in sizes:
        idx = np.arange(off, off + s)
        for i in range(s):                               # a ring plus chords
            W[idx[(i + 1) % s], idx[i]] = rng.uniform(0.2, 3.0)
            W[idx[rng.integers(s)], idx[i]] += rng.uniform(0, 1) * (rng.random() < 0.5)
        blocks.append(idx)
        off += s
    np.fill_diagonal(W, 0.0)
    W[n - 2, 0] = W[n - 1, 0] = 1.0        # one follower pair hears the first source
    W[n - 2, n - 1] = W[n - 1, n - 2] = 1.0
    clusters = [list(b) for b in blocks] + [[n - 2, n - 1]]
    net = ClusteredNetwork(W, clusters)
    _, V = final_states.final_state_factors(net, sparse=True, progress=False)
    L = ref_laplacian(W)
    for p, idx in enumerate(blocks):
        nu = null_space(L[np.ix_(idx, idx)].T)[:, 0]
        np.testing.assert_allclose(V.toarray()[idx, p], nu / nu.sum(), rtol=1e-12)


# ---------------------------------------------------------------------------
# msolve with sparse right-hand sides
# ---------------------------------------------------------------------------
def random_m_matrix(rng, n, p, block=1):
    """A nonsingular M-matrix: strictly lower-triangular random couplings
    between groups of ``block`` rows, dense couplings inside each group,
    diagonal above the row sums."""
    A = np.zeros((n, n))
    g = np.arange(n) // block
    mask = (rng.random((n, n)) < p) & (g[:, None] > g[None, :])
    A[mask] = rng.uniform(0.1, 1.0, mask.sum())
    inside = (g[:, None] == g[None, :]) & ~np.eye(n, dtype=bool)
    A[inside] = rng.uniform(0.1, 1.0, inside.sum())
    perm = rng.permutation(n)
    A = A[np.ix_(perm, perm)]
    return np.diag(A.sum(axis=1) + rng.uniform(0.1, 1.0, n)) - A


@pytest.mark.parametrize("block", [1, 3])
@pytest.mark.parametrize("route", ["auto", "levels", "krylov"])
def test_msolve_sparse_rhs_matches_numpy(block, route, monkeypatch):
    rng = np.random.default_rng(block)
    n, k = 90, 40
    M = random_m_matrix(rng, n, 0.03, block)
    B = sp.random(n, k, density=0.02, random_state=2, format="csr") * 3.0
    kw = {}
    if route == "levels":
        monkeypatch.setattr(_msolve, "_DENSE_FILL", 0)
        monkeypatch.setattr(_msolve, "_DENSE_ENTRIES", 0)
    elif route == "krylov":
        kw = {"direct_block": 1 if block > 1 else 0}
    X = _msolve.msolve(sp.csr_array(M), B, progress=False, **kw)
    assert sp.issparse(X)
    ref = np.linalg.solve(M, B.toarray())
    np.testing.assert_allclose(X.toarray(), ref, atol=1e-12 * np.abs(ref).max())
    # only the columns that reach a row are stored there: never more than
    # the exact solution's nonzeros
    assert X.nnz <= np.count_nonzero(np.abs(ref) > 0)


def test_msolve_sparse_rhs_backward_error_is_checked():
    # an unreachable backward-error target: the iterative block solve and
    # the direct runs report it, as with a dense right-hand side
    rng = np.random.default_rng(0)
    M = sp.csr_array(random_m_matrix(rng, 30, 0.1, 30))     # one strong block
    B = sp.random(30, 4, density=0.2, random_state=1, format="csr")
    with pytest.raises(ConvergenceError) as exc:
        _msolve.msolve(M, B, rtol=1e-300, direct_block=0, progress=False)
    assert exc.value.block_size == 30
    M2 = sp.csr_array(random_m_matrix(rng, 30, 0.1, 1))
    with pytest.raises(ConvergenceError, match="direct solve"):
        _msolve.msolve(M2, B, rtol=0.0, progress=False)


# ---------------------------------------------------------------------------
# groups of sparse rows: the same single-linkage rule
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("norm", ["inf", "2"])
def test_group_close_on_sparse_rows_brute_force(norm):
    rng = np.random.default_rng(5)
    for trial in range(10):
        base = sp.random(5, 30, density=0.1, random_state=trial).toarray()
        X = base[rng.integers(0, 5, 80)]
        # offsets within atol (also close to it: the candidate window must
        # hold them), far outside it, and tiny
        X = X + rng.choice([0.0, 0.0, 1e-12, 0.9e-9, -0.9e-9, 1e-6], (80, 1)) * (X > 0)
        X[rng.integers(0, 80, 5), rng.integers(0, 30, 5)] += 1e-11   # new tiny entries
        atol = 1e-9
        G = nx.Graph()
        G.add_nodes_from(range(80))
        D = X[:, None, :] - X[None, :, :]
        d = np.abs(D).max(axis=2) if norm == "inf" else np.sqrt((D * D).sum(axis=2))
        G.add_edges_from(zip(*np.nonzero(d <= atol)))
        ref = tuple(sorted(tuple(sorted(c)) for c in nx.connected_components(G)))
        assert group_close(sp.csr_array(X), atol, norm=norm) == ref
        assert group_close(X, atol, norm=norm) == ref


@pytest.mark.parametrize("norm", ["inf", "2"])
def test_group_close_on_crowded_dense_sparse_rows_brute_force(norm):
    # few columns, every row full, all rows crowded near one point (more
    # candidate pairs than rows: the second projection), offsets on a grid of
    # atol / 2 so that chains, and distances at atol exactly, occur
    rng = np.random.default_rng(9)
    atol = 1e-9
    for m in (2, 3, 5):
        X = np.array([0.3, 0.4, 0.3, 0.2, 0.1][:m]) + rng.integers(-3, 4, (200, m)) * (atol / 2)
        G = nx.Graph()
        G.add_nodes_from(range(200))
        D = X[:, None, :] - X[None, :, :]
        d = np.abs(D).max(axis=2) if norm == "inf" else np.sqrt((D * D).sum(axis=2))
        G.add_edges_from(zip(*np.nonzero(d <= atol)))
        ref = tuple(sorted(tuple(sorted(c)) for c in nx.connected_components(G)))
        assert group_close(sp.csr_array(X), atol, norm=norm) == ref


# ---------------------------------------------------------------------------
# the report on many reaches
# ---------------------------------------------------------------------------
def test_report_summarises_many_groups_and_writes_them_all(tmp_path):
    W, lab, follow = pairs_network(40, 30, seed=2)
    rep = analyze(ClusteredNetwork(W, lab, convention="in"), progress=False)
    text = str(rep)
    n_groups = len(brute_force_groups(40, follow))
    assert f"{n_groups} sets of 1 to" in text and "write_groups" in text
    assert len(text) < 4000                         # not every group printed
    path = tmp_path / "groups.tsv"
    assert rep.write_groups(path) == n_groups + 40 + 40 + 1
    lines = path.read_text().splitlines()
    groups = [tuple(int(x) for x in ln.split("\t")[2:]) for ln in lines
              if ln.startswith("group\t")]
    assert tuple(groups) == brute_force_groups(40, follow)
    assert sum(ln.startswith("reach\t") for ln in lines) == 40


@pytest.mark.parametrize("group_tol", [None, 1e-6, 0.6])
def test_groups_of_followers_near_a_root_single_linkage(group_tol):
    # followers hearing root 0 with weight 1 and root 1 with a tiny weight
    # end within group_tol of root 0's row e_0: single linkage puts them (and
    # the chain of them) in root 0's group.  Reference: U-bar by a dense
    # numpy solve of eq. (24b) and single linkage by networkx on every pair
    tiny = [1e-12, 2e-12, 3e-10, 5e-7, 0.25, 1.0]
    n_roots, N = 3, 3 + len(tiny) + 1
    W = np.zeros((2 * N, 2 * N))
    for c in range(N):
        W[2 * c, 2 * c + 1] = W[2 * c + 1, 2 * c] = 1.0
    for f, r in enumerate(tiny, start=n_roots):
        for k in (0, 1):
            W[2 * f + k, k] = 1.0
            W[2 * f + k, 2 + k] = r
    for k in (0, 1):                                # the last one hears roots 1 and 2
        W[2 * (N - 1) + k, 2 + k] = W[2 * (N - 1) + k, 4 + k] = 1.0
    net = ClusteredNetwork(sp.csr_array(W), np.repeat(np.arange(N), 2))
    Lq = ref_laplacian(ref_alpha(W, [[2 * c, 2 * c + 1] for c in range(N)]))
    R, F = np.arange(n_roots), np.arange(n_roots, N)
    Ub = np.zeros((N, n_roots))
    Ub[R, R] = 1.0
    Ub[F] = -np.linalg.solve(Lq[np.ix_(F, F)], Lq[np.ix_(F, R)] @ Ub[R])
    atol = (1e-9 if group_tol is None else group_tol) * np.abs(Ub).max()
    d = np.abs(Ub[:, None, :] - Ub[None, :, :]).max(axis=2)
    G = nx.Graph()
    G.add_nodes_from(range(N))
    G.add_edges_from(zip(*np.nonzero(d <= atol)))
    ref = tuple(sorted(tuple(sorted(c)) for c in nx.connected_components(G)))
    got = final_states.final_state_groups(net, group_tol=group_tol, progress=False)
    assert got == ref
    if group_tol is None:
        assert ref[0] == (0, 3, 4, 5)             # weights 1e-12 to 3e-10 join root 0


def test_report_set_lists_behave_as_lists():
    W, lab, follow = pairs_network(6, 9, seed=3)
    rep = analyze(ClusteredNetwork(W, lab, convention="in"), progress=False)
    ref = [list(g) for g in brute_force_groups(6, follow)]
    g = rep.final_state_groups
    assert len(g) == len(ref) and g == ref and ref == g and g != ref[:-1]
    assert g[0] == ref[0] and g[-1] == ref[-1] and g[1:3] == ref[1:3]
    assert list(g) == ref and g.tolist() == ref and repr(g) == repr(ref)
    assert g.sizes().tolist() == [len(x) for x in ref]
    with pytest.raises(IndexError):
        g[len(ref)]
    d = rep.to_dict()
    assert d["final_state_groups"] == ref and type(d["final_state_groups"]) is list
    assert d["reaches"]["roots"] == [[p] for p in range(6)]
    import json
    import pickle
    assert json.loads(rep.to_json())["final_state_groups"] == ref
    assert pickle.loads(pickle.dumps(rep)).final_state_groups == ref


def test_msolve_diagonal_and_given_components_match_numpy():
    # a diagonal M (every block 1 x 1, no edge between them) by one row
    # scaling; the caller's strong components give the same answer as the
    # search (reference: numpy's dense solve)
    rng = np.random.default_rng(11)
    n, k = 50, 6
    d = rng.uniform(0.5, 3.0, n)
    B = sp.random(n, k, density=0.2, random_state=3, format="csr")
    X = _msolve.msolve(sp.csr_array(sp.diags_array(d)), B, progress=False)
    np.testing.assert_allclose(X.toarray(), B.toarray() / d[:, None], rtol=1e-15)
    M = random_m_matrix(rng, 80, 0.05, 3)
    B = sp.random(80, k, density=0.1, random_state=4, format="csr")
    from gcons_control._components import strong_components
    comps = strong_components(sp.csr_array(M))
    X1 = _msolve.msolve(sp.csr_array(M), B, progress=False, components=comps)
    ref = np.linalg.solve(M, B.toarray())
    np.testing.assert_allclose(X1.toarray(), ref, atol=1e-12 * np.abs(ref).max())
    x = _msolve.msolve(sp.csr_array(M), B.toarray()[:, 0], progress=False,
                       components=comps)
    np.testing.assert_allclose(x, ref[:, 0], atol=1e-12 * np.abs(ref).max())


def test_unique_ints_is_numpy_unique():
    from gcons_control._components import unique_ints
    rng = np.random.default_rng(0)
    for x in (np.zeros(0, np.intp), np.array([3]), rng.integers(-5, 50, 300),
              np.arange(10)[::-1]):
        np.testing.assert_array_equal(unique_ints(x), np.unique(x))


def test_rows_alone_settled_first_equal_single_linkage_brute_force():
    # most rows far apart (settled by their projection alone), a few
    # planted within atol of another, some identical: the labels give
    # networkx's components of the pairs within atol (inf-norm)
    rng = np.random.default_rng(9)
    for trial in range(6):
        X = sp.random(120, 8, density=0.3, random_state=trial).toarray()
        near = rng.integers(0, 120, 10)
        X[near[:5]] = X[near[5:]] + rng.choice([0.0, 0.5e-9, 2e-9], (5, 1)) * (X[near[5:]] > 0)
        atol = 1e-9
        G = nx.Graph()
        G.add_nodes_from(range(120))
        d = np.abs(X[:, None, :] - X[None, :, :]).max(axis=2)
        G.add_edges_from(zip(*np.nonzero(d <= atol)))
        ref = tuple(sorted(tuple(sorted(c)) for c in nx.connected_components(G)))
        from gcons_control._grouping import close_labels, groups_from_labels
        lab = close_labels(sp.csr_array(X), atol)
        assert groups_from_labels(lab) == ref


@pytest.mark.parametrize("kind", ["few", "many", "sparse values", "negative", "float"])
def test_sets_from_labels_brute_force(kind):
    # each label's items, sorted, sets ordered by their smallest item:
    # against a dictionary, for labels 0..G-1 with many repeats, large
    # sparse label values, negative and non-integer labels
    from gcons_control._grouping import sets_from_labels
    rng = np.random.default_rng(3)
    for n in (0, 1, 2, 7, 60, 400):
        lab = {"few": lambda: rng.integers(0, 3, n),
               "many": lambda: rng.integers(0, max(n, 1), n),
               "sparse values": lambda: rng.integers(0, 10**9, n) * rng.integers(0, 2, n),
               "negative": lambda: rng.integers(-4, 4, n),
               "float": lambda: rng.choice([0.5, -1.0, 2.0, 7.25], n)}[kind]()
        by = {}
        for i, x in enumerate(lab.tolist()):
            by.setdefault(x, []).append(i)
        ref = sorted(by.values())
        flat, ptr = sets_from_labels(lab)
        assert [flat[a:b].tolist() for a, b in zip(ptr[:-1], ptr[1:])] == ref


@pytest.mark.parametrize("radius", [0.0, 1e-3, 0.05, 0.3, 2.0])
def test_sorted_window_pairs_brute_force(radius):
    # every pair i < j of sorted values with ps[j] <= ps[i] + radius, once
    from gcons_control._grouping import _sorted_window_pairs
    rng = np.random.default_rng(4)
    for n in (0, 1, 5, 80):
        ps = np.sort(np.round(rng.standard_normal(n), 1))
        got = _sorted_window_pairs(ps, radius)
        ref = {(i, j) for i in range(n) for j in range(i + 1, n) if ps[j] <= ps[i] + radius}
        assert len(got) == len(ref) and set(map(tuple, got.tolist())) == ref


@pytest.mark.parametrize("shape", ["one level", "one level, blocks", "levels", "no edge"])
def test_reach_levels_equal_networkx_descendants(shape):
    # R[i, p]: cluster i reachable from the p-th source component of the
    # quotient (numbered by their smallest cluster), against networkx's
    # descendants; every edge from a source (one level, with and without
    # strongly connected blocks of several clusters), edges between
    # followers too (several levels), no edge at all
    from gcons_control._components import first_node_of, strong_components
    from gcons_control.graph.topology import source_components
    rng = np.random.default_rng(6)
    for trial in range(8):
        N = 30
        src = rng.permutation(N)[:6]
        A = np.zeros((N, N))
        if shape != "no edge":
            for i in np.setdiff1d(np.arange(N), src):
                A[i, rng.choice(src, rng.integers(1, 3), replace=False)] = 1.0
        if shape == "one level, blocks":
            fol = np.setdiff1d(np.arange(N), src)
            for i, j in rng.choice(fol, (4, 2)):
                A[i, j] = A[j, i] = 1.0
            for i, j in rng.choice(src, (2, 2)):
                A[i, j] = A[j, i] = 1.0
        if shape == "levels":
            fol = np.setdiff1d(np.arange(N), src)
            for i, j in rng.choice(fol, (12, 2)):
                A[max(i, j), min(i, j)] = 1.0
        np.fill_diagonal(A, 0.0)
        A = sp.csr_array(A)
        n, comp = strong_components(A)
        sources = np.flatnonzero(source_components(A, comp, n))
        first = first_node_of(comp, sources)
        rank = np.argsort(first, kind="stable")
        sources, first = sources[rank], first[rank]
        G = nx.DiGraph()
        G.add_nodes_from(range(N))
        G.add_edges_from(zip(*np.nonzero(A.toarray().T)))       # A[l, k]: k -> l
        ref = np.zeros((N, first.size), dtype=bool)
        for p, v in enumerate(first.tolist()):
            ref[list(nx.descendants(G, v) | {v}), p] = True
        R = final_states._reach_levels(A, comp, first)
        np.testing.assert_array_equal(R.toarray(), ref)
        assert R.has_canonical_format


def test_crowded_rows_single_linkage_brute_force():
    # rows a few atol apart in every direction (all of them candidates of the
    # projection window, many more pairs than rows), a few within atol: the
    # labels give networkx's components of the pairs within atol (inf-norm)
    from gcons_control._grouping import close_labels, groups_from_labels
    rng = np.random.default_rng(10)
    atol = 1e-9
    for trial in range(4):
        base = rng.uniform(0.2, 0.6, 3)
        X = base + rng.integers(0, 4, (150, 3)) * 1.5e-9
        X[rng.integers(0, 150, 10)] += rng.choice([0.0, 0.4e-9], (10, 1))
        G = nx.Graph()
        G.add_nodes_from(range(150))
        d = np.abs(X[:, None, :] - X[None, :, :]).max(axis=2)
        G.add_edges_from(zip(*np.nonzero(d <= atol)))
        ref = tuple(sorted(tuple(sorted(c)) for c in nx.connected_components(G)))
        assert groups_from_labels(close_labels(sp.csr_array(X), atol)) == ref


@pytest.mark.parametrize("first", ["pickle", "len", "item", "sizes", "iter"])
def test_report_reach_sets_read_in_any_order(first):
    # the report's reach sets, whatever is read of them first (or pickled
    # before any is read): the reaches of a network of pairs by construction,
    # root p alone, each follower in the reaches of the two roots it hears
    import pickle
    W, lab, follow = pairs_network(5, 7, seed=8)
    rep = analyze(ClusteredNetwork(W, lab, convention="in"), progress=False)
    ref = [[p] + [5 + k for k, (a, b, _) in enumerate(follow) if p in (a, b)]
           for p in range(5)]
    s = rep.reaches["reaches"]
    if first == "pickle":
        s = pickle.loads(pickle.dumps(rep)).reaches["reaches"]
    elif first == "len":
        assert len(s) == 5
    elif first == "item":
        assert s[2] == ref[2] and s[-1] == ref[-1]
    elif first == "sizes":
        assert s.sizes().tolist() == [len(x) for x in ref]
    else:
        assert list(s) == ref
    assert s == ref and s.tolist() == ref
    assert rep.reaches["exclusive"] == [[p] for p in range(5)]
    assert rep.reaches["roots"] == [[p] for p in range(5)]
    assert rep.reaches["common"] == list(range(5, 12))


def test_report_item_lists_behave_as_lists():
    # cluster names, sizes and the common part, by name and by index:
    # against the lists written out from the construction
    import json
    import pickle
    W, lab, follow = pairs_network(4, 6, seed=2)
    names = [f"c{k}" for k in range(10)]
    for net, ref_names in ((ClusteredNetwork(W, lab, convention="in"), list(range(10))),
                           (ClusteredNetwork(W, lab, cluster_names=names, convention="in"),
                            names)):
        rep = analyze(net, progress=False)
        for got, ref in ((rep.cluster_names, ref_names), (rep.cluster_sizes, [2] * 10),
                         (rep.reaches["common"], ref_names[4:])):
            assert got == ref and ref == got and got != ref[:-1] and got != tuple(ref)
            assert len(got) == len(ref) and got[0] == ref[0] and got[1:3] == ref[1:3]
            assert list(got) == ref and got.tolist() == ref and repr(got) == repr(ref)
            assert ref[-1] in got and got.index(ref[-1]) == ref.index(ref[-1])
            with pytest.raises(IndexError):
                got[len(ref)]
            assert pickle.loads(pickle.dumps(got)) == ref
        d = rep.to_dict()
        assert d["cluster_names"] == ref_names and type(d["cluster_names"]) is list
        assert type(d["cluster_sizes"]) is list and type(d["reaches"]["common"]) is list
        assert json.loads(rep.to_json())["reaches"]["common"] == ref_names[4:]


def test_largest_sets_are_the_stable_sort_of_sizes():
    # the report's largest sets: the first k of a stable sort by decreasing
    # size (ties by position), for sizes with many ties and without
    from gcons_control.graph.analysis import _largest
    rng = np.random.default_rng(11)
    for n in (0, 1, 3, 5, 6, 40, 500):
        for hi in (1, 2, 4, 1000):
            sizes = rng.integers(1, hi + 1, n)
            for k in (1, 5):
                np.testing.assert_array_equal(_largest(sizes, k),
                                              np.argsort(-sizes, kind="stable")[:k])


@pytest.mark.parametrize("cut", [slice(None, 3), slice(2, None), slice(None, None, -2),
                                 slice(-3, -1), slice(5, 2)])
def test_report_item_list_slices_read_first(cut):
    # a slice read before anything else of the list: the list's own slice
    W, lab, _ = pairs_network(4, 6, seed=2)
    names = [f"c{k}" for k in range(10)]
    for kw, ref_names in (({}, list(range(10))), ({"cluster_names": names}, names)):
        net = ClusteredNetwork(W, lab, convention="in", **kw)
        for get, ref in ((lambda rep: rep.cluster_names, ref_names),
                         (lambda rep: rep.cluster_sizes, [2] * 10),
                         (lambda rep: rep.reaches["common"], ref_names[4:])):
            got = get(analyze(net, progress=False))[cut]
            assert got == ref[cut] and type(got) is list
            assert all(type(a) is type(b) for a, b in zip(got, ref[cut]))


def test_rows_of_equal_the_dense_rows():
    # the entries of sorted distinct rows (consecutive or not) of a CSR
    # matrix: against its dense rows, read left to right
    rng = np.random.default_rng(12)
    A = sp.csr_array(sp.random(30, 12, density=0.3, random_state=4))
    D = A.toarray()
    for which in (np.arange(30), np.arange(7, 19), np.array([3]), np.array([], dtype=np.intp),
                  np.sort(rng.choice(30, 11, replace=False))):
        col, val, cnt = final_states._rows_of(A, which)
        row, col2 = final_states._rows_of(A, which, rows=True)
        ref = [(i, j, D[r, j]) for i, r in enumerate(which.tolist()) for j in np.flatnonzero(D[r])]
        assert list(zip(row.tolist(), col.tolist(), val.tolist())) == ref
        np.testing.assert_array_equal(col2, col)
        assert cnt.tolist() == [np.count_nonzero(D[r]) for r in which.tolist()]


def test_group_close_on_non_canonical_sparse_rows():
    # the same rows stored with duplicates, unsorted columns and explicit
    # zeros: networkx's components of the pairs within atol of the dense rows
    rng = np.random.default_rng(13)
    base = np.round(rng.uniform(0, 1, (6, 5)) * (rng.uniform(0, 1, (6, 5)) < 0.5), 3)
    X = base[rng.integers(0, 6, 40)] + rng.choice([0.0, 0.5e-9, 3e-9], (40, 1))
    X[X < 0.01] = 0.0
    r, c = np.nonzero(X)
    v = X[r, c]
    half = v / 2
    rows = np.r_[r, r, r[:5]]
    cols = np.r_[c, c, c[:5]]
    vals = np.r_[half, v - half, np.zeros(5)]           # duplicates summing to v, zeros
    # stored as they come: rows in order, columns unsorted, repeated, zeros
    perm = np.lexsort((rng.permutation(rows.size), rows))
    Y = sp.csr_array((vals[perm], cols[perm],
                      np.r_[0, np.cumsum(np.bincount(rows, minlength=40))]), shape=X.shape)
    assert not Y.has_canonical_format and not Y.data.all()
    atol = 1e-9
    G = nx.Graph()
    G.add_nodes_from(range(40))
    d = np.abs(X[:, None, :] - X[None, :, :]).max(axis=2)
    G.add_edges_from(zip(*np.nonzero(d <= atol)))
    ref = tuple(sorted(tuple(sorted(comp)) for comp in nx.connected_components(G)))
    kept = [a.copy() for a in (Y.data, Y.indices, Y.indptr)]
    assert group_close(Y, atol) == ref
    assert all(np.array_equal(a, b) for a, b in zip(kept, (Y.data, Y.indices, Y.indptr)))
    assert group_close(sp.coo_array((vals, (rows, cols)), shape=X.shape), atol) == ref


def test_msolve_diagonal_non_canonical_rhs_left_untouched():
    # a right-hand side with repeated, unsorted entries: the solve of the
    # summed entries (numpy's division), the caller's arrays unchanged
    d = np.array([2.0, 4.0, 0.5])
    B = sp.csr_array((np.array([1.0, 3.0, 2.0, -1.0]), np.array([1, 0, 1, 0]),
                      np.array([0, 3, 3, 4])), shape=(3, 2))
    kept = [a.copy() for a in (B.data, B.indices, B.indptr)]
    X = _msolve.msolve(sp.csr_array(sp.diags_array(d)), B, progress=False)
    # row 0: columns 1 + 2 and 3 over 2; row 2: -1 over 0.5
    np.testing.assert_allclose(X.toarray(), [[1.5, 1.5], [0.0, 0.0], [-2.0, 0.0]])
    assert all(np.array_equal(a, b) for a, b in zip(kept, (B.data, B.indices, B.indptr)))
