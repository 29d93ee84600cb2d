"""Tests of gcons_control.protocol.design.observer_protocol: observer-based output feedback.

Expected values come from computations written here: the observer equations
of Li, Duan, Chen & Huang (2010) assembled by hand into the full ``2 n N``
closed loop with ``np.kron``, its dense eigenvalues, ``scipy.linalg.expm``,
the gains of ``control.lqr`` / ``control.lqe`` (``dlqr`` / ``dlqe``), a
brute-force scan of ``delta`` and the final-state projector ``Pi`` from the
null spaces of ``L``.
"""

import math

import control
import numpy as np
import pytest
import scipy.linalg as sla
from tests.references import PAPER_CLUSTERS, paper_adjacency, ref_laplacian

import gcons_control as gc
from gcons_control.exceptions import (
    DimensionError,
    ParameterTypeError,
    ParameterError,
)

OSC_A = np.array([[0.0, 1.0], [-1.0, 0.0]])
OSC_B = np.array([[0.0], [1.0]])
POS_C = np.array([[1.0, 0.0]])


def hand_closed_loop(A, B, C, K, F, L, delta):
    """The closed loop of x' = A x - B K v, v' = (A - B K) v - F w,
    z = C (x - v), w = -delta (L (x) I) z, in the order (x_1..x_N, v_1..v_N)."""
    N = L.shape[0]
    I = np.eye(N)
    top = np.hstack([np.kron(I, A), -np.kron(I, B @ K)])
    bot = np.hstack([delta * np.kron(L, F @ C),
                     np.kron(I, A - B @ K) - delta * np.kron(L, F @ C)])
    return np.vstack([top, bot])


def agent_closed_loop(obs, L, delta):
    """I (x) A_agent - delta L (x) B_w C_z from the returned StateSpace's
    port (agent-major order [x_1; v_1; x_2; v_2; ...])."""
    sys = obs.sys
    p = len(obs.port_inputs)
    A, Bw, Cz = np.asarray(sys.A), np.asarray(sys.B)[:, :p], np.asarray(sys.C)[:p]
    return np.kron(np.eye(L.shape[0]), A) - delta * np.kron(L, Bw @ Cz)


def same_multiset(a, b, rtol=1e-7):
    a, b = np.sort_complex(np.asarray(a)), np.sort_complex(np.asarray(b))
    assert a.shape == b.shape
    # greedy matching (sort_complex is not stable across near-ties)
    b = list(b)
    scale = max(1.0, np.abs(a).max())
    for z in a:
        j = int(np.argmin(np.abs(np.asarray(b) - z)))
        assert abs(b[j] - z) <= rtol * scale, (z, b[j])
        b.pop(j)


def disagreement_block(Acl, labels, m):
    """W^T Acl W with W an orthonormal basis of the complement of the
    cluster-synchronous subspace span(1_C) (x) R^m (agent-major states):
    that subspace is invariant for an equitable partition, so group
    consensus is W^T Acl W Hurwitz (Schur)."""
    N = len(labels)
    V = np.zeros((N, max(labels) + 1))
    V[np.arange(N), labels] = 1.0
    S = np.kron(V, np.eye(m))
    Qf, _ = np.linalg.qr(S, mode="complete")
    W = Qf[:, S.shape[1]:]
    return W.T @ Acl @ W


def random_plant(rng, n=3, m=1, p=1):
    while True:
        A = rng.normal(size=(n, n))
        B = rng.normal(size=(n, m))
        C = rng.normal(size=(p, n))
        if np.linalg.eigvals(A).real.max() > 0.1:
            return A, B, C


PAPER_LABELS = np.zeros(10, dtype=int)
for _c, _members in enumerate(PAPER_CLUSTERS):
    PAPER_LABELS[list(_members)] = _c


# ---------------------------------------------------------------------------
# gains: control.lqr / control.lqe (dlqr / dlqe)
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(4))
def test_gains_are_lqr_and_lqe(seed):
    rng = np.random.default_rng(seed)
    A, B, C = random_plant(rng, n=3, m=2, p=2)
    Q, R = np.diag([1.0, 2.0, 3.0]), np.diag([0.5, 2.0])
    QN, RN = np.diag([2.0, 1.0, 0.5]), np.diag([1.0, 4.0])
    _sys, K, F = gc.observer_protocol(A, B, C, Q=Q, R=R, QN=QN, RN=RN)
    np.testing.assert_allclose(K, control.lqr(A, B, Q, R)[0], rtol=1e-7, atol=1e-9)
    L_lqe, _, _ = control.lqe(A, np.eye(3), C, QN, RN)
    np.testing.assert_allclose(F, L_lqe, rtol=1e-7, atol=1e-9)
    obs = gc.observer_protocol(A, B, C, Q=Q, R=R, QN=QN, RN=RN)
    S = obs.S
    res = A @ S + S @ A.T - S @ C.T @ np.linalg.solve(RN, C @ S) + QN
    assert np.linalg.norm(res) <= 1e-8 * np.linalg.norm(QN + A @ S)
    assert np.linalg.eigvals(A - B @ K).real.max() < 0        # u = -K v
    assert np.linalg.eigvals(A - F @ C).real.max() < 0
    same_multiset(obs.E, np.linalg.eigvals(A - B @ K))
    same_multiset(obs.E_obs, np.linalg.eigvals(A - F @ C))


def test_discrete_gains_are_dlqr_and_dlqe():
    sysd = control.c2d(control.ss(OSC_A, OSC_B, POS_C, 0), 0.5)
    obs = gc.observer_protocol(sysd)
    assert obs.dt == 0.5 and obs.sys.dt == 0.5
    np.testing.assert_allclose(obs.K, control.dlqr(sysd.A, sysd.B, np.eye(2), 1)[0],
                               rtol=1e-8)
    np.testing.assert_allclose(obs.F, control.dlqe(sysd.A, np.eye(2), sysd.C,
                                                   np.eye(2), 1)[0], rtol=1e-8)
    assert max(abs(np.linalg.eigvals(sysd.A - obs.F @ sysd.C))) < 1


# ---------------------------------------------------------------------------
# the StateSpace agent and the separation of the modes
# ---------------------------------------------------------------------------

def test_agent_signals_and_port():
    obs = gc.observer_protocol(OSC_A, OSC_B, POS_C)
    sys = obs.sys
    assert isinstance(sys, control.StateSpace) and sys.dt == 0
    assert sys.state_labels == ["x[0]", "x[1]", "v[0]", "v[1]"]
    assert sys.input_labels == ["w[0]"] and sys.output_labels == ["z[0]", "y[0]"]
    assert obs.port_inputs == ("w[0]",) and obs.port_outputs == ("z[0]",)
    np.testing.assert_array_equal(sys.D, 0)
    # z = C x - C v, y = C x; w enters the observer only, as -F
    np.testing.assert_allclose(sys.C, [[1, 0, -1, 0], [1, 0, 0, 0]])
    np.testing.assert_allclose(sys.B[:2], 0)
    np.testing.assert_allclose(sys.B[2:], -obs.F)


def test_feedthrough_plant_keeps_z_free_of_d():
    """y = C x + D u with u = -K v: y carries -D K v, z = C (x - v) none."""
    D = np.array([[0.3]])
    obs = gc.observer_protocol(control.ss(OSC_A, OSC_B, POS_C, D))
    np.testing.assert_allclose(obs.sys.C[0], [1, 0, -1, 0])
    np.testing.assert_allclose(obs.sys.C[1], np.hstack([POS_C[0], -(D @ obs.K)[0]]))


@pytest.mark.parametrize("seed", range(3))
def test_full_closed_loop_separates_into_modes(seed):
    """Dense eigenvalues of the hand-built 2nN closed loop = N copies of
    sigma(A - BK) and sigma(A - delta lambda F C) over lambda in sigma(L);
    the returned StateSpace closes into the same loop."""
    rng = np.random.default_rng(seed)
    A, B, C = random_plant(rng, n=3, m=1, p=1)
    W = rng.uniform(0.2, 1.5, size=(5, 5)) * (rng.random((5, 5)) < 0.6)
    np.fill_diagonal(W, 0.0)
    L = ref_laplacian(W)
    delta = 0.8
    obs = gc.observer_protocol(A, B, C)
    K, F = control.lqr(A, B, np.eye(3), 1)[0], control.lqe(A, np.eye(3), C, np.eye(3), 1)[0]
    full = np.linalg.eigvals(hand_closed_loop(A, B, C, K, F, L, delta))
    expect = [np.linalg.eigvals(A - B @ K)] * 5
    expect += [np.linalg.eigvals(A - delta * lam * F @ C) for lam in np.linalg.eigvals(L)]
    same_multiset(full, np.concatenate(expect), rtol=1e-6)
    same_multiset(np.linalg.eigvals(agent_closed_loop(obs, L, delta)), full, rtol=1e-6)
    # one mode: M(sigma) of the result against the hand blocks
    sigma = 0.9 + 0.4j
    same_multiset(np.linalg.eigvals(obs.mode(sigma)),
                  np.concatenate([np.linalg.eigvals(A - B @ K),
                                  np.linalg.eigvals(A - sigma * F @ C)]))
    np.testing.assert_allclose(obs.error_mode(sigma), A - sigma * F @ C)


# ---------------------------------------------------------------------------
# the bounds analogous to (17), (23); continuous and discrete
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(4))
def test_error_mode_hurwitz_on_half_plane(seed):
    """Re sigma >= 1/2 => A - sigma F C Hurwitz (the dual of eq. (18)), for
    an unstable plant, on a grid reaching far out and onto the line."""
    rng = np.random.default_rng(seed)
    A, B, C = random_plant(rng, n=4, m=1, p=2)
    F = control.lqe(A, np.eye(4), C, np.eye(4), np.eye(2))[0]
    obs = gc.observer_protocol(A, B, C)
    np.testing.assert_allclose(obs.F, F, rtol=1e-7, atol=1e-9)
    re = np.concatenate([[0.5], np.geomspace(0.5, 200, 25)])
    im = np.concatenate([[0.0], np.linspace(-60, 60, 25)])
    for a in re:
        for b in im:
            assert np.linalg.eigvals(A - (a + 1j * b) * F @ C).real.max() < 0


def test_paper_bounds_and_brute_force_group_set():
    """Continuous: the bounds are (17), (23) of the network; every delta of
    a scan at or above the group bound gives group consensus of the full
    40-state loop, and the scan's group set agrees with admissible_coupling
    on the agent's port matrices."""
    W = paper_adjacency()
    net = gc.ClusteredNetwork(W, PAPER_CLUSTERS, convention="in")
    obs = gc.observer_protocol(OSC_A, OSC_B, POS_C, net)
    lhat_min = 1.6 - math.sqrt(0.26)          # smallest eigenvalue of [[1.1,-.1],[-.1,2.1]]
    assert obs.bounds.group == pytest.approx(1 / (2 * lhat_min), rel=1e-10)
    assert obs.bounds.pattern == pytest.approx(2.5, rel=1e-10)
    L = ref_laplacian(W)
    K = control.lqr(OSC_A, OSC_B, np.eye(2), 1)[0]
    F = control.lqe(OSC_A, np.eye(2), POS_C, np.eye(2), 1)[0]
    adm = gc.admissible_coupling(*obs.port_matrices, net, progress=False)
    deltas = np.concatenate([np.geomspace(1e-3, 20, 120), [obs.bounds.group]])
    for d in deltas:
        Acl = hand_closed_loop(OSC_A, OSC_B, POS_C, K, F, L, d)
        # reorder (x-stack, v-stack) to agent-major [x_l; v_l]
        perm = np.concatenate([[l * 2, l * 2 + 1, 20 + l * 2, 20 + l * 2 + 1]
                               for l in range(10)])
        Acl = Acl[np.ix_(perm, perm)]
        ok = np.linalg.eigvals(disagreement_block(Acl, PAPER_LABELS, 4)).real.max() < 0
        if d >= obs.bounds.group:
            assert ok, d
        assert ok == (d in adm), d


def test_discrete_radius_and_intervals():
    """Sampled oscillator: A - sigma F C Schur on the disc |1 - sigma| < r,
    and each delta of the group interval makes the 40-state loop's
    disagreement block Schur."""
    h = 0.5
    sysd = control.c2d(control.ss(OSC_A, OSC_B, POS_C, 0), h)
    W = paper_adjacency()
    net = gc.ClusteredNetwork(W, PAPER_CLUSTERS, convention="in")
    obs = gc.observer_protocol(sysd, net=net)
    Ad, Cd = sysd.A, sysd.C
    F = control.dlqe(Ad, np.eye(2), Cd, np.eye(2), 1)[0]
    # the radius by its formula, from dlqe's Riccati solution
    S = control.dlqe(Ad, np.eye(2), Cd, np.eye(2), 1)[1]
    H = Ad @ S @ Cd.T @ np.linalg.solve(Cd @ S @ Cd.T + 1, Cd @ S @ Ad.T)
    r = 1 / math.sqrt(np.linalg.eigvalsh(0.5 * (H + H.T)).max())
    assert obs.radius == pytest.approx(r, rel=1e-8)
    rng = np.random.default_rng(0)
    for _ in range(300):
        s = 1 + r * math.sqrt(rng.random()) * np.exp(2j * math.pi * rng.random())
        assert max(abs(np.linalg.eigvals(Ad - s * F @ Cd))) < 1
    (lo, hi), = obs.bounds.group_interval.intervals
    L = ref_laplacian(W)
    K = control.dlqr(Ad, sysd.B, np.eye(2), 1)[0]
    for d in np.linspace(lo, hi, 12)[1:-1]:
        Acl = np.kron(np.eye(10), obs.sys.A) - d * np.kron(
            L, obs.sys.B[:, :1] @ obs.sys.C[:1])
        blk = disagreement_block(Acl, PAPER_LABELS, 4)
        assert max(abs(np.linalg.eigvals(blk))) < 1, d
        # the hand-built loop (x-stack, v-stack) has the same spectrum
        same_multiset(np.linalg.eigvals(Acl), np.linalg.eigvals(
            hand_closed_loop(Ad, sysd.B, Cd, K, F, L, d)), rtol=1e-6)


def test_bounds_scale_with_weights():
    """Weights times c: bounds times 1 / c, radius unchanged (no absolute floor)."""
    W = paper_adjacency()
    b1 = gc.observer_protocol(OSC_A, OSC_B, POS_C, gc.ClusteredNetwork(W, PAPER_CLUSTERS, convention="in"))
    for c in (1e-3, 1e4):
        b2 = gc.observer_protocol(OSC_A, OSC_B, POS_C,
                                  gc.ClusteredNetwork(c * W, PAPER_CLUSTERS, convention="in"))
        assert b2.bounds.group == pytest.approx(b1.bounds.group / c, rel=1e-10)
        assert b2.bounds.pattern == pytest.approx(b1.bounds.pattern / c, rel=1e-10)


# ---------------------------------------------------------------------------
# Theorem 3 by simulation: the 3-group pattern from x(0) - v(0)
# ---------------------------------------------------------------------------

def test_paper_pattern_by_expm():
    """delta = 2.5 (the pattern bound): x(T) -> (Pi (x) e^{AT}) (x0 - v0),
    v(T) -> 0, three groups; Pi from the null spaces of L."""
    W = paper_adjacency()
    net = gc.ClusteredNetwork(W, PAPER_CLUSTERS, convention="in")
    obs = gc.observer_protocol(OSC_A, OSC_B, POS_C, net)
    L = ref_laplacian(W)
    R0, L0 = sla.null_space(L), sla.null_space(L.T).T
    assert R0.shape[1] == L0.shape[0] == 2       # two root components: Lemma 1
    Pi = R0 @ np.linalg.solve(L0 @ R0, L0)
    rng = np.random.default_rng(3)
    x0, v0 = rng.normal(size=(10, 2)), rng.normal(size=(10, 2))
    X0 = np.hstack([x0, v0]).ravel()                  # agent-major [x_l; v_l]
    T = 80.0
    XT = (sla.expm(agent_closed_loop(obs, L, obs.bounds.pattern) * T) @ X0).reshape(10, 4)
    expect = (Pi @ (x0 - v0)) @ sla.expm(OSC_A * T).T
    np.testing.assert_allclose(XT[:, :2], expect, atol=1e-6)
    np.testing.assert_allclose(XT[:, 2:], 0, atol=1e-6)
    # three groups: the distinct rows of Pi, {0-3, 6, 7}, {4, 5}, {8, 9}
    assert len({tuple(np.round(row, 8)) for row in Pi}) == 3
    gap = min(np.linalg.norm(XT[0, :2] - XT[4, :2]), np.linalg.norm(XT[0, :2] - XT[8, :2]),
              np.linalg.norm(XT[4, :2] - XT[8, :2]))
    assert gap > 1e-2 and np.abs(XT[[1, 2, 3, 6, 7], :2] - XT[0, :2]).max() < 1e-6


# ---------------------------------------------------------------------------
# inputs
# ---------------------------------------------------------------------------

def test_transfer_function_agent_is_converted():
    """1 / (s^2 + 1) measured at its output: control.tf2ss's realization."""
    tf = control.tf([1], [1, 0, 1])
    ss = control.tf2ss(tf)
    obs_tf = gc.observer_protocol(tf, net=gc.paper_network())
    obs = gc.observer_protocol(ss, net=gc.paper_network())
    assert obs_tf.sys.nstates == 4
    np.testing.assert_allclose(obs_tf.K, control.lqr(ss.A, ss.B, np.eye(2), 1)[0], rtol=1e-8)
    np.testing.assert_allclose(obs_tf.F, obs.F)
    assert obs_tf.bounds.group == pytest.approx(1 / (2 * (1.6 - math.sqrt(0.26))))


def test_bad_inputs_raise_named_errors():
    with pytest.raises(ParameterError, match="C .*required"):
        gc.observer_protocol(OSC_A, OSC_B)
    with pytest.raises(ParameterError, match="C must be None"):
        gc.observer_protocol(control.ss(OSC_A, OSC_B, POS_C, 0), None, POS_C)
    with pytest.raises(DimensionError, match="C"):
        gc.observer_protocol(OSC_A, OSC_B, [[1.0, 0.0, 0.0]])
    with pytest.raises(ParameterError, match="not detectable"):
        gc.observer_protocol(np.diag([1.0, -1.0]), [[1.0], [1.0]], [[0.0, 1.0]])
    with pytest.raises(ParameterError, match=r"\(A, B\) is not stabilizable"):
        gc.observer_protocol(np.diag([1.0, -1.0]), [[0.0], [1.0]], [[1.0, 1.0]])
    with pytest.raises(ParameterError, match="QN must be positive definite"):
        gc.observer_protocol(OSC_A, OSC_B, POS_C, QN=np.diag([1.0, 0.0]))
    with pytest.raises(ParameterTypeError, match="linear"):
        gc.observer_protocol(control.nlsys(lambda t, x, u, p: -x, states=1, inputs=1,
                                           outputs=1))
    with pytest.raises(ParameterTypeError, match="ClusteredNetwork"):
        gc.observer_protocol(OSC_A, OSC_B, POS_C, np.eye(10))
    with pytest.raises(ParameterError, match="sparse"):
        gc.observer_protocol(control.c2d(control.ss(OSC_A, OSC_B, POS_C, 0), 0.5),
                             net=gc.paper_network(), method="sparse")


def test_caller_arrays_not_mutated_and_result_frozen():
    A, B, C = OSC_A.copy(), OSC_B.copy(), POS_C.copy()
    obs = gc.observer_protocol(A, B, C, gc.paper_network())
    np.testing.assert_array_equal(A, OSC_A)
    np.testing.assert_array_equal(C, POS_C)
    import dataclasses
    with pytest.raises(dataclasses.FrozenInstanceError):
        obs.K = None
    import json
    d = json.loads(json.dumps(obs.to_dict()))
    assert d["bounds"]["pattern"] == pytest.approx(2.5)
    assert "Re sigma >= 1/2" in str(obs) and "(17)" in str(obs)


@pytest.mark.filterwarnings("ignore::gcons_control.exceptions.SamplingWarning")  # arbitrary A
@pytest.mark.parametrize("seed", range(3))
def test_discrete_radius_on_random_plants(seed):
    """The disc |1 - sigma| < r of the error mode, r from dlqe's Riccati
    solution by its formula; random samples of the disc are Schur, and the
    radius is the observer's, not the controller's (they differ here)."""
    rng = np.random.default_rng(10 + seed)
    A, B, C = random_plant(rng, n=3, m=1, p=2)
    A = 1.1 * A / max(abs(np.linalg.eigvals(A)))          # spectral radius 1.1
    QN, RN = np.diag([1.0, 2.0, 0.5]), np.diag([1.0, 3.0])
    obs = gc.observer_protocol(A, B, C, QN=QN, RN=RN, dt=1.0)
    F, S, _ = control.dlqe(A, np.eye(3), C, QN, RN)
    np.testing.assert_allclose(obs.F, F, rtol=1e-7, atol=1e-9)
    w, V = np.linalg.eigh(QN)
    Qih = (V / np.sqrt(w)) @ V.T
    H = Qih @ A @ S @ C.T @ np.linalg.solve(C @ S @ C.T + RN, C @ S @ A.T) @ Qih
    r = 1 / math.sqrt(np.linalg.eigvalsh(0.5 * (H + H.T)).max())
    assert obs.radius == pytest.approx(r, rel=1e-8)
    r_ctrl = gc.coupling_bounds(A, B, gc.paper_network(), dt=1.0).radius
    assert abs(r_ctrl - r) > 1e-3 * r
    for _ in range(200):
        s = 1 + r * math.sqrt(rng.random()) * np.exp(2j * math.pi * rng.random())
        assert max(abs(np.linalg.eigvals(A - s * F @ C))) < 1
