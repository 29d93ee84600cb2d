"""The simulation example of Liu & Wong, Section IV-B, with the package API
========================================================================

Usage::

    python examples/paper_example.py [OUTPUT_DIR]      # default ./figures

Runs headless (matplotlib's Agg backend) and writes network.png,
spectrum.png, delta_2.5.png, delta_0.4587.png and delta_0.4587_long.png
into OUTPUT_DIR. The network is ``gcons_control.paper_network()``, a
reconstruction of the paper's Fig. 2 (the drawing is not in the paper's
source) consistent with every number the paper publishes.

``gcons-control paper`` does the same with a published-vs-computed table;
this script shows the individual calls.
"""

import os
import sys

import matplotlib

matplotlib.use("Agg")                       # headless: no display needed
import matplotlib.pyplot as plt
import numpy as np

import gcons_control as gc
from gcons_control.plotting import (
    plot_cluster_separation, plot_network, plot_quotient, plot_spectrum,
    plot_trajectories)


def names(groups):
    return " ".join("{" + ",".join(f"C{i + 1}" for i in g) + "}" for g in groups)


def main(out_dir="figures"):
    os.makedirs(out_dir, exist_ok=True)

    # --- the network (Fig. 2) and its graph conditions
    net = gc.paper_network()
    report = gc.analyze(net)
    print(report)
    print()

    # --- the agents (harmonic oscillators, eq. (33)) and the gain of eq. (16)
    A, B = gc.harmonic_oscillator()
    K, P, _ = gc.consensus_gain(A, B)                 # Q = I, R = 1
    print(f"K = B^T P = {np.round(K.ravel(), 4).tolist()}   (paper: [0.4142, 1.3522])")

    # --- the coupling bounds (17) and (23)
    b = gc.coupling_bounds(net)
    print(f"min Re lambda(L-hat) = {b.min_re_reduced:.4f}   (paper: 1.09)")
    print(f"lambda_underline     = {b.lambda_underline:.4f}   (paper: 0.2)")
    print(f"pattern bound 1/(2 lambda_underline)    = {b.pattern:.4f}   (paper: 2.5)")
    print(f"group bound 1/(2 min Re lambda(L-hat))  = {b.group:.4f}   (paper: 0.4587)")
    print(f"Theorem 3 groups: {names(net.final_state_groups())}")
    print()

    # --- simulate at both bounds from the same random initial state
    x0 = gc.random_initial_state(net, 2, seed=0)
    t = np.linspace(0, 40, 801)
    for delta in (b.pattern, b.group):
        resp = gc.simulate(A, B, K, net, delta, t, x0)
        cg = gc.consensus_groups(resp, net)
        print(f"delta = {delta:.4f}: {cg.n_groups} groups at t = {t[-1]:g} s: "
              f"{names(cg.groups)}")
        out = plot_trajectories(resp, net=net, one_based=True)
        out.figure.suptitle(f"delta = {delta:.4g}")
        out.figure.savefig(os.path.join(out_dir, f"delta_{delta:.4g}.png"), dpi=110)
        plt.close(out.figure)

    # --- the slow inter-cluster modes at the group bound
    ms = gc.modal_stability(A, B, K, net, b.group, modes="quotient")
    rate = -ms.abscissa
    print(f"delta = {b.group:.4f}: inter-cluster modes stable, decay rate "
          f"{rate:.4f} 1/s (lambda = {ms.critical_eigenvalue.real:.3g} in sigma(L_G))")
    t_long = np.linspace(0, 300, 6001)
    resp = gc.simulate(A, B, K, net, b.group, t_long, x0)
    cg = gc.consensus_groups(resp, net)
    print(f"delta = {b.group:.4f}: {cg.n_groups} groups at t = {t_long[-1]:g} s: "
          f"{names(cg.groups)}  (the five groups merge as t -> infinity)")
    # over 300 s (about 50 periods) lines would blur: plot_trajectories draws
    # each cluster's envelope instead; the distances between the clusters
    # (log scale) show the merge at the decay rate
    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(8, 8), layout="constrained")
    plot_trajectories(resp, net=net, ax=[a1, a2], one_based=True)
    plot_cluster_separation(resp, net=net, ax=a3, one_based=True,
                            rates={"inter-cluster modes": rate})
    fig.suptitle(f"delta = {b.group:.4g} over 300 s")
    fig.savefig(os.path.join(out_dir, f"delta_{b.group:.4g}_long.png"), dpi=110)
    plt.close(fig)

    # --- the network, its quotient and the spectra
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2), layout="constrained")
    plot_network(net, ax=a1, one_based=True)
    plot_quotient(net, ax=a2, one_based=True)
    fig.savefig(os.path.join(out_dir, "network.png"), dpi=110)
    plt.close(fig)
    out = plot_spectrum(net, delta=b.group, A=A, B=B, K=K)
    out.figure.savefig(os.path.join(out_dir, "spectrum.png"), dpi=110)
    plt.close(out.figure)
    print()
    print(f"figures written to {out_dir}: "
          + ", ".join(sorted(f for f in os.listdir(out_dir) if f.endswith(".png"))))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
