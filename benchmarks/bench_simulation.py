"""Simulation: the default simulate() beside python-control's dense routes.

Agents: the harmonic oscillator ``A = [[0, 1], [-1, 0]]``, ``B = [0, 1]^T``
with the Riccati gain of eq. (16) (n = 2); ``delta = 2``; ``x0`` uniform in
[-1, 1]; t in [0, 20], 1001 points.  Every case is timed side by side in one
run (interleaved medians of 3).

1. L = 1000 in a few large clusters (``random_equitable_network(10, 100)``)
   and in many small ones (250 clusters of 4, every cluster hearing about
   4 random clusters, 3 root clusters): dense ``control.initial_response``
   of the 2000-state ``closed_loop`` vs the default ``simulate()``
   (``method="auto"``); max abs difference of both against
   ``scipy.linalg.expm(M t) x0`` at 6 time points.  Targets: the default
   >= 5x faster than ``initial_response``, takes the Krylov route, and
   differs from expm by <= 1e-8.
2. The same network with an exogenous input per agent, ``u_l(t) = sin(w_l
   t)`` (linear between the time points): ``control.forced_response`` of
   ``closed_loop(..., inputs="agents")`` vs ``simulate(inputs=U,
   input_kind="agents")``; max abs difference between the two (both exact for
   an input linear between the points).
3. Discrete time (agents sampled by ``control.c2d``, h = 0.02 s, K from
   ``control.dlqr``, 1000 steps): at L = 1000 python-control's dense
   ``initial_response`` (``scipy.signal.dlsim``) vs ``simulate(dt=h)`` (the
   sparse recursion), checked against ``matrix_power(M, k) x0``; at L = 1e4
   (20000 states, a dense ``M`` would take 3.2 GB) the recursion beside the
   dense route extrapolated from its L = 1000 run by ``(n L)^2`` per step
   (marked "extrapolated"), and beside a ``scipy.sparse`` CSR loop ``x = M
   x`` (measured), checked against it.
4. L = 1e5, ``outputs="cluster_stats"`` (per-cluster means and max spreads),
   default method, in 100 clusters of 1000 and in 1e4 clusters of 10: each
   of the 3 runs in a fresh subprocess that builds the network and
   simulates; time = median of the simulate calls, peak = the largest
   ``ru_maxrss``.  Targets: < 20 s and < 2 GB.

5. Stiff and growing: ``random_equitable_network(8, 8, seed=103,
   quotient_degree=2.0)`` (64 agents), a random unstable 4-state agent
   (``default_rng(103)``) with its Riccati gain, ``delta`` = 100 and 1000
   (``||M||_1`` up to 3e5), t in [0, 40] on a coarse (41 points) and a
   fine (401 points; 4001 outside ``--quick``) grid and ``[0, 40]``
   alone: the default ``simulate()`` against ``scipy.linalg.expm(M t)
   x0`` at 3 times, relative to ``||x(t)||``.  Target: <= ``rtol =
   1e-10``; time beside dense ``expm(M h)`` products on the coarse grid
   (``expm_multiply`` takes 30 s at ``delta = 100`` and minutes at 1000).
6. The paper's example (Section IV-B: 10 agents, a defective Laplacian,
   the oscillator, delta = 2.5, 1001 points on [0, 40]): the default
   ``simulate()`` beside ``control.initial_response`` of the built
   ``closed_loop`` (construction included, and excluded) and beside
   ``method="krylov"``, 15 interleaved runs.  Targets: the default takes
   the dense route, matches ``initial_response`` to 1e-10 (relative), and is
   within 1.25x of ``initial_response`` with the construction included.

Accuracy targets are judged in every mode, speed and memory outside
``--quick``.

Usage: ``python benchmarks/bench_simulation.py [--quick]`` (``--quick``:
L = 300 for cases 1-3, 1000 for the large discrete run, 1e4 for case 4,
one run each there).
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np
import scipy.linalg

import control

import _bench
from gcons_control import (
    closed_loop, closed_loop_operator, consensus_gain, random_equitable_network, simulate)

A = np.array([[0.0, 1.0], [-1.0, 0.0]])
B = np.array([[0.0], [1.0]])
DELTA = 2.0
H = 0.02


def shapes(L):
    """The two network shapes of case 1 at L agents."""
    return {"few large clusters": random_equitable_network(10, L // 10, seed=0),
            "many small clusters": random_equitable_network(
                L // 4, 4, quotient_degree=4.0, n_roots=3, seed=0)}


def continuous(net, K, t, repeat):
    """Case 1 on one network: rows, targets."""
    L = net.n_agents
    x0 = np.random.default_rng(1).uniform(-1, 1, 2 * L)
    sys_cl = closed_loop(A, B, K, net, DELTA, inputs=None)
    res = _bench.interleaved_medians({
        "initial_response": lambda: control.initial_response(
            sys_cl, timepts=t, initial_state=x0).states,
        "auto": lambda: simulate(A, B, K, net, DELTA, t, x0, progress=False),
    }, repeat)
    M = closed_loop_operator(A, B, K, net, DELTA, kind="csr").toarray()
    idx = [1, 10, 100, 333, 700, 1000]
    ref = np.column_stack([scipy.linalg.expm(M * t[i]) @ x0 for i in idx])
    d_dense = float(np.max(np.abs(np.asarray(res["initial_response"][2])[:, idx] - ref)))
    auto = res["auto"][2]
    d_auto = float(np.max(np.abs(np.asarray(auto.states)[:, idx] - ref)))
    return res["initial_response"][0], res["auto"][0], d_dense, d_auto, auto.params["method"]


def forced(net, K, t, repeat):
    """Case 2: an input per agent."""
    L = net.n_agents
    x0 = np.random.default_rng(1).uniform(-1, 1, 2 * L)
    w = np.random.default_rng(2).uniform(0.5, 2.0, (L, 1))
    U = np.sin(w * t[None, :])
    sys_u = closed_loop(A, B, K, net, DELTA, inputs="agents")
    res = _bench.interleaved_medians({
        "forced_response": lambda: control.forced_response(
            sys_u, timepts=t, inputs=U, initial_state=x0).states,
        "auto": lambda: simulate(A, B, K, net, DELTA, t, x0, inputs=U, input_kind="agents",
                                 progress=False),
    }, repeat)
    ref = np.asarray(res["forced_response"][2])
    auto = res["auto"][2]
    diff = float(np.max(np.abs(np.asarray(auto.states) - ref)) / np.abs(ref).max())
    return res["forced_response"][0], res["auto"][0], diff, auto.params


def sampled():
    sysd = control.c2d(control.ss(A, B, np.eye(2), 0), H)
    Ad, Bd = np.asarray(sysd.A), np.asarray(sysd.B)
    return Ad, Bd, control.dlqr(Ad, Bd, np.eye(2), 1.0)[0]


def discrete_small(net, repeat):
    """Case 3 at L = 1000: dense dlsim vs the recursion."""
    Ad, Bd, Kd = sampled()
    L = net.n_agents
    t = np.arange(1001) * H
    x0 = np.random.default_rng(1).uniform(-1, 1, 2 * L)
    sys_d = closed_loop(Ad, Bd, Kd, net, DELTA, inputs=None, dt=H)
    res = _bench.interleaved_medians({
        "initial_response": lambda: control.initial_response(
            sys_d, timepts=t, initial_state=x0).states,
        "recursion": lambda: simulate(Ad, Bd, Kd, net, DELTA, t, x0, dt=H,
                                      progress=False),
    }, repeat)
    M = np.asarray(sys_d.A)
    idx = [1, 10, 100, 333, 700, 1000]
    ref = np.column_stack([np.linalg.matrix_power(M, k) @ x0 for k in idx])
    d_dense = float(np.max(np.abs(np.asarray(res["initial_response"][2])[:, idx] - ref)))
    rec = res["recursion"][2]
    d_rec = float(np.max(np.abs(np.asarray(rec.states)[:, idx] - ref)))
    return res["initial_response"][0], res["recursion"][0], d_dense, d_rec, rec.params


def discrete_large(L, repeat):
    """Case 3 at L = 1e4: the recursion beside a scipy CSR loop."""
    Ad, Bd, Kd = sampled()
    net = random_equitable_network(10, L // 10, seed=0)
    t = np.arange(1001) * H
    x0 = np.random.default_rng(1).uniform(-1, 1, 2 * L)
    Mcsr = closed_loop_operator(Ad, Bd, Kd, net, DELTA, kind="csr")

    def csr_loop():
        X = np.empty((x0.size, t.size))
        X[:, 0] = x = x0
        for k in range(1, t.size):
            x = Mcsr @ x
            X[:, k] = x
        return X

    res = _bench.interleaved_medians({
        "csr": csr_loop,
        "recursion": lambda: simulate(Ad, Bd, Kd, net, DELTA, t, x0, dt=H, progress=False),
    }, repeat)
    ref = res["csr"][2]
    rel = float(np.max(np.abs(np.asarray(res["recursion"][2].states) - ref))
                / np.abs(ref).max())
    return res["csr"][0], res["recursion"][0], rel


def stiff(delta, t, repeat):
    """Case 5: relative error of the default simulate() against expm."""
    net = random_equitable_network(8, 8, seed=103, quotient_degree=2.0)
    rng = np.random.default_rng(103)
    A4 = rng.standard_normal((4, 4))
    B4 = rng.standard_normal((4, 1))
    K4 = consensus_gain(A4, B4)[0]
    x0 = rng.uniform(-1, 1, (net.n_agents, 4))
    Ms = closed_loop_operator(A4, B4, K4, net, delta, kind="csr")
    M = Ms.toarray()
    def dense_steps():
        # the dense route of a small network: one expm per distinct step
        out, x = [x0.reshape(-1)], x0.reshape(-1)
        for h in np.diff(t):
            x = scipy.linalg.expm(M * h) @ x
            out.append(x)
        return out

    res = _bench.interleaved_medians({
        "auto": lambda: simulate(A4, B4, K4, net, delta, t, x0, progress=False),
        "dense": dense_steps if t.size <= 41 else (lambda: None),
    }, repeat)
    X = np.asarray(res["auto"][2].states)
    err = 0.0
    for i in sorted({1, t.size // 2, t.size - 1}):
        ref = scipy.linalg.expm(M * t[i]) @ x0.reshape(-1)
        err = max(err, float(np.linalg.norm(X[:, i] - ref) / np.linalg.norm(ref)))
    t_dense = res["dense"][0] if t.size <= 41 else math.nan
    return res["auto"][0], t_dense, err, float(abs(Ms).sum(axis=0).max())


def paper_case(repeat):
    """Case 6: the paper's own 20-state example (a defective Laplacian)."""
    from gcons_control import harmonic_oscillator, paper_network, random_initial_state

    Ao, Bo = harmonic_oscillator()
    Ko = consensus_gain(Ao, Bo)[0]
    net = paper_network()
    x0 = random_initial_state(net, 2, seed=0)
    t = np.linspace(0.0, 40.0, 1001)
    built = closed_loop(Ao, Bo, Ko, net, 2.5)
    res = _bench.interleaved_medians({
        "built": lambda: control.initial_response(built, t, x0).states,
        "build+run": lambda: control.initial_response(
            closed_loop(Ao, Bo, Ko, net, 2.5), t, x0).states,
        "auto": lambda: simulate(Ao, Bo, Ko, net, 2.5, t, x0, progress=False),
        "krylov": lambda: simulate(Ao, Bo, Ko, net, 2.5, t, x0, method="krylov",
                                   progress=False),
    }, max(repeat, 15))
    ref = np.asarray(res["built"][2])
    auto = res["auto"][2]
    rel = float(np.max(np.abs(np.asarray(auto.states) - ref)) / np.max(np.abs(ref)))
    return {k: v[0] for k, v in res.items()}, auto.params["method"], rel


def main():
    args = _bench.parse_args(__doc__.splitlines()[0])
    K = consensus_gain(A, B)[0]
    L1 = 300 if args.quick else 1000
    L3 = 1000 if args.quick else 10_000
    L4 = 10_000 if args.quick else 100_000
    t = np.linspace(0.0, 20.0, 1001)
    print(f"# bench_simulation ({'quick' if args.quick else 'default'} mode; "
          f"{_bench.machine_note()})\n")
    rows, targets = [], []
    nets = shapes(L1)
    for shape, net in nets.items():
        t_ir, t_auto, d_ir, d_auto, how = continuous(net, K, t, args.repeat)
        case = f"L={L1} {shape} ({net.n_clusters} clusters), n=2, {t.size} pts"
        rows += [[case, f"control.initial_response (dense {2 * L1} x {2 * L1})",
                  _bench.fmt_s(t_ir), "1", f"{d_ir:.1e} (vs expm)"],
                 [case, f'simulate() default (method="auto" -> {how})', _bench.fmt_s(t_auto),
                  f"{t_ir / t_auto:.1f}x faster", f"{d_auto:.1e} (vs expm)"]]
        targets += [
            (f"default simulate() >= 5x faster than initial_response, L={L1} {shape}",
             t_ir / t_auto >= 5, f"{t_ir / t_auto:.1f}x", "speed"),
            (f"default simulate() takes the Krylov route at L={L1} {shape}", how == "krylov",
             how),
            (f"max abs diff vs dense expm <= 1e-8, L={L1} {shape}", d_auto <= 1e-8,
             f"{d_auto:.1e}"),
        ]
    net = nets["few large clusters"]
    t_fr, t_f, d_f, params = forced(net, K, t, args.repeat)
    case = f"L={L1}, input per agent sin(w_l t), {t.size} pts"
    rows += [[case, "control.forced_response (dense)", _bench.fmt_s(t_fr), "1", "-"],
             [case, f'simulate(inputs=U) default (-> {params["method"]})', _bench.fmt_s(t_f),
              f"{t_fr / t_f:.1f}x faster", f"{d_f:.1e} (relative, vs forced_response)"]]
    targets += [(f"simulate(inputs=U) matches forced_response to 1e-8 (relative) at L={L1}",
                 d_f <= 1e-8, f"{d_f:.1e}"),
                (f"simulate(inputs=U) not slower than forced_response at L={L1}",
                 t_f <= t_fr, f"{t_fr / t_f:.1f}x", "speed")]
    t_dd, t_dr, d_dd, d_dr, _ = discrete_small(net, args.repeat)
    case = f"L={L1}, discrete (c2d h={H}), 1000 steps"
    rows += [[case, f"control.initial_response (dense dlsim {2 * L1} x {2 * L1})",
              _bench.fmt_s(t_dd), "1", f"{d_dd:.1e} (vs matrix powers)"],
             [case, 'simulate(dt=h) (method="auto" -> recursion)', _bench.fmt_s(t_dr),
              f"{t_dd / t_dr:.1f}x faster", f"{d_dr:.1e} (vs matrix powers)"]]
    targets += [(f"discrete simulate() matches matrix powers to 1e-10 at L={L1}",
                 d_dr <= 1e-10, f"{d_dr:.1e}"),
                (f"discrete simulate() >= 5x faster than dense dlsim at L={L1}",
                 t_dd / t_dr >= 5, f"{t_dd / t_dr:.1f}x", "speed")]
    t_csr, t_big, rel = discrete_large(L3, args.repeat)
    t_dense_est = t_dd * (L3 / L1) ** 2
    case = f"L={L3:.0e}, discrete (c2d h={H}), 1000 steps"
    rows += [[case, f"dense dlsim ({2 * L3} x {2 * L3}, {(2 * L3) ** 2 * 8 / 2**30:.1f} GB)",
              f"{_bench.fmt_s(t_dense_est)} (extrapolated, not run)", "1", "-"],
             [case, "scipy.sparse CSR loop x = M x", _bench.fmt_s(t_csr),
              f"{t_dense_est / t_csr:.0f}x faster", "reference"],
             [case, "simulate(dt=h) (recursion)", _bench.fmt_s(t_big),
              f"{t_dense_est / t_big:.0f}x faster", f"{rel:.1e} (relative, vs CSR)"]]
    targets += [(f"discrete simulate() matches the CSR loop to 1e-12 at L={L3:.0e}",
                 rel <= 1e-12, f"{rel:.1e}"),
                (f"discrete simulate() within 1.5x of the CSR loop at L={L3:.0e}",
                 t_big <= 1.5 * t_csr, f"{t_big / t_csr:.2f}x", "speed")]
    big = {"100 clusters of 1000": (L4 // 1000, 1000),
           "many small: clusters of 10": (L4 // 10, 10)}
    details = []
    for label, (N, size) in big.items():
        runs = [run_big(N, size) for _ in range(1 if args.quick else args.repeat)]
        t_b = float(np.median([r["sim_s"] for r in runs]))
        peak = max(r["peak_mb"] for r in runs)
        rows.append([f"L={L4:.0e} ({label}), n=2, {t.size} pts, cluster_stats",
                     f'simulate() (-> {runs[0]["params"]["method"]})', _bench.fmt_s(t_b), "",
                     f"final max spread {runs[0]['final_spread']:.1e}"
                     f"; peak RSS {peak:.0f} MB"])
        details.append(f"L={L4:.0e} {label}: {runs[0]['params']}; network build "
                       f"{runs[0]['build_s']:.2f} s")
        targets += [(f"L={L4:.0e} {label}: cluster outputs < 20 s", t_b < 20,
                     _bench.fmt_s(t_b), "speed"),
                    (f"L={L4:.0e} {label}: peak RSS < 2 GB", peak < 2048, f"{peak:.0f} MB",
                     "memory")]
    fine = 401 if args.quick else 4001
    for delta in (100.0, 1000.0):
        for label, ts in (("41 pts", np.linspace(0, 40, 41)),
                          (f"{fine} pts", np.linspace(0, 40, fine)),
                          ("[0, 40]", np.array([0.0, 40.0]))):
            t_a, t_e, err, norm1 = stiff(delta, ts, 1 if args.quick else args.repeat)
            case = (f"stiff: L=64, unstable 4-state agent, delta={delta:g} "
                    f"(||M||_1 = {norm1:.1e}), t in [0, 40], {label}")
            rows += [[case, "simulate() default", _bench.fmt_s(t_a), "1",
                      f"{err:.1e} (relative, vs expm)"],
                     [case, "dense expm(M h) per step (256 x 256)",
                      "-" if math.isnan(t_e) else _bench.fmt_s(t_e),
                      "-" if math.isnan(t_e) else f"{t_e / t_a:.2f}", "-"]]
            targets.append(((f"stiff delta={delta:g}, {label}: within rtol = 1e-10 "
                             "relative to ||x(t)||"), err <= 1e-10, f"{err:.1e}"))
    tp, how_p, rel_p = paper_case(args.repeat)
    case = "paper's example (L=10, defective L), n=2, 1001 pts"
    rows += [[case, "control.initial_response (built closed_loop)", _bench.fmt_s(tp["built"]),
              "1", "reference"],
             [case, "control.initial_response(closed_loop(...)) (building it too)",
              _bench.fmt_s(tp["build+run"]), f"{tp['built'] / tp['build+run']:.2f}x", "-"],
             [case, f'simulate() default (method="auto" -> {how_p})', _bench.fmt_s(tp["auto"]),
              f"{tp['built'] / tp['auto']:.2f}x", f"{rel_p:.1e} (relative)"],
             [case, 'simulate(method="krylov")', _bench.fmt_s(tp["krylov"]),
              f"{tp['built'] / tp['krylov']:.2f}x", "-"]]
    targets += [("paper's example: the default takes the dense route", how_p ==
                 "initial_response", how_p),
                ("paper's example: default matches initial_response to 1e-10", rel_p <= 1e-10,
                 f"{rel_p:.1e}"),
                ("paper's example: default within 1.25x of initial_response(closed_loop(...))",
                 tp["auto"] <= 1.25 * tp["build+run"],
                 f"{tp['auto'] / tp['build+run']:.2f}x", "speed")]
    print(_bench.table(["case", "method", "median of 3", "ratio", "accuracy"], rows))
    for line in details:
        print(line)
    return _bench.report(targets, quick=args.quick)


def run_big(N, size):
    quotient = "" if size >= 1000 else ", quotient_degree=4.0, n_roots=3"
    L = N * size
    code = (
        "import numpy as np\n"
        "from gcons_control import consensus_gain, random_equitable_network, simulate\n"
        "A = np.array([[0.0, 1.0], [-1.0, 0.0]]); B = np.array([[0.0], [1.0]])\n"
        "K = consensus_gain(A, B)[0]\n"
        f"t0 = _T(); net = random_equitable_network({N}, {size}{quotient}, seed=0); t1 = _T()\n"
        f"x0 = np.random.default_rng(1).uniform(-1, 1, {2 * L})\n"
        "t = np.linspace(0.0, 20.0, 1001)\n"
        f"t2 = _T(); r = simulate(A, B, K, net, {DELTA}, t, x0, outputs='cluster_stats', "
        "progress=False)\n"
        "t3 = _T()\n"
        "N = net.n_clusters\n"
        "p = {k: v for k, v in r.params.items()}\n"
        "print(json.dumps({'sim_s': t3 - t2, 'build_s': t1 - t0, 'peak_mb': _peak_mb(),"
        " 'params': p, 'final_spread': float(r.outputs[2 * N:, -1].max())}))\n")
    return _bench.run_child(code)


if __name__ == "__main__":
    sys.exit(main())
