"""Discrete-time agents: the paper's example, sampled
==================================================

Controllers run on computers.  Here each harmonic oscillator of Liu & Wong's
Section IV-B (eq. (33)) is sampled with a zero-order hold (``control.c2d``)
at period ``h``: ``x_l(k+1) = A_h x_l(k) + B_h u_l(k)`` with the same
coupling ``u_l(k) = delta K sum_k w_lk (x_k(k) - x_l(k))``.  Group
consensus holds iff ``A_h - delta lambda B_h K`` is Schur for every lambda
in sigma(L-hat) -- and, unlike in continuous time, the admissible
couplings are bounded: the paper's delta = 2.5 fails once h is long enough.

The script

1. samples the agent and designs K from the discrete Riccati equation
   (``consensus_gain(..., dt=h)``, Q = I, R = 1);
2. prints the exact admissible delta set (``admissible_coupling(...,
   dt=h)``) and checks the paper's delta = 2.5 and 0.4587 against it;
3. simulates the sampled network (``simulate(..., dt=h)``) and prints the
   groups;
4. sweeps h and draws the admissible interval against h
   (``plot_coupling_vs_sampling``), and the sampled trajectories.

Usage::

    python examples/discrete_time.py [output_directory]   # default ./figures

Runs headless (matplotlib's Agg backend) in a few seconds.
"""

import os
import sys

import matplotlib

matplotlib.use("Agg")

import control
import matplotlib.pyplot as plt
import numpy as np

import gcons_control as gc
from gcons_control.plotting import plot_coupling_vs_sampling

#: The paper's coupling strengths: bounds (23) and (17).
PAPER_DELTAS = {"delta = 2.5 (eq. (23))": 2.5, "delta = 0.4587 (eq. (17))": 0.4587}


def sampled_design(A, B, net, h):
    """ZOH sampling, the discrete Riccati gain and the exact admissible sets."""
    agent = control.c2d(control.ss(A, B, np.eye(2), 0), h)        # zero-order hold
    K, _, _ = gc.consensus_gain(agent.A, agent.B, dt=h)               # DARE, Q = I, R = 1
    adm = gc.admissible_coupling(agent.A, agent.B, K, net, dt=h)
    return agent, K, adm


def main(out_dir="figures"):
    os.makedirs(out_dir, exist_ok=True)
    net = gc.paper_network()
    A, B = gc.harmonic_oscillator()

    # 1. sample at h = 0.5 s and design the gain
    h = 0.5
    agent, K, adm = sampled_design(A, B, net, h)
    print(f"h = {h} s: A_h = {np.round(agent.A, 4).tolist()}, "
          f"B_h = {np.round(agent.B, 4).ravel().tolist()}")
    print(f"K = (R + B_h^T P B_h)^-1 B_h^T P A_h = {np.round(K, 6).ravel().tolist()}")
    K_sys, _, _ = gc.consensus_gain(agent)             # a discrete StateSpace carries its dt
    print(f"same gain from the StateSpace (its dt = {agent.dt}): {np.allclose(K_sys, K)}")

    # 2. the exact admissible set and the paper's couplings
    print(f"group consensus for delta in {adm.group.set}")
    print(f"Theorem 3 pattern for delta in {adm.pattern.set}")
    for name, delta in PAPER_DELTAS.items():
        ms = gc.modal_stability(agent.A, agent.B, K, net, delta, modes="reduced", dt=h)
        print(f"{name}: {'group consensus' if delta in adm.group else 'NO group consensus'}"
              f" (spectral radius of the error modes {ms.abscissa:.4f})")

    # 3. simulate the sampled network: time points are multiples of h
    x0 = gc.random_initial_state(net, 2, seed=0)
    t = h * np.arange(81)                                          # 0 .. 40 s
    for name, delta in PAPER_DELTAS.items():
        resp = gc.simulate(agent.A, agent.B, K, net, delta, t, x0, dt=h)
        groups = gc.consensus_groups(resp)
        size = np.abs(resp.states[:, -1]).max()
        if groups.intra_cluster_consensus:
            print(f"simulated {name}: {groups.n_groups} groups at t = {t[-1]:g} s")
        else:
            print(f"simulated {name}: diverges (max |x| = {size:.3g} at t = {t[-1]:g} s)")

    # 4. the admissible interval against the sampling period
    hs = np.geomspace(0.01, 1.0, 25)
    upper = np.array([sampled_design(A, B, net, hk)[2].group.set.supremum for hk in hs])
    print("upper end of the group-consensus set:")
    for hk, u in zip(hs[::6], upper[::6]):
        print(f"  h = {hk:.6g} s: delta < {u:.6g}")
    out = plot_coupling_vs_sampling(hs, upper, deltas=PAPER_DELTAS)
    path = os.path.join(out_dir, "coupling_vs_sampling.png")
    out.figure.savefig(path, dpi=110)
    plt.close(out.figure)

    agent, K, _ = sampled_design(A, B, net, 0.1)
    resp = gc.simulate(agent.A, agent.B, K, net, 2.5, 0.1 * np.arange(401), x0, dt=0.1)
    plot = resp.plot(one_based=True)
    plot.figure.suptitle("delta = 2.5 sampled at h = 0.1 s: "
                         f"{gc.consensus_groups(resp).n_groups} groups")
    path2 = os.path.join(out_dir, "sampled_trajectories.png")
    plot.figure.savefig(path2, dpi=110)
    plt.close(plot.figure)
    print(f"figures: {path}, {path2}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
