"""Observer-based output feedback on the paper's example: measuring position only
==============================================================================

Usage::

    python examples/output_feedback.py [OUTPUT_DIR]     # default ./figures

The oscillators of Section IV-B measure ``y = x_1`` only (``C = [1, 0]``).
Each runs a local observer driven by the relative outputs over the network
(Li, Duan, Chen & Huang 2010), designed by ``gc.observer_protocol``: the
agent is a 4-state ``control.StateSpace`` with port ``w -> z = y - C v``.
The script prints the gains, the bounds (17) and (23) (unchanged: the
observer's error mode ``A - sigma F C`` is Hurwitz for ``Re sigma >= 1/2``),
the exact group-consensus and pattern sets beside the full-state
protocol's, the groups of Figs. 3-4 from a simulation, the price of
measuring less (the slowest group-consensus rate against the full-state
protocol at the same ``delta``) and the same for the oscillator sampled at
``h = 0.5``.  It writes observer_fig3.png, observer_fig4.png,
observer_vs_full.png (the full-state Figs. 3-4 beside these) and
observer_fig3_sampled.png into OUTPUT_DIR (Agg backend, headless).
"""

import os
import sys

import matplotlib

matplotlib.use("Agg")                       # headless: no display needed
import control
import matplotlib.pyplot as plt
import numpy as np

import gcons_control as gc
from gcons_control.plotting import plot_trajectories


def names(groups):
    return " ".join("{" + ",".join(f"C{i + 1}" for i in g) + "}" for g in groups)


def rate(ms):
    """Slowest decay rate of the checked modes (continuous: -max Re; discrete,
    per step: -log of the spectral radius)."""
    return -ms.abscissa if not ms.dt else -np.log(ms.abscissa)


def main(out_dir="figures"):
    os.makedirs(out_dir, exist_ok=True)
    net = gc.paper_network()
    A, B = gc.harmonic_oscillator()
    C = np.array([[1.0, 0.0]])                     # position measured only

    # --- the design: control gain K (u = -K v), observer gain F, bounds
    obs = gc.observer_protocol(A, B, C, net)
    sys_obs, K, F = obs
    print(obs)
    print(f"agent: {sys_obs.nstates} states {sys_obs.state_labels}, "
          f"port {list(obs.port_inputs)} -> {list(obs.port_outputs)}")
    print(f"poles of A - BK: {np.round(np.linalg.eigvals(A - B @ K), 4)}, "
          f"of A - FC: {np.round(np.linalg.eigvals(A - F @ C), 4)}")
    print()
    K_full, _, _ = gc.consensus_gain(A, B)
    full = (A, B, K_full)
    port = obs.port_matrices                       # (A_agent, B_w, C_z)

    # --- exact sets: group consensus and the pattern of Theorem 3
    adm_o = gc.admissible_coupling(*port, net, progress=False)
    adm_f = gc.admissible_coupling(*full, net, progress=False)
    print(f"group-consensus set, output feedback: {adm_o.group.set}")
    print(f"group-consensus set, full state:      {adm_f.group.set}")
    print(f"pattern set, output feedback:         {adm_o.pattern.set}")
    print(f"pattern set, full state:              {adm_f.pattern.set}")
    print()

    # --- Figs. 3-4 with observers: x(0) random, v(0) = 0
    x0 = gc.random_initial_state(net, 2, seed=0).reshape(net.n_agents, 2)
    X0 = np.hstack([x0, np.zeros_like(x0)])        # row l: agent l's [x_l; v_l]
    t = np.linspace(0, 40, 801)
    b = obs.bounds
    side, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True, sharey=True,
                              layout="constrained")
    for row, delta in enumerate((b.pattern, b.group)):
        r_full = gc.simulate(*full, net, delta, t, x0, progress=False)
        r_obs = gc.simulate(*port, net, delta, t, X0, progress=False)
        plot_trajectories(r_full, net=net, ax=[axes[row, 0]], components=[0], one_based=True,
                          legend_loc="upper right" if row == 0 else False)
        plot_trajectories(r_obs, net=net, ax=[axes[row, 1]], components=[0], one_based=True,
                          legend_loc=False)
        axes[row, 0].set_title(f"full state, delta = {delta:.4g}")
        axes[row, 1].set_title(f"position measured only (observer), delta = {delta:.4g}")
    side.suptitle("Figs. 3-4: full-state protocol beside observer-based output feedback")
    side.savefig(os.path.join(out_dir, "observer_vs_full.png"), dpi=110)
    plt.close(side)
    for fig_no, delta in ((3, b.pattern), (4, b.group)):
        resp = gc.simulate(*port, net, delta, t, X0, progress=False)
        cg = gc.consensus_groups(resp, net)
        print(f"delta = {delta:.4f}: {cg.n_groups} groups at t = {t[-1]:g} s: "
              f"{names(cg.groups)}")
        out = plot_trajectories(resp, net=net, components=[0, 1], one_based=True)
        out.figure.suptitle(f"Observer-based output feedback (y = x1), delta = "
                            f"{delta:.4g}: cf. Fig. {fig_no}")
        out.figure.savefig(os.path.join(out_dir, f"observer_fig{fig_no}.png"), dpi=110)
        plt.close(out.figure)
    print()

    # --- the price of measuring less: slowest group-consensus rate
    # every mode also has the controller's poles sigma(A - BK) (separation),
    # so output feedback is never faster than min(rate(A - BK), network rate)
    print("slowest group-consensus rate (1/s), modes of sigma(L-hat):")
    print(f"  controller poles A - BK alone: {-obs.E.real.max():.4f}")
    for delta in (b.pattern, b.group):
        r_f = rate(gc.modal_stability(*full, net, delta, progress=False))
        r_o = rate(gc.modal_stability(*port, net, delta, progress=False))
        print(f"  delta = {delta:.4f}: full state {r_f:.4f}, output feedback "
              f"{r_o:.4f}, ratio {r_o / r_f:.3f}")
    print()

    # --- discrete time: the oscillator sampled at h = 0.5 (control.dare)
    h = 0.5
    plant_d = control.c2d(control.ss(A, B, C, 0), h)
    obs_d = gc.observer_protocol(plant_d, net=net)
    bd = obs_d.bounds
    print(f"sampled, h = {h}: error mode Schur for |1 - sigma| < {obs_d.radius:.6f}")
    print(f"  sufficient group interval:  {bd.group_interval}")
    adm_d = gc.admissible_coupling(*obs_d.port_matrices, net, dt=h, progress=False)
    Kd, _, _ = gc.consensus_gain(plant_d)
    adm_df = gc.admissible_coupling(plant_d.A, plant_d.B, Kd, net, dt=h, progress=False)
    print(f"  group-consensus set, output feedback: {adm_d.group.set}")
    print(f"  group-consensus set, full state:      {adm_df.group.set}")
    print(f"  pattern set, output feedback:         {adm_d.pattern.set}")
    (lo, hi), = bd.group_interval.intervals
    delta_d = 0.5 * (lo + hi)
    k = np.arange(0, 401)
    resp = gc.simulate(*obs_d.port_matrices, net, delta_d, k * h, X0, dt=h,
                       progress=False)
    cg = gc.consensus_groups(resp, net)
    print(f"  delta = {delta_d:.4f}: {cg.n_groups} groups at t = {k[-1] * h:g} s: "
          f"{names(cg.groups)}")
    r_f = rate(gc.modal_stability(plant_d.A, plant_d.B, Kd, net, delta_d, dt=h,
                                  progress=False)) / h
    r_o = rate(gc.modal_stability(*obs_d.port_matrices, net, delta_d, dt=h,
                                  progress=False)) / h
    print(f"  slowest group-consensus rate at delta = {delta_d:.4f}: full state "
          f"{r_f:.4f}, output feedback {r_o:.4f} (1/s), ratio {r_o / r_f:.3f}")
    out = plot_trajectories(resp, net=net, components=[0, 1], one_based=True,
                            time_window=(0, 40))
    out.figure.suptitle(f"Sampled (h = {h}) output feedback, delta = {delta_d:.4g}")
    out.figure.savefig(os.path.join(out_dir, "observer_fig3_sampled.png"), dpi=110)
    plt.close(out.figure)
    print()
    print(f"figures written to {out_dir}: "
          + ", ".join(sorted(f for f in os.listdir(out_dir) if f.startswith("observer"))))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
