"""Measure the crossover of ``simulate(method="auto")``: dense vs Krylov.

Times ``simulate(..., method="initial_response")`` (python-control's dense
``initial_response`` of the ``n L``-state closed loop) against
``simulate(..., method="krylov")`` on uniform grids of 1001 points on
[0, 20], ``delta = 2``, Riccati gains, random equitable networks
(``random_equitable_network``, 2 clusters below L = 10, 5 above), for

* n = 1 (``x' = 0.5 x + u``), n = 2 (harmonic oscillator), n = 3 (an
  unstable chain), L = 4 .. 30 (the small end);
* n = 2, L = 5 .. 1000 and n = 6 (three coupled oscillators, two inputs),
  L = 5 .. 500 (the large end).

Each figure is the median CPU time (``time.process_time``) of interleaved
runs, with one BLAS thread (set ``OPENBLAS_NUM_THREADS=1``; on a shared
machine multithreaded BLAS on tiny matrices measures the load, not the
methods).  The result is ``gcons_control._tolerances.AUTO_SIMULATION_STATES``:
the state counts ``lo <= n L <= hi`` where the dense route is faster.

Usage: ``OPENBLAS_NUM_THREADS=1 python benchmarks/measure_simulate_crossover.py
[--inputs | --discrete | --defective] [--few]`` (about 5 minutes; ``--few``: n = 2 and
the small end of the other agents).  Not part of ``bench_all.py``: it measures a constant,
it has no target.

``--inputs`` measures ``gcons_control._tolerances.AUTO_FORCED_STATES`` instead:
the same cases with an exogenous input per agent (``inputs="agents"``),
``u_l(t) = sin(w_l t)`` (a new linear piece at every time point, the
Krylov integrator's worst case: one augmented Arnoldi process per
interval), dense ``control.forced_response`` against the Krylov
integrator.  ``--discrete`` measures ``AUTO_DISCRETE_STATES``: the agents
sampled with ``control.c2d`` (h = 0.02), K from ``control.dlqr``, 1001
steps, python-control's dense ``initial_response`` (``scipy.signal.dlsim``)
against the sparse recursion.

``--defective`` measures the same two routes on defective Laplacians, where
the Krylov window's small eigendecomposition fails and every time point
needs its own ``expm``: the paper's network (``paper_network()``, delta =
2.5, the user's case) and ``k`` disjoint copies of it (L = 10 k), and
cluster chains (clusters of 2, ``a -> b`` inside each, both nodes of a
cluster hearing 0.5 from the first node of the one before: Jordan blocks
of L of the chain's length); n = 1, 2, 6, 8 .. 600 states.  Each row says
whether ``L`` is defective by the route's own test
(``_routes.laplacian_defective``: ``cond(V) > DEFECTIVE_COND_LIMIT``).
"""

import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import numpy as np

import gcons_control as gc
from gcons_control.graph.generators import random_equitable_network


def agent(n):
    if n == 1:
        A, B = np.array([[0.5]]), np.array([[1.0]])
    elif n == 2:
        A, B = np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([[0.0], [1.0]])
    elif n == 3:
        A = np.array([[0, 1, 0], [0, 0, 1], [-1, -1, -1.0]]) + 0.6 * np.eye(3)
        B = np.array([[0.0], [0.0], [1.0]])
    else:
        A = np.zeros((6, 6))
        for k, w in enumerate((1.0, 1.5, 2.0)):
            A[2 * k, 2 * k + 1], A[2 * k + 1, 2 * k] = w, -w
        A[1, 2] = A[3, 4] = 0.3
        B = np.zeros((6, 2))
        B[1, 0] = B[5, 1] = 1.0
    return A, B, gc.consensus_gain(A, B)[0]


def network(L):
    if L < 10:
        return random_equitable_network(2, [L // 2, L - L // 2], seed=0)
    return random_equitable_network(5, L // 5, seed=0)


def paper_copies(k):
    """``k`` disjoint copies of the paper's network (one cluster set each)."""
    base = gc.paper_network()
    W = np.kron(np.eye(k), base.adjacency)
    clusters = [[10 * c + p for p in cl] for c in range(k) for cl in base.cluster_positions]
    return gc.ClusteredNetwork(W, clusters, convention="in")


def cluster_chain(L):
    """Clusters {2c, 2c+1}, ``2c -> 2c+1`` weight 1 inside each, both nodes of
    cluster c hearing 0.5 from node 2(c-1): equitable, defective."""
    P = L // 2
    src = [2 * c for c in range(P)]
    dst = [2 * c + 1 for c in range(P)]
    wts = [1.0] * P
    for c in range(1, P):
        src += [2 * (c - 1)] * 2
        dst += [2 * c, 2 * c + 1]
        wts += [0.5, 0.5]
    return gc.ClusteredNetwork.from_edges(src, dst, wts, [c // 2 for c in range(2 * P)])


def defective_network(shape, L):
    return paper_copies(L // 10) if shape == "paper" else cluster_chain(L)


def measure(n, L, repeat, mode="initial", shape=None):
    A, B, K = agent(n)
    net = network(L) if shape is None else defective_network(shape, L)
    delta = 2.5 if shape == "paper" else 2.0
    t = np.linspace(0.0, 20.0, 1001)
    x0 = np.random.default_rng(1).uniform(-1, 1, (net.n_agents, n))
    kw, fast = {}, "krylov"
    if mode == "inputs":
        w = np.random.default_rng(2).uniform(0.5, 2.0, (net.n_agents * B.shape[1], 1))
        kw = dict(U=np.sin(w * t[None, :]), inputs="agents")
    elif mode == "discrete":
        import control

        h = 0.02
        sysd = control.c2d(control.ss(A, B, np.eye(n), 0), h)
        A, B = np.asarray(sysd.A), np.asarray(sysd.B)
        K = control.dlqr(A, B, np.eye(n), np.eye(B.shape[1]))[0]
        t = np.arange(1001) * h
        kw, fast = dict(dt=h), "recursion"
    calls = {m: (lambda m=m: gc.simulate(A, B, K, net, delta, t, x0, method=m,
                                         dense_limit=10**5, progress=False, **kw))
             for m in ("initial_response", fast)}
    for fn in calls.values():
        fn()
    runs = {m: [] for m in calls}
    for _ in range(repeat if n * L <= 1200 else 3):
        for m, fn in calls.items():
            t0 = time.process_time()
            fn()
            runs[m].append(time.process_time() - t0)
    med = {m: statistics.median(v) for m, v in runs.items()}
    return net.n_agents, med["initial_response"], med[fast]


def main():
    mode = ("inputs" if "--inputs" in sys.argv else
            "discrete" if "--discrete" in sys.argv else "initial")
    if "--defective" in sys.argv:
        defective_main()
        return
    other = "recursion" if mode == "discrete" else "krylov"
    print(f"# mode: {mode}")
    print(f"| n | L | states | initial_response | {other} | dense / {other} |")
    print("|---|---|---|---|---|---|")
    cases = ([(n, L, 15) for n in (1, 2, 3) for L in (4, 6, 8, 10, 12, 16, 20, 30)]
             + [(2, L, 9) for L in (50, 75, 100, 150, 200, 300, 500, 700, 1000)]
             + [(6, L, 7) for L in (5, 10, 20, 30, 40, 50, 75, 100, 200, 300, 500)])
    if "--few" in sys.argv:     # n = 2, and the small end of the other agents
        cases = [c for c in cases if c[0] == 2 or c[1] in (4, 10, 30)]
    if mode == "inputs":        # dense forced_response: about a minute per run at 2000
        cases = [c for c in cases if c[0] * c[1] <= 1400]
    for n, L, rep in cases:
        L, td, tk = measure(n, L, rep, mode)
        print(f"| {n} | {L} | {n * L} | {td * 1e3:.3g} ms | {tk * 1e3:.3g} ms | "
              f"{td / tk:.2f} |", flush=True)


def defective_main():
    from gcons_control._routes import laplacian_defective

    print("# mode: defective")
    print("| shape | n | L | states | defective | initial_response | krylov | dense / krylov |")
    print("|---|---|---|---|---|---|---|---|")
    cases = ([("paper", n, 10 * k) for n in (1, 2, 6) for k in (1, 2, 3, 5, 10, 15, 20, 30)]
             + [("chain", n, L) for n in (1, 2, 6)
                for L in (4, 6, 10, 12, 16, 20, 30, 50, 100, 150, 200, 300)])
    if "--few" in sys.argv:
        cases = [c for c in cases if c[1] == 2]
    for shape, n, L in cases:
        if n * L > 600:
            continue
        defective = laplacian_defective(defective_network(shape, L).laplacian)
        L, td, tk = measure(n, L, 9 if n * L <= 300 else 5, shape=shape)
        print(f"| {shape} | {n} | {L} | {n * L} | {defective} | {td * 1e3:.3g} ms | "
              f"{tk * 1e3:.3g} ms | {td / tk:.2f} |", flush=True)


if __name__ == "__main__":
    main()
