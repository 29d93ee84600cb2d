"""Compose gcons_control's closed loop with python-control
=======================================================

Usage::

    python examples/compose_control.py [OUTPUT_DIR]

The closed loop of eq. (4) is an ordinary ``control.StateSpace``, so every
python-control tool applies to it.  Its signals are labelled so that
python-control's range syntax selects one agent: ``x_<node>[j]`` (states),
``u_<node>[k]`` / ``u_<cluster>[k]`` (inputs), ``mean_<cluster>[j]`` and
``e_<node>[j]`` (outputs).  On the paper's network (Section IV-B,
``delta = 2.5``) this script

1. selects outputs (the agents' positions ``x_l[0]``) and calls
   ``control.initial_response`` directly,
2. adds an exogenous input per agent (``closed_loop(..., inputs="agents")``)
   and pushes a step disturbance into one agent with
   ``control.forced_response``: a cluster loses intra-cluster consensus only
   if the disturbance reaches its members unequally (C3 cannot be reached
   at all; C2 and C5 are reached, but evenly),
3. pushes the same disturbance into *every* agent of that cluster through
   its leader input (``inputs="clusters"``): the group consensus manifold
   is invariant (Assumption 1), so intra-cluster consensus survives,
4. shapes the disturbance with a first-order filter through
   ``control.interconnect``, selecting two agents' states by their signal
   ranges (``"team.x_7[0:2]"``),
5. runs the intra-cluster error system (9) with ``control.initial_response``
   and checks its poles against ``modal_stability``,
6. draws the Bode plot of a cluster mean against a leader input
   (``closed_loop(..., inputs="clusters", outputs="cluster_means")``) and
   checks it against the quotient system (I (x) A - delta L_G (x) BK),
7. samples the agents (``control.c2d``, h = 0.1 s, K from the discrete
   Riccati equation: ``consensus_gain`` of the discrete agent, which
   carries its ``dt``; the same K as ``control.dlqr``)
   and simulates the discrete closed loop, against python-control's own
   ``initial_response`` of the discrete ``closed_loop``.

The Bode plot is written to ``OUTPUT_DIR/cluster_mean_bode.png`` (default
``figures/``).
"""

import os
import sys


import matplotlib.pyplot as plt
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order

import control as ct

import gcons_control as gc


def intra_cluster_errors(states, net, n):
    """max_l ||x_l - mean of its cluster|| at the last time, per cluster."""
    X = np.asarray(states)[:, -1].reshape(net.n_agents, n)
    return [float(np.max(np.linalg.norm(X[list(c)] - X[list(c)].mean(axis=0), axis=1)))
            for c in net.cluster_positions]


def show_errors(title, errs):
    print(f"{title}: " + ", ".join(f"C{i + 1} {e:.1e}" for i, e in enumerate(errs)))


def main(out_dir="figures"):
    net = gc.paper_network()
    A, B = gc.harmonic_oscillator()
    n, L = A.shape[0], net.n_agents
    K, _, _ = gc.consensus_gain(A, B)
    delta = 2.5
    x0 = gc.random_initial_state(net, n, seed=0).ravel()
    T = np.linspace(0, 60, 1201)

    # 1. output selection + control.initial_response
    sys = gc.closed_loop(A, B, K, net, delta, inputs="agents", name="team")
    print(f"closed loop: {sys.nstates} states, {sys.ninputs} inputs "
          f"({sys.input_labels[0]}, ...), {sys.noutputs} outputs")
    positions = sys[[f"x_{l}[0]" for l in net.nodes], :]       # agents by name, 1..10
    resp = ct.initial_response(positions, T, x0)
    final = np.asarray(resp.outputs)[:, -1]
    groups = gc.consensus_groups(final[:, None], net)
    print(f"1. initial_response of the {positions.noutputs} positions: "
          f"{groups.n_groups} groups {[[f'C{i + 1}' for i in g] for g in groups.groups]}")

    # 2. a step disturbance on one agent (the paper's agent 7, in C4; row 6)
    agent = 7
    row = net.nodes.index(agent)
    U = np.zeros((sys.ninputs, T.size))
    U[sys.find_input(f"u_{agent}[0]"), T >= 10] = 0.5
    resp = ct.forced_response(sys, T, U, x0)
    errs = intra_cluster_errors(resp.states, net, n)
    show_errors(f"2. step 0.5 into agent {agent} only, intra-cluster errors at "
                f"t = {T[-1]:g} s", errs)
    # which agents can the disturbance reach? (csgraph entry (i, j) = edge i -> j)
    W = sp.csr_array(net.adjacency)
    reached = set(breadth_first_order(W.T, row, directed=True,
                                      return_predecessors=False).tolist())
    tol = 1e-6 * np.abs(np.asarray(resp.states)[:, -1]).max()
    fmt = lambda cs: ", ".join(f"C{i + 1}" for i in cs) or "none"  # noqa: E731
    split = [i for i, e in enumerate(errs) if e > tol]
    unreached = [i for i, c in enumerate(net.cluster_positions) if not reached & set(c)]
    intact = [i for i in range(net.n_clusters) if i not in split and i not in unreached]
    print(f"   split: {fmt(split)}; not reachable from agent {agent}: "
          f"{fmt(unreached)}; reached but intact: {fmt(intact)} (the disturbance "
          "reaches all their members equally)")

    # 3. the same disturbance on every agent of the cluster of agent 7: its
    #    leader input u_<cluster>[0] (inputs="clusters")
    leader = gc.closed_loop(A, B, K, net, delta, inputs="clusters", name="leaders")
    cluster = int(net.labels[row])
    name = net.cluster_names[cluster]                   # the paper's C1..C5
    U = np.zeros((leader.ninputs, T.size))
    U[leader.find_input(f"u_{name}[0]"), T >= 10] = 0.5
    resp = ct.forced_response(leader, T, U, x0)
    errs = intra_cluster_errors(resp.states, net, n)
    show_errors(f"3. step 0.5 into all of {name} (leader input u_{name}[0]), "
                "intra-cluster errors", errs)
    print(f"   largest error {max(errs):.1e}: a cluster-wise input keeps the group "
          "consensus manifold invariant")

    # 4. a filtered disturbance through control.interconnect; the outputs are
    #    two agents' states, selected by their signal ranges
    filt = ct.tf2ss(ct.tf([1.0], [1.0, 1.0]), inputs="w", outputs=f"u_{agent}[0]",
                    name="filter")
    ic = ct.interconnect([sys, filt], inplist=["w"], inputs=["w"],
                         outlist=[f"team.x_{agent}[0:2]", f"team.x_{agent + 1}[0:2]"],
                         outputs=["a[0]", "a[1]", "b[0]", "b[1]"],
                         check_unused=False, name="team+filter")
    step = ct.step_response(ic, T)
    y = np.asarray(step.outputs).reshape(4, -1)
    gap = y[0] - y[2]                            # x_1 of agent 7 minus agent 8
    print(f"4. interconnect: {ic.nstates} states, outputs {ic.noutputs} "
          f"(team.x_{agent}[0:2], team.x_{agent + 1}[0:2]); unit step through 1/(s+1) "
          f"into agent {agent}: final gap x_1,7 - x_1,8 = {gap[-1]:.4f}")

    # 5. the error system (9) and its poles
    err_sys = gc.error_system(A, B, K, net, delta)
    e0 = (np.asarray(net.lemma2_transform().T_inv) @ x0.reshape(L, n))[net.n_clusters:]
    resp = ct.initial_response(err_sys, T, e0.ravel())
    e = np.asarray(resp.outputs)
    print(f"5. error system: {err_sys.nstates} states, max |e| {np.abs(e[:, 0]).max():.3f} "
          f"at t = 0 -> {np.abs(e[:, -1]).max():.1e} at t = {T[-1]:g} s")
    ms = gc.modal_stability(A, B, K, net, delta)
    p1 = np.sort_complex(np.asarray(err_sys.poles()))
    p2 = np.sort_complex(ms.all_poles())
    print(f"   poles of error_system == modal_stability poles: "
          f"{bool(np.allclose(p1, p2, atol=1e-8))} (abscissa {ms.abscissa:.4f})")

    # 6. a cluster-mean Bode plot: C5's mean position from C1's leader input
    means = gc.closed_loop(A, B, K, net, delta, inputs="clusters", outputs="cluster_means")
    siso = means["mean_C5[0]", "u_C1[0]"]
    w = np.logspace(-2, 1, 401)                 # (w = 1 rad/s, the agents' pole, avoided)
    fr = ct.frequency_response(siso, w)
    os.makedirs(out_dir, exist_ok=True)
    plt.figure()
    ct.bode_plot(siso, w, title="C5 mean position from C1's leader input")
    path = os.path.join(out_dir, "cluster_mean_bode.png")
    plt.savefig(path, dpi=100)
    plt.close("all")
    LG = np.asarray(net.quotient_laplacian)
    Aq = np.kron(np.eye(net.n_clusters), A) - delta * np.kron(LG, B @ K)
    Bq = np.kron(np.eye(net.n_clusters), B)
    G_q = np.array([np.linalg.solve(1j * wk * np.eye(Aq.shape[0]) - Aq, Bq)[8, 0] for wk in w])
    mag = fr.magnitude.ravel()
    g = [abs(complex(np.squeeze(siso(1j * wk)))) for wk in (0.1, 3.0)]
    print(f"6. Bode of mean_C5[0] from u_C1[0] ({path}): |G| = {g[0]:.4g} at 0.1 rad/s, "
          f"{g[1]:.4g} at 3 rad/s, a resonance at 1 rad/s (the agents' own motion, "
          f"which the group follows); equals the quotient system's: "
          f"{bool(np.allclose(mag, np.abs(G_q), rtol=1e-8))}")

    # 7. sampled agents: control.c2d, the discrete Riccati gain, dt carried along
    h = 0.1
    agent_d = ct.c2d(ct.ss(A, B, np.eye(n), 0), h)
    Kd, _, _ = gc.consensus_gain(agent_d)           # control.dare: (R + B'PB)^-1 B'PA
    assert np.allclose(Kd, ct.dlqr(agent_d.A, agent_d.B, np.eye(n), 1.0)[0])
    sys_d = gc.closed_loop(agent_d, None, Kd, net, delta, inputs=None)
    radius = np.sort(np.abs(sys_d.poles()))[::-1]
    Td = np.arange(0, 601) * h
    resp_d = gc.simulate(agent_d, None, Kd, net, delta, Td, x0)
    ref_d = ct.initial_response(sys_d, Td, x0)
    same = np.allclose(resp_d.states, ref_d.states, atol=1e-9)
    cg = gc.consensus_groups(resp_d)
    print(f"7. sampled agents (c2d, h = {h:g} s): closed loop dt = {sys_d.dt}, "
          f"{int(np.sum(radius > 1 - 1e-9))} poles on the unit circle, the others within "
          f"{radius[radius <= 1 - 1e-9].max():.4f}; {cg.n_groups} groups at t = {Td[-1]:g} s "
          f"{[[f'C{i + 1}' for i in g] for g in cg.groups]}; simulate == "
          f"control.initial_response: {bool(same)}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
