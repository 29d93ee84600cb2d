"""Your own network, from scratch: build it, check it, fix it, control it
======================================================================

Usage::

    python examples/custom_network.py [OUTPUT_DIR]     # default: a temp dir

Eleven robots in four squads, named by strings. Squads A and D lead (each
is strongly connected and hears nobody outside), B follows A, and C hears
both B and D, so C's consensus state ends up between the two leaders'.

The script

1. builds the network from a networkx.DiGraph and analyzes it,
2. writes it to an edge-list CSV and a clusters CSV with
   ``gcons_control.write_network`` and reads it back with
   ``gcons_control.read_network`` (what ``gcons-control analyze`` does),
3. designs the gain and the coupling bounds for double-integrator robots and
   simulates, comparing the groups with Theorem 3's prediction,
4. breaks Assumption 1 (unequal in-weights) and prints the explanation and
   the suggested equitable refinement,
5. removes the cluster spanning trees (a squad with two unconnected
   members) and prints why group consensus is impossible.
"""

import os
import sys
import tempfile

import networkx as nx
import numpy as np

import gcons_control as gc
from gcons_control.exceptions import NotConsensusableError, NotEquitableError

SQUADS = {
    "A": ["a1", "a2", "a3"],
    "B": ["b1", "b2"],
    "C": ["c1", "c2", "c3"],
    "D": ["d1", "d2", "d3"],
}


def build_graph(*, b2_to_c2=0.5, d_linked=True):
    """The robots' communication digraph: an edge u -> v means v listens to u."""
    G = nx.DiGraph()
    for squad, members in SQUADS.items():
        G.add_nodes_from(members, squad=squad)
    # inside the squads
    G.add_weighted_edges_from([("a1", "a2", 1.0), ("a2", "a3", 1.0), ("a3", "a1", 1.0),
                               ("b1", "b2", 1.0), ("b2", "b1", 1.0),
                               ("c1", "c2", 1.0), ("c2", "c3", 1.0), ("c3", "c1", 1.0)])
    if d_linked:
        G.add_weighted_edges_from([("d1", "d2", 1.0), ("d2", "d3", 1.0), ("d3", "d1", 1.0)])
    else:
        G.add_weighted_edges_from([("d1", "d2", 1.0)])   # d3 hears nobody, d1 neither
    # between the squads: every member of a squad hears the same total from
    # another squad (Assumption 1)
    G.add_weighted_edges_from([
        ("a1", "b1", 0.4), ("a2", "b2", 0.4),                      # A -> B: 0.4 each
        ("b1", "c1", 0.5), ("b2", "c2", b2_to_c2),                 # B -> C: 0.5 each
        ("b1", "c3", 0.25), ("b2", "c3", 0.25),
        ("d1", "c1", 0.2), ("d2", "c2", 0.2), ("d3", "c3", 0.2),   # D -> C: 0.2 each
    ])
    return G


def squad_names(net, groups):
    order = list(SQUADS)
    return " ".join("{" + ",".join(order[i] for i in g) + "}" for g in groups)


def section(title):
    print()
    print(title)
    print("-" * len(title))


def main(out_dir=None):
    out_dir = out_dir or tempfile.mkdtemp(prefix="gcons_custom_")
    os.makedirs(out_dir, exist_ok=True)
    clusters = list(SQUADS.values())

    section("1. The network")
    G = build_graph()
    net = gc.ClusteredNetwork.from_networkx(G, clusters)
    report = gc.analyze(net)
    print(report)
    print(f"Theorem 3 groups (squads): {squad_names(net, report.final_state_groups)}")

    section("2. The same network in files, and back")
    edges = os.path.join(out_dir, "robots.csv")
    squads = os.path.join(out_dir, "squads.csv")
    named = gc.ClusteredNetwork.from_networkx(G, "squad")    # clusters named A..D
    gc.write_network(named, edges, squads)
    net_f = gc.read_network(edges, squads)
    # net_f's nodes are in order of first appearance in robots.csv
    perm = [net_f.nodes.index(v) for v in net.nodes]
    same = np.array_equal(net_f.adjacency.toarray()[np.ix_(perm, perm)],
                          net.adjacency.toarray())
    print(f"wrote and read {edges} and {squads}: {net_f.n_agents} agents, squads "
          f"{', '.join(net_f.cluster_names)}; same adjacency: {same}")
    print(f"  (the command line does the same: gcons-control analyze {edges} "
          f"--clusters {squads} --A \"0 1; 0 0\" --B \"0; 1\"; exit status 0: every "
          "check passes)")

    section("3. Double-integrator robots: gain, bounds, simulation")
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    K, _, _ = gc.consensus_gain(A, B)
    b = gc.coupling_bounds(net)
    print(f"K = {np.round(K, 4).tolist()}")
    print(b)
    delta = b.pattern
    x0 = gc.random_initial_state(net, 2, seed=1)
    resp = gc.simulate(A, B, K, net, delta, np.linspace(0, 60, 1201), x0)
    cg = gc.consensus_groups(resp, net)
    pred = net.final_state_groups()
    print(f"delta = {delta:.4g}: simulated groups {squad_names(net, cg.groups)}; "
          f"Theorem 3 predicts {squad_names(net, pred)}; agree: {cg.matches(pred)}")

    section("4. Assumption 1 broken: c2 hears 0.3 from squad B, c1 and c3 hear 0.5")
    bad = gc.ClusteredNetwork.from_networkx(build_graph(b2_to_c2=0.3), clusters)
    rep = gc.analyze(bad)
    print(f"Assumption 1 holds: {rep.equitable}")
    print("analyze explains:")
    for r in rep.reasons:
        print(f"  - {r}")
    try:
        gc.coupling_bounds(bad)
    except NotEquitableError as exc:
        print("coupling_bounds refuses:")
        for line in str(exc).splitlines():
            print(f"  {line.strip()}")
    if rep.suggested_clusters is not None:              # in the graph's node names
        print(f"suggested equitable clusters: {rep.suggested_clusters}")

    section("5. No cluster spanning trees: squad D's members are not linked")
    broken = gc.ClusteredNetwork.from_networkx(build_graph(d_linked=False), clusters)
    rep = gc.analyze(broken)
    print(f"Assumption 1 holds: {rep.equitable}; cluster spanning trees: "
          f"{rep.cluster_spanning_trees}; group consensusable: {rep.consensusable}")
    print("analyze explains:")
    for r in rep.reasons:
        print(f"  - {r}")
    try:
        gc.coupling_bounds(broken)
    except NotConsensusableError as exc:
        print(f"coupling_bounds refuses: {exc}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
