"""Topology at scale: analyze(net) vs scipy strong components vs networkx.

Network: ``random_equitable_network`` with 1000-agent clusters, about 5
edges per agent (quotient_degree=0.6, inter_degree=2, intra_degree=2).

Cases (each the median of 3 interleaved runs):

* scipy: ``csgraph.connected_components(W, connection="strong")`` plus
  source-component detection (components with no edge from another
  component) on a prebuilt CSR matrix; the CSR build from edge arrays is
  reported separately.
* analyze: ``analyze(net)`` on a freshly constructed ``ClusteredNetwork``
  (its caches empty; the constructor, which validates the adjacency, is
  timed separately): Assumption 1, Lemma 1 forest sizes, cluster spanning
  trees, Theorems 1-2, reaches, final-state groups, weak connectivity (no
  eigenvalues above 1500 agents).
* networkx: ``nx.DiGraph`` built from the edge list, ``nx.condensation`` and
  its in-degree-zero nodes.  Default mode measures networkx at 1e5 agents
  (and analyze at 1e5 too, for a same-size ratio); ``--full`` measures it
  once at 1e6 (about 30 s or more).

Peak memory: true peak RSS (``ru_maxrss``) of a fresh process that generates
the 1e6-agent network, constructs it and runs ``analyze`` once.

Many small clusters: 1e6 agents in 1e5 clusters of 10 (``--quick``:
1e5 in 1e4), lifted from a quotient of one of three shapes, each with 3 root
clusters so that the common part F of Theorem 3 is every other cluster:

* random: every non-root cluster hears 4 uniformly random clusters (one giant
  strongly connected block of L_G restricted to F: the Krylov path);
* chain: cluster i hears cluster i - 1 and root i mod 3 (F is a chain of
  1x1 blocks: the direct block-triangular path);
* tree: cluster i hears a uniformly random earlier cluster and root i mod 3.

``analyze(net)`` (fresh caches) is timed against
``csgraph.connected_components(W, connection="strong")`` on the same graph,
interleaved (target <= 3x on the random quotient; on the chain and the
tree, whose edges are local in the node numbering, scipy's search is
several times faster than on the random graph, and the ratio is printed
only).  The final-state weights (eq. (24b)) are compared with the old route
(``splu`` of L_G restricted to F, COLAMD) on the chain and the tree at full
size and on the random shape at 4000 clusters (``--quick``: 2000), where it
still runs (it took 20 s at 1e4 clusters).  Memory: the peak RSS of a
fresh process that loads the random 1e6-agent network (written by another
process, so the generator's peak is not counted), constructs it and runs
``analyze`` (target < 2 GB; read from ``/proc/self/status`` VmHWM, since
``ru_maxrss`` of a child inherits the benchmark parent's peak through fork +
exec), and tracemalloc's peak during ``analyze``.

Many root clusters (Theorem 3's factors sparse in the reaches): clusters of
2 agents, (a) 2e5 agents, 5e4 root clusters and 5e4 followers each hearing
two roots (``--quick``: 2e4), (b) 1e6 agents of isolated pairs (``--quick``:
1e5). ``ClusteredNetwork`` + ``analyze`` + ``final_state_groups(outputs="arrays")``
against ``csgraph.connected_components(W, connection="strong")``, interleaved,
after one first run of each, timed and printed apart (target <= 20x on the
runs after it; the first run also pays the kernel's page faults as the heap
grows to the pipeline's working set; what the default tuples and
``str(report)`` cost on top is printed, not judged), the peak RSS (VmHWM) of a child process doing the same
(target < 2 GB), the number of groups against the brute-force count (roots
plus distinct (root pair, weight ratio) of the followers), and the groups at
2000 roots (``--quick``: 1000) against the dense route (``U-bar`` N x m by
``splu``, dense row grouping).  ``many_roots_main()`` runs this section alone (``small_clusters_main()``
the many-small-clusters one).

Usage: ``python benchmarks/bench_topology.py [--quick|--full]``
(``--quick``: 1e5 agents everywhere).
"""

import cProfile
import io
import os
import pstats
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np
from scipy.sparse import csgraph
import scipy.sparse as sp

import scipy.sparse.linalg as spla

import _bench
from gcons_control import ClusteredNetwork, analyze
from gcons_control.graph import final_states
from gcons_control.graph.generators import random_equitable_network

GEN = dict(quotient_degree=0.6, inter_degree=2, intra_degree=2, seed=0,
           return_arrays=True)


def make(L, **kw):
    W, labels = random_equitable_network(L // 1000, 1000, **{**GEN, **kw})
    rows = np.repeat(np.arange(L), np.diff(W.indptr))
    return W, labels, W.indices.copy(), rows        # sources k, targets l


def scipy_sources(W):
    n, comp = csgraph.connected_components(W, directed=True, connection="strong")
    rows = np.repeat(np.arange(W.shape[0]), np.diff(W.indptr))
    a, b = comp[rows], comp[W.indices]
    has_in = np.zeros(n, dtype=bool)
    has_in[a[a != b]] = True
    return int((~has_in).sum())


def networkx_sources(src, dst, L):
    import networkx as nx

    G = nx.DiGraph()
    G.add_nodes_from(range(L))
    G.add_edges_from(zip(src.tolist(), dst.tolist()))
    C = nx.condensation(G)
    return sum(1 for _, d in C.in_degree() if d == 0)


def analyze_fresh(W, labels, box):
    net = ClusteredNetwork(W, labels)
    box["net"] = net

    def run():
        rep = analyze(net)
        return rep.spanning_forest_size
    return run


def time_analyze_and_scipy(W, labels, src, dst, L, repeat):
    nets = [ClusteredNetwork(W, labels) for _ in range(repeat)]   # fresh caches
    it = iter(nets)

    def run_analyze():
        return analyze(next(it)).spanning_forest_size

    def build_csr():
        return sp.csr_array((np.ones(src.size), (dst, src)), shape=(L, L))

    def construct():
        return ClusteredNetwork(W, labels).n_agents

    res = _bench.interleaved_medians(
        {"scipy": lambda: scipy_sources(W), "analyze": run_analyze,
         "csr_build": build_csr, "construct": construct}, repeat)
    return res


# ---------------------------------------------------------------------------
# many small clusters
# ---------------------------------------------------------------------------
SHAPES = ("random", "chain", "tree")


def small_quotient(N, shape, seed=0, roots=3, hears=4):
    """Quotient weights (N, N) of the many-small-clusters shapes (see the
    module docstring): clusters 0 .. roots-1 are the roots."""
    rng = np.random.default_rng(seed)
    i = np.arange(roots, N)
    if shape == "random":
        rows = np.repeat(i, hears)
        cols = rng.integers(0, N - 1, size=rows.size)
        cols = cols + (cols >= rows)
    else:
        parent = i - 1 if shape == "chain" else (rng.random(i.size) * i).astype(np.int64)
        rows, cols = np.r_[i, i], np.r_[parent, i % roots]
    A = sp.csr_array((rng.uniform(0.5, 2.0, rows.size), (rows, cols)), shape=(N, N))
    A.sum_duplicates()
    return A


def make_small(N, shape, seed=0):
    W, labels = random_equitable_network(None, 10, quotient=small_quotient(N, shape, seed),
                                         seed=seed, return_arrays=True)
    return W, labels


def old_cluster_weights(net):
    """The first release's route: splu (COLAMD) of L_G restricted to F."""
    r = net.reaches()
    N, m = net.n_clusters, r.n_reaches
    Ub = np.zeros((N, m))
    for p, v in enumerate(r.exclusive):
        Ub[list(v), p] = 1.0
    F = np.asarray(r.common, dtype=np.intp)
    Lq = net.csr.quotient_laplacian
    R = np.setdiff1d(np.arange(N), F)
    LF = sp.csc_array(Lq[F][:, F])
    Ub[F] = spla.splu(LF, permc_spec="COLAMD", diag_pivot_thresh=0.0,
                      options={"SymmetricMode": True}).solve(-(Lq[F][:, R] @ Ub[R]))
    return Ub


def small_clusters(args):
    big = 10_000 if args.quick else 100_000
    cmp_random = 2000 if args.quick else 4000
    rows, targets = [], []
    for shape in SHAPES:
        W, labels = make_small(big, shape)
        nets = [ClusteredNetwork(W, labels) for _ in range(args.repeat)]
        it = iter(nets)
        res = _bench.interleaved_medians(
            {"scc": lambda W=W: csgraph.connected_components(W, directed=True,
                                                             connection="strong")[0],
             "analyze": lambda: analyze(next(it), progress=False)}, args.repeat)
        rep = res["analyze"][2]
        ratio = res["analyze"][0] / res["scc"][0]
        label = f"{W.shape[0]:.0e} agents / {big:.0e} clusters of 10, {shape} quotient"
        rows.append([label, "scipy connected_components(strong)", _bench.fmt_s(res["scc"][0]),
                     "1", ""])
        rows.append(["", "analyze(net) (fresh caches)", _bench.fmt_s(res["analyze"][0]),
                     f"{ratio:.1f}", f"{len(rep.reaches['common'])} clusters in F, "
                     f"{len(rep.final_state_groups)} final groups"])
        if shape == "random":          # the target; chain and tree are printed
            targets.append((f"analyze <= 3x scipy SCC call, {big:.0e} clusters of 10, {shape}",
                            ratio <= 3.0, f"{ratio:.1f}x", "speed"))
        # the answers against the old route, where it runs, on a fresh
        # network whose reaches and Theorem 2 check both routes share
        if shape != "random":
            net_c = ClusteredNetwork(W, labels)
        else:
            Wc, lc = make_small(cmp_random, shape)
            net_c = ClusteredNetwork(Wc, lc)
        net_c.is_consensusable()
        net_c.reaches()
        N_c = net_c.n_clusters
        t = _bench.interleaved_medians(
            {"old": lambda net_c=net_c: old_cluster_weights(net_c),
             "new": lambda net_c=net_c: final_states._cluster_weights(net_c, False)}, 1)
        diff = float(np.abs(t["old"][2] - t["new"][2]).max())
        rows.append([f"{N_c} clusters, {shape}: final-state weights (24b)",
                     "old splu (COLAMD) of L_G on F", _bench.fmt_s(t["old"][0]), "", ""])
        rows.append(["", "block-triangular solve (new)", _bench.fmt_s(t["new"][0]),
                     f"{t['old'][0] / t['new'][0]:.1f}x faster", f"max |diff| {diff:.1e}"])
        targets.append((f"final-state weights = old splu route, {N_c} clusters, {shape}",
                        diff <= 1e-9, f"max |diff| {diff:.1e}"))
        del W, labels, nets, net_c
    child = run_peak_small(big)
    rows.append([f"{10 * big:.0e} agents / {big:.0e} clusters, random",
                 "peak RSS: load + construct + analyze (subprocess)",
                 f"{child['peak_mb']:.0f} MB",
                 f"analyze alone there {_bench.fmt_s(child['analyze_s'])}; tracemalloc "
                 f"peak of analyze {child['traced_mb']:.0f} MB (separate process)"])
    targets.append((f"peak RSS < 2 GB, {big:.0e} clusters of 10", child["peak_mb"] < 2048,
                    f"{child['peak_mb']:.0f} MB", "memory"))
    return rows, targets


# ---------------------------------------------------------------------------
# many root clusters: Theorem 3's factors sparse in the reaches
# ---------------------------------------------------------------------------
RATIOS = (1.0, 2.0, 0.5, 3.0)


def pairs_network(n_roots, n_followers, seed=0):
    """Clusters of 2 agents (a bidirected pair, unit weights); clusters
    ``n_roots..`` each hear two roots p (random) and q = p + 1 (mod the
    number of roots), agent k of the pair from agent k of p (weight 1) and
    of q (weight r from ``RATIOS``), so that many followers share a final
    state.  Returns the CSR adjacency, the labels and the followers' (p, q,
    r)."""
    rng = np.random.default_rng(seed)
    N = n_roots + n_followers
    a = 2 * np.arange(N)
    f = np.arange(n_roots, N)
    p = rng.integers(0, n_roots, f.size)
    q = (p + 1) % n_roots
    r = np.asarray(RATIOS)[rng.integers(0, len(RATIOS), f.size)]
    rows = np.concatenate([a, a + 1] + [2 * f + k for k in (0, 1) for _ in (0, 1)])
    cols = np.concatenate([a + 1, a] + [2 * x + k for k in (0, 1) for x in (p, q)])
    w = np.concatenate([np.ones(2 * N)] + [v for _ in (0, 1) for v in (np.ones(f.size), r)])
    W = sp.csr_array((w, (rows, cols)), shape=(2 * N, 2 * N))
    return W, np.repeat(np.arange(N), 2), (p, q, r)


def brute_force_group_count(n_roots, follow):
    """Roots alone, plus one group per distinct (root pair, weight ratio) of
    the followers: follower (p, q, r) ends at (x_p + r x_q) / (1 + r), the
    same state as (q, p, 1 / r)."""
    p, q, r = follow
    swap = p > q
    lo, hi = np.where(swap, q, p), np.where(swap, p, q)
    w_lo = np.where(swap, r / (1 + r), 1 / (1 + r))
    keys = np.unique(np.column_stack([lo, hi, np.round(w_lo, 12)]), axis=0)
    return n_roots + keys.shape[0]


def dense_route_groups(net):
    """The dense route: ``U-bar`` (N x m) dense by splu on L_G restricted to
    F (:func:`old_cluster_weights`), rows grouped by the dense rule."""
    from gcons_control._tolerances import ROW_RTOL
    from gcons_control._grouping import group_close

    Ub = old_cluster_weights(net)
    return group_close(Ub, ROW_RTOL * float(np.abs(Ub).max()))


def pipeline(W, labels, outputs="arrays"):
    """ClusteredNetwork + analyze + final_state_groups (the at-scale form:
    ``outputs="arrays"``; the report's sets are built when read)."""
    net = ClusteredNetwork(W, labels)
    analyze(net, progress=False)
    return final_states.final_state_groups(net, outputs=outputs, progress=False)


def n_groups(groups):
    return groups[1].size - 1 if isinstance(groups[0], np.ndarray) else len(groups)


def many_roots(args):
    """The pairs shapes side by side with scipy's strong components, with
    their peak memory in child processes and the answers checked."""
    half = 5_000 if args.quick else 50_000
    pairs = 50_000 if args.quick else 500_000
    shapes = [((f"{4 * half:.0e} agents / {2 * half:.0e} clusters of 2: {half:.0e} roots + "
                f"{half:.0e} followers of two roots"), half, half),
              (f"{2 * pairs:.0e} agents of isolated pairs ({pairs:.0e} root clusters)",
               pairs, 0)]
    rows, targets = [], []
    for label, n_roots, n_follow in shapes:
        W, labels, follow = pairs_network(n_roots, n_follow)
        cases = {"scc": lambda W=W: csgraph.connected_components(W, directed=True,
                                                                 connection="strong")[0],
                 "pipeline": lambda W=W, labels=labels: pipeline(W, labels)}
        # the first run of each, timed apart: after it the allocator's heap
        # holds the pipeline's working set; the first run also pays the
        # kernel's page faults on fresh memory (system time)
        cold = _bench.interleaved_medians(cases, 1)
        res = _bench.interleaved_medians(cases, args.repeat)
        groups = n_groups(res["pipeline"][2])
        ratio = res["pipeline"][0] / res["scc"][0]
        cold_ratio = cold["pipeline"][0] / cold["scc"][0]
        ref = brute_force_group_count(n_roots, follow) if n_follow else n_roots
        child = run_peak_pairs(n_roots, n_follow)
        # what the tuples of the default outputs cost on top (built from the
        # memoized arrays), and the report's str (its summary)
        net = ClusteredNetwork(W, labels)
        rep = analyze(net, progress=False)
        extra = _bench.interleaved_medians(
            {"tuples": lambda net=net: final_states.final_state_groups(net, progress=False),
             "str": lambda rep=rep: str(rep)}, 1)
        rows.append([label, "scipy connected_components(strong)", _bench.fmt_s(res["scc"][0]),
                     "1", ""])
        rows.append(["", "ClusteredNetwork + analyze + final_state_groups (arrays)",
                     _bench.fmt_s(res["pipeline"][0]), f"{ratio:.1f}",
                     (f"{groups} groups (brute force {ref}); peak RSS "
                      f"{child['peak_mb']:.0f} MB")])
        rows.append(["", "the same, first run of each (before the runs above)",
                     _bench.fmt_s(cold["pipeline"][0]), f"{cold_ratio:.1f}",
                     f"scipy {_bench.fmt_s(cold['scc'][0])}; not in the target"])
        rows.append(["", "then final_state_groups as tuples / str(report)",
                     f"{_bench.fmt_s(extra['tuples'][0])} / {_bench.fmt_s(extra['str'][0])}",
                     f"{extra['tuples'][0] / res['scc'][0]:.1f} / "
                     f"{extra['str'][0] / res['scc'][0]:.1f}", "not in the target"])
        del net, rep
        targets += [(f"groups = brute-force count, {label}", groups == ref,
                     f"{groups} / {ref}"),
                    (f"pipeline <= 20x scipy SCC call, {label}", ratio <= 20.0,
                     f"{ratio:.1f}x", "speed"),
                    (f"peak RSS < 2 GB, {label}", child["peak_mb"] < 2048,
                     f"{child['peak_mb']:.0f} MB", "memory")]
        del W, labels, follow
    # the answers against the dense route, where it still runs
    n_small = 1000 if args.quick else 2000
    W, labels, _ = pairs_network(n_small, n_small, seed=3)
    t = _bench.interleaved_medians(
        {"dense": lambda: dense_route_groups(ClusteredNetwork(W, labels)),
         "sparse": lambda: pipeline(W, labels, outputs="tuples")}, 1)
    same = t["dense"][2] == t["sparse"][2]
    rows.append([f"{4 * n_small} agents, {n_small} roots + {n_small} followers",
                 "dense route (U-bar N x m, splu)", _bench.fmt_s(t["dense"][0]), "", ""])
    rows.append(["", "sparse factors (this release)", _bench.fmt_s(t["sparse"][0]), "",
                 f"same groups: {same}"])
    targets.append((f"groups = the dense route's, {n_small} roots", same, str(same)))
    return rows, targets


def run_peak_pairs(n_roots, n_follow):
    """Peak RSS (VmHWM) of a fresh process that builds the pairs network and
    runs ClusteredNetwork + analyze + final_state_groups."""
    return _bench.run_child(
        "import runpy\n"
        f"mod = runpy.run_path({os.path.abspath(__file__)!r}, run_name='bench_child')\n"
        f"W, lab, _ = mod['pairs_network']({n_roots}, {n_follow})\n"
        "t0 = _T(); mod['pipeline'](W, lab); t1 = _T()\n"
        "hwm = [ln for ln in open('/proc/self/status') if ln.startswith('VmHWM')]\n"
        "peak = int(hwm[0].split()[1]) / 1024 if hwm else _peak_mb()\n"
        "print(json.dumps({'peak_mb': peak, 'seconds': t1 - t0}))\n")


def many_roots_main():
    """Only the many-roots section (``python -c`` entry for a short run)."""
    args = _bench.parse_args(__doc__.splitlines()[0])
    rows, targets = many_roots(args)
    print(_bench.table(["network", "case", f"median of {args.repeat}", "ratio", "check"], rows))
    return _bench.report(targets, quick=args.quick)


def small_clusters_main():
    """Only the many-small-clusters section (``python -c`` entry for a short run)."""
    args = _bench.parse_args(__doc__.splitlines()[0])
    rows, targets = small_clusters(args)
    print(_bench.table(["network", "case", f"median of {args.repeat}", "ratio", "check"], rows))
    return _bench.report(targets, quick=args.quick)


def run_peak_small(N):
    """Peak RSS of a fresh process that loads the network (written to disk by
    another process, so the generator's own peak is not counted), constructs
    it and runs analyze; and tracemalloc's peak during analyze alone."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "net.npz")
        _bench.run_child(
            "import runpy, numpy as np, scipy.sparse as sp\n"
            f"mod = runpy.run_path({os.path.abspath(__file__)!r}, run_name='bench_child')\n"
            f"W, lab = mod['make_small']({N}, 'random')\n"
            f"np.savez({path!r}, data=W.data, indices=W.indices, indptr=W.indptr, lab=lab)\n"
            "print(json.dumps({}))\n")
        load = (
            "import numpy as np, scipy.sparse as sp, tracemalloc\n"
            "from gcons_control import ClusteredNetwork, analyze\n"
            f"z = np.load({path!r})\n"
            "n = z['lab'].size\n"
            "W = sp.csr_array((z['data'], z['indices'], z['indptr']), shape=(n, n))\n"
            "lab = z['lab']\n"
            "del z\n"
            "net = ClusteredNetwork(W, lab)\n")
        # VmHWM, the high-water mark of this process's own memory map: unlike
        # ru_maxrss it does not inherit the (large) benchmark parent's peak
        # through fork + exec
        out = _bench.run_child(load + (
            "t0 = _T(); analyze(net, progress=False); t1 = _T()\n"
            "hwm = [ln for ln in open('/proc/self/status') if ln.startswith('VmHWM')]\n"
            "peak = int(hwm[0].split()[1]) / 1024 if hwm else _peak_mb()\n"
            "print(json.dumps({'peak_mb': peak, 'analyze_s': t1 - t0}))\n"))
        # tracemalloc's own bookkeeping is large: in a process of its own
        out.update(_bench.run_child(load + (
            "tracemalloc.start()\n"
            "analyze(net, progress=False)\n"
            "peak = tracemalloc.get_traced_memory()[1] / 2**20\n"
            "print(json.dumps({'traced_mb': peak}))\n")))
        return out


def main():
    args = _bench.parse_args(__doc__.splitlines()[0])
    big = 100_000 if args.quick else 1_000_000
    nx_size = big if (args.quick or args.full) else 100_000
    nx_repeat = 1 if (args.full and not args.quick) else args.repeat
    print(f"# bench_topology ({'quick' if args.quick else 'full' if args.full else 'default'}"
          f" mode; {_bench.machine_note()})\n")
    W, labels, src, dst = make(big)
    E = W.nnz
    res = time_analyze_and_scipy(W, labels, src, dst, big, args.repeat)
    assert res["scipy"][2] == res["analyze"][2], "source counts disagree"
    rows = [
        [f"{big:.0e} / {E:.2e}", "scipy CSR build (coo -> csr)", _bench.fmt_s(res["csr_build"][0]), ""],
        [f"{big:.0e} / {E:.2e}", "scipy strong components + sources", _bench.fmt_s(res["scipy"][0]), "1"],
        [f"{big:.0e} / {E:.2e}", "ClusteredNetwork(W, labels) (validation)",
         _bench.fmt_s(res["construct"][0]), f"{res['construct'][0] / res['scipy'][0]:.1f}"],
        [f"{big:.0e} / {E:.2e}", "analyze(net) (fresh caches)", _bench.fmt_s(res["analyze"][0]),
         f"{res['analyze'][0] / res['scipy'][0]:.1f}"],
    ]
    # the general path: several root components (no single-source shortcut
    # for weak connectivity and cluster spanning trees)
    Wm, lm, sm, dm = make(big, n_roots=4)
    resm = time_analyze_and_scipy(Wm, lm, sm, dm, big, args.repeat)
    ratio_m = resm["analyze"][0] / resm["scipy"][0]
    rows.append([f"{big:.0e} / {Wm.nnz:.2e}", "4 root components: scipy strong components + sources",
                 _bench.fmt_s(resm["scipy"][0]), "1"])
    rows.append([f"{big:.0e} / {Wm.nnz:.2e}", "4 root components: analyze(net) (fresh caches)",
                 _bench.fmt_s(resm["analyze"][0]), f"{ratio_m:.1f}"])
    del Wm, lm, sm, dm
    # networkx, and analyze at the same size
    if nx_size == big:
        Wn, ln, sn, dn = W, labels, src, dst
        an_small = res["analyze"][0]
    else:
        Wn, ln, sn, dn = make(nx_size)
        an_small = time_analyze_and_scipy(Wn, ln, sn, dn, nx_size, args.repeat)["analyze"][0]
        rows.append([f"{nx_size:.0e} / {Wn.nnz:.2e}", "analyze(net) (fresh caches)",
                     _bench.fmt_s(an_small), ""])
    nxr = _bench.interleaved_medians({"nx": lambda: networkx_sources(sn, dn, nx_size)},
                                     nx_repeat)
    t_nx = nxr["nx"][0]
    rows.append([f"{nx_size:.0e} / {Wn.nnz:.2e}",
                 f"networkx DiGraph + condensation ({nx_repeat} run{'s' if nx_repeat > 1 else ''})",
                 _bench.fmt_s(t_nx), f"{t_nx / an_small:.0f}x slower than analyze"])
    # peak RSS of a fresh process doing generate + construct + analyze at `big`
    child = run_peak(big)
    rows.append([f"{big:.0e}", "peak RSS: generate + construct + analyze (subprocess)",
                 f"{child['peak_mb']:.0f} MB", f"analyze alone there: {_bench.fmt_s(child['analyze_s'])}"])
    print(_bench.table(["agents / edges", "case", f"median of {args.repeat}", "ratio to scipy"], rows))
    small_rows, small_targets = small_clusters(args)
    print("\nMany small clusters:\n")
    print(_bench.table(["network", "case", f"median of {args.repeat}", "ratio", "check"], small_rows))
    root_rows, root_targets = many_roots(args)
    print("\nMany root clusters (Theorem 3's factors sparse in the reaches):\n")
    print(_bench.table(["network", "case", f"median of {args.repeat}", "ratio", "check"], root_rows))
    ratio = res["analyze"][0] / res["scipy"][0]
    targets = [
        (f"analyze <= 5x scipy SCC call at {big:.0e}", ratio <= 5.0, f"{ratio:.1f}x", "speed"),
        (f"analyze <= 5x scipy SCC call at {big:.0e}, 4 root components", ratio_m <= 5.0,
         f"{ratio_m:.1f}x", "speed"),
        (f"analyze >= 20x faster than networkx at {nx_size:.0e}", t_nx / an_small >= 20,
         f"{t_nx / an_small:.0f}x", "speed"),
        ("peak RSS < 2 GB", child["peak_mb"] < 2048, f"{child['peak_mb']:.0f} MB", "memory"),
    ] + small_targets + root_targets
    status = _bench.report(targets, quick=args.quick)
    if max(ratio, ratio_m) > 5.0:
        print("\nanalyze misses its target; cProfile of one analyze(net) "
              "(fresh caches), top 15 by internal time:\n")
        net = ClusteredNetwork(W, labels)
        pr = cProfile.Profile()
        pr.enable()
        analyze(net)
        pr.disable()
        s = io.StringIO()
        pstats.Stats(pr, stream=s).sort_stats("tottime").print_stats(15)
        print("```\n" + "\n".join(s.getvalue().strip().splitlines()[4:]) + "\n```")
        s = io.StringIO()
        pstats.Stats(pr, stream=s).sort_stats("cumtime").print_stats("network.py", 12)
        print("cumulative, network.py only:\n```\n"
              + "\n".join(s.getvalue().strip().splitlines()[4:]) + "\n```")
    return status


def run_peak(L):
    code = (
        "from gcons_control.graph.generators import random_equitable_network\n"
        "from gcons_control import ClusteredNetwork, analyze\n"
        f"W, lab = random_equitable_network({L // 1000}, 1000, quotient_degree=0.6, "
        "inter_degree=2, intra_degree=2, seed=0, return_arrays=True)\n"
        "net = ClusteredNetwork(W, lab)\n"
        "t0 = _T(); analyze(net); t1 = _T()\n"
        "print(json.dumps({'peak_mb': _peak_mb(), 'analyze_s': t1 - t0}))\n")
    return _bench.run_child(code)


if __name__ == "__main__":
    sys.exit(main())
