"""Spectral: dense eigvals of the n L x n L closed loop vs L eigenvalues + n x n blocks,
and dense vs ARPACK min Re lambda(L-hat).

1. Closed-loop poles of eq. (4): ``control.ss(M).poles()`` (dense LAPACK on
   the ``n L x n L`` matrix; what ``closed_loop(...).poles()`` does) vs
   ``modal_stability(..., modes="laplacian", method="dense")`` (eigenvalues
   of the ``L x L`` Laplacian plus batched ``n x n`` eigenproblems ``A -
   delta lambda BK``; the ``n_zero`` zero eigenvalues of L, counted by
   Lemma 1, contribute the poles of ``A`` itself, so the abscissa of (4)
   is ``max(ms.abscissa, max Re eig(A))`` when ``ms.n_zero > 0``).
   n = 2: harmonic oscillator; n = 6: a chain of three oscillators (frequencies 1, 1.5, 2)
   with two inputs. L = 1000 for n = 2. For n = 6 the dense 6000 x 6000 eigenproblem
   takes minutes on 2 cores, so the default mode uses L = 250 (1500 states),
   ``--full`` L = 1000 (dense measured once).
2. ``min Re lambda(L-hat)`` (bound (17)): dense LAPACK on L-hat vs ARPACK
   ``eigs(which="SR")`` on the L-hat LinearOperator (iterative), through
   ``gcons_control.graph.spectral.min_re_reduced_eigenvalue``, at L = 3000 (dense
   measured once in the default mode, 3 runs with ``--full``) and L = 1e4
   (ARPACK only; the dense time there is *estimated* as (L / 3000)^3 times the
   L = 3000 one, marked "est.").

3. ``min Re lambda(L-hat)`` at scale: ``random_equitable_network(C,
   1000, seed=1)`` with C = 1000 clusters of 1000 (1e6 agents; ``--quick``: 30
   clusters), the default route (``min_re_reduced_eigenvalue(net)``: L-hat's
   blocks that the quotient's Gershgorin bound cannot exclude, dense or by
   ARPACK on their union, graph/_invariant.py) against the first release's
   route (every block: dense LAPACK up to 1500 rows, ARPACK ``eigs(which="SR",
   k=6, ncv=20, tol=0)`` above), run once each on fresh networks.  The
   first release's route is measured at 100 clusters of 1000 in the default
   mode and at the full size with ``--full`` (about 4 minutes).

Every timed figure is a median of 3 interleaved runs unless marked.

Usage: ``python benchmarks/bench_spectral.py [--quick|--full]``.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np

import control

import _bench
from gcons_control import (
    ClusteredNetwork, closed_loop_operator, consensus_gain, min_re_reduced_eigenvalue, modal_stability,
    random_equitable_network)

OSC = (np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([[0.0], [1.0]]))


def six_state():
    A = np.zeros((6, 6))
    for k, w in enumerate((1.0, 1.5, 2.0)):       # distinct frequencies
        A[2 * k, 2 * k + 1], A[2 * k + 1, 2 * k] = w, -w
    A[1, 2] = A[3, 4] = 0.3                        # couple the oscillators
    B = np.zeros((6, 2))
    B[1, 0] = B[5, 1] = 1.0
    return A, B


def modal_abscissa(A, B, K, net, delta):
    """Abscissa of the whole closed loop (4) from its modes."""
    ms = modal_stability(A, B, K, net, delta, modes="laplacian", method="dense")
    return max(ms.abscissa, float(np.max(np.linalg.eigvals(A).real))) if ms.n_zero \
        else ms.abscissa


def poles_case(A, B, L, repeat, delta=2.0):
    K = consensus_gain(A, B)[0]
    net = random_equitable_network(10, L // 10, seed=0)
    M = closed_loop_operator(A, B, K, net, delta, kind="csr").toarray()
    nst = M.shape[0]
    sysd = control.ss(M, np.zeros((nst, 1)), np.zeros((1, nst)), 0)
    res = _bench.interleaved_medians({
        "dense": lambda: float(np.max(sysd.poles().real)),
        "blocks": lambda: modal_abscissa(A, B, K, net, delta),
    }, repeat)
    return res, nst


def main():
    args = _bench.parse_args(__doc__.splitlines()[0])
    mode = "quick" if args.quick else "full" if args.full else "default"
    print(f"# bench_spectral ({mode} mode; {_bench.machine_note()})\n")
    rows, targets = [], []
    L_n2 = 300 if args.quick else 1000
    L_n6 = 100 if args.quick else (1000 if args.full else 250)
    rep_n6 = 1 if args.full else args.repeat
    for (A, B), L, rep in ((OSC, L_n2, args.repeat), (six_state(), L_n6, rep_n6)):
        res, nst = poles_case(A, B, L, rep)
        td, tb = res["dense"][0], res["blocks"][0]
        agree = abs(res["dense"][2] - res["blocks"][2])
        note = "" if rep == 3 else f" ({rep} run)"
        rows.append([f"poles of (4), L={L}, n={A.shape[0]} ({nst} states)",
                     f"dense eigvals {nst} x {nst}{note}", _bench.fmt_s(td), "1", ""])
        rows.append(["", "eig(L) + L blocks n x n", _bench.fmt_s(tb),
                     f"{td / tb:.1f}x faster", f"|abscissa diff| {agree:.1e}"])
        targets.append((f"blocks: same abscissa as dense, L={L}, n={A.shape[0]}",
                        agree < 1e-6, f"diff {agree:.1e}"))
        targets.append((f"blocks faster than dense, L={L}, n={A.shape[0]}",
                        td > tb, f"{td / tb:.1f}x", "speed"))
    # min Re lambda(L-hat)
    sizes = (1000, 3000) if args.quick else (3000, 10_000)
    dense_rep = args.repeat if (args.full or args.quick) else 1
    t_dense_small = None
    for L in sizes:
        net = random_equitable_network(10, L // 10, seed=1)
        W_, lab_ = net.adjacency, net.labels

        def fresh():                     # the network keeps its results: time fresh copies
            return ClusteredNetwork(W_, lab_)
        cases = {"sparse": lambda: min_re_reduced_eigenvalue(fresh(), method="sparse")}
        res = _bench.interleaved_medians(cases, args.repeat)
        ts, vs = res["sparse"][0], res["sparse"][2]
        if L == sizes[0]:
            rd = _bench.interleaved_medians(
                {"dense": lambda: min_re_reduced_eigenvalue(fresh(), method="dense")}, dense_rep)
            td, vd = rd["dense"][0], rd["dense"][2]
            t_dense_small = td
            diff = abs(float(vd) - float(vs))
            note = "" if dense_rep == 3 else f" ({dense_rep} run)"
            rows.append([f"min Re lambda(L-hat), L={L}", f"dense LAPACK{note}",
                         _bench.fmt_s(td), "1", f"value {float(vd):.6g}"])
            rows.append(["", "ARPACK eigs(SR), iterative", _bench.fmt_s(ts),
                         f"{td / ts:.0f}x faster",
                         f"|diff| {diff:.1e}, residual {vs.residual:.1e}"])
            targets.append((f"ARPACK: same value as dense, L={L}",
                            diff <= 1e-6 * abs(float(vd)), f"diff {diff:.1e}"))
            targets.append((f"ARPACK faster than dense, L={L}", ts < td,
                            f"{td / ts:.0f}x", "speed"))
        else:
            est = t_dense_small * (L / sizes[0]) ** 3
            rows.append([f"min Re lambda(L-hat), L={L}", "dense LAPACK (not run)",
                         f"est. {_bench.fmt_s(est)}", "", f"(L/{sizes[0]})^3 scaling"])
            rows.append(["", "ARPACK eigs(SR), iterative", _bench.fmt_s(ts),
                         f"est. {est / ts:.0f}x faster",
                         f"value {float(vs):.6g}, residual {vs.residual:.1e}"])
            targets.append((f"ARPACK converged with small residual, L={L}",
                            vs.residual <= 1e-8 * net.max_in_degree,
                            f"residual {vs.residual:.1e}"))
    scale_rows, scale_targets = min_re_at_scale(args)
    rows += scale_rows
    targets += scale_targets
    print(_bench.table(["case", "method", "median of 3", "ratio", "check"], rows))
    return _bench.report(targets, quick=args.quick)


def first_release_min_re(net):
    """The first release's route: every strong-component block of L-hat,
    dense up to 1500 rows, ARPACK which="SR" above."""
    from gcons_control.graph import spectral
    return spectral._least_real(net, "reduced", "auto", None)[0]


def min_re_at_scale(args):
    big = 30 if args.quick else 1000
    base = big if (args.quick or args.full) else 100
    rows, targets = [], []
    net = random_equitable_network(big, 1000, seed=1)
    t = _bench.interleaved_medians(
        {"new": lambda: min_re_reduced_eigenvalue(net, progress=False)}, 1)
    tn, v = t["new"][0], t["new"][2]
    rows.append([f"min Re lambda(L-hat), {net.n_agents:.0e} agents, {big} clusters of 1000",
                 "pruned blocks + ARPACK on their union (default)", _bench.fmt_s(tn),
                 "", f"value {float(v):.10g}, {v.method}, residual {v.residual:.1e}"])
    targets.append((f"min Re lambda(L-hat) at {net.n_agents:.0e} agents in under 60 s",
                    tn < 60.0, _bench.fmt_s(tn), "speed"))
    net_b = random_equitable_network(base, 1000, seed=1)
    tb = _bench.interleaved_medians({"old": lambda: first_release_min_re(net_b)}, 1)
    vb = tb["old"][2]
    if base == big:
        vn, tn_b = float(v), tn
    else:
        tt = _bench.interleaved_medians(
            {"new": lambda: min_re_reduced_eigenvalue(random_equitable_network(
                base, 1000, seed=1), progress=False)}, 1)
        vn, tn_b = float(tt["new"][2]), tt["new"][0]
        rows.append([f"min Re lambda(L-hat), {net_b.n_agents:.0e} agents, {base} clusters "
                     "of 1000", "pruned blocks + ARPACK on their union (default)",
                     _bench.fmt_s(tn_b), "", f"value {vn:.10g}"])
    diff = abs(vn - vb)
    rows.append(["" if base == big else "", "first release: every block, dense <= 1500 "
                 "rows, ARPACK SR above (1 run)", _bench.fmt_s(tb["old"][0]),
                 f"{tb['old'][0] / tn_b:.1f}x slower", f"value {vb:.10g}, |diff| {diff:.1e}"])
    targets.append((f"min Re lambda(L-hat): same value as the first release's route, "
                    f"{net_b.n_agents:.0e} agents", diff <= 1e-8 * abs(vb), f"diff {diff:.1e}"))
    targets.append((f"min Re lambda(L-hat): faster than the first release's route, "
                    f"{net_b.n_agents:.0e} agents", tn_b < tb["old"][0],
                    f"{tb['old'][0] / tn_b:.1f}x", "speed"))
    return rows, targets


if __name__ == "__main__":
    sys.exit(main())
