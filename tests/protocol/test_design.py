"""Tests of gcons_control.protocol.design: the Riccati gain (16) and the bounds (17), (23)."""

import json
import warnings

import numpy as np
import pytest

from gcons_control.exceptions import (
    DimensionError,
    HurwitzWarning,
    NotConsensusableError,
    NotEquitableError,
    ParameterError,
)
from gcons_control.graph.network import ClusteredNetwork
from gcons_control.paper.example import paper_network
from gcons_control.protocol.design import (
    CouplingBounds,
    consensus_gain,
    coupling_bounds,
    is_stabilizable,
)
from tests.references import PAPER_CLUSTERS, consensusable_lift, paper_adjacency

OSC_A = np.array([[0.0, 1.0], [-1.0, 0.0]])
OSC_B = np.array([[0.0], [1.0]])


def not_consensusable_network():
    # cluster {0, 1} has no in-edges: two roots, while the quotient needs one
    W = np.zeros((4, 4))
    W[2, 0] = W[3, 1] = 1.0
    W[3, 2] = 0.5
    return ClusteredNetwork(W, [(0, 1), (2, 3)], convention="in")


# ---------------------------------------------------------------------------
# consensus_gain
# ---------------------------------------------------------------------------

_rng = np.random.default_rng(20240607)
_M6 = _rng.standard_normal((6, 6))
RICCATI_CASES = [
    # (label, A, B, Q, R)
    ("oscillator", OSC_A, OSC_B, None, None),
    ("oscillator Q=diag", OSC_A, OSC_B, np.diag([3.0, 0.5]), 2.0),
    ("double integrator", [[0, 1], [0, 0]], [[0], [1]], np.diag([1.0, 2.0]),
     [[0.5]]),
    ("scalar unstable", [[1.0]], [[1.0]], None, None),
    ("multi-input", [[0.5, 1, 0], [0, 0.2, 1], [-1, 0, 0.1]],
     [[1, 0], [0, 0], [0, 1]], np.eye(3), [[2.0, 0.5], [0.5, 1.0]]),
    ("ill-scaled Q", [[1.0, 0], [0, -1.0]], [[1.0], [1.0]],
     np.diag([1.0, 1e-6]), None),
    ("stable uncontrollable mode", [[-1.0, 0], [0, 1.0]], [[0.0], [1.0]],
     None, None),
    ("random 6x6, 2 inputs", _M6, _rng.standard_normal((6, 2)),
     _M6.T @ _M6 + np.eye(6), np.diag([1.0, 3.0])),
    ("1-D B", OSC_A, np.array([0.0, 1.0]), None, None),
]


@pytest.mark.parametrize("label,A,B,Q,R", RICCATI_CASES,
                         ids=[c[0] for c in RICCATI_CASES])
def test_riccati_residual(label, A, B, Q, R):
    A = np.asarray(A, float)
    B = np.asarray(B, float).reshape(A.shape[0], -1)
    n, m = B.shape
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HurwitzWarning)
        K, P, _ = consensus_gain(A, B, Q, R)
    Qm = np.eye(n) if Q is None else np.asarray(Q, float)
    Rm = np.eye(m) if R is None else np.atleast_2d(np.asarray(R, float))
    res = A.T @ P + P @ A - P @ B @ np.linalg.solve(Rm, B.T @ P) + Qm
    scale = np.linalg.norm(Qm) + 2 * np.linalg.norm(A) * np.linalg.norm(P) \
        + np.linalg.norm(P) ** 2 * np.linalg.norm(B) ** 2 / np.min(
            np.linalg.eigvalsh(Rm))
    assert np.linalg.norm(res) <= 1e-10 * scale
    assert K.shape == (m, n) and P.shape == (n, n)
    np.testing.assert_allclose(P, P.T, atol=0)
    assert np.min(np.linalg.eigvalsh(P)) >= -1e-10 * np.linalg.norm(P)
    np.testing.assert_allclose(K, np.linalg.solve(Rm, B.T @ P), rtol=1e-12,
                               atol=1e-14)
    assert np.max(np.linalg.eigvals(A - B @ K).real) < 0


def test_oscillator_gain_matches_paper():
    K, P, _ = consensus_gain(OSC_A, OSC_B)
    np.testing.assert_allclose(K, [[0.41421, 1.35219]], atol=5e-6)
    np.testing.assert_allclose(K[0, 0], np.sqrt(2) - 1, rtol=1e-12)


def test_scalar_closed_form():
    K, P, _ = consensus_gain([[1.0]], [[1.0]])
    np.testing.assert_allclose(P, [[1 + np.sqrt(2)]], rtol=1e-12)


def test_gain_margin_eq18():
    # Re c >= 1/2 keeps A - c B K Hurwitz (eq. (18)), also for complex c
    K, _, _ = consensus_gain(OSC_A, OSC_B)
    for c in [0.5, 0.5 + 3j, 0.5 - 10j, 2.0 + 1j, 50.0]:
        assert np.max(np.linalg.eigvals(OSC_A - c * OSC_B @ K).real) < 0


@pytest.mark.parametrize("A,B", [
    ([[1.0, 0.0], [0.0, -1.0]], [[0.0], [1.0]]),            # unstable mode
    ([[0, 1, 0], [-1, 0, 0], [0, 0, -1.0]], [[0.0], [0.0], [1.0]]),  # on axis
    ([[0.0, 1.0], [0.0, 0.0]], [[1.0], [0.0]]),             # Jordan block
])
def test_unstabilizable_raises(A, B):
    assert not is_stabilizable(A, B)
    with pytest.raises(ParameterError, match="not stabilizable"):
        consensus_gain(A, B)


def test_stabilizable_not_controllable_is_fine():
    A = [[-1.0, 0.0], [0.0, 1.0]]
    B = [[0.0], [1.0]]
    assert is_stabilizable(A, B)
    K, _, _ = consensus_gain(A, B)
    assert np.max(np.linalg.eigvals(np.array(A) - np.array(B) @ K).real) < 0


def test_stabilizability_scale_invariant():
    A = np.array([[1.0, 0.0], [0.0, -1.0]])
    B = np.array([[1.0], [1.0]])
    for s in (1e-6, 1.0, 1e6):
        assert is_stabilizable(s * A, s * B)
        assert not is_stabilizable(s * A, s * np.array([[0.0], [1.0]]))


@pytest.mark.parametrize("Q,R,match", [
    (np.diag([1.0, -1.0]), None, "Q must be positive definite.*smallest eigenvalue is -1"),
    (np.diag([1.0, 0.0]), None, "Q must be positive definite.*smallest eigenvalue is 0"),
    (np.zeros((2, 2)), None, "Q must be positive definite.*smallest eigenvalue is 0"),
    ([[1.0, 0.5], [0.0, 1.0]], None, "Q must be symmetric"),
    (None, [[0.0]], "R must be positive definite"),
    (None, [[-2.0]], "R must be positive definite.*-2"),
])
def test_bad_weights(Q, R, match):
    with pytest.raises(ParameterError, match=match):
        consensus_gain(OSC_A, OSC_B, Q, R)


def test_semidefinite_q_refused():
    """With Q = 0 the scalar agent x' = x + u would get K = 2 (P = 2), and at
    the bound (17) the mode A - BK/2 = 0 is only marginally stable: eq. (18)
    needs Q > 0, so Q = 0 is refused, naming the smallest eigenvalue."""
    with pytest.raises(ParameterError, match="smallest eigenvalue is 0"):
        consensus_gain([[1.0]], [[1.0]], Q=[[0.0]])
    # weight_tol sets the definiteness margin relative to ||Q||
    with pytest.raises(ParameterError, match="positive definite"):
        consensus_gain(OSC_A, OSC_B, Q=np.diag([1.0, 1e-9]), weight_tol=1e-8)
    K, _, _ = consensus_gain(OSC_A, OSC_B, Q=np.diag([1.0, 1e-9]), weight_tol=1e-10)
    assert np.all(np.isfinite(K))


@pytest.mark.parametrize("a", [1e-8, 1.0, 1e8])
@pytest.mark.parametrize("q", [1e-10, 1.0, 1e10])
def test_scalar_riccati_closed_form_at_every_scale(a, q):
    """Scalar agent x' = a x + u: 2 a p - p^2 + q = 0, p = a + sqrt(a^2 + q).
    The verification of P is relative to the terms, so no scale is refused
    (``control.care`` itself is accurate to about 1e-9 when q << a^2)."""
    K, P, _ = consensus_gain([[a]], [[1.0]], Q=[[q]])
    p = a + np.sqrt(a * a + q)
    np.testing.assert_allclose(P, [[p]], rtol=1e-8)
    np.testing.assert_allclose(K, [[p]], rtol=1e-8)


def test_returned_solution_is_verified(monkeypatch):
    """A wrong P from the solver is caught before it is returned."""
    import gcons_control.protocol.design as design

    good = design.control.care

    def wrong(A, B, Q, R):
        P, L, G = good(A, B, Q, R)
        return 1.01 * P, L, G            # residual of order 1e-2

    monkeypatch.setattr(design.control, "care", wrong)
    with pytest.raises(ParameterError, match="Riccati residual"):
        consensus_gain(OSC_A, OSC_B)

    def indefinite(A, B, Q, R):
        P, L, G = good(A, B, Q, R)
        return -P, L, G

    monkeypatch.setattr(design.control, "care", indefinite)
    with pytest.raises(ParameterError, match="not positive definite"):
        consensus_gain(OSC_A, OSC_B)


def test_tolerance_keywords():
    with pytest.raises(TypeError, match="tol"):
        consensus_gain(OSC_A, OSC_B, tol=1e-8)
    with pytest.raises(ParameterError, match="pbh_tol"):
        consensus_gain(OSC_A, OSC_B, pbh_tol=-1.0)
    with pytest.raises(ParameterError, match="weight_tol"):
        consensus_gain(OSC_A, OSC_B, weight_tol=np.nan)
    # pbh_tol: a weakly controllable unstable mode is uncontrollable for a
    # loose enough rank tolerance
    A = np.diag([1.0, -1.0])
    B = np.array([[1e-6], [1.0]])
    assert is_stabilizable(A, B)
    assert not is_stabilizable(A, B, pbh_tol=1e-3)
    with pytest.raises(ParameterError):
        consensus_gain(A, B, pbh_tol=1e-3)


def test_nearly_symmetric_q_is_symmetrized():
    Q = np.eye(2) + np.array([[0.0, 1e-13], [0.0, 0.0]])
    K, P, _ = consensus_gain(OSC_A, OSC_B, Q)
    np.testing.assert_allclose(K, consensus_gain(OSC_A, OSC_B)[0], atol=1e-12)


@pytest.mark.parametrize("A,B,Q,R,name", [
    ([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]], OSC_B, None, None, "A"),
    (OSC_A, [[0.0], [1.0], [2.0]], None, None, "B"),
    (OSC_A, np.zeros((2, 0)), None, None, "B"),
    (OSC_A, OSC_B, np.eye(3), None, "Q"),
    (OSC_A, OSC_B, None, np.eye(2), "R"),
])
def test_shape_errors_name_the_matrix(A, B, Q, R, name):
    with pytest.raises(DimensionError, match=rf"{name} matrix.*expected.*found"):
        consensus_gain(A, B, Q, R)


def test_nonfinite_and_complex_rejected():
    with pytest.raises(ValueError, match="A must be finite"):
        consensus_gain([[np.nan, 1.0], [0.0, 0.0]], OSC_B)
    with pytest.raises(ValueError, match="B must be real"):
        consensus_gain(OSC_A, OSC_B * 1j)


def test_hurwitz_warns_but_returns():
    with pytest.warns(HurwitzWarning):
        K, P, _ = consensus_gain([[-1.0, 0.0], [0.0, -2.0]], [[1.0], [1.0]])
    assert np.all(np.isfinite(K))


def test_inputs_not_mutated():
    A, B, Q, R = OSC_A.copy(), OSC_B.copy(), np.diag([2.0, 1.0]), np.eye(1)
    copies = [M.copy() for M in (A, B, Q, R)]
    consensus_gain(A, B, Q, R)
    for M, C in zip((A, B, Q, R), copies):
        np.testing.assert_array_equal(M, C)


# ---------------------------------------------------------------------------
# coupling_bounds
# ---------------------------------------------------------------------------

def test_paper_bounds():
    b = coupling_bounds(paper_network())
    assert isinstance(b, CouplingBounds)
    assert b.min_re_reduced == pytest.approx(1.0901, abs=5e-5)
    assert b.lambda_underline == pytest.approx(0.2, abs=1e-12)
    assert b.group == pytest.approx(0.4587, abs=5e-5)
    assert b.pattern == pytest.approx(2.5, abs=1e-10)
    # exact: the smaller eigenvalue of the L-hat block [[1.1, -0.1], [-0.1, 2.1]]
    assert b.min_re_reduced == pytest.approx(1.6 - np.sqrt(0.26), rel=1e-12)
    assert b.min_re_reduced_eigenvalue.real == pytest.approx(b.min_re_reduced)
    assert b.lambda_underline_eigenvalue.real == pytest.approx(0.2)


def test_bounds_str_and_dict():
    b = coupling_bounds(paper_network())
    s = str(b)
    assert "0.45867" in s and "2.5" in s and "(17)" in s and "(23)" in s
    d = json.loads(json.dumps(b.to_dict()))
    assert d["group"] == pytest.approx(b.group)
    assert d["min_re_reduced_eigenvalue"][0] == pytest.approx(1.0901, abs=5e-5)
    with pytest.raises(Exception):
        b.group = 1.0  # frozen


@pytest.mark.parametrize("seed", range(6))
def test_bounds_on_random_networks(seed):
    """pattern >= group (sigma(L-hat) is part of the nonzero sigma(L)), and
    the bounds make the modes Hurwitz with the Riccati gain (Theorems 1, 3),
    also for complex eigenvalues."""
    rng = np.random.default_rng(seed)
    W, clusters = consensusable_lift(rng, [3, 2, 4, 1])
    net = ClusteredNetwork(W, clusters)
    b = coupling_bounds(net)
    assert b.pattern >= b.group * (1 - 1e-12) > 0
    lhat = np.linalg.eigvals(np.asarray(net.reduced_laplacian))
    assert b.min_re_reduced == pytest.approx(lhat.real.min(), rel=1e-9)
    K, _, _ = consensus_gain(OSC_A, OSC_B)
    for lam in lhat:
        M = OSC_A - b.group * lam * OSC_B @ K
        assert np.max(np.linalg.eigvals(M).real) < 0


def test_not_consensusable_raises_with_reason():
    with pytest.raises(NotConsensusableError, match="no coupling bound"):
        coupling_bounds(not_consensusable_network())


def test_not_equitable_raises():
    W = paper_adjacency()
    W[0, 6] = 0.3  # node 0 now gets 0.3 from cluster {6, 7}, node 1 only 0.1
    net = ClusteredNetwork(W, PAPER_CLUSTERS)
    with pytest.raises(NotEquitableError):
        coupling_bounds(net)


def test_bad_method():
    with pytest.raises(ValueError, match="method"):
        coupling_bounds(paper_network(), method="magic")
    with pytest.raises(TypeError, match="tol"):
        coupling_bounds(paper_network(), tol=1e-8)


def test_singleton_clusters_give_zero_group_bound():
    """Every cluster a singleton: L-hat is empty, nothing to stabilize
    (1/(2 inf) = 0); lambda_underline is that of L (here 2, the 2-cycle)."""
    W = np.array([[0, 1.0], [1.0, 0]])
    b = coupling_bounds(ClusteredNetwork(W, [(0,), (1,)], allow_trivial=True))
    assert b.group == 0.0 and b.min_re_reduced == np.inf
    assert b.lambda_underline == pytest.approx(2.0) and b.pattern == pytest.approx(0.25)


def test_sparse_method_agrees_with_dense():
    from gcons_control.graph.generators import random_equitable_network

    net = random_equitable_network(5, 30, seed=2)
    d = coupling_bounds(net, method="dense")
    s = coupling_bounds(net, method="sparse")
    assert s.method == "sparse" and d.method == "dense"
    assert s.group == pytest.approx(d.group, rel=1e-6)
    assert s.pattern == pytest.approx(d.pattern, rel=1e-6)


# ---------------------------------------------------------------------------
# calling conventions: consensus_gain returns what control.lqr returns; the
# agent comes first in coupling_bounds
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("dt", [0, 0.5])
def test_consensus_gain_unpacks_like_lqr(dt):
    """``K, S, E`` equal control.lqr's (control.dlqr's) for the same weights:
    python-control solves the same Riccati equation by its own route."""
    import control
    A, B = OSC_A, OSC_B
    if dt:
        sysd = control.c2d(control.ss(A, B, np.eye(2), 0), dt)
        A, B = sysd.A, sysd.B
    Q, R = np.diag([2.0, 0.5]), np.array([[3.0]])
    K, S, E = consensus_gain(A, B, Q, R, dt=dt)
    lqr = control.dlqr if dt else control.lqr
    K2, S2, E2 = lqr(A, B, Q, R)
    np.testing.assert_allclose(K, K2, rtol=1e-8)
    np.testing.assert_allclose(S, S2, rtol=1e-8)
    np.testing.assert_allclose(np.sort_complex(E), np.sort_complex(E2), rtol=1e-8)
    # E are the eigenvalues of A - B K themselves
    np.testing.assert_allclose(np.sort_complex(E),
                               np.sort_complex(np.linalg.eigvals(A - B @ K)), rtol=1e-10)


def test_coupling_bounds_call_forms_agent_first():
    import control
    import math
    net = paper_network()
    b_net = coupling_bounds(net)
    b_arr = coupling_bounds(OSC_A, OSC_B, net)
    b_sys = coupling_bounds(control.ss(OSC_A, OSC_B, np.eye(2), 0), net)
    b_kw = coupling_bounds(OSC_A, OSC_B, net=net)
    for b in (b_arr, b_sys, b_kw):
        assert b.group == b_net.group and b.pattern == b_net.pattern
        # with an agent the Riccati gain is designed and returned
        np.testing.assert_allclose(b.gain, [[np.sqrt(2) - 1, 1.3521934]], rtol=1e-6)
    assert b_net.gain is None
    # discrete: the agent first, as a sampled StateSpace or as arrays with dt
    sysd = control.c2d(control.ss(OSC_A, OSC_B, np.eye(2), 0), 0.5)
    bd = coupling_bounds(sysd, net)
    bd2 = coupling_bounds(sysd.A, sysd.B, net, dt=0.5)
    assert bd.radius == pytest.approx(1 / math.sqrt(2), rel=1e-6)
    assert bd.group_interval == bd2.group_interval


def test_coupling_bounds_refuses_network_first_and_missing_network():
    from gcons_control.exceptions import ParameterTypeError
    net = paper_network()
    with pytest.raises(ParameterError, match="agent first"):
        coupling_bounds(net, OSC_A, OSC_B)
    with pytest.raises(ParameterTypeError, match="needs the network"):
        coupling_bounds(OSC_A, OSC_B)
    with pytest.raises(ParameterTypeError, match="ClusteredNetwork"):
        coupling_bounds(OSC_A, OSC_B, np.eye(10))
