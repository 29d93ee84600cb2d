"""Beyond the paper: exact coupling sets and asymptotic patterns
=============================================================

For the 10-agent example of Liu & Wong, Section IV-B (harmonic oscillators,
Riccati gain K = B^T P with Q = I), this script prints the paper's
sufficient coupling bounds (17) and (23) beside the exact admissible sets,
and the asymptotic group pattern with the time scale of each merge, then
saves three figures:

* ``consensus_region.png``  -- {sigma : A - sigma BK Hurwitz} with
  delta*sigma(L-hat) and delta*sigma(L_G) at delta = 0.4587 and 2.5;
* ``pattern_vs_coupling.png`` -- number of final groups and decay rates
  against delta;
* ``admissible_coupling.png`` -- exact admissible delta sets vs the paper's
  bounds, for the Riccati gain and for a non-Riccati gain.

Usage::

    python examples/beyond_the_paper.py [output_directory]   # default ./figures

Runs headless (matplotlib's Agg backend).
"""

import os
import sys

import matplotlib

matplotlib.use("Agg")

import control
import matplotlib.pyplot as plt
import numpy as np
import scipy.linalg as sla

from gcons_control import (
    ClusteredNetwork, admissible_coupling, asymptotic_pattern, consensus_region,
    harmonic_oscillator, paper_network, pattern_vs_coupling)


def ring_network(n_clusters=12, size=2, intra=2.0, inter=1.0):
    """Clusters on a directed ring: every agent of cluster i+1 receives
    ``inter`` from cluster i (split equally); a directed path inside each
    cluster.  L_G is the ring Laplacian, eigenvalues 1 - exp(2 pi i k / N)."""
    L = n_clusters * size
    W = np.zeros((L, L))
    for i in range(n_clusters):
        src = range(i * size, (i + 1) * size)
        dst = range(((i + 1) % n_clusters) * size, ((i + 1) % n_clusters + 1) * size)
        for l in dst:
            W[l, list(src)] = inter / size
        for a in range(i * size, (i + 1) * size - 1):
            W[a + 1, a] = intra
    return ClusteredNetwork(W, [list(range(i * size, (i + 1) * size))
                                for i in range(n_clusters)], convention="in")


def spread_history(A, B, K, net, delta, groups, times, seed=0):
    """Largest distance inside the merging groups, relative to the smallest
    distance between groups at the last time, from a simulation of (4)."""
    L = net.laplacian
    L = L.toarray() if hasattr(L, "toarray") else np.asarray(L)
    M = np.kron(np.eye(net.n_agents), A) - delta * np.kron(L, B @ K)
    n = A.shape[0]
    x = np.random.default_rng(seed).normal(size=M.shape[0])
    dt = 0.05
    E = sla.expm(M * dt)
    out, t = [], 0.0
    states = []
    for T in times:
        while t < T - 1e-12:
            x = E @ x
            t += dt
        X = x.reshape(net.n_agents, n)
        states.append(np.array([X[list(c)].mean(axis=0) for c in net.cluster_positions]))
    last = states[-1]
    reps = [g[0] for g in groups]
    apart = min(np.linalg.norm(last[i] - last[j])
                for a, i in enumerate(reps) for j in reps[a + 1:])
    for cs in states:
        within = max((np.linalg.norm(cs[i] - cs[g[0]]) for g in groups for i in g),
                     default=0.0)
        out.append(within / apart)
    return out


def main(outdir):
    os.makedirs(outdir, exist_ok=True)
    net = paper_network()
    A, B = harmonic_oscillator()
    K = control.care(A, B, np.eye(2))[2]
    print("Liu & Wong, Section IV-B: harmonic oscillators, K = B^T P (Q = I) =",
          np.round(K, 4).tolist())

    # ---- part 1: exact admissible coupling sets --------------------------
    res = admissible_coupling(A, B, K, net)
    print("\n== Part 1: coupling strengths ==")
    print(res)
    for name, s in (("group consensus", res.group), ("Theorem 3 pattern", res.pattern)):
        print(f"{name:18s} paper bound {s.paper_bound:.4f}  exact set {s.set}  "
              f"conservatism {s.conservatism}")
    K2 = np.array([[-0.5, 1.0]])
    res2 = admissible_coupling(A, B, K2, net)
    print(f"\nNon-Riccati gain K = {K2.tolist()}:")
    print(res2)

    # ---- part 2: asymptotic pattern --------------------------------------
    print("\n== Part 2: asymptotic pattern ==")
    pats = {}
    for delta in (res.paper_bound, res.pattern.paper_bound):
        p = asymptotic_pattern(A, B, K, net, delta)
        pats[delta] = p
        print(p)
        print()
    deltas = np.geomspace(1e-2, 1e2, 201)
    sweep = pattern_vs_coupling(A, B, K, net, deltas)
    print(sweep)
    print(f"groups for every delta in [{deltas[0]:g}, {deltas[-1]:g}]: "
          f"{sorted(set(sweep.n_groups.tolist()))}; merge rate from "
          f"{np.nanmin(sweep.slowest_merge_rate):.4g} to "
          f"{np.nanmax(sweep.slowest_merge_rate):.4g} 1/s")
    d0 = res.paper_bound
    times = [0.0, 10.0, 20.0, 50.0, 100.0, 200.0, 400.0]
    rel = spread_history(A, B, K, net, d0, pats[d0].groups, times)
    print(f"\nSimulation at delta = {d0:.4f}: spread inside group (C1, C2, C4) "
          "relative to the distance between groups:")
    print("  " + "  ".join(f"t={t:g}: {r:.3g}" for t, r in zip(times, rel)))

    # ---- a network where the exact threshold is positive ------------------
    ring = ring_network()
    print("\n== Directed ring of 12 clusters (2 agents each), same agents and gain ==")
    rr = admissible_coupling(A, B, K, ring)
    print(rr)
    for delta in (0.2, 1.0):
        p = asymptotic_pattern(A, B, K, ring, delta)
        print(f"delta = {delta}: {p.n_groups} asymptotic groups (Theorem 3: "
              f"{len(p.theorem3_groups)}), group consensus {p.group_consensus}, "
              f"slowest merge rate {p.slowest_merge_rate:.4g}")

    # ---- figures ----------------------------------------------------------
    reg = consensus_region(A, B, K, extent=(-1.0, 6.0, -3.0, 3.0), n=(281, 241))
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.5), layout="constrained")
    for ax, delta in zip(axs, (res.paper_bound, res.pattern.paper_bound)):
        reg.plot(ax=ax, net=net, delta=delta)
        ax.set_title(f"Consensus region, delta = {delta:.4g}")
    path = os.path.join(outdir, "consensus_region.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"\nsaved {path}")

    out = sweep.plot()
    path = os.path.join(outdir, "pattern_vs_coupling.png")
    out.figure.savefig(path, dpi=120)
    plt.close(out.figure)
    print(f"saved {path}")

    fig, axs = plt.subplots(2, 1, figsize=(9, 5), layout="constrained")
    res.plot(ax=axs[0], xlim=(1e-2, 1e2))
    axs[0].set_title("Riccati gain K = B^T P")
    res2.plot(ax=axs[1], xlim=(1e-2, 1e2))
    axs[1].set_title(f"gain K = {K2.tolist()}")
    path = os.path.join(outdir, "admissible_coupling.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"saved {path}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
