"""Coarsest equitable refinement at scale.

No other library computes external equitable partitions of weighted
digraphs, so the baseline is the cheapest related pass on the same graph: one
Assumption 1 check (``ClusteredNetwork(W, clusters).is_equitable()``, a
single sparse sweep). The case is planted-partition recovery: a random
equitable network of 1000 clusters of 100 agents (1e5 agents, about 1e6
edges), handed over with its clusters merged in pairs; the refinement must
split them back (checked).

Usage: ``python benchmarks/bench_refinement.py [--quick] [--repeat N]``.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np

import _bench
from gcons_control import (
    ClusteredNetwork, coarsest_equitable_refinement, random_equitable_network)


def refined_labels(W, labels):
    """Cluster index of every node in the coarsest equitable refinement (the
    benchmark's one call of coarsest_equitable_refinement)."""
    clusters = coarsest_equitable_refinement(W, labels)
    out = np.empty(W.shape[0], dtype=np.intp)
    for i, members in enumerate(clusters):
        out[list(members)] = i
    return out


def main():
    args = _bench.parse_args(__doc__.splitlines()[0])
    n_clusters, size = (100, 100) if args.quick else (1000, 100)
    print(f"# bench_refinement ({'quick' if args.quick else 'default'} mode; "
          f"{_bench.machine_note()})\n")
    W, labels = random_equitable_network(n_clusters, size, quotient_degree=3.0,
                                         inter_degree=3, intra_degree=6, seed=0,
                                         return_arrays=True)
    merged = labels // 2                      # pairs of planted clusters merged

    res = _bench.interleaved_medians({
        "check": lambda: ClusteredNetwork(W, merged, allow_trivial=True).is_equitable(),
        "refine": lambda: refined_labels(W, merged),
    }, args.repeat)
    found = np.asarray(res["refine"][2])
    # the refinement is equitable, refines the merged clustering and is no
    # coarser than the planted one (which is equitable)
    net = ClusteredNetwork(W, found, allow_trivial=True)
    equitable = net.is_equitable()
    refines = all(len(set(merged[found == c].tolist())) == 1 for c in np.unique(found))
    n_found = int(found.max()) + 1
    L, E = W.shape[0], W.nnz
    rows = [
        [f"{L:.0e} / {E:.2e}", "Assumption 1 check of the merged clustering (one pass)",
         _bench.fmt_s(res["check"][0]), "1", f"equitable: {res['check'][2]}"],
        [f"{L:.0e} / {E:.2e}", "coarsest_equitable_refinement", _bench.fmt_s(res["refine"][0]),
         f"{res['refine'][0] / res['check'][0]:.1f}",
         f"{n_found} clusters (planted {n_clusters}), equitable: {equitable}"],
    ]
    print(_bench.table(["agents / edges", "case", "median of 3", "ratio to check", "result"],
                       rows))
    targets = [("refinement is an equitable refinement of the input", equitable and refines,
                f"equitable {equitable}, refines {refines}"),
               ("refinement is no coarser than the planted partition", n_found >= n_clusters,
                f"{n_found} >= {n_clusters}")]
    return _bench.report(targets, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
