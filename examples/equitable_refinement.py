"""Beyond the paper: the coarsest equitable refinement of a weighted digraph
=========================================================================

Assumption 1 asks every node of a cluster to receive the same total weight
from every other cluster (an external equitable partition).  When a
clustering breaks it, :func:`gcons_control.coarsest_equitable_refinement`
finds the coarsest clustering that refines it and satisfies it; ``analyze``
suggests it as the fix.  Weights matter: counting edges instead of adding
weights gives a different answer.

Usage::

    python examples/equitable_refinement.py [output_directory]   # default ./figures

Saves ``refinement.png``: the clustering as given and its refinement.
Runs headless (matplotlib's Agg backend).
"""

import os
import sys

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

import gcons_control as gc
from gcons_control.plotting import plot_network


def broken_paper_network():
    """The paper's network with the edge 5 -> 9 weighing 0.3 instead of 0.1:
    agents 9 and 10 (cluster C5) now hear 0.3 and 0.1 from C3."""
    net = gc.paper_network()
    W = np.array(net.adjacency)
    W[8, 4] = 0.3                        # row 8 = agent 9, column 4 = agent 5
    return gc.ClusteredNetwork(W, dict(zip(net.cluster_names, net.clusters)),
                               nodes=net.nodes, convention="in")


def weights_matter():
    """Node 2 hears 0.5 + 0.5 from {0, 1}, node 3 hears 1.0 from node 0:
    equal totals, so {2, 3} is equitable, although the edge counts differ."""
    W = np.zeros((4, 4))
    W[0, 1] = W[1, 0] = 1.0
    W[2, 0] = W[2, 1] = 0.5
    W[3, 0] = 1.0
    W[2, 3] = W[3, 2] = 1.0
    return W


def refined_clusters(W, clusters):
    """The clusters of the coarsest equitable refinement of ``clusters``."""
    return gc.coarsest_equitable_refinement(W, clusters)


def main(outdir):
    net = broken_paper_network()
    report = gc.analyze(net)
    print("The paper's network with w(5 -> 9) = 0.3:")
    print(f"  Assumption 1 holds: {report.equitable}")
    for reason in report.reasons:
        print(f"  - {reason}")
    refined = net.with_clusters(gc.coarsest_equitable_refinement(net))
    print(f"  refined clustering: {refined.clusters} "
          f"(equitable: {refined.is_equitable()}, "
          f"group consensusable: {refined.is_consensusable()})")

    W = weights_matter()
    start = [[0, 1], [2, 3]]
    weighted = refined_clusters(W, start)
    unweighted = refined_clusters((W > 0).astype(float), start)
    print("\nWeights matter (clusters {0, 1} and {2, 3}):")
    print(f"  weighted refinement:   {weighted}")
    print(f"  unweighted refinement: {unweighted}  (counts edges, splits {{2, 3}})")

    os.makedirs(outdir, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    plot_network(net, ax=axes[0], one_based=True)
    axes[0].set_title("clusters as given: Assumption 1 fails for (C5, C3)")
    plot_network(refined, ax=axes[1], one_based=True)
    axes[1].set_title(f"coarsest equitable refinement: {refined.n_clusters} clusters")
    path = os.path.join(outdir, "refinement.png")
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    print(f"\nsaved {path}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
