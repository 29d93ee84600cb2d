"""Random networks whose clustering is an external equitable partition.

The generators build *lifts* of a quotient graph: every agent of cluster
``i`` receives total in-weight exactly ``alpha_ij`` from cluster ``j``, so
the clustering satisfies Assumption 1 and the quotient graph (Definition 2)
is the one requested; intra-cluster edges are random, optionally around a
spanning structure of every cluster (Theorem 2).  Everything is vectorised
over nodes and edges.  ``adjacency[l, k]`` is the weight of the edge ``k ->
l`` and ``alpha[i, j]`` that of the quotient edge ``j -> i``.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under
Nonnegative Directed Graphs".

N. O'Clery, Y. Yuan, G.-B. Stan and M. Barahona, "Observability and
coarse graining of consensus dynamics through the external equitable
partition", Phys. Rev. E 88, 042805 (2013).
"""

import numbers
import operator

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..exceptions import (
    DimensionError,
    ParameterError,
    ParameterTypeError,
    ClusteringError,
)
from .._components import source_components, strong_components
from .._validation import (
    check_bool,
    check_choice,
    check_int,
    check_range,
    check_real,
    check_seed,
    check_tol,
)

__all__ = ["random_equitable_network", "random_quotient"]

_INTER_SPLITS = ("random", "equal")
_SPANNING = ("tree", "cycle")


# argument checks
def _is_default(value, default):
    try:
        return bool(np.array_equal(np.asarray(value, dtype=object), np.asarray(default, dtype=object)))
    except Exception:  # pragma: no cover - unusual objects
        return False


def _as_sizes(cluster_sizes, n_clusters, default_n=None):
    """Validated ``cluster_sizes`` (``default_n``, a quotient's size, for a missing ``n_clusters``)."""
    if isinstance(cluster_sizes, numbers.Integral) and not isinstance(
            cluster_sizes, (bool, np.bool_)):
        size = operator.index(cluster_sizes)
        if size < 1:
            raise ClusteringError(f"cluster_sizes must be >= 1 (no empty cluster), got {size}")
        if n_clusters is None:
            n_clusters = default_n
        if n_clusters is None:
            raise ClusteringError(
                "n_clusters is None and cluster_sizes is a single int: pass n_clusters, "
                "a quotient, or one size per cluster")
        return np.full(n_clusters, size, dtype=np.int64)
    if isinstance(cluster_sizes, (str, bytes)) or not np.iterable(cluster_sizes):
        raise ParameterTypeError(f"cluster_sizes must be an int or a sequence of ints, "
                        f"got {cluster_sizes!r}")
    sizes = np.asarray(cluster_sizes)
    if sizes.ndim != 1:
        raise ClusteringError(f"cluster_sizes must be one-dimensional, got shape {sizes.shape}")
    if sizes.size == 0:
        raise ClusteringError("cluster_sizes is empty: at least one cluster is needed")
    if not np.issubdtype(sizes.dtype, np.integer) or sizes.dtype == np.bool_:
        raise ParameterTypeError(f"cluster_sizes must contain integers, got dtype {sizes.dtype}")
    if np.any(sizes < 1):
        bad = int(np.flatnonzero(sizes < 1)[0])
        raise ClusteringError(f"cluster_sizes[{bad}] = {int(sizes[bad])}: every cluster "
                              f"needs at least one agent")
    if n_clusters is not None and sizes.size != n_clusters:
        raise ClusteringError(f"cluster_sizes has {sizes.size} entries but n_clusters is "
                              f"{n_clusters}")
    return sizes.astype(np.int64)


def _quotient_edges_from_matrix(quotient, n_clusters):
    """``(N, i, j, alpha_ij)``: the edge list of a user quotient, sorted by (i, j)."""
    q = quotient
    if not sp.issparse(q):
        try:
            q = np.asarray(q)
        except Exception as exc:  # pragma: no cover - exotic inputs
            raise ParameterTypeError(f"quotient must be an array-like or scipy.sparse matrix "
                                     f"({exc})") from None
        if q.dtype == object or not (np.issubdtype(q.dtype, np.number) or q.dtype == np.bool_):
            raise ParameterTypeError(f"quotient must be numeric, got dtype {q.dtype}")
    if q.dtype.kind not in "biuf":
        raise ParameterTypeError(f"quotient must have real entries, got dtype {q.dtype}")
    shape = q.shape
    if len(shape) != 2 or shape[0] != shape[1]:
        raise DimensionError(f"quotient must be a square (N, N) matrix, got shape {shape}")
    if n_clusters is not None and shape[0] != n_clusters:
        raise DimensionError(f"quotient has shape {shape} but n_clusters is {n_clusters}")
    q = sp.coo_array(q)
    q.sum_duplicates()
    rows, cols, vals = q.row, q.col, q.data
    vals = np.asarray(vals, dtype=np.float64)
    if not np.all(np.isfinite(vals)):
        raise ParameterError("quotient contains NaN or infinite entries")
    if np.any(vals < 0):
        raise ParameterError(f"quotient must be nonnegative, found minimum {vals.min()}")
    keep = vals > 0
    rows, cols, vals = rows[keep], cols[keep], vals[keep]
    if np.any(rows == cols):
        i = int(rows[rows == cols][0])
        raise ParameterError(
            f"quotient[{i}, {i}] is nonzero: the quotient diagonal must be zero "
            f"(intra-cluster weights are set by intra_degree and weight_range)")
    order = np.lexsort((cols, rows))
    return (shape[0], rows[order].astype(np.int64), cols[order].astype(np.int64),
            vals[order])


# vectorised building blocks
def _exclusive_cumsum(counts):
    out = np.zeros(len(counts), dtype=np.int64)
    np.cumsum(counts[:-1], out=out[1:])
    return out


def _sample_distinct(rng, n, k, kmax):
    """Uniform random ``k[r]``-subsets of ``range(n[r])`` for every request (Floyd's algorithm, vectorised).

    Returns an ``(R, kmax)`` array; slots ``q >= k[r]`` hold -1.
    """
    n_req = len(n)
    out = np.full((n_req, kmax), -1, dtype=np.int64)
    for q in range(kmax):
        active = q < k
        top = n - k + q                       # Floyd's j, in [n - k, n - 1]
        high = np.where(active, top + 1, 1)
        t = rng.integers(0, high)
        if q:
            dup = (out[:, :q] == t[:, None]).any(axis=1)
            t = np.where(dup, top, t)
        out[:, q] = np.where(active, t, -1)
    return out


def _pick(rng, group, wanted, n_groups):
    """One uniformly random node of group ``wanted[r]`` for every r (``group[v] = -1`` excludes v)."""
    wanted = np.asarray(wanted, dtype=np.int64)
    valid = np.flatnonzero(group >= 0)
    g = group[valid]
    order = valid[np.argsort(g, kind="stable")]
    counts = np.bincount(g, minlength=n_groups)
    starts = _exclusive_cumsum(counts)
    return order[starts[wanted] + rng.integers(0, counts[wanted])]


def _strong_roots(n, rows, cols):
    """``(n_comp, comp, is_root)`` of the digraph with edges ``cols[e] -> rows[e]``."""
    W = sp.csr_array((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    n_comp, comp = strong_components(sp.csr_array(W.T))   # numbered as csgraph reads W^T
    return n_comp, comp, source_components(W, comp, n_comp)


def _random_quotient_edges(n, mean_degree, n_roots, alpha_range, weakly_connected, rng):
    """Edge list ``(rows, cols, alpha)`` of a random quotient: G(n, p), then minimally repaired."""
    empty = np.zeros(0, dtype=np.int64)
    if n == 1:
        return empty, empty, np.zeros(0)
    pop = n * (n - 1)
    m = int(rng.binomial(pop, min(1.0, mean_degree / (n - 1))))
    e = rng.choice(pop, size=m, replace=False) if m else empty
    rows = e // (n - 1)
    r = e % (n - 1)
    cols = r + (r >= rows)

    if n_roots is not None:
        n_comp, comp, is_root = _strong_roots(n, rows, cols)
        root_ids = np.flatnonzero(is_root)
        n_have = len(root_ids)
        if n_have > n_roots:
            # Give every surplus root one in-edge from a kept root: it stops
            # being a root and nothing else changes.
            keep = rng.choice(root_ids, size=n_roots, replace=False)
            drop = np.setdiff1d(root_ids, keep)
            targets = _pick(rng, comp, drop, n_comp)
            sources = _pick(rng, comp, keep[rng.integers(0, n_roots, size=len(drop))], n_comp)
            rows = np.concatenate([rows, targets])
            cols = np.concatenate([cols, sources])
        elif n_have < n_roots:
            # Cutting every in-edge of a set X of clusters leaves the untouched
            # old roots plus every member of X as the roots (each member of X
            # still reaches what it reached), so pick X with
            # |X| - #(old roots X meets) = n_roots - n_have.
            need = n_roots - n_have
            comp_size = np.bincount(comp, minlength=n_comp)
            node_root = is_root[comp]
            pool = ~node_root
            cut = [empty]
            n_free = int(pool.sum())
            if n_free < need:
                multi = rng.permutation(root_ids[comp_size[root_ids] > 1])
                gained = n_free + np.cumsum(comp_size[multi] - 1)
                broken = multi[: int(np.searchsorted(gained, need)) + 1]
                heads = _pick(rng, comp, broken, n_comp)
                pool |= np.isin(comp, broken)
                pool[heads] = False
                cut.append(heads)
            cut.append(rng.choice(np.flatnonzero(pool), size=need, replace=False))
            keep_edge = ~np.isin(rows, np.concatenate(cut))
            rows, cols = rows[keep_edge], cols[keep_edge]

    if weakly_connected:
        n_weak, weak = connected_components(
            sp.csr_array((np.ones(len(rows)), (cols, rows)), shape=(n, n)), connection="weak")
        if n_weak > 1 and n_roots is None:
            hub = int(rng.integers(n_weak))
            others = np.setdiff1d(np.arange(n_weak), [hub])
            a = _pick(rng, weak, others, n_weak)
            b = _pick(rng, weak, np.full(len(others), hub), n_weak)
            forward = rng.random(len(others)) < 0.5
            rows = np.concatenate([rows, np.where(forward, a, b)])
            cols = np.concatenate([cols, np.where(forward, b, a)])
        elif n_weak > 1:
            # Join the weak components with edges that only enter non-root
            # clusters, so the number of roots is kept.
            n_comp, comp, is_root = _strong_roots(n, rows, cols)
            nonroot = ~is_root[comp]
            rich = np.bincount(weak[nonroot], minlength=n_weak) > 0
            if not rich.any():
                # Every weak component is a lone root strong component; split
                # one with several clusters by cutting the in-edges of a member
                # (same roots, the rest of it becomes non-root).
                comp_size = np.bincount(comp, minlength=n_comp)
                big = np.flatnonzero(is_root & (comp_size > 1))
                head = _pick(rng, comp, [rng.choice(big)], n_comp)
                keep_edge = rows != head[0]
                rows, cols = rows[keep_edge], cols[keep_edge]
                n_comp, comp, is_root = _strong_roots(n, rows, cols)
                nonroot = ~is_root[comp]
                rich = np.bincount(weak[nonroot], minlength=n_weak) > 0
            hub = int(rng.choice(np.flatnonzero(rich)))
            others = np.setdiff1d(np.arange(n_weak), [hub])
            rich_o, pure_o = others[rich[others]], others[~rich[others]]
            weak_nonroot = np.where(nonroot, weak, -1)
            src = np.concatenate([_pick(rng, weak, np.full(len(rich_o), hub), n_weak),
                                  _pick(rng, weak, pure_o, n_weak)])
            dst = np.concatenate([_pick(rng, weak_nonroot, rich_o, n_weak),
                                  _pick(rng, weak_nonroot, np.full(len(pure_o), hub), n_weak)])
            rows = np.concatenate([rows, dst])
            cols = np.concatenate([cols, src])

    order = np.lexsort((cols, rows))
    rows, cols = rows[order].astype(np.int64), cols[order].astype(np.int64)
    alpha = rng.uniform(alpha_range[0], alpha_range[1], size=len(rows))
    return rows, cols, alpha


def _check_quotient_options(n, mean_degree, n_roots, weakly_connected, degree_name):
    # random_quotient has the switch; random_equitable_network (degree_name
    # quotient_degree) always builds a weakly connected quotient
    alt = ", or weakly_connected=False" if degree_name == "mean_degree" else ""
    mean_degree = check_real(mean_degree, degree_name, minimum=0.0)
    if n_roots is not None:
        n_roots = check_int(n_roots, "n_roots", minimum=1)
        if n_roots > n:
            raise ParameterError(f"n_roots must be <= the number of clusters ({n}), got {n_roots}")
        if weakly_connected and 2 <= n_roots == n:
            raise ParameterError(
                f"n_roots = {n_roots} equals the number of clusters: a weakly connected "
                f"quotient with more than one root needs at least one non-root cluster "
                f"(use n_roots < {n}{alt})")
    return mean_degree, n_roots


# public API
def random_quotient(n_clusters, *, mean_degree=1.5, n_roots=1, alpha_range=(0.5, 2.0),
                    weakly_connected=True, seed=None, sparse=False):
    """Random weighted quotient digraph with a prescribed number of roots.

    An Erdos-Renyi digraph repaired minimally to have exactly ``n_roots`` root
    strong components -- the zero eigenvalues of ``L_G`` (Lemma 1) -- and, if
    asked, to be weakly connected.

    Parameters
    ----------
    n_clusters : int
        Number ``N >= 1`` of quotient nodes (clusters).
    mean_degree : float, default 1.5
        Expected in-degree of the Erdos-Renyi stage, ``>= 0``.
    n_roots : int or None, default 1
        Root strong components, ``1 <= n_roots <= N``; None: unconstrained.
    alpha_range : (float, float), default (0.5, 2.0)
        Edge weights are uniform on ``(low, high)``, ``0 < low <= high``.
    weakly_connected : bool, default True
        Join the weak components (never into a root component).
    seed : None, int or numpy.random.Generator, optional
        Source of randomness.
    sparse : bool, default False
        Return a ``scipy.sparse.csr_array``.

    Returns
    -------
    alpha : ndarray or scipy.sparse.csr_array, shape (N, N)
        ``alpha[i, j]`` the weight of the quotient edge ``j -> i``; zero diagonal.

    Raises
    ------
    ClusteringError, ParameterError, ParameterTypeError
        Bad arguments, named in the message.

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import random_quotient
    >>> alpha = random_quotient(6, n_roots=2, seed=3)
    >>> L_G = np.diag(alpha.sum(axis=1)) - alpha
    >>> int(np.sum(np.abs(np.linalg.eigvals(L_G)) < 1e-9))
    2

    See Also
    --------
    random_equitable_network
    """
    n = check_int(n_clusters, "n_clusters", minimum=1, error=ClusteringError)
    weakly_connected = check_bool(weakly_connected, "weakly_connected")
    mean_degree, n_roots = _check_quotient_options(n, mean_degree, n_roots,
                                                   weakly_connected, "mean_degree")
    alpha_range = check_range(alpha_range, "alpha_range")
    sparse = check_bool(sparse, "sparse")
    rng = check_seed(seed)
    rows, cols, vals = _random_quotient_edges(n, mean_degree, n_roots, alpha_range,
                                              weakly_connected, rng)
    alpha = sp.csr_array((vals, (rows, cols)), shape=(n, n))
    return alpha if sparse else alpha.toarray()


def random_equitable_network(n_clusters, cluster_sizes, *, quotient=None,
                             quotient_degree=1.5, n_roots=1, alpha_range=(0.5, 2.0),
                             inter_degree=2, inter_split="random", intra_degree=2,
                             weight_range=(0.5, 1.5), ensure_cluster_spanning_trees=True,
                             spanning="tree", shuffle=False, seed=None,
                             return_arrays=False, eep_tol=None, allow_trivial=False):
    """Random weighted digraph whose clustering is an external equitable partition.

    For every quotient edge ``j -> i`` every agent of cluster ``i`` gets
    in-edges from ``min(inter_degree, |C_j|)`` random agents of cluster ``j``
    whose weights sum to ``alpha_ij``, so Assumption 1 holds and the quotient is
    ``alpha`` (to round-off); with ``ensure_cluster_spanning_trees`` the
    network is group consensusable (Theorem 2).  The cost is linear in the
    number of edges for small degrees.

    Parameters
    ----------
    n_clusters : int or None
        Number ``N`` of clusters; None: from ``quotient`` or ``cluster_sizes``.
    cluster_sizes : int or sequence of int
        Agents per cluster, each ``>= 1``.
    quotient : array_like or scipy.sparse matrix, shape (N, N), optional
        Quotient weights ``alpha_ij >= 0`` to lift (default :func:`random_quotient`).
    quotient_degree, n_roots, alpha_range : optional
        The random quotient's ``mean_degree``, ``n_roots`` and ``alpha_range``
        (not with ``quotient``).
    inter_degree : int, default 2
        In-neighbours of each agent in cluster ``j`` per quotient edge.
    inter_split : {"random", "equal"}, default "random"
        ``alpha_ij`` split over an agent's in-edges in random proportions or equally.
    intra_degree : int, default 2
        Random intra-cluster in-neighbours of each agent.
    weight_range : (float, float), default (0.5, 1.5)
        Intra-cluster weights (and the spread of ``"random"`` splits).
    ensure_cluster_spanning_trees : bool, default True
        Add a spanning structure inside every cluster.
    spanning : {"tree", "cycle"}, default "tree"
        A random recursive tree, or a random Hamiltonian cycle.
    shuffle : bool, default False
        Randomly permute the agents (cluster ``i`` stays quotient row ``i``).
    seed : None, int or numpy.random.Generator, optional
        Source of randomness.
    return_arrays : bool, default False
        Return ``(adjacency, labels)`` instead of a network.
    eep_tol : float, optional
        Passed to :class:`~gcons_control.graph.network.ClusteredNetwork`.
    allow_trivial : bool, default False
        Accept a single cluster or all-singleton clusters.

    Returns
    -------
    net : ClusteredNetwork
        Sparse network clustered by the generated labels.
    adjacency, labels : scipy.sparse.csr_array (L, L), ndarray of int (L,)
        Instead of ``net`` when ``return_arrays`` is True.

    Raises
    ------
    ClusteringError
        Bad cluster sizes, or a trivial clustering without ``allow_trivial``.
    DimensionError, ParameterError, ParameterTypeError
        Other bad arguments, named in the message, before any work.

    Examples
    --------
    >>> from gcons_control import random_equitable_network
    >>> net = random_equitable_network(3, [4, 5, 6], seed=1)
    >>> net.cluster_sizes.tolist(), net.is_equitable(), net.has_cluster_spanning_trees()
    ([4, 5, 6], True, True)

    See Also
    --------
    random_quotient, ClusteredNetwork
    """
    # ---- validation (before any work) ------------------------------------
    if n_clusters is not None:
        n_clusters = check_int(n_clusters, "n_clusters", minimum=1, error=ClusteringError)
    q_edges = None
    if quotient is not None:
        if not (_is_default(quotient_degree, 1.5) and _is_default(n_roots, 1)
                and _is_default(alpha_range, (0.5, 2.0))):
            raise ParameterError(
                "quotient_degree, n_roots and alpha_range describe the random quotient "
                "and cannot be combined with an explicit quotient=")
        n_q, qr, qc, qv = _quotient_edges_from_matrix(quotient, n_clusters)
        q_edges = (qr, qc, qv)
    sizes = _as_sizes(cluster_sizes, n_clusters, None if q_edges is None else n_q)
    n = len(sizes)
    if q_edges is not None and n != n_q:
        raise DimensionError(f"quotient has shape {(n_q, n_q)} but cluster_sizes has "
                             f"{n} entries")
    if q_edges is None:
        quotient_degree, n_roots = _check_quotient_options(
            n, quotient_degree, n_roots, True, "quotient_degree")
        alpha_range = check_range(alpha_range, "alpha_range")
    inter_degree = check_int(inter_degree, "inter_degree", minimum=1)
    intra_degree = check_int(intra_degree, "intra_degree", minimum=0)
    inter_split = check_choice(inter_split, "inter_split", _INTER_SPLITS)
    spanning = check_choice(spanning, "spanning", _SPANNING)
    low, high = check_range(weight_range, "weight_range")
    ensure = check_bool(ensure_cluster_spanning_trees, "ensure_cluster_spanning_trees")
    shuffle = check_bool(shuffle, "shuffle")
    return_arrays = check_bool(return_arrays, "return_arrays")
    allow_trivial = check_bool(allow_trivial, "allow_trivial")
    check_tol(eep_tol, "eep_tol", None)
    if not return_arrays and not allow_trivial and (n == 1 or np.all(sizes == 1)):
        raise ClusteringError(
            f"the requested clustering is trivial ({n} cluster(s) of sizes "
            f"{sizes.min()}..{sizes.max()}): the paper excludes one cluster and "
            f"all-singleton clusters; pass allow_trivial=True to accept it")
    rng = check_seed(seed)

    # ---- quotient -------------------------------------------------------
    if q_edges is None:
        q_edges = _random_quotient_edges(n, quotient_degree, n_roots, alpha_range,
                                         True, rng)
    qr, qc, qv = q_edges

    n_agents = int(sizes.sum())
    start = _exclusive_cumsum(sizes)
    labels = np.repeat(np.arange(n, dtype=np.intp), sizes)
    position = np.arange(n_agents, dtype=np.int64) - start[labels]   # index inside cluster
    size_of = sizes[labels]
    blocks_r, blocks_c, blocks_w = [], [], []

    # ---- intra-cluster spanning tree / cycle -----------------------------
    parent = np.full(n_agents, -1, dtype=np.int64)
    if ensure:
        perm = rng.permutation(n_agents)
        order = perm[np.argsort(labels[perm], kind="stable")]   # random order per cluster
        if spanning == "tree":
            has = position >= 1
            up = rng.integers(0, np.maximum(position[has], 1))
            parent[order[has]] = order[start[labels[has]] + up]
        else:
            has = size_of >= 2
            prev = (position - 1) % size_of
            parent[order[has]] = order[(start[labels] + prev)[has]]
        child = np.flatnonzero(parent >= 0)
        blocks_r.append(child)
        blocks_c.append(parent[child])

    # ---- intra-cluster random extras (distinct, no self-loop, not the parent)
    if intra_degree:
        has_parent = parent >= 0
        avail = size_of - 1 - has_parent
        k = np.minimum(intra_degree, avail)
        kmax = int(k.max()) if n_agents else 0
        if kmax:
            v = _sample_distinct(rng, avail, k, kmax)
            parent_pos = np.where(has_parent, parent - start[labels], size_of)
            lo_ex = np.minimum(position, parent_pos)[:, None]
            hi_ex = np.maximum(position, parent_pos)[:, None]
            v += v >= lo_ex
            v += v >= hi_ex
            ok = np.arange(kmax) < k[:, None]
            blocks_r.append(np.broadcast_to(np.arange(n_agents)[:, None], v.shape)[ok])
            blocks_c.append((start[labels][:, None] + v)[ok])
    n_intra = sum(len(b) for b in blocks_r)
    blocks_w.append(rng.uniform(low, high, size=n_intra))

    # ---- inter-cluster edges: the EEP lift ------------------------------
    if len(qr):
        count = sizes[qr]                      # one request per agent of cluster i
        edge = np.repeat(np.arange(len(qr)), count)
        target = np.arange(int(count.sum()), dtype=np.int64) \
            - np.repeat(_exclusive_cumsum(count), count) + start[qr][edge]
        pop = sizes[qc][edge]
        k = np.minimum(inter_degree, pop)
        kmax = int(k.max())
        v = _sample_distinct(rng, pop, k, kmax)
        ok = v >= 0
        alpha = qv[edge][:, None]
        if inter_split == "equal":
            w = np.broadcast_to(alpha / k[:, None], v.shape)
        else:
            u = np.where(ok, rng.uniform(low, high, size=v.shape), 0.0)
            w = alpha * (u / u.sum(axis=1, keepdims=True))
        blocks_r.append(np.broadcast_to(target[:, None], v.shape)[ok])
        blocks_c.append((start[qc][edge][:, None] + v)[ok])
        blocks_w.append(w[ok])

    rows = np.concatenate(blocks_r) if blocks_r else np.zeros(0, dtype=np.int64)
    cols = np.concatenate(blocks_c) if blocks_c else np.zeros(0, dtype=np.int64)
    weights = np.concatenate(blocks_w)
    if shuffle:
        relabel = rng.permutation(n_agents)
        rows, cols = relabel[rows], relabel[cols]
        shuffled = np.empty_like(labels)
        shuffled[relabel] = labels
        labels = shuffled
    index_dtype = np.int32 if n_agents < 2**31 - 1 else np.int64
    adjacency = sp.csr_array(
        (weights, (rows.astype(index_dtype), cols.astype(index_dtype))),
        shape=(n_agents, n_agents))
    adjacency.sum_duplicates()      # sorts indices; there are no duplicates

    if return_arrays:
        return adjacency, labels
    from .network import ClusteredNetwork

    clusters = labels
    if shuffle:
        # ClusteredNetwork numbers label-form clusters by first appearance;
        # the partition form keeps cluster i = label i = quotient row i.
        members = np.argsort(labels, kind="stable")
        clusters = np.split(members, np.cumsum(sizes)[:-1])
    return ClusteredNetwork(adjacency, clusters, eep_tol=eep_tol, allow_trivial=allow_trivial)
