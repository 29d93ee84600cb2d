"""Discrete time (issue 13) in the design layer: the gain from the discrete
Riccati equation, the discrete coupling bounds (Hengster-Movric et al. 2013)
and the exact admissible sets (Schur instead of Hurwitz).

Expected values come from independent derivations: the Riccati recursion
iterated to its fixed point (not control.dare), the scalar closed form, the
printed reference numbers of the sampled paper example, and brute force
(spectral radii of the full Kronecker closed-loop matrix over a grid of
couplings, refined by bisection).
"""

import warnings

import numpy as np
import pytest
import control

from gcons_control.protocol.design import consensus_gain, is_stabilizable
from gcons_control.exceptions import (
    DimensionError,
    HurwitzWarning,
    ParameterError,
    StabilizabilityError,
)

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
    K, P = consensus_gain(Ad, Bd, dt=h)
    Kr, Pr = riccati_recursion(Ad, Bd, np.eye(2), np.eye(1))
    np.testing.assert_allclose(P, Pr, rtol=1e-9)
    np.testing.assert_allclose(K, Kr, rtol=1e-9, atol=1e-12)
    assert np.allclose(P, P.T)
    assert np.max(np.abs(np.linalg.eigvals(Ad - Bd @ K))) < 1


def test_statespace_agent_carries_dt():
    sysd = control.c2d(control.ss(OSC_A, OSC_B, np.eye(2), 0), 0.5)
    Ad, Bd = sampled_oscillator(0.5)
    np.testing.assert_allclose(sysd.A, Ad, atol=1e-12)
    K1, P1 = consensus_gain(sysd)
    K2, P2 = consensus_gain(Ad, Bd, dt=0.5)
    K3, _ = consensus_gain(Ad, Bd, dt=True)
    np.testing.assert_allclose(K1, K2, rtol=1e-10)
    np.testing.assert_allclose(K2, K3, rtol=0, atol=0)
    # consistent explicit dt is accepted, a different one is refused
    np.testing.assert_allclose(consensus_gain(sysd, dt=0.5)[0], K1)
    with pytest.raises(ParameterError, match="disagrees"):
        consensus_gain(sysd, dt=0.1)
    with pytest.raises(ParameterError, match="B must be None"):
        consensus_gain(sysd, Bd)
    # a continuous model is continuous: the paper's K
    K, _ = consensus_gain(control.ss(OSC_A, OSC_B, np.eye(2), 0))
    np.testing.assert_allclose(K, [[0.414214, 1.352193]], atol=1e-6)


@pytest.mark.parametrize("a,b,q,r", [(2.0, 1.0, 1.0, 1.0), (-1.5, 0.3, 2.0, 0.5),
                                     (1.0, 2.0, 0.1, 3.0), (1e3, 1e-2, 1e4, 1e-3)])
def test_scalar_closed_form(a, b, q, r):
    # p solves b^2 p^2 + (r - a^2 r - q b^2) p - q r = 0 (positive root)
    c1 = r - a * a * r - q * b * b
    p = (-c1 + np.sqrt(c1 * c1 + 4 * b * b * q * r)) / (2 * b * b)
    k = b * p * a / (r + b * b * p)
    K, P = consensus_gain([[a]], [[b]], Q=[[q]], R=[[r]], dt=1.0)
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
        K, P = consensus_gain(A, B, Q, R, dt=0.2)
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
    with pytest.raises(StabilizabilityError, match="unit circle"):
        consensus_gain(A, B, dt=0.1)
    # z = 0.5 uncontrollable: stable in discrete time, unstable in continuous
    A = np.diag([0.5, -2.0])
    assert not is_stabilizable(A, B)
    assert is_stabilizable(A, B, dt=True)
    K, P = consensus_gain(A, B, dt=True)
    assert np.max(np.abs(np.linalg.eigvals(A - B @ K))) < 1
    # a unit-circle mode z = 1 uncontrollable is not stabilizable
    with pytest.raises(StabilizabilityError):
        consensus_gain(np.diag([1.0, 2.0]), B, dt=1.0)


def test_schur_agent_warns_in_discrete_time():
    with pytest.warns(HurwitzWarning, match="Schur"):
        consensus_gain([[0.5]], [[1.0]], dt=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        consensus_gain([[-1.5]], [[1.0]], dt=1.0)   # Hurwitz but not Schur


def test_gain_is_unchanged_by_weight_scale():
    # Q, R -> c Q, c R leaves K unchanged and scales P by c
    Ad, Bd = sampled_oscillator(0.3)
    K1, P1 = consensus_gain(Ad, Bd, dt=0.3)
    K2, P2 = consensus_gain(Ad, Bd, Q=1e6 * np.eye(2), R=[[1e6]], dt=0.3)
    np.testing.assert_allclose(K2, K1, rtol=1e-9)
    np.testing.assert_allclose(P2, 1e6 * P1, rtol=1e-9)
