"""The agent path: a 4-state observer-based agent given as a python-control system.

An agent given as a ``control.StateSpace`` with a network port goes through
the same large-network routes as the paper's ``(A, B, K)`` arrays: its
port matrices ``(A, B_w, C_z)`` are exactly those arrays.  This script
measures, side by side in one run, each tool on the observer-based agent of
:func:`gcons_control.observer_protocol` (the paper's harmonic oscillators
measuring their position only, ``C = [1, 0]``: plant and observer, 4 states)
passed two ways:

* as the agent, ``gc.agent_port(obs.sys, inputs="w", outputs="z")``;
* as its port matrices, ``*obs.port_matrices`` (the ``(A, B, K)`` form,
  whose speed targets the other scripts pin against dense routes).

Cases: ``modal_stability`` (the sparse modal route at scale) and
``simulate(outputs="cluster_stats")`` (the Krylov route) on random equitable
networks of clusters of 10 with a random quotient: 10^4 and 10^5 agents by
default, 10^6 with ``--full``, 10^3 with ``--quick``.

Targets: the agent path gives the same answers as the arrays (accuracy,
judged in every mode) and costs at most 1.25x the arrays path (speed,
judged in the default and ``--full`` modes), so every speed target of
``bench_modal.py`` and ``bench_simulation.py`` holds for such an agent.

Usage: ``python benchmarks/bench_agent.py [--quick|--full] [--repeat N]``.
"""

import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import _bench  # noqa: E402

import gcons_control as gc  # noqa: E402

#: Largest cost of the agent path relative to the arrays path.
RATIO_TARGET = 1.25
DELTA = 2.5


def observer_agent():
    """The observer-based agent of the paper's oscillators with ``C = [1, 0]``."""
    A, B = gc.harmonic_oscillator()
    obs = gc.observer_protocol(A, B, [[1.0, 0.0]])
    return obs, gc.agent_port(obs.sys, inputs="w", outputs="z")


def measure(n_agents, repeat):
    obs, port = observer_agent()
    arrays = obs.port_matrices
    net = gc.random_equitable_network(n_agents // 10, 10, seed=0)
    x0 = gc.random_initial_state(net, 4, seed=1)
    t = np.linspace(0, 5, 51)
    jobs = {
        "modal_stability": (
            lambda: gc.modal_stability(*arrays, net, DELTA, progress=False),
            lambda: gc.modal_stability(port, net, DELTA, progress=False),
            lambda a, b: (a.is_stable == b.is_stable
                          and np.allclose(a.abscissa, b.abscissa, rtol=1e-12, atol=0))),
        "simulate (cluster_stats)": (
            lambda: gc.simulate(*arrays, net, DELTA, t, x0, outputs="cluster_stats",
                                progress=False),
            lambda: gc.simulate(port, net, DELTA, t, x0, outputs="cluster_stats",
                                progress=False),
            lambda a, b: np.array_equal(np.asarray(a.outputs), np.asarray(b.outputs))),
    }
    out = {}
    for name, (f_arrays, f_agent, same) in jobs.items():
        res = _bench.interleaved_medians({"arrays": f_arrays, "agent": f_agent}, repeat)
        out[name] = (res["arrays"][0], res["agent"][0],
                     same(res["arrays"][2], res["agent"][2]))
    return net.n_agents, out


def main():
    args = _bench.parse_args(__doc__.splitlines()[0])
    sizes = [1_000] if args.quick else [10_000, 100_000, 1_000_000] if args.full \
        else [10_000, 100_000]
    mode = "quick" if args.quick else "full" if args.full else "default"
    print(f"# bench_agent: a 4-state observer-based agent as a python-control system "
          f"({mode} mode; {_bench.machine_note()})\n")
    rows, targets = [], []
    for size in sizes:
        n, out = measure(size, args.repeat)
        for name, (t_arr, t_ag, same) in out.items():
            ratio = t_ag / t_arr
            rows.append([f"L={n:.0e}, n=4", name, _bench.fmt_s(t_arr), _bench.fmt_s(t_ag),
                         f"{ratio:.2f}", same])
            targets.append((f"{name}: agent path = arrays path, L={n:.0e}", same, str(same)))
            targets.append((f"{name}: agent path <= {RATIO_TARGET:g}x arrays path, "
                            f"L={n:.0e}", ratio <= RATIO_TARGET, f"{ratio:.2f}x", "speed"))
    print(_bench.table(["network", "tool", "arrays (A, B_w, C_z)", "agent_port(sys)",
                        "agent / arrays", "same answer"], rows))
    return _bench.report(targets, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
