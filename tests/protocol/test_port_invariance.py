"""Dense changes of state coordinates on python-control agents and on the
Riccati design: the coupling bounds (17)/(23) with the weight carried along,
and the port agents of ``control.ss`` (with ``C``, ``D``),
``control.interconnect`` and ``control.c2d`` transformed by
``control.similarity_transform`` (``z = T x``: ``(T A T^-1, T B, C T^-1)``).

Expected values: the bounds by hand from the networks' eigenvalues (worked
in the docstrings), the disc radius from ``scipy.linalg.solve_discrete_are``,
and every verdict on a mode from exact rational arithmetic on the user's
floating-point matrices (``fractions.Fraction``: the characteristic
polynomial of the 3 x 3 mode and the Routh conditions, through the bilinear
map in discrete time), which decides every coupling double precision
cannot.
"""

import math
import warnings
from fractions import Fraction

import control as ct
import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import given, settings
from hypothesis import strategies as st

from gcons_control import (
    ClusteredNetwork,
    admissible_coupling,
    agent_port,
    asymptotic_pattern,
    consensus_gain,
    coupling_bounds,
    modal_stability,
)
from gcons_control.exceptions import ParameterError, PrecisionWarning
from tests.protocol.exact_modes import polymul
from tests.protocol.test_realization_invariance import (
    A3, B3, NET4, SETTINGS, _certain_verdict, _points, _same, _well_conditioned, change_units,
    check_pattern, dense)


# ---------------------------------------------------------------------------
# exact verdicts of a real 3 x 3 mode (independent of the package)
# ---------------------------------------------------------------------------

def _charpoly3(M):
    """``[1, c2, c1, c0]`` of ``det(s I - M)``, exactly."""
    tr = M[0][0] + M[1][1] + M[2][2]
    m2 = sum(M[i][i] * M[j][j] - M[i][j] * M[j][i] for i in range(3) for j in range(i + 1, 3))
    det = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1])
           - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0])
           + M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]))
    return [Fraction(1), -tr, m2, -det]


def _routh3(c3, c2, c1, c0):
    """``c3 s^3 + c2 s^2 + c1 s + c0`` Hurwitz (Routh)."""
    if c3 < 0:
        c3, c2, c1, c0 = -c3, -c2, -c1, -c0
    return c3 > 0 and c2 > 0 and c1 > 0 and c0 > 0 and c2 * c1 > c3 * c0


def exact_stable(A, G, sigma, discrete):
    """Whether ``A - sigma G`` (float arrays, real ``sigma``) is Hurwitz
    (Schur), decided in exact arithmetic on the floating-point numbers
    given; Schur through ``z = (1 + s) / (1 - s)``."""
    s = Fraction(float(sigma))
    M = [[Fraction(float(A[i, j])) - s * Fraction(float(G[i, j])) for j in range(3)]
         for i in range(3)]
    p = _charpoly3(M)
    if not discrete:
        return _routh3(*p)
    q = [Fraction(0)] * 4
    for k, pk in enumerate(p):                  # pk z^(3-k)
        term = [Fraction(1)]
        for _ in range(3 - k):
            term = polymul(term, [Fraction(1), Fraction(1)])
        for _ in range(k):
            term = polymul(term, [Fraction(-1), Fraction(1)])
        q = [a + pk * b for a, b in zip(q, term)]
    return _routh3(*q)


def test_exact_oracle_on_hand_cases():
    # s^3 + d s^2 + d s + 3d - 2 (A3, B3, K3 = [3, 1, 1]): Hurwitz iff
    # 2/3 < d < 1 or d > 2 (Routh)
    G = B3 @ np.array([[3.0, 1, 1]])
    assert [exact_stable(A3, G, d, False) for d in (0.5, 0.8, 1.5, 2.5)] == \
        [False, True, False, True]
    # diag(0.5, 0.5, 0.5) - sigma I: Schur iff |0.5 - sigma| < 1
    assert [exact_stable(0.5 * np.eye(3), np.eye(3), d, True) for d in (-0.6, 0.1, 1.4, 1.6)] \
        == [False, True, True, False]


# ---------------------------------------------------------------------------
# coupling bounds (17), (23) with the Riccati weight carried along
# ---------------------------------------------------------------------------

def cycle_net(a, b):
    """A directed 3-cycle of weight ``a`` (one cluster) and one follower of
    node 0 with weight ``b``.  sigma(L) = {0, a (1 - e^{+-2 pi i / 3}) =
    a (1.5 +- 0.866 i), b}; L_G = [[0, 0], [-b, b]] (sigma = {0, b}), so
    sigma(L-hat) = {a (1.5 +- 0.866 i)}: (17) is 1 / (3 a), (23) is
    1 / (2 min(1.5 a, b))."""
    W = np.zeros((4, 4))
    W[1, 0] = W[2, 1] = W[0, 2] = a
    W[3, 0] = b
    return ClusteredNetwork(W, [[0, 1, 2], [3]])


#: NET4: L = [[1, -1, 0, 0], [-1, 1, 0, 0], [-.5, 0, 1.5, -1], [0, -.5, -1, 1.5]]
#: is block triangular, sigma(L) = {0, 2} U {0.5, 2.5}; L_G = [[0, 0], [-.5,
#: .5]], sigma = {0, 0.5}; so sigma(L-hat) = {2, 2.5}: (17) is 1/4, (23) is 1.
NET4_BOUNDS = (0.25, 1.0)

DOUBLE_INT = (np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]))
OSCILLATOR = (np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([[0.0], [1.0]]))
COMPANION = (A3, B3)


def _carried(A, B, T):
    """The agent in the coordinates ``T x`` and the weight ``Q = I`` there,
    ``T^-T T^-1``: then ``P' = T^-T P T^-1`` and ``K' = K T^-1``."""
    Ti = np.linalg.inv(T)
    At, Bt, _ = change_units(A, B, np.zeros((B.shape[1], A.shape[0])), T)
    Qt = Ti.T @ Ti
    return At, Bt, 0.5 * (Qt + Qt.T), Ti


def _bounds_case(agent, net, expected, log_cond, seed):
    A, B = agent
    T = _well_conditioned(A.shape[0], log_cond, seed)
    At, Bt, Qt, Ti = _carried(A, B, T)
    K, _, _ = consensus_gain(A, B)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            b1 = coupling_bounds(At, Bt, net, Q=Qt, progress=False)
        except ParameterError as exc:
            # the design's own rule: Q' is refused when cond(Q') = cond(T)^2
            # passes 1 / weight_tol = 1e8 (or the solve fails its check)
            assert log_cond > 3.9, exc
            return "refused"
    assert b1.group == pytest.approx(expected[0], rel=1e-12)
    assert b1.pattern == pytest.approx(expected[1], rel=1e-12)
    # the gain of the carried weight is K T^-1, to the accuracy of the solve
    # (the Riccati solution's condition grows with cond(T)^2)
    np.testing.assert_allclose(b1.gain, K @ Ti,
                               rtol=0, atol=1e-9 * 10 ** (2 * log_cond) * np.linalg.norm(K @ Ti))
    # eq. (18) in the new coordinates: every mode at and above the bound is
    # Hurwitz; the brute force never says otherwise, the package never calls
    # one unstable
    Kt = b1.gain
    lams = {"reduced": np.linalg.eigvals(dense(net.reduced_laplacian))}
    L = np.linalg.eigvals(dense(net.laplacian))
    lams["laplacian"] = L[np.abs(L) > 1e-9 * np.abs(L).max()]
    for modes, bound in (("reduced", b1.group), ("laplacian", b1.pattern)):
        for d in (bound, 3 * bound, 100 * bound):
            for lam in lams[modes]:
                assert _certain_verdict(At - d * lam * Bt @ Kt, False) in (True, None)
            ms = modal_stability(At, Bt, Kt, net, d, modes=modes)
            assert ms.is_stable or ms.uncertain.any(), (modes, d, ms)
    return "unchanged"


BOUND_NETS = [(NET4, NET4_BOUNDS), (cycle_net(1.0, 1.0), (1 / 3, 0.5)),
              (cycle_net(0.2, 3.0), (1 / 0.6, 1 / 0.6)), (cycle_net(4.0, 0.5), (1 / 12, 1.0))]


@pytest.mark.parametrize("agent", [DOUBLE_INT, OSCILLATOR, COMPANION])
@pytest.mark.parametrize("k", range(len(BOUND_NETS)))
def test_bounds_with_the_weight_carried_along(agent, k):
    net, expected = BOUND_NETS[k]
    for log_cond in (0.0, 3.0):
        assert _bounds_case(agent, net, expected, log_cond, seed=k) == "unchanged"


@settings(max_examples=30, **SETTINGS)
@given(st.integers(0, 2), st.integers(0, len(BOUND_NETS) - 1), st.floats(0.0, 6.0),
       st.integers(0, 2**31))
def test_bounds_dense_T_property(a, k, log_cond, seed):
    net, expected = BOUND_NETS[k]
    _bounds_case((DOUBLE_INT, OSCILLATOR, COMPANION)[a], net, expected, log_cond, seed)


def _hand_radius(A, B):
    """The disc radius of the DARE design with Q = I, R = I, from scipy."""
    P = sla.solve_discrete_are(A, B, np.eye(A.shape[0]), np.eye(B.shape[1]))
    BtPA = B.T @ P @ A
    H = BtPA.T @ np.linalg.solve(B.T @ P @ B + np.eye(B.shape[1]), BtPA)
    return 1.0 / math.sqrt(np.linalg.eigvalsh(0.5 * (H + H.T))[-1])


def _hand_interval(lams, r):
    """``{d > 0 : |1 - d lam| < r}`` for real positive ``lam``:
    ``((1 - r) / lam, (1 + r) / lam)``, intersected."""
    lo = max(max((1 - r) / lam, 0.0) for lam in lams)
    hi = min((1 + r) / lam for lam in lams)
    return lo, hi


@pytest.mark.parametrize("h", [1e-3, 1e-2, 0.1])
@pytest.mark.parametrize("log_cond", [0.0, 2.0, 3.5])
def test_discrete_disc_bound_with_the_weight_carried_along(h, log_cond):
    """The radius ``r`` is invariant: ``A'^T P' B' = T^-T A^T P B`` and
    ``Q'^-1 (.)`` is similar to ``Q^-1 (.)``; on NET4 the group interval is
    ``|1 - 2 d| < r, |1 - 2.5 d| < r`` by hand."""
    sysd = ct.c2d(ct.ss(*OSCILLATOR, np.eye(2), 0), h)
    A, B = np.asarray(sysd.A), np.asarray(sysd.B)
    r = _hand_radius(A, B)
    T = _well_conditioned(2, log_cond, 11)
    At, Bt, Qt, _ = _carried(A, B, T)
    b1 = coupling_bounds(At, Bt, NET4, Q=Qt, dt=h, progress=False)
    assert b1.radius == pytest.approx(r, rel=1e-9 * 10 ** (2 * log_cond))
    (lo, hi), = b1.group_interval.intervals
    elo, ehi = _hand_interval((2.0, 2.5), r)
    assert lo == pytest.approx(elo, rel=1e-8 * 10 ** (2 * log_cond))
    assert hi == pytest.approx(ehi, rel=1e-8 * 10 ** (2 * log_cond))


# ---------------------------------------------------------------------------
# port agents of python-control
# ---------------------------------------------------------------------------

def _port_agents():
    """3-state agents with a port ``w -> z`` and an exogenous ``d -> y``:
    ``control.ss`` with ``C`` and ``D``; a double integrator behind a fast
    first-order filter, by ``control.interconnect``; both sampled at ``h =
    1e-3, 1e-2, 0.1`` by ``control.c2d``."""
    A = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
    B = np.array([[0.0, 0.0], [1.0, 0.3], [0.5, 1.0]])
    C = np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 2.0]])
    D = np.array([[0.0, 0.4], [0.7, 0.2]])
    ss = ct.ss(A, B, C, D, inputs=["w", "d"], outputs=["z", "y"])
    filt = ct.ss([[-20.0]], [[20.0]], [[1.0]], 0, inputs="w", outputs="u", name="filt")
    plant = ct.ss([[0, 1], [0, 0]], [[0, 0], [1, 1]], [[1, 1.5], [1, 0]], [[0, 0], [0, 0.1]],
                  inputs=["u", "d"], outputs=["z", "y"], name="plant")
    ic = ct.interconnect([filt, plant], connections=[["plant.u", "filt.u"]],
                         inplist=["filt.w", "plant.d"], inputs=["w", "d"],
                         outlist=["plant.z", "plant.y"], outputs=["z", "y"])
    out = [ss, ic]
    for h in (1e-3, 1e-2, 0.1):
        out += [ct.c2d(ss, h), ct.c2d(ic, h)]
    return out


PORT_AGENTS = _port_agents()
#: sigma(L-hat) and the nonzero sigma(L) of NET4 (see NET4_BOUNDS)
LAM_GROUP, LAM_PATTERN = (2.0, 2.5), (0.5, 2.0, 2.5)


def test_similarity_transform_convention():
    sys = PORT_AGENTS[1]
    T = _well_conditioned(3, 2.0, 3)
    zs = ct.similarity_transform(sys, T)
    Ti = np.linalg.inv(T)
    for got, want in ((zs.A, T @ sys.A @ Ti), (zs.B, T @ sys.B), (zs.C, sys.C @ Ti),
                      (zs.D, sys.D)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.linalg.norm(want) + 1e-300)
    assert zs.input_labels == ["w", "d"] and zs.output_labels == ["z", "y"]


def _undecided(d, s, slack=1e-9):
    return any(lo * (1 - slack) <= d <= hi * (1 + slack) for lo, hi in s.uncertain.intervals)


def _port_case(k, log_cond, seed):
    """Returns ``"unchanged"``, ``"undecided"`` or ``"changed"`` (a set of
    the rounded realization that differs, every decided coupling of it
    confirmed by exact arithmetic); any coupling decided against exact
    arithmetic fails."""
    sys = PORT_AGENTS[k]
    T = _well_conditioned(sys.nstates, log_cond, seed)
    p0 = agent_port(sys, inputs="w", outputs="z")
    p1 = agent_port(ct.similarity_transform(sys, T), inputs="w", outputs="z")
    disc = p0.discrete
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r0 = admissible_coupling(p0, NET4, progress=False)
        r1 = admissible_coupling(p1, NET4, progress=False)
        pts = _points(r0.group.set, r1.group.set, r1.group.uncertain, r1.pattern.set)
        for i, d in enumerate(pts[::2]):
            for p, r in ((p0, r0), (p1, r1)):
                G = p.B_w @ p.C_z
                for s, lams in ((r.group, LAM_GROUP), (r.pattern, LAM_PATTERN)):
                    if _undecided(d, s):
                        continue
                    truth = all(exact_stable(p.A, G, d * lam, disc) for lam in lams)
                    assert (d in s.set) == truth, (k, log_cond, seed, d, s)
            m1 = modal_stability(p1, NET4, d)
            truth = all(exact_stable(p1.A, p1.B_w @ p1.C_z, d * lam, disc) for lam in LAM_GROUP)
            if not m1.uncertain.any():
                assert m1.is_stable == truth, (k, log_cond, seed, d, m1)
            elif m1.is_stable:
                raise AssertionError("an undecided mode reported stable")
            # each quotient mode of the pattern as exact arithmetic says or
            # flagged undecided; where both are decided, the same pattern
            if i % 3:
                continue
            pats = [check_pattern((p,), NET4, d, None, exact=_exact_mode(p, d))
                    for p in (p0, p1)]
            if pats[0][1] and pats[1][1]:
                assert str(pats[0][0].groups) == str(pats[1][0].groups)
    if r1.group.uncertain or r1.pattern.uncertain:
        return "undecided"
    if _same(r1.group.set, r0.group.set, 1e-6) and _same(r1.pattern.set, r0.pattern.set, 1e-6):
        return "unchanged"
    return "changed"


def _exact_mode(p, d):
    """Exact verdict of the quotient mode of a real ``lam`` (those of NET4)."""
    return lambda lam: exact_stable(p.A, p.B_w @ p.C_z, d * lam.real, p.discrete)


def test_undecided_quotient_modes_are_flagged_in_the_pattern():
    """``control.c2d(ss, 0.1)`` in coordinates with ``cond(T) = 10^2.83``:
    at ``delta = 1e-9`` the quotient mode ``lambda = 0.5`` is Schur in exact
    arithmetic but within its own error bound of the unit circle (undecided:
    the pattern keeps the clusters apart and says so); at ``2.93e-8`` it is
    certified, and the pattern is the one of the original coordinates."""
    sys = PORT_AGENTS[6]
    assert sys.dt == 0.1
    p1 = agent_port(ct.similarity_transform(sys, _well_conditioned(3, 2.83, 1882349081)),
                    inputs="w", outputs="z")
    p0 = agent_port(sys, inputs="w", outputs="z")
    G = p1.B_w @ p1.C_z
    for d in (1e-9, 2.93e-8):
        assert exact_stable(p1.A, G, 0.5 * d, True)
    with pytest.warns(PrecisionWarning, match="undecided"):
        pat = asymptotic_pattern(p1, NET4, 1e-9)
    assert pat.uncertain.tolist() == [False, True] and pat.persisting.all()
    assert "undecided" in str(pat)
    pat, decided = check_pattern((p1,), NET4, 2.93e-8, None,
                                 exact=_exact_mode(p1, 2.93e-8))
    assert decided and pat.persisting.tolist() == [True, False]
    assert pat.groups == asymptotic_pattern(p0, NET4, 2.93e-8).groups == ((0, 1),)


def _port_bounds(k, log_cond, seed):
    """coupling_bounds of the transformed agent with ``Q = T^-T T^-1``
    against the untransformed one: the hand bounds in continuous time, the
    same radius and intervals in discrete time."""
    sys = PORT_AGENTS[k]
    T = _well_conditioned(sys.nstates, log_cond, seed)
    Ti = np.linalg.inv(T)
    zs = ct.similarity_transform(sys, T)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        b0 = coupling_bounds(sys, NET4, progress=False)
        try:
            b1 = coupling_bounds(zs, NET4, Q=0.5 * (Ti.T @ Ti + (Ti.T @ Ti).T), progress=False)
        except ParameterError:
            assert log_cond > 3.9
            return
    if not b0.dt:
        assert (b1.group, b1.pattern) == pytest.approx(NET4_BOUNDS, rel=1e-12)
        return
    assert b1.radius == pytest.approx(b0.radius, rel=1e-8 * 10 ** (2 * log_cond))
    assert b1.radius == pytest.approx(_hand_radius(np.asarray(sys.A), np.asarray(sys.B)),
                                      rel=1e-8 * 10 ** (2 * log_cond))
    for i0, i1 in ((b0.group_interval, b1.group_interval),
                   (b0.pattern_interval, b1.pattern_interval)):
        assert len(i0.intervals) == len(i1.intervals)
        for (a, b), (c, e) in zip(i0.intervals, i1.intervals):
            assert c == pytest.approx(a, rel=1e-7 * 10 ** (2 * log_cond), abs=1e-12)
            assert e == pytest.approx(b, rel=1e-7 * 10 ** (2 * log_cond))


def test_fixed_boundary_modes_are_invariant_under_dense_coordinates():
    """The double integrator behind a filter, sampled at ``h = 0.1``, in
    coordinates with ``cond(T) = 1e6``: its eigenvalues at 1 are
    controllable and observable through the port (they move with the
    coupling), so a small coupling is stable as in the original units --
    exact arithmetic on the transformed matrices says so -- and never
    certified unstable."""
    sys = PORT_AGENTS[7]
    assert sys.dt == 0.1 and sys.nstates == 3
    p1 = agent_port(ct.similarity_transform(sys, _well_conditioned(3, 6.0, 7)),
                    inputs="w", outputs="z")
    for d in (1e-6, 1e-4):
        assert all(exact_stable(p1.A, p1.B_w @ p1.C_z, d * lam, True) for lam in LAM_GROUP)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ms = modal_stability(p1, NET4, d)
            res = admissible_coupling(p1, NET4, progress=False)
        assert ms.is_stable or ms.uncertain.all()
        assert d in res.group.set or _undecided(d, res.group)


def test_a_trimmed_certified_edge_leaves_the_gap_undecided():
    """The ``control.ss`` agent with ``C``, ``D`` in coordinates with
    ``cond(T)`` near 8e5: the verdicts chatter between stable and
    undecided near ``delta = 62`` (exact arithmetic: stable).  Where the
    certified interval is trimmed to its last certified point, the rest up
    to the next undecided interval is undecided, never decided unstable."""
    p1 = agent_port(ct.similarity_transform(PORT_AGENTS[0],
                                            _well_conditioned(3, 5.893483969770948, 6)),
                    inputs="w", outputs="z")
    G = p1.B_w @ p1.C_z
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = admissible_coupling(p1, NET4, progress=False)
    for d in np.linspace(55.0, 80.0, 26):
        assert all(exact_stable(p1.A, G, d * lam, False) for lam in LAM_GROUP)
        assert d in res.group.set or _undecided(d, res.group), (d, res.group)


@pytest.mark.parametrize("k, log_cond, seed, deltas", [
    (5, 5.819552479296796, 344997561, (1e-3,)),
    (1, 5.992814925794411, 306564011, (1e-3, 1e-2, 100.0, 1000.0))])
def test_boundary_eigenvalue_near_a_zero_is_not_pinned(k, log_cond, seed, deltas):
    """The filtered double integrator (sampled at ``h = 0.01``; continuous)
    in coordinates with ``cond(T)`` near 7e5 and 1e6: its double eigenvalue
    (1; 0) is controllable and observable through the port, but known only
    to about 6e-3 there, and the loop has a zero beside it (0.9934; -2/3).
    The couplings tried are stable in exact arithmetic and must not be
    certified unstable (neither by modal_stability nor in the sets)."""
    p1 = agent_port(ct.similarity_transform(PORT_AGENTS[k],
                                            _well_conditioned(3, log_cond, seed)),
                    inputs="w", outputs="z")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = admissible_coupling(p1, NET4, progress=False)
        for d in deltas:
            assert all(exact_stable(p1.A, p1.B_w @ p1.C_z, d * lam, p1.discrete)
                       for lam in LAM_GROUP)
            ms = modal_stability(p1, NET4, d)
            assert ms.is_stable or ms.uncertain.all(), (d, ms)
            assert d in res.group.set or _undecided(d, res.group), (d, res.group)


def test_an_uncontrollable_oscillator_stays_fixed():
    """``A = diag([[0, 1], [-1, 0]], 1)`` with ``B = e3``, ``K = [0, 0, 2]``:
    the oscillator's ``+-i`` are uncontrollable, so every mode ``A - d lam
    B K`` keeps them (block diagonal: exactly ``+-i``, ``np.linalg.eigvals``
    of each mode agrees), and the third eigenvalue is ``1 - 2 d lam``.  In
    the given coordinates the verdict is certain: not stable.  In dense
    coordinates it is never "stable"; where the oscillator is coupled
    (``B = [0, 1, 1]^T``) its eigenvalues move and a stabilizing coupling
    is not pinned."""
    A = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    B = np.array([[0.0], [0.0], [1.0]])
    K = np.array([[0.0, 0.0, 2.0]])
    for lam in LAM_GROUP:
        mu = np.sort_complex(np.linalg.eigvals(A - 1.0 * lam * B @ K))
        np.testing.assert_allclose(mu, [1 - 2 * lam, -1j, 1j], atol=1e-15)
    ms = modal_stability(A, B, K, NET4, 1.0)
    assert not ms.is_stable and not ms.uncertain.any()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for log_cond in (2.0, 4.0):
            At, Bt, Kt = change_units(A, B, K, _well_conditioned(3, log_cond, 5))
            assert not modal_stability(At, Bt, Kt, NET4, 1.0).is_stable
    Bc = np.array([[0.0], [1.0], [1.0]])
    Kc = np.array([[0.0, 1.0, 2.0]])
    # det(sI - A + d BK) = s^3 + (3 d - 1) s^2 + (1 - d) s + 2 d - 1 (d =
    # delta lam): Routh holds at d = 0.52 and 0.65 (delta = 0.26), e.g.
    # 0.95 * 0.35 = 0.3325 > 0.3
    for lam in LAM_GROUP:
        assert exact_stable(A, Bc @ Kc, 0.26 * lam, False)
    ms = modal_stability(A, Bc, Kc, NET4, 0.26)
    assert ms.is_stable, ms


@settings(max_examples=8, **SETTINGS)
@given(st.integers(0, len(PORT_AGENTS) - 1), st.floats(0.0, 6.0), st.integers(0, 2**31))
def test_port_agents_dense_change_of_coordinates(k, log_cond, seed):
    _port_case(k, log_cond, seed)
    _port_bounds(k, log_cond, seed)


@pytest.mark.slow
@settings(max_examples=80, **SETTINGS)
@given(st.integers(0, len(PORT_AGENTS) - 1), st.floats(0.0, 6.0), st.integers(0, 2**31))
def test_port_agents_dense_change_of_coordinates_many(k, log_cond, seed):
    _port_case(k, log_cond, seed)
    _port_bounds(k, log_cond, seed)
