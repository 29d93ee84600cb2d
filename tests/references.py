"""Independent references shared by the tests: reference implementations,
random network builders, hypothesis strategies and hand-made cases with
answers known by construction.

Everything here is written from the paper (Liu & Wong, "Group Consensus of
Linear Multi-agent Systems under Nonnegative Directed Graphs") with plain
numpy / scipy / networkx, *without* calling gcons_control, so that the tests
compare the package against an independent computation rather than against
itself. The exceptions are :func:`paper_adjacency`, a copy of the adjacency
of ``gcons_control.paper.example.paper_network()`` (the network the
protocol-layer tests use), :func:`riccati_oscillator` (the paper's agents
and their Riccati gain, from ``gcons_control.paper.example`` and
``control.care``) and :func:`random_consensusable_network` (a
``ClusteredNetwork`` around :func:`consensusable_lift`); they import
lazily, so importing this module imports neither.

Imported by the test modules as ``from tests.references import ...``; the
pytest fixtures built on it live in ``tests/conftest.py``.

Conventions (DEVELOPERS.md): ``W[l, k] = w_lk`` is the weight of the edge
k -> l; ``L = diag(W 1) - W``.
"""

from dataclasses import dataclass

import networkx as nx
import numpy as np
import scipy.sparse as sp
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

#: settings used by every property test of the graph layer
PROPERTY_SETTINGS = settings(max_examples=40, deadline=None,
                             suppress_health_check=[HealthCheck.too_slow,
                                                    HealthCheck.filter_too_much])


# ---------------------------------------------------------------------------
# reference implementations (plain numpy / networkx, straight from the paper)
# ---------------------------------------------------------------------------
def as_dense(A):
    return A.toarray() if sp.issparse(A) else np.asarray(A, dtype=float)


#: the documented target of the M-matrix solves (gcons_control._tolerances.SOLVE_RTOL)
SOLVE_RTOL = 1e-12


def ref_backward_error(M, x, b):
    """Normwise backward error ``||b - M x||_inf / (||M||_inf ||x||_inf + ||b||_inf)``
    of a solve, from the dense matrix."""
    M = as_dense(M)
    r = b - M @ x
    return np.abs(r).max() / (np.abs(M).sum(axis=1).max() * np.abs(x).max()
                              + np.abs(b).max())


def ref_laplacian(W):
    """The Laplacian defined under eq. (3): l_ll = sum_k w_lk, l_lk = -w_lk."""
    W = as_dense(W)
    return np.diag(W.sum(axis=1)) - W


def ref_digraph(W):
    """networkx.DiGraph with an edge k -> l for every w_lk > 0."""
    W = as_dense(W)
    n = W.shape[0]
    G = nx.DiGraph()
    G.add_nodes_from(range(n))
    ls, ks = np.nonzero(W)
    G.add_weighted_edges_from((int(k), int(l), float(W[l, k])) for l, k in zip(ls, ks))
    return G


def ref_forest_size(W):
    """Lemma 1(c) by brute force: number of source components of the
    condensation (networkx), i.e. the minimum number of directed trees that
    together span the digraph."""
    C = nx.condensation(ref_digraph(W))
    return sum(1 for v in C if C.in_degree(v) == 0)


def ref_unspanned(W, clusters):
    """Clusters that no single node reaches entirely (brute force, Sec. II-B)."""
    G = ref_digraph(W)
    reach = {v: nx.descendants(G, v) | {v} for v in G}
    return tuple(i for i, c in enumerate(clusters)
                 if not any(set(c) <= reach[v] for v in G))


def ref_alpha(W, clusters):
    """alpha_ij of Definition 2: (1/l_i) sum_{l in C_i} sum_{k in C_j} w_lk,
    with a zero diagonal (the quotient graph has no self-loops)."""
    W = as_dense(W)
    N = len(clusters)
    a = np.zeros((N, N))
    for i, ci in enumerate(clusters):
        for j, cj in enumerate(clusters):
            if i != j:
                a[i, j] = W[np.ix_(list(ci), list(cj))].sum() / len(ci)
    return a


def ref_quotient_laplacian(W, clusters):
    """L_G = [beta_ij] of eq. (7)."""
    a = ref_alpha(W, clusters)
    return np.diag(a.sum(axis=1)) - a


def ref_reduced_laplacian(W, clusters):
    """L-hat of eqs. (10)-(13), assembled block by block from the paper's
    formulas: L-hat_ij = L~_ij - 1 gamma_ij^T, gamma_ij the row of the
    representative (first listed node) of C_i on the non-representative
    columns of C_j, L~_ij the non-representative rows/columns."""
    L = ref_laplacian(W)
    blocks = []
    for ci in clusters:
        rep_i, rest_i = ci[0], list(ci[1:])
        row = []
        for cj in clusters:
            rest_j = list(cj[1:])
            gamma = L[rep_i, rest_j]                      # eq. (11)
            Lt = L[np.ix_(rest_i, rest_j)]                # eq. (12)
            row.append(Lt - np.outer(np.ones(len(rest_i)), gamma))   # eq. (13)
        blocks.append(row)
    m = sum(len(c) - 1 for c in clusters)
    if m == 0:
        return np.zeros((0, 0))
    return np.block(blocks)


def ref_is_equitable(W, clusters, rtol=1e-9):
    """Assumption 1 directly, per pair: the in-weights of the nodes of C_i from
    C_j (i != j) spread by at most ``rtol`` times the largest of them."""
    W = as_dense(W)
    for i, ci in enumerate(clusters):
        for j, cj in enumerate(clusters):
            if i == j:
                continue
            s = W[np.ix_(list(ci), list(cj))].sum(axis=1)
            if s.max() - s.min() > rtol * s.max():
                return False
    return True


def ref_reaches(alpha):
    """Reaches of the quotient graph (Section III-B) by brute force: the
    maximal reachable sets R(i), with their exclusive and common parts."""
    N = alpha.shape[0]
    Q = ref_digraph(alpha)
    R = {i: frozenset(nx.descendants(Q, i) | {i}) for i in range(N)}
    maximal = {r for r in R.values() if not any(r < s for s in R.values())}
    reaches = sorted(tuple(sorted(r)) for r in maximal)
    count = np.zeros(N, int)
    for r in reaches:
        count[list(r)] += 1
    exclusive = [tuple(c for c in r if count[c] == 1) for r in reaches]
    common = tuple(int(c) for c in np.flatnonzero(count >= 2))
    return reaches, exclusive, common


def spectra_match(a, b, atol):
    """Multiset comparison of two spectra: both sorted, then the optimal
    one-to-one matching (assignment on |a_i - b_j|) must pair every value
    within ``atol``. Returns the largest matched distance."""
    a = np.sort_complex(np.asarray(a, complex))
    b = np.sort_complex(np.asarray(b, complex))
    assert a.size == b.size, (a.size, b.size)
    if a.size == 0:
        return 0.0
    D = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(D)
    worst = float(D[r, c].max())
    assert worst <= atol, (worst, atol, a, b)
    return worst


def spectral_atol(M, rel=1e-5):
    """Tolerance for comparing computed eigenvalues of a possibly defective
    matrix (a Jordan block of size k moves by ~(eps ||M||)^(1/k))."""
    return rel * max(1.0, float(np.abs(as_dense(M)).sum(axis=1).max()))


# ---------------------------------------------------------------------------
# random equitable lifts
# ---------------------------------------------------------------------------
@dataclass
class Lift:
    """A random network satisfying Assumption 1 by construction."""

    W: np.ndarray              # dense (L, L), W[l, k] = w_lk (edge k -> l)
    clusters: list             # list of lists of node indices (any order)
    alpha: np.ndarray          # (N, N) quotient weights used to build it
    seed: int = 0

    @property
    def n(self):
        return self.W.shape[0]

    @property
    def labels(self):
        lab = np.empty(self.n, int)
        for i, c in enumerate(self.clusters):
            lab[c] = i
        return lab

    def sparse(self):
        return sp.csr_array(self.W)


def random_equitable_lift(rng, sizes, *, quotient_density=0.5, intra_density=0.5,
                          max_senders=None, permute=True, weight_range=(0.2, 2.0),
                          ring=False, n_roots=None, sparse_output=False):
    """A random EEP lift: every node of C_i receives exactly alpha_ij from C_j.

    Built as in the paper's Assumption 1: choose quotient weights alpha_ij
    (edge j -> i), then for every node l of C_i split alpha_ij over a random
    non-empty subset of C_j; intra-cluster edges are arbitrary. With
    ``permute`` the node indices are shuffled, so clusters are
    non-contiguous and listed in random order. With ``ring`` (or for
    clusters above 20 nodes) each cluster gets a directed ring plus
    ``2 * intra_density * size`` random chords instead of independent
    random edges.

    With ``n_roots`` the quotient is acyclic with exactly that many source
    clusters (clusters 0..n_roots-1 in construction order; every other
    cluster hears from at least one cluster built before it), so it has
    ``n_roots`` reaches, usually with a common part.

    Returns ``(rows, cols, vals, clusters, alpha, n)`` if ``sparse_output``
    else a :class:`Lift`.
    """
    sizes = list(sizes)
    N = len(sizes)
    n = int(sum(sizes))
    perm = rng.permutation(n) if permute else np.arange(n)
    off = np.r_[0, np.cumsum(sizes)]
    clusters = [perm[off[i]:off[i + 1]].tolist() for i in range(N)]
    lo, hi = weight_range
    alpha = np.where(rng.random((N, N)) < quotient_density,
                     rng.uniform(lo, hi, (N, N)), 0.0)
    np.fill_diagonal(alpha, 0.0)
    if n_roots is not None:
        alpha = np.tril(alpha, -1)
        alpha[:n_roots] = 0.0
        for i in range(n_roots, N):
            if not alpha[i].any():
                alpha[i, rng.integers(0, i)] = rng.uniform(lo, hi)
    rows, cols, vals = [], [], []
    for i in range(N):
        for j in np.flatnonzero(alpha[i]):
            cj = clusters[j]
            top = len(cj) if max_senders is None else min(max_senders, len(cj))
            for l in clusters[i]:
                r = int(rng.integers(1, top + 1))
                ks = rng.choice(cj, size=r, replace=False)
                u = rng.uniform(0.2, 1.0, r)
                rows += [l] * r
                cols += ks.tolist()
                vals += (alpha[i, j] * u / u.sum()).tolist()
    for c in clusters:
        s = len(c)
        if s < 2:
            continue
        if s * s <= 400 and not ring:
            mask = rng.random((s, s)) < intra_density
            np.fill_diagonal(mask, False)
            a, b = np.nonzero(mask)
        else:   # large clusters: a ring plus a few random edges
            a = np.r_[np.arange(s), rng.integers(0, s, int(intra_density * 2 * s))]
            b = np.r_[(np.arange(s) + 1) % s, rng.integers(0, s, int(intra_density * 2 * s))]
            keep = a != b
            a, b = a[keep], b[keep]
        ca = np.asarray(c)
        rows += ca[a].tolist()
        cols += ca[b].tolist()
        vals += rng.uniform(lo, hi, a.size).tolist()
    if sparse_output:
        return rows, cols, vals, clusters, alpha, n
    W = np.zeros((n, n))
    np.add.at(W, (np.asarray(rows, int), np.asarray(cols, int)), vals)
    return Lift(W, clusters, alpha)


def large_equitable_sparse(seed, n_clusters, size, *, extra_degree=1.0, n_roots=1,
                           ring=False):
    """A large sparse EEP lift (csr_array), built vectorised.

    The quotient is a random forest of ``n_roots`` trees (cluster r < n_roots
    are the roots; every other cluster has a parent of smaller index) plus
    about ``extra_degree`` random extra in-edges per cluster from clusters
    of smaller index (so the quotient stays acyclic with exactly ``n_roots``
    source clusters); every node of C_i hears alpha_ij from one or two nodes
    of C_j; every cluster is a directed ring plus random chords (strongly
    connected), so G has cluster spanning trees. Nodes are shuffled.
    With ``ring`` (and ``n_roots=1``) the quotient also gets the edges
    c -> c + 1 (mod N), so it is strongly connected: L-hat is then one
    strong-component block. Returns (csr_array W, clusters).
    """
    rng = np.random.default_rng(seed)
    N, s = n_clusters, size
    n = N * s
    perm = rng.permutation(n)
    members = perm.reshape(N, s)                       # members[c] = nodes of C_c
    child = np.arange(n_roots, N)
    parent = (rng.random(child.size) * child).astype(int)       # in 0..child-1
    n_extra = int(extra_degree * N)
    ei = rng.integers(1, N, n_extra)
    ej = (rng.random(n_extra) * ei).astype(int)
    keep = ei >= n_roots
    qi = np.r_[child, ei[keep]]
    qj = np.r_[parent, ej[keep]]
    if ring:
        qi = np.r_[qi, (np.arange(N) + 1) % N]
        qj = np.r_[qj, np.arange(N)]
    pairs = np.unique(np.c_[qi, qj], axis=0)
    qi, qj = pairs[:, 0], pairs[:, 1]
    alpha = rng.uniform(0.2, 2.0, qi.size)
    # every node l of C_i hears alpha from one or two nodes of C_j
    E = qi.size
    recv = members[qi].ravel()                          # (E * s,)
    a_e = np.repeat(alpha, s)
    j_e = np.repeat(qj, s)
    k1 = rng.integers(0, s, E * s)
    two = (rng.random(E * s) < 0.5) & (s > 1)
    k2 = (k1 + rng.integers(1, max(s, 2), E * s)) % s
    u = np.where(two, rng.uniform(0.2, 0.8, E * s), 1.0)
    rows = [recv, recv[two]]
    cols = [members[j_e, k1], members[j_e[two], k2[two]]]
    vals = [a_e * u, a_e[two] * (1 - u[two])]
    # intra: ring + chords
    c = np.repeat(np.arange(N), s)
    a = np.tile(np.arange(s), N)
    if s > 1:
        rows.append(members[c, (a + 1) % s])
        cols.append(members[c, a])
        vals.append(rng.uniform(0.5, 2.0, n))
        m = n // 2
        cc = rng.integers(0, N, m)
        x, y = rng.integers(0, s, m), rng.integers(0, s, m)
        ok = x != y
        rows.append(members[cc[ok], x[ok]])
        cols.append(members[cc[ok], y[ok]])
        vals.append(rng.uniform(0.5, 2.0, int(ok.sum())))
    W = sp.csr_array((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                     shape=(n, n))
    W.sum_duplicates()
    return W, members.tolist()


def split_root_sparse(seed, n_clusters, size):
    """A large network without cluster spanning trees: the root cluster C0 of
    a consensusable :func:`large_equitable_sparse` lift loses its internal
    edges (its nodes become separate sources), so L-hat has size - 1 zero
    eigenvalues. Returns (csr_array W, clusters)."""
    W, clusters = large_equitable_sparse(seed, n_clusters, size)
    W = W.tolil()
    c0 = clusters[0]
    for a in c0:
        for b in c0:
            W[a, b] = 0
    W = sp.csr_array(W)
    W.eliminate_zeros()
    return W, clusters


@st.composite
def multi_root_lifts(draw, max_clusters=6, max_size=3):
    """Lifts whose quotient has 2-3 reaches (usually with a common part F)
    and whose clusters are rings (so G has cluster spanning trees)."""
    N = draw(st.integers(3, max_clusters))
    r = draw(st.integers(2, min(3, N - 1)))
    sizes = draw(st.lists(st.integers(1, max_size), min_size=N, max_size=N)
                 .filter(lambda s: max(s) >= 2))
    seed = draw(st.integers(0, 2**32 - 1))
    qd = draw(st.sampled_from([0.3, 0.6, 1.0]))
    lift = random_equitable_lift(np.random.default_rng(seed), sizes, quotient_density=qd,
                                 intra_density=0.3, ring=True, n_roots=r,
                                 max_senders=draw(st.sampled_from([None, 1])))
    lift.seed = seed
    return lift


@st.composite
def equitable_lifts(draw, max_clusters=5, max_size=4, spanning=None):
    """Hypothesis strategy for random equitable lifts (Assumption 1 holds).

    ``spanning=True`` / ``False`` restricts to lifts with / without cluster
    spanning trees (checked by the brute-force :func:`ref_unspanned`);
    ``None`` gives both.
    """
    N = draw(st.integers(2, max_clusters))
    sizes = draw(st.lists(st.integers(1, max_size), min_size=N, max_size=N)
                 .filter(lambda s: max(s) >= 2))
    if spanning is True:
        qd = draw(st.sampled_from([0.5, 0.8, 1.0]))
        idn = draw(st.sampled_from([0.5, 0.8, 1.0]))
    elif spanning is False:
        qd = draw(st.sampled_from([0.0, 0.3, 0.6]))
        idn = draw(st.sampled_from([0.0, 0.1, 0.3]))
    else:
        qd = draw(st.sampled_from([0.0, 0.3, 0.6, 1.0]))
        idn = draw(st.sampled_from([0.0, 0.3, 0.7, 1.0]))
    seed = draw(st.integers(0, 2**32 - 1))
    ms = draw(st.sampled_from([None, 1, 2]))
    lift = random_equitable_lift(np.random.default_rng(seed), sizes,
                                 quotient_density=qd, intra_density=idn,
                                 max_senders=ms)
    lift.seed = seed
    if spanning is not None:
        has = not ref_unspanned(lift.W, lift.clusters)
        draw(st.just(has).filter(lambda h: h == spanning))
    return lift


def spread_weights(lift, rng, decades=8.0):
    """The lift with weights spread over ``2 * decades`` decades: the edges
    inside cluster c are multiplied by one factor ``10^U(-decades, decades)``,
    the edges from C_j into C_i by another, per pair (so Assumption 1 holds
    exactly as before: every node of C_i hears ``alpha_ij`` times the same
    factor from C_j)."""
    lab = lift.labels
    N = len(lift.clusters)
    F = 10.0 ** rng.uniform(-decades, decades, (N, N))      # F[i, j]: from C_j into C_i
    W = lift.W * F[lab[:, None], lab[None, :]]
    return Lift(W, lift.clusters, lift.alpha * F * (1 - np.eye(N)), lift.seed)


@st.composite
def spread_lifts(draw, max_clusters=5, max_size=4):
    """Random equitable lifts with weights spread over 16 decades inside one
    network (:func:`spread_weights`) and an acyclic quotient with 1-3 roots
    (so the heavy and the light parts meet in one strong component only
    through cluster-level blocks). Clusters are rings plus chords
    (``ring``, cluster spanning trees) or random (often none)."""
    N = draw(st.integers(2, max_clusters))
    sizes = draw(st.lists(st.integers(1, max_size), min_size=N, max_size=N)
                 .filter(lambda s: max(s) >= 2))
    roots = draw(st.integers(1, min(3, N - 1)))
    ring = draw(st.booleans())
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    lift = random_equitable_lift(rng, sizes, quotient_density=draw(st.sampled_from([0.3, 0.7])),
                                 intra_density=draw(st.sampled_from([0.0, 0.3, 0.8])),
                                 ring=ring, n_roots=roots,
                                 max_senders=draw(st.sampled_from([None, 1])))
    lift.seed = seed
    return spread_weights(lift, rng)


def random_digraph(rng, n, p, lo=0.2, hi=2.0):
    """Erdos-Renyi weighted digraph as a dense in-adjacency (no loops)."""
    W = np.where(rng.random((n, n)) < p, rng.uniform(lo, hi, (n, n)), 0.0)
    np.fill_diagonal(W, 0.0)
    return W


# ---------------------------------------------------------------------------
# hand-made reference graphs with answers known by construction
# ---------------------------------------------------------------------------
@dataclass
class RefCase:
    name: str
    W: np.ndarray
    clusters: list
    forest: int                 # min # trees spanning G (Lemma 1(c))
    quotient_forest: int        # same for the quotient graph
    cluster_spanning: bool      # Sec. II-B
    unspanned: tuple
    reaches: tuple              # sorted reaches (cluster indices)
    exclusive: tuple            # exclusive part of each reach, same order
    common: tuple
    consensusable: bool
    no_single_root: tuple = ()  # reaches (sorted order) whose V_p has != 1 root of G
    spectrum: tuple = None      # exact sigma(L) when known by hand
    min_re_hat: float = None
    lambda_under: float = None
    final_groups: tuple = None
    Pi: np.ndarray = None


def _strongly_connected_case():
    # C0 = {0, 1}, C1 = {2, 3}; 0 <-> 1 and 2 <-> 3 weight 1; 0 -> 2, 1 -> 3
    # weight 0.5; 2 -> 0, 3 -> 1 weight 0.25. Strongly connected.
    W = np.zeros((4, 4))
    W[0, 1] = W[1, 0] = W[2, 3] = W[3, 2] = 1.0
    W[2, 0] = W[3, 1] = 0.5
    W[0, 2] = W[1, 3] = 0.25
    # L_G = [[.25, -.25], [-.5, .5]] -> {0, .75};
    # L-hat = [[2.25, -.25], [-.5, 2.5]] -> {2, 2.75}  (computed by hand)
    # nu = (1/3, 1/3, 1/6, 1/6) from nu^T L = 0 by symmetry.
    Pi = np.tile([1 / 3, 1 / 3, 1 / 6, 1 / 6], (4, 1))
    return RefCase("strongly_connected", W, [[0, 1], [2, 3]], 1, 1, True, (),
                   ((0, 1),), ((0, 1),), (), True, (),
                   spectrum=(0.0, 0.75, 2.0, 2.75), min_re_hat=2.0,
                   lambda_under=0.75, final_groups=((0, 1),), Pi=Pi)


def _chain_case():
    # C0 -> C1 -> C2, node-wise, weight 0.5; clusters internally 2-cycles
    W = np.zeros((6, 6))
    for a in (0, 2, 4):
        W[a, a + 1] = W[a + 1, a] = 1.0
    W[2, 0] = W[3, 1] = W[4, 2] = W[5, 3] = 0.5
    # L is block lower triangular: spectrum {0, 2} u {.5, 2.5} u {.5, 2.5}
    Pi = np.tile([0.5, 0.5, 0, 0, 0, 0], (6, 1))
    return RefCase("chain", W, [[0, 1], [2, 3], [4, 5]], 1, 1, True, (),
                   ((0, 1, 2),), ((0, 1, 2),), (), True, (),
                   spectrum=(0.0, 2.0, 0.5, 2.5, 0.5, 2.5), min_re_hat=2.0,
                   lambda_under=0.5, final_groups=((0, 1, 2),), Pi=Pi)


def _two_roots_case():
    # C0 = {0,1}, C1 = {2,3} are roots (2-cycles); C2 = {4,5} (2-cycle)
    # hears 0.3 from C0 (0 -> 4, 1 -> 5) and 0.1 from C1 (2 -> 4, 3 -> 5).
    W = np.zeros((6, 6))
    W[0, 1] = W[1, 0] = W[2, 3] = W[3, 2] = W[4, 5] = W[5, 4] = 1.0
    W[4, 0] = W[5, 1] = 0.3
    W[4, 2] = W[5, 3] = 0.1
    # L_F = [[1.4, -1], [-1, 1.4]], -L_FR x_R = (.3 c0 + .1 c1) 1, so
    # x_F -> (.3 c0 + .1 c1) / .4 = .75 c0 + .25 c1 (c_i = mean of C_i):
    # rows 4, 5 of Pi are (.375, .375, .125, .125, 0, 0)
    Pi = np.array([[.5, .5, 0, 0, 0, 0], [.5, .5, 0, 0, 0, 0],
                   [0, 0, .5, .5, 0, 0], [0, 0, .5, .5, 0, 0],
                   [.375, .375, .125, .125, 0, 0], [.375, .375, .125, .125, 0, 0]])
    # spectrum: {0, 2}, {0, 2}, and the F block -> {0.4, 2.4}
    return RefCase("two_roots_common", W, [[0, 1], [2, 3], [4, 5]], 2, 2, True, (),
                   ((0, 2), (1, 2)), ((0,), (1,)), (2,), True, (),
                   spectrum=(0.0, 0.0, 0.4, 2.0, 2.0, 2.4), min_re_hat=2.0,
                   lambda_under=0.4, final_groups=((0,), (1,), (2,)), Pi=Pi)


def _split_root_cluster_case():
    # C0 = {0, 1} has no internal edge (two source nodes); it feeds
    # C1 = {2, 3} (a 2-cycle) node-wise with weight 0.5. The quotient
    # C0 -> C1 is a tree, C1 is spanned (from node 0), C0 is not.
    W = np.zeros((4, 4))
    W[2, 3] = W[3, 2] = 1.0
    W[2, 0] = W[3, 1] = 0.5
    return RefCase("split_inside_cluster", W, [[0, 1], [2, 3]], 2, 1, False, (0,),
                   ((0, 1),), ((0, 1),), (), False, (0,),
                   spectrum=(0.0, 0.0, 0.5, 2.5), min_re_hat=0.0, lambda_under=0.5)


def _split_strong_quotient_case():
    # Quotient strongly connected (C0 <-> C1), but G is two disjoint 2-cycles
    # 0 <-> 2 and 1 <-> 3: no cluster can be spanned.
    W = np.zeros((4, 4))
    W[0, 2] = W[2, 0] = W[1, 3] = W[3, 1] = 1.0
    return RefCase("split_strong_quotient", W, [[0, 1], [2, 3]], 2, 1, False, (0, 1),
                   ((0, 1),), ((0, 1),), (), False, (0,),
                   spectrum=(0.0, 0.0, 2.0, 2.0), min_re_hat=0.0, lambda_under=2.0)


REF_CASES = [_strongly_connected_case(), _chain_case(), _two_roots_case(),
             _split_root_cluster_case(), _split_strong_quotient_case()]



def non_equitable_W():
    """A 5-node network violating Assumption 1 for clusters [[0, 1], [2, 3, 4]].

    Node 0 hears 0.2 from C1, node 1 hears 0; nodes 2, 3, 4 hear 0.5, 0.5,
    0.9 from C0 (node 3 from both nodes of C0). Both ordered pairs (0, 1) and
    (1, 0) violate it.
    """
    W = np.zeros((5, 5))
    W[0, 1] = W[1, 0] = 1.0
    W[2, 3] = W[3, 4] = W[4, 2] = 1.0
    W[0, 2] = 0.2
    W[2, 0] = 0.5
    W[3, 1] = 0.25
    W[3, 0] = 0.25
    W[4, 1] = 0.9
    return W


def permuted_case(case, perm):
    """Relabel the nodes of a RefCase: new node perm[v] is old node v."""
    n = case.W.shape[0]
    P = np.zeros((n, n))
    P[perm, np.arange(n)] = 1.0
    W = P @ case.W @ P.T
    clusters = [[int(perm[v]) for v in c] for c in case.clusters]
    return W, clusters


# ---------------------------------------------------------------------------
# networks shared by the protocol-layer tests
# ---------------------------------------------------------------------------
#: The clusters of the paper's example (Section IV-B), 0-based node indices.
PAPER_CLUSTERS = [(0, 1), (2, 3), (4, 5), (6, 7), (8, 9)]


def paper_adjacency():
    """A fresh, writable dense copy of the adjacency of
    ``gcons_control.paper.example.paper_network()`` (Section IV-B), clusters
    :data:`PAPER_CLUSTERS`; for tests that perturb or compare it."""
    from gcons_control.paper.example import paper_network

    return np.array(paper_network().adjacency, dtype=float)


def riccati_oscillator():
    """The agents of eq. (33) and the Riccati gain of eq. (16) with Q = I:
    ``(A, B, K)``, ``A, B = gcons_control.paper.example.harmonic_oscillator()``,
    ``K = control.care(A, B, I)[2]`` (``[[0.41421356, 1.35219345]]``)."""
    import control

    from gcons_control.paper.example import harmonic_oscillator

    A, B = harmonic_oscillator()
    return A, B, control.care(A, B, np.eye(2))[2]


def consensusable_lift(rng, sizes, *, p_inter=0.6, p_intra=0.4, shuffle=False):
    """A random equitable network with cluster spanning trees.

    Lifts a random quotient: each node of cluster i receives exactly
    alpha_ij from cluster j (probability ``p_inter`` per pair), spread
    randomly over cluster j's nodes; random intra-cluster edges
    (probability ``p_intra``) plus a chain per cluster, which gives cluster
    spanning trees, hence group consensusability. Clusters are contiguous
    unless ``shuffle``, which permutes the node positions afterwards.
    Returns ``(W, clusters)``, clusters as tuples.
    """
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    clusters = [tuple(range(offsets[i], offsets[i + 1]))
                for i in range(len(sizes))]
    L = int(offsets[-1])
    W = np.zeros((L, L))
    for i, ci in enumerate(clusters):
        for j, cj in enumerate(clusters):
            if i == j or rng.random() > p_inter:
                continue
            alpha = rng.uniform(0.2, 1.5)
            for l in ci:
                w = rng.random(len(cj)) * (rng.random(len(cj)) < 0.7)
                if w.sum() == 0:
                    w[rng.integers(len(cj))] = 1.0
                W[l, list(cj)] = alpha * w / w.sum()
        for l in ci:
            for k in ci:
                if k != l and rng.random() < p_intra:
                    W[l, k] = rng.uniform(0.2, 1.5)
        for a, b in zip(ci[:-1], ci[1:]):
            W[b, a] = max(W[b, a], rng.uniform(0.5, 1.5))
    if shuffle:   # node positions permuted, so clusters are not contiguous
        perm = rng.permutation(L)
        inv = np.argsort(perm)
        W = W[np.ix_(perm, perm)]
        clusters = [tuple(int(inv[l]) for l in c) for c in clusters]
    return W, clusters


def quotient_lift(alpha, sizes, *, intra=1.0, cycle=False, rng=None):
    """The lift of given quotient weights: every node of cluster i receives
    alpha_ij from cluster j, split equally over the nodes of j, or with
    ``rng`` over random weights ``rng.uniform(0.5, 1.5)`` of them; inside
    each cluster a path of weight ``intra`` (closed to a cycle with
    ``cycle`` for clusters of more than 2 nodes). Contiguous clusters.
    Returns ``(W, clusters)``, clusters as lists.
    """
    alpha = np.asarray(alpha, float)
    N = len(sizes)
    starts = np.cumsum([0] + list(sizes))
    W = np.zeros((starts[-1], starts[-1]))
    for i in range(N):
        for l in range(starts[i], starts[i + 1]):
            for j in range(N):
                if i != j and alpha[i, j] > 0:
                    w = (np.ones(sizes[j]) if rng is None
                         else rng.uniform(0.5, 1.5, sizes[j]))
                    W[l, starts[j]:starts[j + 1]] = alpha[i, j] * w / w.sum()
        for l in range(starts[i] + 1, starts[i + 1]):
            W[l, l - 1] = intra                  # path l - 1 -> l
        if cycle and sizes[i] > 2:
            W[starts[i], starts[i + 1] - 1] = intra
    return W, [list(range(starts[i], starts[i + 1])) for i in range(N)]


def random_consensusable_network(seed, sizes=(3, 2, 4, 1, 2)):
    """``(ClusteredNetwork, rng)``: :func:`consensusable_lift` with shuffled
    node positions (the package imported lazily)."""
    from gcons_control.graph.network import ClusteredNetwork

    rng = np.random.default_rng(seed)
    W, clusters = consensusable_lift(rng, list(sizes), shuffle=True)
    return ClusteredNetwork(W, clusters), rng


def assert_same_spectrum(a, b, rtol=1e-6):
    """Multisets of complex numbers agree within ``rtol`` times their scale
    (optimal one-to-one matching)."""
    a = np.asarray(a, complex).ravel()
    b = np.asarray(b, complex).ravel()
    assert a.size == b.size
    cost = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(cost)
    scale = max(1.0, np.abs(a).max(), np.abs(b).max())
    assert cost[r, c].max() <= rtol * scale, cost[r, c].max()


def union_modes(A, BK, delta, eigs):
    """sigma(A - delta lambda BK) over the lambdas, concatenated."""
    return np.concatenate([np.linalg.eigvals(A - delta * lam * BK) for lam in eigs])


# ---------------------------------------------------------------------------
# the closed loop's inputs and outputs, forced and discrete-time trajectories
# (plain numpy / scipy)
# ---------------------------------------------------------------------------

def ref_indicator(labels, n_clusters):
    """The L x N cluster indicator H (H[l, i] = 1 iff node l is in C_i)."""
    labels = np.asarray(labels)
    H = np.zeros((labels.size, n_clusters))
    H[np.arange(labels.size), labels] = 1.0
    return H


def ref_clusters_of(clusters, L):
    """Cluster index of every node of a partition (list of node lists)."""
    lab = np.empty(L, dtype=int)
    for i, c in enumerate(clusters):
        lab[list(c)] = i
    return lab


def ref_closed_loop_matrix(W, A, B, K, delta):
    """I_L (x) A - delta L (x) BK, eq. (4), with L from W (numpy)."""
    L = ref_laplacian(W)
    return np.kron(np.eye(L.shape[0]), A) - delta * np.kron(L, np.asarray(B) @ np.asarray(K))


def ref_foh_response(M, Bcl, x0, t, U):
    """x' = M x + Bcl u with u linear between the time points (first-order
    hold), exactly, interval by interval from the block exponential
    expm([[M h, Bcl h, 0], [0, 0, I], [0, 0, 0]]) (scipy); any grid."""
    N, m = Bcl.shape
    X = np.empty((N, len(t)))
    X[:, 0] = np.ravel(x0)
    for i in range(1, len(t)):
        h = t[i] - t[i - 1]
        Z = np.zeros((N + 2 * m, N + 2 * m))
        Z[:N, :N] = M * h
        Z[:N, N:N + m] = Bcl * h
        Z[N:N + m, N + m:] = np.eye(m)
        E = scipy_expm(Z)
        P1 = E[:N, N + m:]
        P0 = E[:N, N:N + m] - P1
        X[:, i] = E[:N, :N] @ X[:, i - 1] + P0 @ U[:, i - 1] + P1 @ U[:, i]
    return X


def ref_discrete_response(M, Bcl, x0, steps, U=None):
    """x(k+1) = M x(k) + Bcl u(k) step by step (u linear in k between the
    listed steps, as scipy.signal.dlsim interpolates), states at ``steps``."""
    steps = np.asarray(steps, dtype=int)
    x = np.ravel(x0).astype(float)
    X = np.empty((x.size, steps.size))
    X[:, 0] = x
    for i in range(1, steps.size):
        k0, k1 = steps[i - 1], steps[i]
        for k in range(k0, k1):
            x = M @ x
            if U is not None:
                u = U[:, i - 1] + (k - k0) / (k1 - k0) * (U[:, i] - U[:, i - 1])
                x = x + Bcl @ u
        X[:, i] = x
    return X


def scipy_expm(M):
    import scipy.linalg

    return scipy.linalg.expm(M)
