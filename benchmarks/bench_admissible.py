"""Admissible coupling at scale: the discrete-time exact admissible set.

``admissible_coupling(agent, None, K, net)`` with the harmonic oscillator
sampled at ``h = 0.1`` (zero-order hold, ``control.c2d``) and its discrete
Riccati gain, on ``random_equitable_network(N, 10, quotient_degree=0.9)``
(``N`` clusters of 10 agents, a random sparse quotient with one root), against
the dense route a user would otherwise take: the dense eigenvalues of the
``9N x 9N`` L-hat and of ``L_G`` (``numpy.linalg.eigvals``), then
``mode_coupling_set(..., dt=h)`` for every eigenvalue (one of each conjugate
pair) and the intersection of the sets.

The package's route computes sigma(L-hat) block by block over the strong
components of L-hat (its block-triangular form), once per network, removes
repeated and conjugate modes, and computes the pattern part from the
``L_G`` modes only.  Each timed call is given a freshly built network (so
no cached spectrum is reused between runs).

Sizes: ``--quick`` 1000 agents (both routes measured); default 10^4 agents
(1000 clusters of 10) for the package, the dense route measured at 3000
agents and *estimated* at 10^4 as ``t_eig (9000 / 2700)^3 + t_modes x
(modes at 10^4 / modes at 3000)`` (marked "est."); ``--full`` measures the
dense route at 10^4 once.

Usage: ``python benchmarks/bench_admissible.py [--quick|--full]``.
"""

import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np

import control

import _bench
from gcons_control import (
    ClusteredNetwork, admissible_coupling, consensus_gain, harmonic_oscillator,
    paper_network, random_equitable_network)
from gcons_control.protocol.admissible import (
    CouplingIntervals, mode_coupling_set)

H = 0.1


def agent_and_gain(h=H):
    A, B = harmonic_oscillator()
    agent = control.c2d(control.ss(A, B, np.eye(2), 0), h)
    return agent, consensus_gain(agent)[0]


def network_factory(n_clusters, seed=1):
    net = random_equitable_network(n_clusters, 10, quotient_degree=0.9, seed=seed)
    W, labels = net.adjacency, np.asarray(net.labels)
    return lambda: ClusteredNetwork(W, labels)


def _dense(M):
    return M.toarray() if hasattr(M, "toarray") else np.asarray(M, dtype=float)


def dense_route(agent, K, net):
    """Dense eigenvalues of L-hat and L_G, then one mode set per eigenvalue."""
    t0 = time.perf_counter()
    lam = np.linalg.eigvals(_dense(net.reduced_laplacian_sparse()))
    lq = np.linalg.eigvals(_dense(net.quotient_laplacian))
    f_g = net.quotient_spanning_forest_size()
    lq = lq[np.argsort(np.abs(lq))][f_g:]                 # Lemma 1: f_G zeros
    t_eig = time.perf_counter() - t0
    group = CouplingIntervals(((0.0, math.inf),))
    for z in lam[lam.imag >= 0]:
        group = group.intersection(mode_coupling_set(agent, None, K, z).set)
    pattern = group
    for z in lq[lq.imag >= 0]:
        pattern = pattern.intersection(mode_coupling_set(agent, None, K, z).set)
    n_modes = int(np.count_nonzero(lam.imag >= 0) + np.count_nonzero(lq.imag >= 0))
    return group, pattern, t_eig, n_modes


def fast_route(agent, K, net):
    res = admissible_coupling(agent, None, K, net, progress=False)
    return res.group.set, res.pattern.set, len(res.group.modes) + len(res.pattern.modes)


def same_sets(a, b, rtol=1e-9):
    if len(a.intervals) != len(b.intervals):
        return False, math.inf
    worst = 0.0
    for (p, q), (r, s) in zip(a.intervals, b.intervals):
        for x, y in ((p, r), (q, s)):
            if x == y:
                continue
            worst = max(worst, abs(x - y) / max(abs(x), abs(y)))
    return worst <= rtol, worst


def main():
    args = _bench.parse_args(__doc__.splitlines()[0])
    mode = "quick" if args.quick else "full" if args.full else "default"
    print(f"# bench_admissible ({mode} mode; {_bench.machine_note()})\n")
    rows, targets = [], []
    agent, K = agent_and_gain()

    # the sampled paper example (reference numbers of examples/discrete_time.py)
    res = admissible_coupling(agent_and_gain(0.5)[0], None, agent_and_gain(0.5)[1],
                              paper_network(), progress=False)
    sup = res.group.set.supremum
    targets.append(("sampled paper example h=0.5: group set (0, 1.828722)",
                    abs(sup / 1.828722 - 1) < 1e-5 and res.group.set.infimum == 0,
                    f"{res.group.set}"))

    small = 100 if args.quick else 300
    big = None if args.quick else 1000
    rep = 1 if args.quick else args.repeat

    # both routes measured at the small size
    make = network_factory(small)
    t = _bench.interleaved_medians({
        "dense": lambda: dense_route(agent, K, make()),
        "fast": lambda: fast_route(agent, K, make()),
    }, rep)
    td, tf = t["dense"][0], t["fast"][0]
    g_d, p_d, t_eig_small, modes_small = t["dense"][2]
    g_f, p_f, _ = t["fast"][2]
    ok_g, err_g = same_sets(g_d, g_f)
    ok_p, err_p = same_sets(p_d, p_f)
    L = small * 10
    note = "" if rep == 3 else f" ({rep} run)"
    rows.append([f"L={L} ({small} clusters of 10), dt={H}",
                 f"dense eigvals + {modes_small} mode sets{note}", _bench.fmt_s(td), "1",
                 f"group {g_d}"])
    rows.append(["", "admissible_coupling (blocks, cached)", _bench.fmt_s(tf),
                 f"{td / tf:.1f}x faster", f"group {g_f}, pattern {p_f}"])
    targets.append((f"same group set as the dense route, L={L}", ok_g,
                    f"max rel. diff {err_g:.1e}"))
    targets.append((f"same pattern set as the dense route, L={L}", ok_p,
                    f"max rel. diff {err_p:.1e}"))
    targets.append((f"faster than the dense route, L={L}", tf < td,
                    f"{td / tf:.1f}x", "speed"))

    if big is not None:
        make_big = network_factory(big)
        tb = _bench.interleaved_medians({"fast": lambda: fast_route(agent, K, make_big())},
                                        args.repeat)
        t_fast = tb["fast"][0]
        g_b, p_b, _ = tb["fast"][2]
        Lb = big * 10
        if args.full:
            t0 = time.perf_counter()
            g_db, p_db, t_eig_big, modes_big = dense_route(agent, K, make_big())
            t_dense = time.perf_counter() - t0
            label, est = "dense eigvals + mode sets (1 run)", ""
            ok_gb, err_gb = same_sets(g_db, g_b)
            targets.append((f"same group set as the dense route, L={Lb}", ok_gb,
                            f"max rel. diff {err_gb:.1e}"))
            ok_pb, err_pb = same_sets(p_db, p_b)
            targets.append((f"same pattern set as the dense route, L={Lb}", ok_pb,
                            f"max rel. diff {err_pb:.1e}"))
        else:
            nb = make_big()
            # modes of the dense route at 10^4: one per eigenvalue with Im >= 0
            from gcons_control.graph.spectral import eigenvalues
            modes_big = int(np.count_nonzero(eigenvalues(nb, "reduced").imag >= 0)
                            + np.count_nonzero(eigenvalues(nb, "quotient", nonzero=True).imag >= 0))
            n_small, n_big = small * 9, big * 9
            t_modes_small = td - t_eig_small
            t_dense = (t_eig_small * (n_big / n_small) ** 3
                       + t_modes_small * modes_big / max(modes_small, 1))
            label, est = "dense eigvals + mode sets (not run)", "est. "
        rows.append([f"L={Lb} ({big} clusters of 10), dt={H}", label,
                     f"{est}{_bench.fmt_s(t_dense)}", "1",
                     "" if est == "" else f"(9N)^3 eig scaling from L={L}"])
        rows.append(["", "admissible_coupling (blocks, cached)", _bench.fmt_s(t_fast),
                     f"{est}{t_dense / t_fast:.0f}x faster",
                     f"group {g_b}, pattern {p_b}"])
        targets.append((f"admissible set at L={Lb} at least 5x faster than the dense route",
                        t_dense >= 5 * t_fast, f"{est}{t_dense / t_fast:.0f}x", "speed"))
        targets.append((f"group set at L={Lb} bounded and nonempty",
                        (not g_b.is_empty) and g_b.is_bounded, f"{g_b}"))

    print(_bench.table(["case", "method", "median", "ratio", "result"], rows))
    return _bench.report(targets, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
