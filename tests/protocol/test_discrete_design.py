"""Discrete time in the design layer: the gain from the discrete
Riccati equation, the discrete coupling bounds (Hengster-Movric et al. 2013)
and the exact admissible sets (Schur instead of Hurwitz).

Expected values come from independent derivations: the Riccati recursion
iterated to its fixed point (not control.dare), the scalar closed form, the
printed reference numbers of the sampled paper example, and brute force
(spectral radii of the full Kronecker closed-loop matrix over a grid of
couplings, refined by bisection).
"""

import warnings

import control
import numpy as np
import pytest

from gcons_control.exceptions import (
    DimensionError,
    HurwitzWarning,
    SamplingWarning,
    ParameterError,
)
from gcons_control.protocol.design import consensus_gain, is_stabilizable

# the discrete-time matrices here are arbitrary ones (negative or complex
# eigenvalues at more than 1 rad per step, which no sampling of a continuous
# agent gives): the SamplingWarning they draw is right for a user and beside
# the point here (its own tests: tests/protocol/test_seams_sampling.py)
pytestmark = pytest.mark.filterwarnings("ignore::gcons_control.exceptions.SamplingWarning")

OSC_A = np.array([[0.0, 1.0], [-1.0, 0.0]])
OSC_B = np.array([[0.0], [1.0]])


def sampled_oscillator(h):
    """ZOH samples of the harmonic oscillator in closed form:
    Ad = [[cos h, sin h], [-sin h, cos h]], Bd = [[1 - cos h], [sin h]]."""
    c, s = np.cos(h), np.sin(h)
    return np.array([[c, s], [-s, c]]), np.array([[1 - c], [s]])


def riccati_recursion(A, B, Q, R, iters=20000):
    """The discrete Riccati difference equation iterated from P = Q to its
    fixed point (value iteration of the LQ problem), independent of dare."""
    P = np.array(Q, float)
    for _ in range(iters):
        G = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
        Pn = A.T @ P @ A - A.T @ P @ B @ G + Q
        if np.linalg.norm(Pn - P) <= 1e-15 * np.linalg.norm(Pn):
            P = Pn
            break
        P = Pn
    K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    return K, P


# ---------------------------------------------------------------------------
# the discrete gain
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("h", [0.05, 0.1, 0.5])
def test_gain_of_sampled_oscillator_matches_riccati_recursion(h):
    Ad, Bd = sampled_oscillator(h)
    K, P, _ = consensus_gain(Ad, Bd, dt=h)
    Kr, Pr = riccati_recursion(Ad, Bd, np.eye(2), np.eye(1))
    np.testing.assert_allclose(P, Pr, rtol=1e-9)
    np.testing.assert_allclose(K, Kr, rtol=1e-9, atol=1e-12)
    assert np.allclose(P, P.T)
    assert np.max(np.abs(np.linalg.eigvals(Ad - Bd @ K))) < 1


def test_statespace_agent_carries_dt():
    sysd = control.c2d(control.ss(OSC_A, OSC_B, np.eye(2), 0), 0.5)
    Ad, Bd = sampled_oscillator(0.5)
    np.testing.assert_allclose(sysd.A, Ad, atol=1e-12)
    K1, P1, _ = consensus_gain(sysd)
    K2, P2, _ = consensus_gain(Ad, Bd, dt=0.5)
    K3, _, _ = consensus_gain(Ad, Bd, dt=True)
    np.testing.assert_allclose(K1, K2, rtol=1e-10)
    np.testing.assert_allclose(K2, K3, rtol=0, atol=0)
    # consistent explicit dt is accepted, a different one is refused
    np.testing.assert_allclose(consensus_gain(sysd, dt=0.5)[0], K1)
    with pytest.raises(ParameterError, match="disagrees"):
        consensus_gain(sysd, dt=0.1)
    with pytest.raises(ParameterError, match="B must be None"):
        consensus_gain(sysd, Bd)
    # a continuous model is continuous: the paper's K
    K, _, _ = consensus_gain(control.ss(OSC_A, OSC_B, np.eye(2), 0))
    np.testing.assert_allclose(K, [[0.414214, 1.352193]], atol=1e-6)


@pytest.mark.parametrize("a,b,q,r", [(2.0, 1.0, 1.0, 1.0), (-1.5, 0.3, 2.0, 0.5),
                                     (1.0, 2.0, 0.1, 3.0), (1e3, 1e-2, 1e4, 1e-3)])
def test_scalar_closed_form(a, b, q, r):
    # p solves b^2 p^2 + (r - a^2 r - q b^2) p - q r = 0 (positive root)
    c1 = r - a * a * r - q * b * b
    p = (-c1 + np.sqrt(c1 * c1 + 4 * b * b * q * r)) / (2 * b * b)
    k = b * p * a / (r + b * b * p)
    K, P, _ = consensus_gain([[a]], [[b]], Q=[[q]], R=[[r]], dt=1.0)
    np.testing.assert_allclose(P, [[p]], rtol=1e-9)
    np.testing.assert_allclose(K, [[k]], rtol=1e-9)


def test_random_agents_match_recursion():
    rng = np.random.default_rng(3)
    for n, m in [(3, 1), (4, 2), (5, 2)]:
        A = rng.normal(size=(n, n))
        A *= 1.3 / max(abs(np.linalg.eigvals(A)))     # unstable, radius 1.3
        B = rng.normal(size=(n, m))
        M = rng.normal(size=(n, n))
        Q = M @ M.T + 0.5 * np.eye(n)
        R = np.diag(rng.uniform(0.5, 2.0, m))
        K, P, _ = consensus_gain(A, B, Q, R, dt=0.2)
        Kr, Pr = riccati_recursion(A, B, Q, R)
        np.testing.assert_allclose(P, Pr, rtol=1e-8)
        np.testing.assert_allclose(K, Kr, rtol=1e-8, atol=1e-10)


def test_discrete_input_checks():
    Ad, Bd = sampled_oscillator(0.1)
    with pytest.raises(ParameterError, match="Q must be positive definite.*smallest eigenvalue"):
        consensus_gain(Ad, Bd, Q=np.diag([1.0, 0.0]), dt=0.1)
    with pytest.raises(ParameterError, match="R must be positive definite.*-1"):
        consensus_gain(Ad, Bd, R=[[-1.0]], dt=0.1)
    with pytest.raises(ParameterError, match="Q must be symmetric"):
        consensus_gain(Ad, Bd, Q=[[1.0, 0.5], [0.0, 1.0]], dt=0.1)
    with pytest.raises(DimensionError):
        consensus_gain(Ad, np.ones((3, 1)), dt=0.1)
    with pytest.raises(ParameterError, match="dt"):
        consensus_gain(Ad, Bd, dt=-0.1)
    with pytest.raises(ParameterError, match="dt"):
        consensus_gain(Ad, Bd, dt="fast")


def test_discrete_stabilizability_is_the_unit_circle():
    B = np.array([[0.0], [1.0]])
    # z = -1 uncontrollable: unstable in discrete time (not in continuous)
    A = np.diag([-1.0, 0.5])
    assert is_stabilizable(A, B)                  # continuous: -1 is stable
    assert not is_stabilizable(A, B, dt=0.1)
    with pytest.raises(ParameterError, match="unit circle"):
        consensus_gain(A, B, dt=0.1)
    # z = 0.5 uncontrollable: stable in discrete time, unstable in continuous
    A = np.diag([0.5, -2.0])
    assert not is_stabilizable(A, B)
    assert is_stabilizable(A, B, dt=True)
    K, P, _ = consensus_gain(A, B, dt=True)
    assert np.max(np.abs(np.linalg.eigvals(A - B @ K))) < 1
    # a unit-circle mode z = 1 uncontrollable is not stabilizable
    with pytest.raises(ParameterError):
        consensus_gain(np.diag([1.0, 2.0]), B, dt=1.0)


def test_schur_agent_warns_in_discrete_time():
    with pytest.warns(HurwitzWarning, match="Schur"):
        consensus_gain([[0.5]], [[1.0]], dt=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", HurwitzWarning)
        # Hurwitz but not Schur; a negative real eigenvalue is no sampled real pole
        with pytest.warns(SamplingWarning, match="continuous-time"):
            consensus_gain([[-1.5]], [[1.0]], dt=1.0)


def test_gain_is_unchanged_by_weight_scale():
    # Q, R -> c Q, c R leaves K unchanged and scales P by c
    Ad, Bd = sampled_oscillator(0.3)
    K1, P1, _ = consensus_gain(Ad, Bd, dt=0.3)
    K2, P2, _ = consensus_gain(Ad, Bd, Q=1e6 * np.eye(2), R=[[1e6]], dt=0.3)
    np.testing.assert_allclose(K2, K1, rtol=1e-9)
    np.testing.assert_allclose(P2, 1e6 * P1, rtol=1e-9)


# ---------------------------------------------------------------------------
# brute-force oracles (plain numpy, independent of the package's spectra)
# ---------------------------------------------------------------------------

import math  # noqa: E402

from gcons_control import ClusteredNetwork, paper_network  # noqa: E402
from gcons_control.exceptions import DenseTooLargeError, NotConsensusableError  # noqa: E402
from gcons_control.protocol.admissible import (  # noqa: E402
    admissible_coupling,
    mode_coupling_set,
)
from gcons_control.protocol.design import coupling_bounds  # noqa: E402
from tests.references import (  # noqa: E402
    PAPER_CLUSTERS,
    paper_adjacency,
    random_consensusable_network,
    ref_forest_size,
    ref_laplacian,
    ref_reduced_laplacian,
)


def _radii(Ms):
    return np.abs(np.linalg.eigvals(Ms)).max(axis=-1)


def group_radius(A, BK, W, clusters, deltas):
    """Spectral radius of the full discrete error system
    I (x) A - delta L-hat (x) BK (L-hat from the paper's formulas)."""
    Lh = ref_reduced_laplacian(W, [list(c) for c in clusters])
    big = np.kron(np.eye(Lh.shape[0]), A)[None] - \
        np.asarray(deltas)[:, None, None] * np.kron(Lh, BK)[None]
    return _radii(big)


def pattern_radius(A, BK, W, deltas):
    """Spectral radius of I (x) A - delta L (x) BK - Pi_0 (x) A, Pi_0 the
    spectral projector of L at 0 (numpy eig, f eigenvalues nearest 0 with
    f the forest size by networkx): its eigenvalues are 0 on the zero modes
    and those of A - delta lambda BK for the nonzero lambda."""
    L = ref_laplacian(W)
    w, V = np.linalg.eig(L)
    f = ref_forest_size(W)
    z = np.argsort(np.abs(w))[:f]
    Pi = (V[:, z] @ np.linalg.inv(V)[z, :]).real
    base = np.kron(np.eye(L.shape[0]), A) - np.kron(Pi, A)
    big = base[None] - np.asarray(deltas)[:, None, None] * np.kron(L, BK)[None]
    return _radii(big)


def bisect_edge(f, lo, hi, iters=60):
    """The point in (lo, hi) where f(d) = rho - 1 changes sign."""
    flo = f(lo) < 1
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if (f(mid) < 1) == flo:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def brute_intervals(rho_of, dmax, n=3000):
    """Intervals of {d in (0, dmax) : rho(d) < 1} from a dense grid, the
    edges refined by bisection of the spectral radius."""
    d = np.linspace(dmax / n, dmax, n)
    r = rho_of(d)
    s = r < 1
    edges = []
    for i in np.flatnonzero(np.diff(s.astype(int))):
        edges.append(bisect_edge(lambda x: rho_of(np.array([x]))[0], d[i], d[i + 1]))
    out, start = [], (0.0 if s[0] else None)
    for e in edges:
        if start is None:
            start = e
        else:
            out.append((start, e))
            start = None
    if start is not None:
        out.append((start, math.inf))
    return out


def assert_same_intervals(got, want, rtol=1e-6):
    got = [tuple(iv) for iv in got]
    assert len(got) == len(want), (got, want)
    for (a, b), (c, d) in zip(got, want):
        assert a == pytest.approx(c, rel=rtol, abs=rtol * max(d if np.isfinite(d) else 1, 1e-300))
        if math.isinf(d):
            assert math.isinf(b) or b > 1e3 * c
        else:
            assert b == pytest.approx(d, rel=rtol)


def sampled_agent(h):
    Ad, Bd = sampled_oscillator(h)
    K, _, _ = consensus_gain(Ad, Bd, dt=h)
    return Ad, Bd, K


# ---------------------------------------------------------------------------
# the sampled paper example: the printed reference numbers
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("h,sup", [(0.05, 14.39226), (0.1, 7.387540), (0.5, 1.828722)])
def test_sampled_paper_example_reference_intervals(h, sup):
    agent = control.c2d(control.ss(OSC_A, OSC_B, np.eye(2), 0), h)
    K, _, _ = consensus_gain(agent)
    res = admissible_coupling(agent, None, K, paper_network())
    for part in (res.group, res.pattern):
        assert len(part.intervals) == 1
        lo, hi = part.intervals[0]
        assert lo == 0.0
        assert hi == pytest.approx(sup, rel=1e-5)
        assert math.isnan(part.paper_bound) and not part.paper_bound_valid
    assert 0.4587 in res
    assert res.dt == h and "Schur" in str(res)
    assert "bounded" in res.group.conservatism_note
    # the brute force agrees to bisection accuracy
    W = paper_adjacency()
    BK = agent.B @ K
    rho = lambda d: group_radius(agent.A, BK, W, PAPER_CLUSTERS, d)  # noqa: E731
    want = brute_intervals(rho, 1.5 * sup, n=600)
    assert_same_intervals(res.group.intervals, want, rtol=1e-8)


def test_paper_delta_2_5_fails_for_long_sampling_periods():
    W = paper_adjacency()
    Ad, Bd, K = sampled_agent(0.5)
    r = group_radius(Ad, Bd @ K, W, PAPER_CLUSTERS, [2.5])[0]
    assert r == pytest.approx(1.724, abs=1e-3)
    assert 2.5 not in admissible_coupling(Ad, Bd, K, paper_network(), dt=0.5)
    for h, ok in [(0.3345, True), (0.3347, False)]:        # threshold h = 0.33460
        Ad, Bd, K = sampled_agent(h)
        res = admissible_coupling(Ad, Bd, K, paper_network(), dt=h)
        assert (2.5 in res) is ok
        assert bool(group_radius(Ad, Bd @ K, W, PAPER_CLUSTERS, [2.5])[0] < 1) is ok


# ---------------------------------------------------------------------------
# random networks and random agents against brute force
# ---------------------------------------------------------------------------

def _random_discrete_agent(rng, n, m, riccati):
    A = rng.normal(size=(n, n))
    A *= rng.uniform(1.0, 1.3) / max(abs(np.linalg.eigvals(A)))
    B = rng.normal(size=(n, m))
    K, _, _ = consensus_gain(A, B, dt=True)
    if not riccati:     # a perturbed gain: not the Riccati design
        K = K * (1 + 0.4 * rng.normal(size=K.shape))
    return A, B, K


@pytest.mark.parametrize("seed", range(6))
def test_random_networks_and_agents_against_brute_force(seed):
    net, rng = random_consensusable_network(seed, sizes=(3, 2, 2, 1))
    W = np.asarray(net.adjacency.toarray() if hasattr(net.adjacency, "toarray")
                   else net.adjacency)
    clusters = [list(c) for c in net.cluster_positions]
    n, m = [(2, 1), (3, 1), (3, 2)][seed % 3]
    A, B, K = _random_discrete_agent(rng, n, m, riccati=seed % 2 == 0)
    res = admissible_coupling(A, B, K, net, dt=0.1, progress=False)
    BK = B @ K
    for part, rho in [(res.group, lambda d: group_radius(A, BK, W, clusters, d)),
                      (res.pattern, lambda d: pattern_radius(A, BK, W, d))]:
        top = part.set.supremum if not part.is_empty else 1.0
        top = 1.0 if not np.isfinite(top) else top
        want = brute_intervals(rho, 2.0 * top, n=800)
        assert_same_intervals(part.intervals, want, rtol=1e-6)


def test_disconnected_mode_set_built_by_hand():
    # companion agent: A - d BK has the characteristic polynomial
    # z^3 - (1.7 - 1.3 d) z^2 + 0.6 d z - (0.5 - 0.4 d); Schur on two
    # separate pieces, about (0.521, 1.857) U (2.391, 2.908)
    A = np.array([[0.0, 1, 0], [0, 0, 1], [0.5, 0, 1.7]])
    B = np.array([[0.0], [0], [1]])
    K = np.array([[0.4, 0.6, 1.3]])
    BK = B @ K

    def rho(d):
        return _radii(A[None] - np.asarray(d)[:, None, None] * BK[None])

    want = brute_intervals(rho, 4.0, n=4000)
    assert len(want) == 2
    got = mode_coupling_set(A, B, K, 1.0, dt=1.0)
    assert_same_intervals(got.intervals, want, rtol=1e-9)
    assert got.crossings == pytest.approx([e for iv in want for e in iv], rel=1e-9)
    # lambda = 2 halves every end
    half = mode_coupling_set(A, B, K, 2.0, dt=1.0)
    assert_same_intervals(half.intervals, [(a / 2, b / 2) for a, b in want], rtol=1e-9)
    # a network whose L-hat has the eigenvalues 1 and 1.1: the group set is
    # the intersection of the scaled pieces, still two intervals
    W = np.array([[0, 1.0, 0, 0], [0, 0, 0, 0], [0.55, 0.55, 0, 0],
                  [0.55, 0.55, 0, 0]], float)
    W[1, 0] = 1.0
    W[0, 1] = 0.0
    W[3, 2] = 0.0
    net = ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")
    lam = np.sort(np.linalg.eigvals(ref_reduced_laplacian(W, [[0, 1], [2, 3]])).real)
    res = admissible_coupling(A, B, K, net, dt=1.0)
    big = lambda d: group_radius(A, BK, W, [[0, 1], [2, 3]], d)  # noqa: E731
    want = brute_intervals(big, 4.0 / lam.min(), n=3000)
    assert len(want) == 2
    assert_same_intervals(res.group.intervals, want, rtol=1e-8)


@pytest.mark.parametrize("c", [1e-3, 7.0, 1e4])
def test_discrete_sets_scale_by_one_over_c(c):
    net, rng = random_consensusable_network(11, sizes=(2, 3, 2))
    A, B, K = _random_discrete_agent(rng, 2, 1, riccati=True)
    W = net.adjacency
    net_c = ClusteredNetwork(W * c, [list(x) for x in net.cluster_positions], convention="in")
    r1 = admissible_coupling(A, B, K, net, dt=1.0)
    r2 = admissible_coupling(A, B, K, net_c, dt=1.0)
    for p1, p2 in [(r1.group, r2.group), (r1.pattern, r2.pattern)]:
        assert len(p1.intervals) == len(p2.intervals)
        for (a, b), (x, y) in zip(p1.intervals, p2.intervals):
            assert x == pytest.approx(a / c, rel=1e-9, abs=0)
            assert y == pytest.approx(b / c, rel=1e-9)
    b1 = coupling_bounds(A, B, net, dt=1.0)
    b2 = coupling_bounds(A, B, net_c, dt=1.0)
    for i1, i2 in [(b1.group_interval, b2.group_interval),
                   (b1.pattern_interval, b2.pattern_interval)]:
        for (a, b), (x, y) in zip(i1.intervals, i2.intervals):
            assert x == pytest.approx(a / c, rel=1e-12)
            assert y == pytest.approx(b / c, rel=1e-12)


def test_discrete_mode_set_checks():
    Ad, Bd, K = sampled_agent(0.1)
    with pytest.raises(ParameterError, match="dt"):
        mode_coupling_set(Ad, Bd, K, 1.0, dt=-1)
    # lambda = 0: constant A, not Schur (on the unit circle)
    assert mode_coupling_set(Ad, Bd, K, 0.0, dt=0.1).set.is_empty
    assert mode_coupling_set([[0.5]], [[1.0]], [[1.0]], 0.0, dt=1).intervals == \
        ((0.0, math.inf),)
    # complex lambda: |2 - d (1 + j)| < 1 has no solution; |2 - d (1 + 0.2j)|
    # < 1 iff 1.04 d^2 - 4 d + 3 < 0
    assert mode_coupling_set([[2.0]], [[1.0]], [[1.0]], 1 + 1j, dt=1).set.is_empty
    got = mode_coupling_set([[2.0]], [[1.0]], [[1.0]], 1 + 0.2j, dt=1).intervals
    r = np.sort(np.roots([1.04, -4, 3]))
    assert len(got) == 1 and got[0] == pytest.approx(tuple(r), rel=1e-10)


# ---------------------------------------------------------------------------
# the discrete bound of Hengster-Movric, You, Lewis & Xie (2013)
# ---------------------------------------------------------------------------

def ref_radius(A, B, Q, R):
    """r from the Riccati recursion's P and an SVD (not eigh)."""
    K, P = riccati_recursion(A, B, Q, R)
    w, V = np.linalg.eig(Q)
    Qih = V @ np.diag(1 / np.sqrt(w.real)) @ V.T
    BtPA = B.T @ P @ A
    H = Qih @ BtPA.T @ np.linalg.inv(B.T @ P @ B + R) @ BtPA @ Qih
    return 1 / np.sqrt(np.linalg.svd(H, compute_uv=False)[0])


@pytest.mark.parametrize("h", [0.05, 0.1, 0.5])
def test_discrete_bound_of_the_sampled_paper_example(h):
    agent = control.c2d(control.ss(OSC_A, OSC_B, np.eye(2), 0), h)
    b = coupling_bounds(agent, paper_network())
    assert b.radius == pytest.approx(1 / np.sqrt(2), rel=1e-9)
    assert b.dt == h and math.isnan(b.group) and math.isnan(b.pattern)
    (lo, hi), = b.group_interval.intervals
    assert lo == pytest.approx(0.2687, abs=1e-4) and hi == pytest.approx(0.8091, abs=1e-4)
    # by hand: (1 - r) / min lambda, (1 + r) / max lambda over sigma(L-hat)
    r = 1 / np.sqrt(2)
    assert lo == pytest.approx((1 - r) / 1.0900980486, rel=1e-8)
    assert hi == pytest.approx((1 + r) / 2.1099019514, rel=1e-8)
    # lambda_underline = 0.2 of L_G: (1 - r) / 0.2 > (1 + r) / 2.11, empty
    assert b.pattern_interval.is_empty and "empty" in str(b)
    exact = admissible_coupling(agent, None, b.gain, paper_network())
    assert exact.group.set.intervals[0][0] <= lo and hi <= exact.group.set.supremum
    np.testing.assert_allclose(b.gain, consensus_gain(agent)[0])
    d = b.to_dict()
    assert d["group"] is None and d["group_interval"]["intervals"][0][0] == lo


@pytest.mark.parametrize("seed", range(5))
def test_discrete_bound_inside_exact_set_random(seed):
    net, rng = random_consensusable_network(40 + seed, sizes=(2, 3, 2, 2))
    W = np.asarray(net.adjacency.toarray() if hasattr(net.adjacency, "toarray")
                   else net.adjacency)
    clusters = [list(c) for c in net.cluster_positions]
    n, m = [(2, 1), (3, 2), (4, 1), (3, 1), (2, 2)][seed]
    A = rng.normal(size=(n, n))
    A *= 1.05 / max(abs(np.linalg.eigvals(A)))
    B = rng.normal(size=(n, m))
    M = rng.normal(size=(n, n))
    Q = M @ M.T + np.eye(n)
    R = np.diag(rng.uniform(0.5, 2, m))
    b = coupling_bounds(A, B, net, Q=Q, R=R, dt=0.2)
    assert b.radius == pytest.approx(ref_radius(A, B, Q, R), rel=1e-7)
    # the interval by brute force over the spectrum (numpy eig of L-hat, L)
    lam_g = np.linalg.eigvals(ref_reduced_laplacian(W, clusters))
    lam_l = np.linalg.eigvals(ref_laplacian(W))
    lam_l = lam_l[np.argsort(np.abs(lam_l))][ref_forest_size(W):]
    grid = np.linspace(1e-4, 3.0 / np.abs(lam_g).min(), 20000)
    for iv, lams in [(b.group_interval, lam_g), (b.pattern_interval, lam_l)]:
        ok = np.all(np.abs(1 - grid[:, None] * lams[None, :]) < b.radius, axis=1)
        pred = iv.contains(grid)
        step = grid[1] - grid[0]
        near = np.zeros_like(ok)
        for e in [x for t in iv.intervals for x in t]:
            near |= np.abs(grid - e) <= 2 * step
        assert not np.any((ok != pred) & ~near)
    # the interval is inside the exact admissible set (sufficient condition),
    # checked by the full error system's spectral radius
    exact = admissible_coupling(A, B, b.gain, net, dt=0.2)
    for iv, ex in [(b.group_interval, exact.group.set),
                   (b.pattern_interval, exact.pattern.set)]:
        for lo, hi in iv.intervals:
            ds = np.linspace(lo, hi, 9)[1:-1]
            assert ex.contains(ds).all()
    if not b.group_interval.is_empty:
        lo, hi = b.group_interval.intervals[0]
        ds = np.linspace(lo, hi, 7)[1:-1]
        assert np.all(group_radius(A, B @ b.gain, W, clusters, ds) < 1)


def test_discrete_bound_complex_spectrum_and_errors():
    # a directed 3-cycle cluster gives complex eigenvalues of L-hat
    W = np.zeros((4, 4))
    W[1, 0] = W[2, 1] = W[0, 2] = 1.0
    W[3, 0] = W[3, 1] = W[3, 2] = 1.0 / 3
    net = ClusteredNetwork(W, [[0, 1, 2], [3]], convention="in")
    Ad, Bd = sampled_oscillator(0.1)
    b = coupling_bounds(Ad, Bd, net, dt=0.1)
    lam = np.linalg.eigvals(ref_reduced_laplacian(W, [[0, 1, 2], [3]]))
    assert np.abs(lam.imag).max() > 0.5
    grid = np.linspace(1e-4, 2, 40001)
    ok = np.all(np.abs(1 - grid[:, None] * lam[None, :]) < b.radius, axis=1)
    lo, hi = grid[ok][0], grid[ok][-1]
    (a, c), = b.group_interval.intervals
    assert a == pytest.approx(lo, abs=1e-4) and c == pytest.approx(hi, abs=1e-4)
    with pytest.raises(ParameterError, match="agent model"):
        coupling_bounds(net, dt=0.1)
    with pytest.raises(ParameterError, match="sparse"):
        coupling_bounds(Ad, Bd, net, dt=0.1, method="sparse")
    # continuous time: unchanged paper bounds, no discrete fields
    bc = coupling_bounds(paper_network())
    assert bc.dt == 0 and bc.group_interval is None and math.isnan(bc.radius)
    assert bc.group == pytest.approx(0.4586743, rel=1e-6)
    bc2 = coupling_bounds(OSC_A, OSC_B, paper_network())
    assert bc2.group == bc.group and bc2.group_interval is None
    W2 = np.zeros((4, 4))
    W2[2, 0] = W2[3, 1] = 1.0
    with pytest.raises(NotConsensusableError):
        coupling_bounds(Ad, Bd, ClusteredNetwork(W2, [[0, 1], [2, 3]], convention="in"), dt=0.1)


# ---------------------------------------------------------------------------
# at scale: spectra once per network, block by block; the size guard
# ---------------------------------------------------------------------------

def test_block_spectrum_cached_and_equal_to_dense():
    from gcons_control.protocol import admissible as adm

    net, _ = random_consensusable_network(5, sizes=(3, 2, 4, 1, 2))
    W = np.asarray(net.adjacency.toarray() if hasattr(net.adjacency, "toarray")
                   else net.adjacency)
    ev1 = adm._block_spectrum(net, "reduced")
    ev2 = adm._block_spectrum(net, "reduced")
    assert ev1 is ev2                                # computed once per network
    ref = np.linalg.eigvals(ref_reduced_laplacian(W, [list(c) for c in net.cluster_positions]))
    from tests.references import assert_same_spectrum
    assert_same_spectrum(ev1[0], ref, rtol=1e-9)


def test_size_guard_names_size_estimate_and_alternatives():
    net, _ = random_consensusable_network(5, sizes=(3, 2, 4, 1, 2))
    Ad, Bd, K = sampled_agent(0.1)
    with pytest.raises(DenseTooLargeError) as err:
        admissible_coupling(Ad, Bd, K, net, dt=0.1, dense_limit=1)
    msg = str(err.value)
    assert "dense_limit=1" in msg and "rows" in msg and "about" in msg
    assert "coupling_bounds" in msg and "modal_stability" in msg
    assert isinstance(err.value, ValueError)
    with pytest.raises(TypeError, match="progress"):
        admissible_coupling(Ad, Bd, K, net, dt=0.1, progress="yes")


def test_progress_off_is_quiet(capsys):
    Ad, Bd, K = sampled_agent(0.1)
    admissible_coupling(Ad, Bd, K, paper_network(), dt=0.1, progress=False)
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""


# ---------------------------------------------------------------------------
# the discrete consensus region and the plots
# ---------------------------------------------------------------------------

def test_discrete_consensus_region_against_brute_force():
    from gcons_control.protocol.region import consensus_region

    Ad, Bd, K = sampled_agent(0.5)
    BK = Bd @ K
    reg = consensus_region(Ad, Bd, K, dt=0.5, n=(61, 41))
    assert reg.dt == 0.5 and "Schur" in str(reg)
    # grid mask = spectral radius < 1 by numpy, off the boundary
    S = reg.re[None, :] + 1j * reg.im[:, None]
    r = _radii(Ad[None] - S.ravel()[:, None, None] * BK[None]).reshape(S.shape)
    far = np.abs(r - 1) > 1e-6
    assert np.array_equal(reg.mask[far], (r < 1)[far])
    assert reg.mask.any() and not reg.mask.all()
    # the boundary curve puts an eigenvalue on the unit circle
    M = Ad[None] - reg.boundary[:, None, None] * BK[None]
    gap = np.abs(np.abs(np.linalg.eigvals(M)) - 1).min(axis=1)
    assert gap.max() < 1e-8
    assert np.all(np.abs(reg.boundary_omega) <= np.pi + 1e-12)
    # on the positive real axis the region is the lambda = 1 mode set
    sup = mode_coupling_set(Ad, Bd, K, 1.0, dt=0.5).set.supremum
    assert reg.contains(0.999 * sup) and not reg.contains(1.001 * sup)
    # delta sigma(L-hat) inside the region iff delta is admissible
    lam = np.linalg.eigvals(ref_reduced_laplacian(paper_adjacency(), PAPER_CLUSTERS))
    for delta in (0.4587, 1.8, 1.85, 2.5):
        inside = bool(reg.contains(delta * lam).all())
        assert inside == bool(group_radius(Ad, BK, paper_adjacency(), PAPER_CLUSTERS,
                                           [delta])[0] < 1)
    # a StateSpace agent carries its dt
    agent = control.c2d(control.ss(OSC_A, OSC_B, np.eye(2), 0), 0.5)
    reg2 = consensus_region(agent, None, K, n=11)
    assert reg2.dt == 0.5 and reg2.contains(1.0)
    assert reg2.with_grid(n=7).dt == 0.5


def test_discrete_multi_input_region_boundary_points():
    from gcons_control.protocol.region import consensus_region

    rng = np.random.default_rng(8)
    A, B, K = _random_discrete_agent(rng, 3, 2, riccati=True)
    reg = consensus_region(A, B, K, dt=True, n=15)
    assert reg.boundary_kind == "points"
    M = A[None] - reg.boundary[:, None, None] * (B @ K)[None]
    assert np.abs(np.abs(np.linalg.eigvals(M)) - 1).min(axis=1).max() < 1e-7


def test_discrete_plots_headless():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gcons_control.protocol.region import consensus_region

    agent = control.c2d(control.ss(OSC_A, OSC_B, np.eye(2), 0), 0.5)
    K, _, _ = consensus_gain(agent)
    out = consensus_region(agent, None, K, n=31).plot(net=paper_network(), delta=1.5)
    assert "discrete" in out.axes[0, 0].get_title()
    assert len(out.artists["reduced"].get_xdata()) == 5
    plt.close(out.figure)
    res = admissible_coupling(agent, None, K, paper_network())
    out = res.plot(bounds=coupling_bounds(agent, paper_network()))
    assert len(out.artists["group"]) == 1 and len(out.artists["paper"]) == 1
    lo, hi = out.axes[0, 0].get_xlim()
    assert lo < 0.2687 and hi > 1.8287
    plt.close(out.figure)
    with pytest.raises(ParameterError, match="bounds"):
        res.plot(bounds=coupling_bounds(paper_network()))
    plt.close("all")


def test_fixed_unit_circle_mode_and_zero_gain_are_empty():
    # z = -1 is a mode of A that BK cannot move: never Schur
    A = np.diag([-1.0, 1.5])
    B = np.array([[0.0], [1.0]])
    K = np.array([[0.0, 1.0]])
    assert mode_coupling_set(A, B, K, 1.0, dt=1.0).set.is_empty
    # without it, 1.5 - d is Schur iff d in (0.5, 2.5)
    got = mode_coupling_set(np.diag([0.2, 1.5]), B, K, 1.0, dt=1.0)
    assert len(got.intervals) == 1
    assert got.intervals[0] == pytest.approx((0.5, 2.5), rel=1e-12)
    assert mode_coupling_set(A, B, np.zeros((1, 2)), 1.0, dt=1.0).set.is_empty
    assert mode_coupling_set(A, B, np.zeros((1, 2)), 1.0, dt=1.0).method == "constant"


def test_is_stabilizable_reads_a_statespace_agent():
    sysd = control.ss(np.diag([-1.0, 0.5]), [[0.0], [1.0]], np.eye(2), 0, 0.1)
    assert not is_stabilizable(sysd)
    assert is_stabilizable(control.ss(np.diag([-1.0, 0.5]), [[0.0], [1.0]], np.eye(2), 0))


def test_real_modes_by_division_equal_direct_mode_sets():
    net, rng = random_consensusable_network(21, sizes=(3, 3, 2, 2))
    Ad, Bd, K = sampled_agent(0.2)
    res = admissible_coupling(Ad, Bd, K, net, dt=0.2)
    real = [m for m in res.group.modes + res.pattern.modes
            if complex(m.eigenvalue).imag == 0 and complex(m.eigenvalue).real > 0]
    assert len(real) >= 2
    for m in real:
        direct = mode_coupling_set(Ad, Bd, K, m.eigenvalue, dt=0.2)
        assert len(direct.intervals) == len(m.intervals)
        for a, b in zip(direct.intervals, m.intervals):
            assert b == pytest.approx(a, rel=1e-12)


def _scalar_schur_set(a, k, lams):
    """Exact {d > 0 : |a - d k lam| < 1 for every lam}, by hand: each lam
    gives k^2 |lam|^2 d^2 - 2 a k Re(lam) d + a^2 - 1 < 0, an interval
    between the roots of that quadratic (intersected over lam)."""
    lo, hi = 0.0, math.inf
    for lam in lams:
        qa, qb, qc = k * k * abs(lam) ** 2, -2 * a * k * lam.real, a * a - 1
        disc = qb * qb - 4 * qa * qc
        assert disc > 0
        r1, r2 = (-qb - math.sqrt(disc)) / (2 * qa), (-qb + math.sqrt(disc)) / (2 * qa)
        lo, hi = max(lo, r1), min(hi, r2)
    return lo, hi


@pytest.mark.parametrize("c", [1e-12, 1e-8, 1.0, 1e8, 1e12])
def test_discrete_sets_scale_with_complex_modes(c):
    """Found by an independent brute-force review: with complex eigenvalues
    of L-hat the Stein pencil of c*lam lost its roots at c = 1e8.  The
    reference is the scalar agent's exact set, from the eigenvalues of a
    dense L-hat built here (rows of L minus the representative's row)."""
    from gcons_control import random_equitable_network
    net = random_equitable_network(3, [3, 4, 3], seed=9520, spanning="cycle")
    W = net.adjacency.toarray()
    C = [list(x) for x in net.cluster_positions]
    L = np.diag(W.sum(axis=1)) - W
    rows = [v for cl in C for v in cl[1:]]
    reps = [cl[0] for cl in C for _ in cl[1:]]
    Lhat = (L[rows] - L[reps])[:, rows]
    lams = np.linalg.eigvals(Lhat)
    assert np.abs(lams.imag).max() > 0.1          # complex modes: the case that broke
    a = 1.2
    K, _, _ = consensus_gain([[a]], [[1.0]], dt=0.1)
    k = float(K[0, 0])
    lo, hi = _scalar_schur_set(a, k, lams)
    res = admissible_coupling([[a]], [[1.0]], K, ClusteredNetwork(c * W, C, convention="in"), dt=0.1,
                              progress=False)
    ((x, y),) = res.group.set.intervals
    assert x * c == pytest.approx(lo, rel=1e-8)
    assert y * c == pytest.approx(hi, rel=1e-8)
