"""Design tools at scale: modal_stability, asymptotic_pattern and pattern_vs_coupling,
sparse (operator / quotient) route vs the dense sigma(L-hat) route.

Network: many small clusters (``random_equitable_network(N, 10, n_roots=3,
quotient_degree=4)``: N clusters of 10 agents, a random quotient in which
every cluster hears 4 clusters on average, 3 root clusters), harmonic oscillator agents, ``K`` from
``consensus_gain``, ``delta = 2.5`` (and a 6-point delta grid for the sweep).

* ``modal_stability(..., method="sparse")``: the rightmost poles of the
  error system ``I (x) A - delta L-hat (x) BK`` (Krylov-Schur on L-hat,
  L-hat applied sparse) vs ``method="dense"`` (every eigenvalue of the
  dense L-hat).  Same verdict, abscissa within ``1e-9 |abscissa|``.
* ``asymptotic_pattern`` and ``pattern_vs_coupling`` with ``method="sparse"``
  (groups from the N x N ``L_G`` only, group consensus from the sparse
  modal test) vs ``method="dense"``.  Same groups and verdicts.
* Discrete time (ZOH, h = 0.5, K from the DARE): the same comparison of
  the spectral radius (accuracy only).

Every dense figure is measured on its own fresh copy of the network (no
cache shared between the routes), once (it is the slow side); the sparse
figures are medians of ``--repeat`` runs.  Sizes: ``--quick`` 1000 agents
(accuracy only judged); default 10^4 agents (the issue's size: target 20x);
The default and ``--full`` modes add ``modal_stability`` at 10^5 agents (sparse only; target
under 60 s).

Measured (``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_modal.py --repeat 1``,
2 cores, CI's slow tests on the other): modal_stability 482 s dense vs
0.171 s sparse; asymptotic_pattern 471 s vs 5.2 s (91x); pattern_vs_coupling
341 s vs 11.5 s (30x; 3.9-4.1 s alone); 10^5 agents modal_stability sparse
6.23 s.

Usage: ``python benchmarks/bench_modal.py [--quick|--full]``.
"""

import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np

import control

import _bench
from gcons_control import (
    asymptotic_pattern, consensus_gain, modal_stability,
    pattern_vs_coupling, random_equitable_network)

OSC = (np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([[0.0], [1.0]]))
DELTA = 2.5
DELTAS = [0.05, 0.2, 0.5, 1.0, 2.5, 10.0]


def fresh(net):
    """A new network object with the same data (no cached spectra)."""
    return net.with_clusters(net.clusters)


def once(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def sampled_gain(h):
    sysd = control.c2d(control.ss(*OSC, np.eye(2), 0), h)
    P = control.dare(sysd.A, sysd.B, np.eye(2), np.eye(1))[0]
    Kd = np.linalg.solve(np.eye(1) + sysd.B.T @ P @ sysd.B, sysd.B.T @ P @ sysd.A)
    return sysd, Kd


def main():
    args = _bench.parse_args(__doc__.splitlines()[0])
    mode = "quick" if args.quick else "full" if args.full else "default"
    print(f"# bench_modal ({mode} mode; {_bench.machine_note()})\n")
    A, B = OSC
    K = consensus_gain(A, B)[0]
    n_clusters = 100 if args.quick else 1000
    net = random_equitable_network(n_clusters, 10, seed=1, n_roots=3, quotient_degree=4)
    L = net.n_agents
    dl = dict(dense_limit=net.nonrepresentatives.size + 1)
    rows, targets = [], []

    def sparse_median(fn):
        return _bench.interleaved_medians({"s": fn}, args.repeat)["s"]

    # 1. modal_stability
    ts, _, ms_s = sparse_median(lambda: modal_stability(
        A, B, K, fresh(net), DELTA, method="sparse", progress=False))
    td, ms_d = once(lambda: modal_stability(A, B, K, fresh(net), DELTA, method="dense",
                                            **dl))
    diff = abs(ms_s.abscissa - ms_d.abscissa)
    rows += [[f"modal_stability, L={L}", "dense sigma(L-hat)", _bench.fmt_s(td), "1",
              f"abscissa {ms_d.abscissa:.10g}"],
             ["", "sparse (Krylov-Schur on the error system)", _bench.fmt_s(ts),
              f"{td / ts:.0f}x faster", f"diff {diff:.1e}"]]
    targets += [(f"modal_stability: same verdict, L={L}",
                 ms_s.is_stable == ms_d.is_stable, str(ms_s.is_stable)),
                (f"modal_stability: abscissa diff <= 1e-9 abs(abscissa), L={L}",
                 diff <= 1e-9 * abs(ms_d.abscissa), f"{diff:.1e}"),
                (f"modal_stability sparse >= 20x faster than dense, L={L}",
                 td >= 20 * ts, f"{td / ts:.0f}x", "speed")]

    # 2. asymptotic_pattern
    ts, _, p_s = sparse_median(lambda: asymptotic_pattern(
        A, B, K, fresh(net), DELTA, method="sparse"))
    td, p_d = once(lambda: asymptotic_pattern(A, B, K, fresh(net), DELTA, method="dense",
                                              **dl))
    same = (p_s.groups == p_d.groups and p_s.group_consensus == p_d.group_consensus)
    rows += [[f"asymptotic_pattern, L={L}", "dense sigma(L-hat)", _bench.fmt_s(td), "1",
              f"{p_d.n_groups} groups"],
             ["", "sparse (quotient + error-system test)", _bench.fmt_s(ts),
              f"{td / ts:.0f}x faster", f"same groups: {same}"]]
    targets += [(f"asymptotic_pattern: same groups and verdict, L={L}", same,
                 f"{p_s.n_groups} groups"),
                (f"asymptotic_pattern sparse >= 20x faster than dense, L={L}",
                 td >= 20 * ts, f"{td / ts:.0f}x", "speed")]

    # 3. pattern_vs_coupling over 6 deltas
    ts, _, s_s = sparse_median(lambda: pattern_vs_coupling(
        A, B, K, fresh(net), DELTAS, method="sparse", progress=False))
    td, s_d = once(lambda: pattern_vs_coupling(A, B, K, fresh(net), DELTAS,
                                               method="dense", progress=False, **dl))
    same = (s_s.groups == s_d.groups
            and np.array_equal(s_s.group_consensus, s_d.group_consensus))
    rows += [[f"pattern_vs_coupling ({len(DELTAS)} deltas), L={L}", "dense sigma(L-hat)",
              _bench.fmt_s(td), "1", f"n_groups {s_d.n_groups.tolist()}"],
             ["", "sparse (one L_G Schur form, per-delta test)", _bench.fmt_s(ts),
              f"{td / ts:.0f}x faster", f"same groups: {same}"]]
    targets += [(f"pattern_vs_coupling: same groups and verdicts, L={L}", same,
                 f"{s_s.group_consensus.tolist()}"),
                (f"pattern_vs_coupling sparse >= 20x faster than dense, L={L}",
                 td >= 20 * ts, f"{td / ts:.0f}x", "speed")]

    # 4. discrete time (accuracy): sampled agents, h = 0.5
    small = random_equitable_network(100, 10, seed=2, n_roots=3)
    sysd, Kd = sampled_gain(0.5)
    worst = 0.0
    agree = True
    for d in (0.3, 1.0, 2.5):
        a = modal_stability(sysd, None, Kd, small, d, method="sparse", progress=False)
        b = modal_stability(sysd, None, Kd, small, d, method="dense")
        agree &= a.is_stable == b.is_stable
        worst = max(worst, abs(a.abscissa - b.abscissa) / b.abscissa)
    rows.append([f"discrete (h=0.5), L={small.n_agents}", "sparse vs dense radius", "",
                 "", f"max rel diff {worst:.1e}"])
    targets += [("discrete: same Schur verdicts, L=1000", agree, str(agree)),
                ("discrete: spectral radius rel diff <= 1e-9", worst <= 1e-9,
                 f"{worst:.1e}")]

    # 5. 10^5 agents, sparse only (not in --quick)
    if not args.quick:
        big = random_equitable_network(10_000, 10, seed=1, n_roots=3, quotient_degree=4)
        tb, mb = once(lambda: modal_stability(A, B, K, big, DELTA, method="sparse",
                                              progress=False))
        rows.append([f"modal_stability, L={big.n_agents}", "sparse (1 run)",
                     _bench.fmt_s(tb), "", f"abscissa {mb.abscissa:.10g}, "
                                            f"stable {mb.is_stable}"])
        targets.append((f"modal_stability sparse under 60 s, L={big.n_agents}",
                        tb < 60, _bench.fmt_s(tb), "speed"))
    print(_bench.table(["case", "method", "time", "ratio", "check"], rows))
    return _bench.report(targets, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
