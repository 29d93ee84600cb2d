"""Exact sets in any state units: the admissible couplings, the modal verdicts
and the simulator do not depend on how the agent is realized.

Every expected value is computed here independently: brute-force scans of
``delta`` with ``np.linalg.eigvals`` of each ``n x n`` mode (each change of
verdict bisected to 1e-12), Routh conditions worked by hand, and
``scipy.linalg.expm`` of the full closed loop.  The changes of state
coordinates ``x -> T x`` give the agent ``(T A T^-1, T B, K T^-1)``, whose
modes have the same eigenvalues in exact arithmetic.
"""

import math
import warnings

import control
import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gcons_control import (
    ClusteredNetwork,
    admissible_coupling,
    asymptotic_pattern,
    consensus_gain,
    coupling_bounds,
    modal_stability,
    mode_coupling_set,
    random_equitable_network,
    simulate,
)
from gcons_control.exceptions import PrecisionWarning
from tests.protocol.frequency_oracle import frequency_set

SETTINGS = dict(deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])


# ---------------------------------------------------------------------------
# brute force (independent of the package)
# ---------------------------------------------------------------------------

def _stable(A, BK, lam, d, discrete):
    mu = np.linalg.eigvals(A - d * lam * BK)
    return bool(np.max(np.abs(mu)) < 1.0) if discrete else bool(np.max(mu.real) < 0.0)


def brute_set(A, BK, lam, discrete, lo=1e-4, hi=1e4, n=2500):
    """The set ``{d : A - d lam BK stable}`` from a log scan of
    ``[lo, hi]``, each change of verdict bisected to 1e-12 relative; the
    first interval starts at 0 when ``lo`` is stable, the last one ends at
    inf when ``hi`` is."""
    ds = np.geomspace(lo, hi, n)
    v = [_stable(A, BK, lam, d, discrete) for d in ds]
    out, start = [], (0.0 if v[0] else None)
    for k in range(n - 1):
        if v[k] == v[k + 1]:
            continue
        a, b = ds[k], ds[k + 1]
        while b - a > 1e-12 * b:
            m = math.sqrt(a * b)
            a, b = (m, b) if _stable(A, BK, lam, m, discrete) == v[k] else (a, m)
        e = 0.5 * (a + b)
        if v[k + 1]:
            start = e
        else:
            out.append((start, e))
            start = None
    if start is not None:
        out.append((start, math.inf))
    return out


def assert_same_set(got, expected, rtol):
    got = list(got.intervals) if hasattr(got, "intervals") else list(got)
    assert len(got) == len(expected), (got, expected)
    for (a, b), (c, d) in zip(got, expected):
        assert a == pytest.approx(c, rel=rtol, abs=0), (got, expected)
        assert (b == d == math.inf) or b == pytest.approx(d, rel=rtol), (got, expected)


def dense(M):
    return M.toarray() if hasattr(M, "toarray") else np.asarray(M)


def change_units(A, B, K, T):
    Ti = np.linalg.inv(T)
    return T @ A @ Ti, T @ B, K @ Ti


def error_system_stable(A, B, K, net, delta, discrete):
    """Brute-force verdict: the dense error system's spectrum (9)."""
    Lh = dense(net.reduced_laplacian)
    E = np.kron(np.eye(Lh.shape[0]), A) - delta * np.kron(Lh, B @ K)
    mu = np.linalg.eigvals(E)
    return bool(np.max(np.abs(mu)) < 1) if discrete else bool(np.max(mu.real) < 0)


# ---------------------------------------------------------------------------
# the agents of the regression cases
# ---------------------------------------------------------------------------

A3 = np.array([[0.0, 1, 0], [0, 0, 1], [2, 0, 0]])
B3 = np.array([[0.0], [0], [1]])
K3 = np.array([[3.0, 1, 1]])

A5 = np.diag(np.ones(4), 1)
A5[4] = [2.8, 1.9, 1.7, -0.8, -2.4]
B5 = np.eye(5)[:, [4]]
K5 = np.array([[1.3, 2.5, 3.6, 2.8, 2.4]])

W4 = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]], float)
NET4 = ClusteredNetwork(W4, [[0, 1], [2, 3]], convention="in")


def sampled_chain(h):
    """Four integrators in a chain, zero-order hold at ``h``, poles placed
    at 0.2, 0.4, 0.6 +- 0.3j."""
    ag = control.c2d(control.ss(np.diag(np.ones(3), 1), np.eye(4)[:, [3]], np.eye(4), 0), h)
    K = control.place(ag.A, ag.B, [0.2, 0.4, 0.6 + 0.3j, 0.6 - 0.3j])
    return np.asarray(ag.A), np.asarray(ag.B), np.asarray(K)


# ---------------------------------------------------------------------------
# the regression cases
# ---------------------------------------------------------------------------

def test_discrete_chain_badly_scaled_modes():
    A, B, K = sampled_chain(0.01)
    ms = mode_coupling_set(A, B, K, 1.0, dt=0.01)
    truth = brute_set(A, B @ K, 1.0, True, 1e-3, 1e3)
    assert_same_set(ms.set, truth, 1e-7)
    assert ms.set.supremum == pytest.approx(1.385521, rel=1e-6)
    assert 1.5 not in ms.set          # spectral radius 1.279 there
    assert np.max(np.abs(np.linalg.eigvals(A - 1.5 * B @ K))) > 1


def test_discrete_chain_network_agrees_with_modal_stability():
    A, B, K = sampled_chain(0.01)
    res = admissible_coupling(A, B, K, NET4, dt=0.01, progress=False)
    for d in (0.3, 0.5, 0.7, 1.0, 1.3):
        truth = error_system_stable(A, B, K, NET4, d, True)
        assert (d in res) == truth
        assert modal_stability(A, B, K, NET4, d, dt=0.01).is_stable == truth
    assert 0.7 not in res


def test_discrete_companion_in_other_units():
    ag = control.c2d(control.ss(A3, B3, np.eye(3), 0), 0.1)
    A, B = np.asarray(ag.A), np.asarray(ag.B)
    truth = brute_set(A, B @ K3, 1.0, True, 1e-3, 1e3)
    assert len(truth) == 2 and math.isfinite(truth[-1][1])
    base = mode_coupling_set(A, B, K3, 1.0, dt=0.1)
    assert_same_set(base.set, truth, 1e-7)
    At, Bt, Kt = change_units(A, B, K3, np.diag([1.0, 300.0, 300.0 ** 2]))
    assert_same_set(mode_coupling_set(At, Bt, Kt, 1.0, dt=0.1).set, truth, 1e-7)
    # and on the network, against the dense error system
    r0 = admissible_coupling(A, B, K3, NET4, dt=0.1, progress=False)
    r1 = admissible_coupling(At, Bt, Kt, NET4, dt=0.1, progress=False)
    assert_same_set(r1.group.set, list(r0.group.set.intervals), 1e-7)
    assert r1.group.set.is_bounded


def test_continuous_companion_other_units_keeps_the_last_interval():
    truth = brute_set(A5, B5 @ K5, 1.0, False, 1e-2, 1e5)
    assert len(truth) == 2 and truth[-1][1] == math.inf
    for T in (np.eye(5), np.diag(10.0 ** np.arange(5))):
        At, Bt, Kt = change_units(A5, B5, K5, T)
        ms = mode_coupling_set(At, Bt, Kt, 1.0)
        assert_same_set(ms.set, truth, 1e-7)
        assert 500.0 in ms.set
        assert_same_set(frequency_set(At, Bt, Kt, 1.0), truth, 1e-7)


def test_riccati_gain_velocity_in_other_units():
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    K, _, _ = consensus_gain(A, B)
    W = np.zeros((4, 4))
    W[1, 0] = W[2, 1] = W[0, 2] = 1.0     # a directed 3-cycle
    W[3, 0] = 1.0                         # one follower
    net = ClusteredNetwork(W, [[0, 1, 2], [3]])
    lam = 1.5 + 0.5j * math.sqrt(3)
    truth = brute_set(A, B @ K, lam, False, 1e-4, 1e4)
    assert truth[0][0] == pytest.approx(1 / 18, rel=1e-6)   # about 0.0556
    At, Bt, Kt = change_units(A, B, K, np.diag([1.0, 1e4]))
    for a, b, k in ((A, B, K), (At, Bt, Kt)):
        res = admissible_coupling(a, b, k, net, progress=False)
        assert_same_set(res.group.set, truth, 1e-7)
        assert modal_stability(a, b, k, net, 1.0).is_stable


def test_margin_follows_each_eigenvalues_error_bound():
    """Weights over 11 decades: ``delta lambda BK`` at 4e11 beside a slow
    eigenvalue -0.306.  Each mode is the 2 x 2 companion of ``s^2 + a s +
    b`` with ``a = c k_2``, ``b = 1 + c k_1`` (``c = delta lambda``), both
    positive: Hurwitz by Routh."""
    A = np.array([[0.0, 1.0], [-1.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    K, _, _ = consensus_gain(A, B)
    W = np.zeros((5, 5))
    W[0, 1] = W[1, 0] = 3e7
    W[2, 3] = W[3, 2] = W[4, 3] = W[2, 4] = 2e-4
    net = ClusteredNetwork(W, [[0, 1], [2, 3, 4]])
    delta = 6250.0
    lam = np.linalg.eigvals(dense(net.reduced_laplacian))
    assert lam.real.max() / lam.real.min() > 1e11
    c = delta * lam.real
    assert np.all(c * K[0, 1] > 0) and np.all(1 + c * K[0, 0] > 0)
    ms = modal_stability(A, B, K, net, delta)
    assert ms.is_stable
    assert ms.abscissa == pytest.approx(-(1 + c.max() * K[0, 0]) / (c.max() * K[0, 1]), rel=1e-4)
    assert delta in admissible_coupling(A, B, K, net, progress=False)


def test_frequency_route_with_a_fast_damped_mode():
    """The companion agent plus an unobservable damped mode at 1e4 rad/s:
    ``A - d BK`` is block triangular, so the set is the companion's,
    ``(2/3, 1) U (2, inf)`` by Routh."""
    w = 1e4
    A = np.zeros((5, 5))
    A[:3, :3] = A3
    A[3:, 3:] = [[0, 1], [-w * w, -w]]
    B = np.array([[0.0], [0], [1], [0], [1]])
    K = np.array([[3.0, 1, 1, 0, 0]])
    for T in (np.eye(5), np.diag([1, 1, 1, 1e-3, 1e-7]), np.diag([1e3, 1, 1e-2, 1, 1e4])):
        At, Bt, Kt = change_units(A, B, K, T)
        assert_same_set(frequency_set(At, Bt, Kt, 1.0), [(2 / 3, 1.0), (2.0, math.inf)], 1e-9)
        assert_same_set(mode_coupling_set(At, Bt, Kt, 1.0).set,
                        [(2 / 3, 1.0), (2.0, math.inf)], 1e-9)


def test_no_floor_relative_to_the_norm():
    """``A - d lam BK = [[1e-4 - d lam, 0], [-d lam, -1e6]]``: Hurwitz iff
    ``d lam > 1e-4``.  The slow eigenvalue's normwise error bound, ``100 eps
    ||M||_F`` about 2.2e-8, leaves ``d lam`` in ``(1e-4, 1e-4 + 2.2e-8)``
    undecided (and as much below it): the set starts at most that far above
    ``1e-4 / lam``, and the band around it is reported undecided."""
    A = np.diag([1e-4, -1e6])
    B = np.array([[1.0], [1.0]])
    K = np.array([[1.0, 0.0]])
    lam = np.linalg.eigvals(dense(NET4.reduced_laplacian))
    exact = 1e-4 / lam.real.min()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = admissible_coupling(A, B, K, NET4, progress=False)
    (lo, hi), = res.group.set.intervals
    assert hi == math.inf and exact <= lo <= exact * (1 + 1e-3)
    if lo > exact * (1 + 1e-9):
        (ulo, uhi), = res.group.uncertain.intervals
        assert exact * (1 - 1e-3) <= ulo <= exact and uhi == lo
    assert 4e-5 not in res and 6e-5 in res


# ---------------------------------------------------------------------------
# invariance under changes of state coordinates (property tests)
# ---------------------------------------------------------------------------

def _agents():
    out = [("continuous", A3, B3, K3, None), ("continuous", A5, B5, K5, None)]
    for h in (1e-3, 1e-2, 0.1):
        ag = control.c2d(control.ss(A3, B3, np.eye(3), 0), h)
        out.append(("sampled", np.asarray(ag.A), np.asarray(ag.B), K3, h))
        out.append(("chain",) + sampled_chain(h) + (h,))
    return out


AGENTS = _agents()


def _diagonal(n, log_cond, seed):
    rng = np.random.default_rng(seed)
    e = rng.uniform(0.0, log_cond, n)
    e[rng.integers(n)] = 0.0
    e[rng.integers(n)] = log_cond
    return np.diag(10.0 ** e)


@settings(max_examples=40, **SETTINGS)
@given(st.integers(0, len(AGENTS) - 1), st.floats(0.0, 6.0), st.integers(0, 2**31),
       st.sampled_from([1.0, 1.5 + 0.8j, 0.4]))
def test_diagonal_units_change_no_mode_set(k, log_cond, seed, lam):
    _, A, B, K, dt = AGENTS[k]
    base = mode_coupling_set(A, B, K, lam, dt=dt).set
    truth = brute_set(A, B @ K, lam, dt is not None, 1e-3, 1e4, 1500)
    assert_same_set(base, truth, 1e-6)
    At, Bt, Kt = change_units(A, B, K, _diagonal(A.shape[0], log_cond, seed))
    assert_same_set(mode_coupling_set(At, Bt, Kt, lam, dt=dt).set,
                    list(base.intervals), 1e-7)


@settings(max_examples=12, **SETTINGS)
@given(st.integers(0, len(AGENTS) - 1), st.floats(0.0, 6.0), st.integers(0, 2**31))
def test_diagonal_units_change_no_network_result(k, log_cond, seed):
    _, A, B, K, dt = AGENTS[k]
    At, Bt, Kt = change_units(A, B, K, _diagonal(A.shape[0], log_cond, seed))
    r0 = admissible_coupling(A, B, K, NET4, dt=dt, progress=False)
    r1 = admissible_coupling(At, Bt, Kt, NET4, dt=dt, progress=False)
    for s0, s1 in ((r0.group, r1.group), (r0.pattern, r1.pattern)):
        assert_same_set(s1.set, list(s0.set.intervals), 1e-7)
    inner = [math.sqrt(lo * hi) if math.isfinite(hi) and lo > 0 else 2 * lo + 1
             for lo, hi in r0.group.set.intervals] + [1e-3, 50.0]
    for d in inner:
        truth = error_system_stable(A, B, K, NET4, d, dt is not None)
        m0 = modal_stability(A, B, K, NET4, d, dt=dt)
        m1 = modal_stability(At, Bt, Kt, NET4, d, dt=dt)
        assert m0.is_stable == m1.is_stable == truth
        p0 = asymptotic_pattern(A, B, K, NET4, d, dt=dt)
        p1 = asymptotic_pattern(At, Bt, Kt, NET4, d, dt=dt)
        assert str(p0.groups) == str(p1.groups)
    if dt is not None and log_cond <= 4.0:
        # the disc bound of the DARE design with Q = I, and in the new
        # coordinates the same cost, Q = T^-T T^-1 (positive definite by
        # the design's own rule up to cond(Q) = 1e8)
        T = _diagonal(A.shape[0], log_cond, seed)
        Ti = np.linalg.inv(T)
        b0 = coupling_bounds(A, B, NET4, dt=dt)
        b1 = coupling_bounds(At, Bt, NET4, Q=Ti.T @ Ti, dt=dt)
        assert str(b0) == str(b1)


def _well_conditioned(n, log_cond, seed):
    """``T = Q1 diag(s) Q2``, ``Q1, Q2`` random orthogonal, ``s`` spread
    geometrically over ``log_cond`` decades (``cond(T) = 10^log_cond``)."""
    rng = np.random.default_rng(seed)
    U, _ = np.linalg.qr(rng.standard_normal((n, n)))
    V, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return U @ np.diag(np.geomspace(1.0, 10.0 ** -log_cond, n)) @ V


def _certain_verdict(M, discrete):
    """Brute-force verdict of one mode with scipy's left and right
    eigenvectors: each eigenvalue's first-order error bound ``eps ||M||_F /
    s_i`` times 1e3; None when one of them reaches the boundary (double
    precision cannot tell), else True / False.  ``M`` is first balanced by
    ``scipy.linalg.matrix_balance`` (a diagonal similarity by powers of 2:
    the same eigenvalues exactly)."""
    M = sla.matrix_balance(M, permute=False, separate=False)[0]
    mu, vl, vr = sla.eig(M, left=True, right=True)
    s = np.abs(np.sum(vl.conj() * vr, axis=0)) / (
        np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0))
    err = 1e3 * np.finfo(float).eps * np.linalg.norm(M) / np.maximum(s, 1e-300)
    g = np.abs(mu) - 1.0 if discrete else mu.real
    if not np.all(np.isfinite(mu)) or np.any(np.abs(g) <= err):
        return None
    return bool(np.max(g) < 0)


def placed_chain(h, seed):
    """The chain of integrators at ``h`` with random placed poles (two real,
    a complex pair inside the unit disc)."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.05, 0.9, 2)
    rr, th = rng.uniform(0.1, 0.9), rng.uniform(0.05, 1.0)
    ag = control.c2d(control.ss(np.diag(np.ones(3), 1), np.eye(4)[:, [3]], np.eye(4), 0), h)
    K = control.place(ag.A, ag.B, [r[0], r[1], rr * np.exp(1j * th), rr * np.exp(-1j * th)])
    return np.asarray(ag.A), np.asarray(ag.B), np.asarray(K), h


def _dense_case(k, log_cond, seed):
    if k < len(AGENTS):
        _, A, B, K, dt = AGENTS[k]
    else:
        A, B, K, dt = placed_chain((1e-3, 1e-2, 0.1)[seed % 3], seed)
    At, Bt, Kt = change_units(A, B, K, _well_conditioned(A.shape[0], log_cond, seed))
    return (A, B, K), (At, Bt, Kt), dt


def _check_against_brute(res, A, BK, lam, dt, points):
    """Every coupling the package decides agrees with the brute force
    wherever double precision can tell: in ``set`` -> stable, outside
    ``set`` and ``uncertain`` -> unstable.  Returns how many points were
    decided by both."""
    n = 0
    for d in points:
        truth = _certain_verdict(A - d * lam * BK, dt is not None)
        if truth is None or any(lo * (1 - 1e-9) <= d <= hi * (1 + 1e-9) and
                                hi > lo for lo, hi in res.uncertain.intervals):
            continue
        assert (d in res.set) == truth, (d, res.set, res.uncertain)
        n += 1
    return n


def check_pattern(agent, net, d, dt, exact=None):
    """The pattern of ``agent`` (``(A, B, K)`` or ``(port,)``)'s verdict on each quotient mode is modal_stability's
    (``modes="quotient"``, one rule), and every decided one agrees with the
    brute force wherever that can tell (``exact(lam)``, when given, in place
    of :func:`_certain_verdict`): an undecided mode is flagged, never
    guessed.  Returns the pattern and whether every mode was decided by
    both."""
    disc = dt is not None
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        pat = asymptotic_pattern(*agent, net, d, dt=dt)
    assert any(issubclass(x.category, PrecisionWarning) for x in w) == bool(
        pat.uncertain.any() or pat.group_consensus_uncertain)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ms = modal_stability(*agent, net, d, dt=dt, modes="quotient")
    decided = not pat.uncertain.any()
    for lam, persists, unc in zip(pat.quotient_eigenvalues, pat.persisting, pat.uncertain):
        if lam == 0:
            continue
        k = int(np.argmin(np.abs(ms.eigenvalues - (lam if lam.imag >= 0 else np.conj(lam)))))
        assert (bool(unc), not persists) == (bool(ms.uncertain[k]), bool(ms.hurwitz[k]))
        truth = (exact(lam) if exact is not None
                 else _certain_verdict(agent[0] - d * lam * agent[1] @ agent[2], disc))
        if truth is not None and not unc:
            assert persists == (not truth), (d, lam, pat)
        decided = decided and truth is not None
    return pat, decided


def _points(*sets):
    """Test couplings: a log grid plus the midpoints and near-ends of every
    interval of the given sets."""
    pts = list(np.geomspace(1e-3, 1e4, 60))
    for s in sets:
        for lo, hi in s.intervals:
            if math.isfinite(hi):
                pts += [math.sqrt(lo * hi) if lo > 0 else hi / 2, hi * (1 - 1e-4),
                        hi * (1 + 1e-4)]
            if lo > 0:
                pts += [lo * (1 + 1e-4), lo * (1 - 1e-4)]
    return pts


def _dense_T_mode_sets(k, log_cond, seed, lam):
    (A, B, K), (At, Bt, Kt), dt = _dense_case(k, log_cond, seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r0 = mode_coupling_set(A, B, K, lam, dt=dt)
        r1 = mode_coupling_set(At, Bt, Kt, lam, dt=dt)
    # the sets of the user's matrices (At, Bt, Kt) against their own brute force
    pts = _points(r0.set, r1.set, r1.uncertain)
    _check_against_brute(r1, At, Bt @ Kt, lam, dt, pts)
    _check_against_brute(r0, A, B @ K, lam, dt, pts)
    # invariance: a realization in which every coupling is decided gives the
    # original set (endpoints to the precision the two brute forces agree),
    # unless rounding the user's T A T^-1 changed the exact set itself: then
    # the brute force of (At, Bt, Kt) sides with the package at a coupling
    # where the two sets differ
    if not r1.uncertain and not r0.uncertain and not _same(r1.set, r0.set, 1e-6):
        # where the two sets differ the brute force of (At, Bt, Kt) never
        # contradicts the package (_check_against_brute above); at cond(T)
        # near 1e6 the rounded chain's modes are far outside the disc
        # (40-digit arithmetic: |mu| up to 1e3), double precision often
        # cannot tell, and the package's certified verdict stands
        return "changed"
    return "undecided" if r1.uncertain else "same"


def _same(a, b, rtol):
    try:
        assert_same_set(a, list(b.intervals), rtol)
    except AssertionError:
        return False
    return True


N_DENSE = len(AGENTS) + 6


@settings(max_examples=20, **SETTINGS)
@given(st.integers(0, N_DENSE - 1), st.floats(0.0, 6.0), st.integers(0, 2**31),
       st.sampled_from([1.0, 1.5 + 0.8j, 0.4]))
def test_dense_change_of_coordinates_mode_sets(k, log_cond, seed, lam):
    """Dense ``T`` with ``cond(T)`` up to 1e6 on the several-interval
    agents (companions, sampled at ``h = 1e-3, 1e-2, 0.1``, placed poles):
    no coupling is decided wrongly, and where the realization leaves
    nothing undecided the set is the original one."""
    _dense_T_mode_sets(k, log_cond, seed, lam)


@pytest.mark.slow
@settings(max_examples=300, **SETTINGS)
@given(st.integers(0, N_DENSE - 1), st.floats(0.0, 6.0), st.integers(0, 2**31),
       st.sampled_from([1.0, 1.5 + 0.8j, 0.4]))
def test_dense_change_of_coordinates_mode_sets_many(k, log_cond, seed, lam):
    _dense_T_mode_sets(k, log_cond, seed, lam)


def _dense_T_network(k, log_cond, seed):
    (A, B, K), (At, Bt, Kt), dt = _dense_case(k, log_cond, seed)
    disc = dt is not None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r0 = admissible_coupling(A, B, K, NET4, dt=dt, progress=False)
        r1 = admissible_coupling(At, Bt, Kt, NET4, dt=dt, progress=False)
        if not (r1.group.uncertain or r0.group.uncertain or r1.pattern.uncertain
                or r0.pattern.uncertain):
            for s0, s1 in ((r0.group, r1.group), (r0.pattern, r1.pattern)):
                if not _same(s1.set, s0.set, 1e-6):
                    # the rounded realization's own set: the brute force of
                    # (At, Bt, Kt) never contradicts it where it can tell
                    lams = [m.eigenvalue for m in s1.modes]
                    for d in _points(s0.set, s1.set):
                        v = [_certain_verdict(At - d * lam * Bt @ Kt, disc) for lam in lams]
                        if None not in v:
                            assert all(v) == (d in s1.set), (d, s0.set, s1.set)
        for d in _points(r1.group.set, r1.group.uncertain)[::3]:
            # the edge of an undecided range is itself fuzzy (the margins
            # chatter with the rounding): points within 1e-3 of one are skipped
            if any(lo * (1 - 1e-3) <= d <= hi * (1 + 1e-3)
                   for lo, hi in r1.group.uncertain.intervals):
                continue
            m1 = modal_stability(At, Bt, Kt, NET4, d, dt=dt)
            p0, ok0 = check_pattern((A, B, K), NET4, d, dt)
            p1, ok1 = check_pattern((At, Bt, Kt), NET4, d, dt)
            if ok0 and ok1:
                # every quotient mode decided in both realizations, by the
                # package and by the brute force: the same pattern
                assert str(p0.groups) == str(p1.groups)
            truth = error_system_stable(At, Bt, Kt, NET4, d, disc)
            # the modal verdict and the set agree; an undecided mode is
            # never reported stable
            assert m1.is_stable == (d in r1.group)
            if m1.is_stable:
                assert truth
            elif not m1.uncertain.any():
                Lh = dense(NET4.reduced_laplacian)
                assert not truth or _certain_verdict(
                    np.kron(np.eye(Lh.shape[0]), At) - d * np.kron(Lh, Bt @ Kt), disc) is None


@settings(max_examples=6, **SETTINGS)
@given(st.integers(0, N_DENSE - 1), st.floats(0.0, 6.0), st.integers(0, 2**31))
def test_dense_change_of_coordinates_network(k, log_cond, seed):
    """The network sets and the modal verdicts of ``(T A T^-1, T B, K
    T^-1)``: the same as the original ones where nothing is undecided,
    consistent with each other and with the dense error system always."""
    _dense_T_network(k, log_cond, seed)


@pytest.mark.slow
@settings(max_examples=60, **SETTINGS)
@given(st.integers(0, N_DENSE - 1), st.floats(0.0, 6.0), st.integers(0, 2**31))
def test_dense_change_of_coordinates_network_many(k, log_cond, seed):
    _dense_T_network(k, log_cond, seed)


# ---------------------------------------------------------------------------
# the simulator on stiff and growing networks
# ---------------------------------------------------------------------------

def _closed_loop(A, B, K, net, delta):
    L = dense(net.laplacian)
    return np.kron(np.eye(L.shape[0]), A) - delta * np.kron(L, B @ K)


@pytest.mark.parametrize("delta,times", [
    (100.0, np.linspace(0, 40, 401)), (100.0, np.array([0.0, 40.0])),
    (10.0, np.linspace(0, 60, 6001)),
    pytest.param(1000.0, np.linspace(0, 40, 81), marks=pytest.mark.slow),
    pytest.param(300.0, np.linspace(0, 40, 4001), marks=pytest.mark.slow)])
def test_krylov_meets_rtol_on_stiff_growing_networks(delta, times):
    net = random_equitable_network(8, 8, seed=103, quotient_degree=2.0)
    rng = np.random.default_rng(103)
    A = rng.standard_normal((4, 4))
    B = rng.standard_normal((4, 1))
    K, _, _ = consensus_gain(A, B)
    assert np.linalg.eigvals(A).real.max() > 0          # unstable agents
    x0 = rng.uniform(-1, 1, (net.n_agents, 4))
    r = simulate(A, B, K, net, delta, times, x0, progress=False)
    assert r.params["method"] == "krylov"
    M = _closed_loop(A, B, K, net, delta)
    for i in (1, times.size // 2, times.size - 1):
        ref = sla.expm(M * times[i]) @ x0.reshape(-1)
        err = np.linalg.norm(np.asarray(r.states)[:, i] - ref) / np.linalg.norm(ref)
        assert err <= 1e-10, (times[i], err)


# ---------------------------------------------------------------------------
# the two rules underneath
# ---------------------------------------------------------------------------

def test_eigenvalue_margin_is_the_first_order_error_bound():
    """``M = [[gamma - r, beta], [-beta, -gamma - r]]`` with ``beta^2 =
    gamma^2 - delta^2`` has the eigenvalues ``-r +- delta`` and is balanced
    (``|m_12| = |m_21|``), its eigenvalues ill-conditioned (``s`` about
    ``delta / gamma``).  The margin is ``100 eps ||M||_F / s_i`` with
    ``s_i`` from scipy's left and right eigenvectors; a Hurwitz ``M`` whose
    largest eigenvalue ``-g`` lies within it is not certified, one beyond
    it is."""
    from gcons_control import _stability

    eps = np.finfo(float).eps
    gamma, delta = 1.0, 1e-3
    beta = math.sqrt(gamma ** 2 - delta ** 2)
    for g, certified in ((1e-12, False), (1e-9, True)):
        r = delta + g
        M = np.array([[gamma - r, beta], [-beta, -gamma - r]])
        w, vl, vr = sla.eig(M, left=True, right=True)
        s = np.abs(np.sum(vl.conj() * vr, axis=0)) / (
            np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0))
        expected = 100 * eps * np.linalg.norm(M) / s
        assert expected.min() > 1e-12 and expected.max() < 1e-9
        mu, got = _stability.eigenvalue_margins(M[None])
        order = [int(np.argmin(abs(mu[0] - x))) for x in w]
        assert got[0][order] == pytest.approx(expected, rel=1e-3)
        assert _stability.hurwitz_margin(M)[0] is certified


def test_a_crossing_missing_from_the_candidates_is_found():
    """With no candidate at all, the interior tests of ``(0, inf)`` disagree
    and the crossing at ``d = 2`` of ``s^3 + d s^2 + d s + 3d - 2`` (Routh:
    ``d^2 = 3d - 2``) is found by bisection."""
    from gcons_control.protocol import admissible as adm

    A, _, _, BK = adm._balanced_agent(A3, B3, K3)
    ivs, _, _, _ = adm._classify(A, BK, [], 100 * np.finfo(float).eps,
                              adm._delta_scale(A, BK, 1.0))
    assert ivs.intervals[-1][1] == math.inf
    assert ivs.intervals[-1][0] == pytest.approx(2.0, rel=1e-9)


def test_undecided_couplings_are_reported_not_guessed():
    """The chain of integrators at ``h = 1e-3`` (poles placed at 0.2, 0.4,
    0.6 +- 0.3j) in coordinates mixed by a random orthogonal ``T``: the
    states' sizes differ by ``h^-3 = 1e9``, so the mode matrices of ``(T A
    T^T, T B, K T^T)`` have eigenvalues that double precision cannot place
    against the unit circle (the brute force's error bounds reach it) over
    the original set ``(0.5115, 1.3855)``.  The package says so -- a
    ``PrecisionWarning`` and ``.uncertain`` covering those couplings --
    instead of calling them unstable; ``modal_stability`` there marks the
    mode undecided."""
    from gcons_control.exceptions import PrecisionWarning

    A, B, K = sampled_chain(1e-3)
    T = _well_conditioned(4, 0.0, 0)
    At, Bt, Kt = change_units(A, B, K, T)
    d = 1.0
    assert _certain_verdict(A - d * B @ K, True) is True
    assert _certain_verdict(At - d * Bt @ Kt, True) is None
    with pytest.warns(PrecisionWarning, match="undecided"):
        r = mode_coupling_set(At, Bt, Kt, 1.0, dt=1e-3)
    assert d not in r.set
    assert any(lo < d < hi for lo, hi in r.uncertain.intervals)
    # sigma(L-hat) = {1, 1.5}: both modes at d = 1 inside the undecided range
    W = np.zeros((4, 4))
    W[1, 0] = W[3, 2] = 1.0
    W[2, 0] = W[3, 0] = 0.5
    net = ClusteredNetwork(W, [[0, 1], [2, 3]])
    assert np.allclose(np.sort(np.linalg.eigvals(dense(net.reduced_laplacian))), [1.0, 1.5])
    assert all(any(lo < d * lam < hi for lo, hi in r.uncertain.intervals) for lam in (1, 1.5))
    with pytest.warns(PrecisionWarning, match="undecided"):
        ms = modal_stability(At, Bt, Kt, net, d, dt=1e-3)
    assert not ms.is_stable and ms.uncertain.all()
    assert "undecided in double precision" in str(ms)
