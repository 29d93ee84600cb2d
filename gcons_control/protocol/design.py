"""Controller design for group consensus: the gain K and the coupling bounds.

The protocol of Liu & Wong is ``u_l = delta K sum_k w_lk (x_k - x_l)``
(eq. (2)).  The gain is designed once, for the agent alone, from the
algebraic Riccati equation (16); the overall coupling strength ``delta`` is
then chosen from the spectrum of the network:

* ``delta >= 1 / (2 min Re lambda(L-hat))`` (eq. (17), Theorem 1) gives group
  consensus;
* ``delta >= 1 / (2 lambda_underline)`` (eq. (23), Theorem 3) also gives the
  final-state pattern of eq. (24).

In discrete time (``dt`` with python-control's meaning, or a discrete
`control.StateSpace` agent such as a `control.c2d` result) the gain comes
from the discrete Riccati equation (`control.dare`), ``K = (R + B^T P
B)^{-1} B^T P A``, and :func:`coupling_bounds` gives the sufficient
interval ``|1 - delta lambda| < r`` of Hengster-Movric et al. (2013)
instead of (17) and (23).

Agents that measure only ``y = C x`` get the observer-based protocol of Li,
Duan, Chen & Huang (2010) from :func:`observer_protocol`: the agent with
its local observer as a `control.StateSpace`, both Riccati gains and the
bounds analogous to (17) and (23).

The argument checks (``A``, ``B``, ``K``, ``delta``, the network) are
those of :mod:`gcons_control._validation`, shared by the whole protocol
layer; every tolerance default is :mod:`gcons_control._tolerances`'s.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs".

K. Hengster-Movric, K. You, F. L. Lewis and L. Xie, "Synchronization of
discrete-time multi-agent systems on graphs using Riccati design",
Automatica 49(2):414-423, 2013 (the discrete gain and condition).

Z. Li, Z. Duan, G. Chen and L. Huang, "Consensus of multiagent systems and
synchronization of complex networks: a unified viewpoint", IEEE Trans.
Circuits Syst. I 57(1):213-224, 2010 (the observer-based protocol).
"""

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

import control

from .. import _riccati, _stability, _tolerances
from .._tolerances import PBH_RTOL, WEIGHT_RTOL
from .._validation import (
    as_matrix,
    check_agent,
    check_choice,
    check_dt,
    check_network,
    check_progress,
    check_tol,
    is_discrete,
    shape_error,
    warn_if_stable,
)
from .._progress import honours_progress
from .._results import Result
from .agent import agent_port
from ..exceptions import (
    HurwitzWarning,
    NotConsensusableError,
    ParameterTypeError,
    ParameterError,
)
from ..graph.spectral import eigenvalues
from ._spectra import not_consensusable_message, paper_bounds

__all__ = [
    "consensus_gain",
    "coupling_bounds",
    "CouplingBounds",
    "is_stabilizable",
    "observer_protocol",
    "ObserverProtocol",
]


# ---------------------------------------------------------------------------
# Stabilizability and the gain of eq. (16)
# ---------------------------------------------------------------------------

def _uncontrollable_unstable_modes(A, B, pbh_tol, discrete=False):
    """Unstable eigenvalues of A failing the PBH test.

    Unstable means the closed right half-plane (continuous time) or
    ``|z| >= 1`` (discrete time), each with the margin of
    :mod:`gcons_control._stability` relative to ``||A||_2``.
    ``rank [A - lambda I, B]`` does not change when ``B`` is scaled, so ``B``
    is scaled to the size of ``A`` first (``c = ||A||_2 / ||B||_2``): the
    numerical rank is then unchanged by the units of the input and of time.
    """
    n = A.shape[0]
    eig = np.linalg.eigvals(A)
    na, nb = np.linalg.norm(A, 2), np.linalg.norm(B, 2)
    margin = _tolerances.HURWITZ_RTOL * na
    if discrete:
        unstable = eig[np.abs(eig) >= 1.0 - margin]
    else:
        # the closed right half-plane: not left of the Hurwitz margin
        unstable = eig[eig.real >= -margin]
    Bs = B * (na / nb) if na > 0 and nb > 0 else B
    scale = np.linalg.norm(np.hstack([A, Bs]), 2)
    bad = []
    for lam in unstable:
        pbh = np.hstack([A - lam * np.eye(n), Bs])
        smin = np.linalg.svd(pbh, compute_uv=False)[-1]
        if smin <= pbh_tol * scale:
            bad.append(complex(lam))
    return bad


def is_stabilizable(A, B=None, *, dt=None, pbh_tol=None):
    """Test whether the pair (A, B) is stabilizable (PBH rank test).

    Parameters
    ----------
    A : array_like, shape (n, n)
        Agent dynamics matrix of eq. (1).
    B : array_like, shape (n, n_u)
        Agent input matrix of eq. (1); a 1-D array is read as a column.
        None when ``A`` is a `control.StateSpace` agent model (its ``B``
        and ``dt`` are used).
    dt : None, 0, True or float, optional
        Sampling time with python-control's meaning: 0 (default) for
        continuous time, ``True`` or a positive period for discrete time,
        where the unstable eigenvalues tested are those with
        ``|z| >= 1 - 100 eps ||A||_2``.
    pbh_tol : float, optional
        Relative rank tolerance: an unstable eigenvalue ``lambda`` of ``A``
        (continuous time: ``Re lambda >= -100 eps ||A||_2``,
        ``HURWITZ_RTOL = 100 eps`` relative to ``||A||_2``) is declared uncontrollable when the
        smallest singular value of ``[A - lambda I, c B]`` is at most
        ``pbh_tol * ||[A, c B]||_2``, with ``c = ||A||_2 / ||B||_2`` (the
        rank does not depend on ``c``; this choice makes the test
        independent of the units of the input).  Default
        ``gcons_control._tolerances.PBH_RTOL = 1e-8``.

    Returns
    -------
    bool
        True when every closed-right-half-plane eigenvalue of ``A`` is
        controllable, i.e. ``rank [A - lambda I, B] = n``.

    Raises
    ------
    DimensionError
        If ``A`` is not square or ``B`` has the wrong number of rows.

    Examples
    --------
    >>> from gcons_control.protocol.design import is_stabilizable
    >>> is_stabilizable([[0, 1], [-1, 0]], [[0], [1]])
    True
    >>> is_stabilizable([[1, 0], [0, -1]], [[0], [1]])
    False

    In discrete time the mode ``z = -1`` is unstable, ``z = 0.5`` is not:

    >>> is_stabilizable([[-1, 0], [0, 0.5]], [[0], [1]], dt=0.1)
    False
    >>> is_stabilizable([[0.5, 0], [0, -1]], [[0], [1]], dt=0.1)
    True

    See Also
    --------
    consensus_gain

    Notes
    -----
    In the paper: Section II (``(A, B)`` stabilizable).
    """
    A, B, dt = check_agent(A, B, dt)
    pbh_tol = check_tol(pbh_tol, "pbh_tol", PBH_RTOL)
    return not _uncontrollable_unstable_modes(A, B, pbh_tol, is_discrete(dt))


def _check_weight(M, size, name, weight_tol):
    """Validated, symmetrized Riccati weight: symmetric positive definite."""
    arr = as_matrix(M, name, vector="row")
    if arr.shape != (size, size):
        raise shape_error(name, (size, size), arr.shape)
    scale = np.linalg.norm(arr, 2)
    asym = np.linalg.norm(arr - arr.T, 2)
    if asym > weight_tol * scale:
        raise ParameterError(
            f"{name} must be symmetric; ||{name} - {name}^T||_2 = {asym:.3g} "
            f"exceeds weight_tol * ||{name}||_2 = {weight_tol * scale:.3g}")
    arr = 0.5 * (arr + arr.T)
    w = np.linalg.eigvalsh(arr)
    if w[0] <= weight_tol * scale:
        raise ParameterError(
            f"{name} must be positive definite (eq. (16) needs {name} > 0 for the "
            f"guarantee (18)); its smallest eigenvalue is {w[0]:.6g}, not above "
            f"weight_tol * ||{name}||_2 = {weight_tol * scale:.3g}")
    return arr


def _verify_solution(A, B, Q, R, P, K, discrete=False):
    """P symmetric positive definite, small relative residual, A - BK stable
    (Hurwitz, or Schur in discrete time)."""
    eq = _riccati_name(discrete)
    why = None
    if not np.all(np.isfinite(P)):
        why = "P is not finite"
    else:
        lam_min = float(np.linalg.eigvalsh(P)[0])
        if discrete:
            res = _riccati.dare_residual(A, B, Q, R, P)
        else:
            res = _riccati.riccati_residual(A, B, Q, R, P)
        stable, absc = _stability.stability_margin(A - B @ K, discrete=discrete)
        if not lam_min > 0:
            why = f"P is not positive definite (smallest eigenvalue {lam_min:.3g})"
        elif not res <= _tolerances.RICCATI_RTOL:
            why = (f"the relative Riccati residual {res:.3g} exceeds "
                   f"{_tolerances.RICCATI_RTOL:g}")
        elif not stable:
            why = (f"A - B K is not Schur (spectral radius {absc:.3g})" if discrete
                   else f"A - B K is not Hurwitz (spectral abscissa {absc:.3g})")
    if why is not None:
        raise ParameterError(
            f"{eq} has no acceptable stabilizing solution for "
            f"these A, B, Q, R: {why}")


def consensus_gain(A, B=None, Q=None, R=None, *, dt=None, pbh_tol=None,
                   weight_tol=None):
    r"""Controller gain K of the consensus protocol from the Riccati eq. (16).

    Solves :math:`A^T P + P A - P B R^{-1} B^T P + Q = 0` for the
    stabilizing solution ``P`` with `control.care` and returns
    :math:`K = R^{-1} B^T P` (with ``R = I`` the paper's ``K = B^T P``).
    Then ``A - c B K`` is Hurwitz for every complex ``c`` with ``Re c >=
    1/2`` (eq. (18), which needs ``Q`` and ``R`` positive definite), which
    turns the bounds of :func:`coupling_bounds` into guarantees.  ``P`` is
    verified (symmetric positive definite, relative Riccati residual at
    most 1e-8, ``A - B K`` Hurwitz) before it is returned.

    **Discrete time** (a discrete `control.StateSpace`, e.g.
    ``control.c2d(agent, h)``, or bare sampled arrays with ``dt``): the
    discrete Riccati equation :math:`A^T P A - P - A^T P B (R + B^T P
    B)^{-1} B^T P A + Q = 0` (`control.dare`), :math:`K = (R + B^T P B)^{-1}
    B^T P A`, the design of Hengster-Movric et al. (2013), with the same
    checks on the unit circle.  ``dt`` does not sample bare arrays.

    Parameters
    ----------
    A : array_like, shape (n, n), or control.StateSpace
        Agent dynamics matrix of eq. (1), or the agent model itself (then
        ``B`` is None and the model's ``dt`` is used).
    B : array_like, shape (n, n_u)
        Agent input matrix of eq. (1); a 1-D array is read as a column.
    Q : array_like, shape (n, n), optional
        State weight, symmetric positive definite (default ``I_n``);
        symmetrized before the solve.
    R : array_like, shape (n_u, n_u) or float, optional
        Input weight, symmetric positive definite (default ``I``).
    dt : None, 0, True or float, optional
        Sampling time with python-control's meaning: 0 or None (default,
        unless ``A`` is a discrete `control.StateSpace`) for continuous
        time (`control.care`), ``True`` or a positive period for discrete
        time (`control.dare`): then bare ``A``, ``B`` are the already
        sampled matrices.  Given together with a `control.StateSpace`
        agent, the two must agree.
    pbh_tol : float, optional
        Relative tolerance of the PBH stabilizability test (see
        :func:`is_stabilizable`, default 1e-8).
    weight_tol : float, optional
        Relative tolerance of the symmetry and definiteness checks of
        ``Q`` and ``R``: an asymmetry above ``weight_tol * ||M||_2`` or a
        smallest eigenvalue at most ``weight_tol * ||M||_2`` is an error
        (default 1e-8).

    Returns
    -------
    K : ndarray, shape (n_u, n)
        Controller gain ``R^{-1} B^T P`` (discrete time:
        ``(R + B^T P B)^{-1} B^T P A``).
    S : ndarray, shape (n, n)
        Symmetric positive definite stabilizing solution ``P`` of eq. (16)
        (of the discrete Riccati equation when ``dt`` is discrete).
    E : ndarray, shape (n,)
        Eigenvalues of ``A - B K`` (Hurwitz; Schur in discrete time).
        ``K, S, E`` is what `control.lqr` (`control.dlqr`) returns for
        the same ``A, B, Q, R``.

    Raises
    ------
    DimensionError
        If a matrix has the wrong shape (the message names it).
    ParameterError
        If ``(A, B)`` is not stabilizable (names the uncontrollable
        closed-right-half-plane eigenvalues, or those with ``|z| >= 1`` in
        discrete time), if ``Q`` or ``R`` is not symmetric positive definite (the message
        names the matrix and its smallest eigenvalue), the computed
        solution fails its verification, or ``dt`` is invalid or disagrees
        with the agent model's.

    Warns
    -----
    HurwitzWarning
        If ``A`` is Hurwitz (Schur in discrete time), the trivial case the
        paper excludes.
    SamplingWarning
        Bare arrays with ``dt`` whose eigenvalues cannot be those of a
        sampled agent (e.g. the continuous oscillator's ``+-i``), or
        arrays without ``dt`` that look sampled (pass ``dt=0`` to say
        they are continuous).

    See Also
    --------
    coupling_bounds, control.care, control.dare, control.lqr, control.dlqr

    Notes
    -----
    In the paper: eqs. (16) and (18); the harmonic-oscillator example of
    Section IV-B gives ``K = [0.4142, 1.3522]``.


    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control.protocol.design import consensus_gain
    >>> A = np.array([[0.0, 1.0], [-1.0, 0.0]])   # harmonic oscillator
    >>> B = np.array([[0.0], [1.0]])
    >>> K, P, E = consensus_gain(A, B)
    >>> K.round(5)
    array([[0.41421, 1.35219]])
    >>> bool(np.allclose(np.sort_complex(E), np.sort_complex(np.linalg.eigvals(A - B @ K))))
    True
    >>> bool(np.allclose(A.T @ P + P @ A - P @ B @ B.T @ P + np.eye(2), 0))
    True

    A semidefinite ``Q`` is refused (with ``Q = 0`` the scalar agent
    ``x' = x + u`` would get ``K = 2`` and ``A - B K / 2 = 0``):

    >>> consensus_gain([[1.0]], [[1.0]], Q=[[0.0]])
    Traceback (most recent call last):
    ...
    gcons_control.exceptions.ParameterError: Q must be positive definite ...

    The oscillator sampled with a zero-order hold at ``h = 0.5`` (the
    `control.c2d` model carries its ``dt``):

    >>> import control
    >>> sysd = control.c2d(control.ss(A, B, np.eye(2), 0), 0.5)
    >>> Kd, Pd, _ = consensus_gain(sysd)
    >>> Ad, Bd = sysd.A, sysd.B
    >>> bool(np.allclose(Kd, np.linalg.solve(1 + Bd.T @ Pd @ Bd, Bd.T @ Pd @ Ad)))
    True
    >>> bool(max(abs(np.linalg.eigvals(Ad - Bd @ Kd))) < 1)
    True
    """
    if isinstance(A, control.InputOutputSystem) and B is not None:
        # consensus_gain(sys, Q, R), as control.lqr(sys, Q, R)
        if R is not None:
            raise ParameterTypeError(
                "consensus_gain takes consensus_gain(A, B, Q, R) or consensus_gain(sys, Q, "
                "R); got a system and three more arguments")
        n = A.nstates
        if np.ndim(B) != 2 or np.shape(B) != (n, n):
            raise ParameterError(
                f"B must be None when A is a StateSpace agent model (its B is the "
                f"system's); consensus_gain(sys, Q, R) reads the second argument as Q, "
                f"which must be {n} x {n}, got shape {np.shape(B)}")
        B, Q, R = None, B, Q
    A, B, dt = check_agent(A, B, dt)
    K, P, _, _ = _riccati_gain(A, B, Q, R, dt, pbh_tol, weight_tol)
    return K, P, np.linalg.eigvals(A - B @ K)


def _riccati_name(discrete):
    return "the discrete Riccati equation" if discrete else "the Riccati equation (16)"


def _riccati_gain(A, B, Q, R, dt, pbh_tol, weight_tol):
    """The body of :func:`consensus_gain` on checked ``A``, ``B``, ``dt``:
    ``(K, P, Q, R)`` with the checked weights (default identities)."""
    discrete = is_discrete(dt)
    n, m = B.shape
    pbh_tol = check_tol(pbh_tol, "pbh_tol", PBH_RTOL)
    weight_tol = check_tol(weight_tol, "weight_tol", WEIGHT_RTOL)
    Q = np.eye(n) if Q is None else _check_weight(Q, n, "Q", weight_tol)
    R = np.eye(m) if R is None else _check_weight(R, m, "R", weight_tol)
    bad = _uncontrollable_unstable_modes(A, B, pbh_tol, discrete)
    eq = _riccati_name(discrete)
    if bad:
        modes = ", ".join(f"{z:.6g}" for z in bad)
        where = "on or outside the unit circle" if discrete \
            else "in the closed right half-plane"
        raise ParameterError(
            f"(A, B) is not stabilizable: the eigenvalue(s) {modes} of A "
            f"{where} fail the PBH rank test rank [A - lambda I, B] = n, so "
            f"{eq} has no stabilizing solution")
    warn_if_stable(A, dt, stacklevel=4)
    try:
        if discrete:
            P, _, _ = control.dare(A, B, Q, R)
        else:
            P, _, _ = control.care(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ParameterError(
            f"{eq} has no stabilizing solution for these "
            f"A, B, Q, R ({exc})") from exc
    P = 0.5 * (P + P.T)
    if discrete:
        K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    else:
        K = np.linalg.solve(R, B.T @ P)
    _verify_solution(A, B, Q, R, P, K, discrete)
    return K, P, Q, R


# ---------------------------------------------------------------------------
# Coupling bounds (17) and (23)
# ---------------------------------------------------------------------------

@dataclass(frozen=True, repr=False)
class CouplingBounds(Result):
    """Lower bounds on the coupling strength delta (Theorems 1 and 3).

    Attributes
    ----------
    group : float
        ``1 / (2 min Re lambda(L-hat))`` (eq. (17)): with the gain of
        :func:`consensus_gain`, any ``delta >= group`` gives group consensus
        (Theorem 1).  0.0 when ``L-hat`` is empty (every cluster a
        singleton).
    pattern : float
        ``1 / (2 lambda_underline)`` (eq. (23)): any ``delta >= pattern``
        also gives the final states of eq. (24) (Theorem 3).  0.0 when
        ``L`` has no nonzero eigenvalue.  Always ``pattern >= group``.
    min_re_reduced : float
        ``min Re lambda(L-hat)``, the value that sets ``group``.
    lambda_underline : float
        ``min {Re lambda(L) : lambda(L) != 0}``, the value that sets
        ``pattern`` (the zero eigenvalues are known by count, Lemma 1).
    min_re_reduced_eigenvalue : complex
        The eigenvalue of ``L-hat`` attaining ``min_re_reduced``.
    lambda_underline_eigenvalue : complex
        The nonzero eigenvalue of ``L`` attaining ``lambda_underline``.
    method : str
        The method the graph layer's spectral functions used (``"dense"``
        or ``"sparse"``).
    dt : 0, True or float
        Sampling time: 0 for the paper's continuous-time bounds; otherwise
        the discrete-time analog below was computed and ``group``,
        ``pattern`` are nan (there is no lower bound in discrete time: the
        admissible couplings are bounded).
    radius : float
        Discrete time: the radius ``r = 1 / sqrt(sigma_max(Q^{-1/2} A^T P B
        (B^T P B + R)^{-1} B^T P A Q^{-1/2}))`` of Hengster-Movric et al.
        (2013); nan in continuous time.
    group_interval : CouplingIntervals or None
        Discrete time: ``{delta > 0 : |1 - delta lambda| < r for every
        lambda in sigma(L-hat)}``, an open interval or empty; any
        ``delta`` in it gives group consensus with the discrete Riccati gain.
    pattern_interval : CouplingIntervals or None
        Discrete time: the same over every nonzero eigenvalue of ``L``
        (``sigma(L-hat)`` and the nonzero ``sigma(L_G)``): the final states
        of Theorem 3 (often empty when ``L_G`` has a small eigenvalue).
    gain : ndarray or None
        The gain of :func:`consensus_gain` for the agent given (discrete
        time: ``K = (R + B^T P B)^{-1} B^T P A``, the gain the intervals are
        for); None when only the network was given.
    """

    group: float
    pattern: float
    min_re_reduced: float
    lambda_underline: float
    min_re_reduced_eigenvalue: complex
    lambda_underline_eigenvalue: complex
    method: str = "auto"
    dt: object = 0
    radius: float = math.nan
    group_interval: object = None
    pattern_interval: object = None
    gain: object = field(default=None, compare=False, repr=False)

    _repr_fields = ("group", "pattern", "method", "dt")

    def __str__(self):
        if self.dt:
            out = [f"Discrete-time coupling intervals (Hengster-Movric et al. 2013), "
                   f"dt = {self.dt}",
                   f"disc radius r = {self.radius:.6g}: delta works if "
                   "|1 - delta*lambda| < r for every lambda",
                   f"group consensus, sigma(L-hat):        {self.group_interval}",
                   f"final-state pattern, sigma(L) minus 0: {self.pattern_interval}"]
            return "\n".join(out)
        rows = [
            ("group consensus, eq. (17)", "min Re lambda(L-hat)",
             self.min_re_reduced, self.group),
            ("final-state pattern, eq. (23)", "lambda_underline",
             self.lambda_underline, self.pattern),
        ]
        out = ["Coupling bounds (Liu & Wong, Theorems 1 and 3)",
               f"{'bound':<30} {'set by':<22} {'value':>10} {'delta >=':>10}"]
        for what, by, val, bound in rows:
            out.append(f"{what:<30} {by:<22} {val:>10.5g} {bound:>10.5g}")
        return "\n".join(out)

    def _to_dict(self, d):
        if not self.dt:              # the discrete-time fields are undefined
            for name in ("dt", "radius", "group_interval", "pattern_interval", "gain"):
                del d[name]
        return d


@honours_progress
def coupling_bounds(sys_or_A, B=None, net=None, *, Q=None, R=None, dt=None,
                    method="auto", dense_limit=None, pbh_tol=None, weight_tol=None,
                    progress=True):
    r"""Coupling-strength bounds of Theorem 1 (eq. (17)) and Theorem 3 (eq. (23)).

    ``1 / (2 x)`` for ``x = min Re lambda(L-hat)`` and ``x =
    lambda_underline``.  The agent comes first: ``coupling_bounds(A, B,
    net)`` or ``coupling_bounds(sys, net)``; in continuous time the bounds
    hold for the gain of :func:`consensus_gain` with any ``Q > 0``, ``R >
    0`` and depend on the network only, so ``coupling_bounds(net)`` is
    enough (with an agent the gain is designed too, in ``.gain``).  The
    zero eigenvalues of L are counted (Lemma 1), never thresholded, so the
    bounds scale exactly as ``1 / c`` when every weight is scaled by ``c``.

    **Discrete time** (``dt`` positive or ``True``, or a discrete agent):
    the admissible set is bounded, and the sufficient condition of
    Hengster-Movric et al. (2013) is used.  With the discrete Riccati gain
    of :func:`consensus_gain` (same ``Q``, ``R``), ``A - sigma B K`` is
    Schur for every complex ``sigma`` with ``|1 - sigma| < r``,

    .. math::
        r = 1 / \sqrt{\sigma_{max}(Q^{-1/2} A^T P B (B^T P B + R)^{-1}
        B^T P A Q^{-1/2})},

    so group consensus holds for every ``delta`` with ``|1 - delta lambda|
    < r`` for all ``lambda`` in ``sigma(L-hat)`` (the final states of
    Theorem 3: all nonzero ``lambda`` of ``L``).  For each ``lambda`` this
    is an open interval of ``delta``; their intersection may be empty
    (printed ``empty``).  It needs the whole spectra, so ``method="sparse"``
    is refused in discrete time.

    Parameters
    ----------
    sys_or_A : array_like, shape (n, n), control.StateSpace or ClusteredNetwork
        The agent: its state matrix ``A`` (then ``B`` is its input matrix),
        or a `control.StateSpace` agent model (then the network is the
        second argument and the model's ``dt`` is used).  A
        `ClusteredNetwork` alone gives the continuous-time bounds, which
        need no agent.  The agent is required in discrete time.
    B : array_like, shape (n, n_u), optional
        The agent input matrix when ``sys_or_A`` is an array.
    net : ClusteredNetwork
        Equitable clustered network (Assumption 1).
    Q, R : array_like, optional
        Riccati weights of the gain (default identities), as in
        :func:`consensus_gain`.
    dt : None, 0, True or float, optional
        Sampling time with python-control's meaning (default 0:
        continuous time, the paper's bounds).
    method : {"auto", "dense", "sparse"}, optional
        Passed to the graph layer's ``min_re_reduced_eigenvalue`` and
        ``lambda_underline`` (dense LAPACK, or ARPACK for large networks).
    dense_limit : int, optional
        The dense-size guard of those functions.
    pbh_tol, weight_tol : float, optional
        Passed to :func:`consensus_gain` (discrete time).
    progress : bool, optional
        Show progress bars on the long eigenvalue computations (default
        True; see :func:`gcons_control.set_progress` for the global switch).

    Returns
    -------
    CouplingBounds
        ``.group = 1 / (2 min Re lambda(L-hat))`` and
        ``.pattern = 1 / (2 lambda_underline)`` with the eigenvalues that
        set them.  The bounds hold for the gain of :func:`consensus_gain`
        (any ``Q > 0``, ``R > 0``), which is ``.gain`` when an agent was
        given.  In discrete time ``.group_interval``,
        ``.pattern_interval``, ``.radius`` and ``.gain`` hold the
        discrete analog (``.group``, ``.pattern`` are nan).

    Raises
    ------
    NotEquitableError
        If the clustering violates Assumption 1.
    NotConsensusableError
        If the network is not group consensusable (Theorems 1-2, decided
        by the forest sizes): ``L-hat`` has a zero eigenvalue and no
        coupling strength works, so no bound exists.
    ParameterError
        In discrete time without an agent, or with ``method="sparse"``;
        with the network before the agent (``coupling_bounds(net, A, B)``);
        the errors of :func:`consensus_gain`.
    ParameterTypeError
        If no network is given, or ``net`` is not a `ClusteredNetwork`.

    See Also
    --------
    consensus_gain, gcons_control.protocol.modal.modal_stability,
    gcons_control.protocol.admissible.admissible_coupling

    Notes
    -----
    In the paper: eqs. (17), (23); Theorems 1 and 3. For the 10-agent example
    of Section IV-B: ``min Re lambda(L-hat) = 1.09``, ``lambda_underline =
    0.2``, bounds 0.4587 and 2.5.


    Examples
    --------
    Two clusters ``{0, 1}`` and ``{2, 3}``; agent 0 drives agent 1, agent 2
    drives agent 3, and agent 0 feeds both agents of the second cluster:

    >>> import numpy as np
    >>> from gcons_control.graph.network import ClusteredNetwork
    >>> from gcons_control.protocol.design import coupling_bounds
    >>> W = np.zeros((4, 4))
    >>> W[1, 0] = W[3, 2] = 1.0          # edges 0 -> 1 and 2 -> 3
    >>> W[2, 0] = W[3, 0] = 0.5          # edges 0 -> 2 and 0 -> 3
    >>> b = coupling_bounds(ClusteredNetwork(W, [(0, 1), (2, 3)]))
    >>> round(b.group, 4), round(b.pattern, 4)
    (0.5, 1.0)

    The paper's example with the oscillator sampled at ``h = 0.5``
    (``r = 1 / sqrt(2)``; the exact group set is ``(0, 1.8287)``):

    >>> import control
    >>> from gcons_control import harmonic_oscillator, paper_network
    >>> agent = control.c2d(control.ss(*harmonic_oscillator(), np.eye(2), 0), 0.5)
    >>> bd = coupling_bounds(agent, paper_network())
    >>> round(bd.radius, 6), str(bd.group_interval), str(bd.pattern_interval)
    (0.707107, '(0.268685, 0.809093)', 'empty')
    """
    A, B, net = _agent_and_network(sys_or_A, B, net)
    check_network(net)
    check_choice(method, "method", ("auto", "dense", "sparse"))
    check_progress(progress)
    if A is not None:
        A, B, dt = check_agent(A, B, dt)
    else:
        dt = check_dt(dt)
    discrete = is_discrete(dt)
    if discrete and A is None:
        raise ParameterError(
                "coupling_bounds with a discrete dt needs the agent model A, B (or "
                "a discrete control.StateSpace): the discrete bound depends on "
                "the Riccati solution; call coupling_bounds(A, B, net, dt=h) or "
                "coupling_bounds(sys, net)")
    if discrete and method == "sparse":
        raise ParameterError(
            "method='sparse' is not available in discrete time: the discrete bound "
            "needs every eigenvalue of L-hat and L_G (method='auto' or 'dense')")
    K = radius = None
    if A is not None:
        K, P, Qm, Rm = _riccati_gain(A, B, Q, R, dt, pbh_tol, weight_tol)
        if discrete:
            radius = _disc_radius(A, B, Qm, Rm, P)
    return _network_bounds(net, dt, radius, K, method, dense_limit, progress)


def _agent_and_network(agent, B, net):
    """``(A, B, net)`` from the agent-first call forms of :func:`coupling_bounds`:
    ``(A, B, net)``, ``(sys, net)`` or ``(net,)`` alone."""
    def is_net(x):
        return hasattr(x, "check_equitable") and hasattr(x, "laplacian")

    if is_net(agent):
        if B is not None or net is not None:
            raise ParameterError(
                "coupling_bounds takes the agent first, as every design function: "
                "coupling_bounds(A, B, net) or coupling_bounds(sys, net); got the "
                "network as the first argument followed by more arguments")
        return None, None, agent
    if net is None and is_net(B):
        B, net = None, B
    if net is None:
        raise ParameterTypeError(
            "coupling_bounds needs the network: coupling_bounds(A, B, net), "
            "coupling_bounds(sys, net) or, in continuous time, coupling_bounds(net); "
            "net must be a gcons_control.ClusteredNetwork")
    return agent, B, net


def _network_bounds(net, dt, radius, gain, method, dense_limit, progress=True):
    """The :class:`CouplingBounds` of a checked network: the bounds (17) and
    (23) and, when ``dt`` is discrete, the intervals ``|1 - delta lambda| <
    radius`` over ``sigma(L-hat)`` and the nonzero ``sigma(L)``.  ``radius``
    is that of the mode's disc (the gain's: :func:`_disc_radius`)."""
    if not net.is_consensusable():
        raise NotConsensusableError(not_consensusable_message(net))
    group, pattern, red, low = paper_bounds(net, method=method, dense_limit=dense_limit,
                                            progress=progress)
    extra = {} if gain is None else {"gain": gain}
    if is_discrete(dt):
        lam_red = eigenvalues(net, "reduced", dense_limit=dense_limit)
        lam_quo = eigenvalues(net, "quotient", nonzero=True, dense_limit=dense_limit)
        g_iv = _disc_interval(lam_red, radius)
        p_iv = g_iv.intersection(_disc_interval(lam_quo, radius))
        group = pattern = math.nan
        extra.update(dt=dt, radius=radius, group_interval=g_iv, pattern_interval=p_iv)
    return CouplingBounds(
        group=group,
        pattern=pattern,
        min_re_reduced=float(red),
        lambda_underline=float(low),
        min_re_reduced_eigenvalue=complex(red.eigenvalue),
        lambda_underline_eigenvalue=complex(low.eigenvalue),
        method=str(red.method),
        **extra,
    )


def _disc_radius(A, B, Q, R, P):
    """``1 / sqrt(sigma_max(Q^{-1/2} A^T P B (B^T P B + R)^{-1} B^T P A Q^{-1/2}))``
    (Hengster-Movric et al. 2013); ``inf`` when that matrix is 0."""
    w, V = np.linalg.eigh(Q)
    Qih = (V / np.sqrt(w)) @ V.T
    BtPA = B.T @ P @ A
    H = Qih @ BtPA.T @ np.linalg.solve(B.T @ P @ B + R, BtPA) @ Qih
    smax = float(np.linalg.eigvalsh(0.5 * (H + H.T))[-1])
    return 1.0 / math.sqrt(smax) if smax > 0 else math.inf


def _disc_interval(lams, r):
    """``{delta > 0 : |1 - delta lambda| < r for every lambda}`` as
    :class:`~gcons_control.protocol.admissible.CouplingIntervals`.

    Per ``lambda``: the roots of ``|lambda|^2 d^2 - 2 Re(lambda) d + 1 -
    r^2``, the smaller from the product of the roots (no cancellation), so
    scaling every ``lambda`` by ``c`` scales the ends by ``1 / c`` exactly
    up to rounding.
    """
    from .admissible import CouplingIntervals

    lams = np.asarray(lams, dtype=complex).ravel()
    if lams.size == 0:
        return CouplingIntervals(((0.0, math.inf),))
    if math.isinf(r):
        return CouplingIntervals(((0.0, math.inf),))
    a = np.abs(lams) ** 2
    b = lams.real
    c = 1.0 - r * r
    disc = b * b - a * c
    if np.any(a == 0) or np.any(disc <= 0) or (np.any(b <= 0) and c >= 0):
        return CouplingIntervals(())
    hi = (b + np.sqrt(disc)) / a
    if np.any(hi <= 0):
        return CouplingIntervals(())
    lo = np.maximum(c / (a * hi), 0.0)
    lo_all, hi_all = float(lo.max()), float(hi.min())
    return CouplingIntervals(((lo_all, hi_all),) if lo_all < hi_all else ())


# ---------------------------------------------------------------------------
# Observer-based output feedback (Li, Duan, Chen & Huang 2010)
# ---------------------------------------------------------------------------
#
# The agent x' = A x + B u, y = C x + D u runs v' = A v + B u - F w, u = -K v
# and sends z = y - C v - D u = C (x - v); the network closes
# w_l = delta sum_k w_lk (z_k - z_l).  In the coordinates (x, e = x - v) the
# mode of sigma = delta lambda is [[A - BK, BK], [0, A - sigma F C]]: the
# separation that makes K a design for the agent alone and leaves the
# network only the error mode A - sigma F C, the dual of A - sigma B K.

@dataclass(frozen=True, eq=False, repr=False)
class ObserverProtocol(Result):
    """An observer-based consensus agent, its gains and its coupling bounds.

    Unpacks as ``sys, K, F = observer_protocol(...)``, as `control.lqr`'s
    result unpacks into its gain, Riccati solution and eigenvalues.

    Attributes
    ----------
    sys : control.StateSpace
        The agent: states ``x[i]`` (the plant) and ``v[i]`` (the observer),
        port inputs ``w[i]``, port outputs ``z[i] = y[i] - (C v + D u)[i]``
        and the measured outputs ``y[j]``; ``dt`` of the plant.  Its
        network port is ``inputs=port_inputs, outputs=port_outputs``.
    K : ndarray, shape (n_u, n)
        State-feedback gain, ``u = -K v``; ``A - B K`` is Hurwitz (Schur
        for ``dt > 0``).  The gain of :func:`consensus_gain` (`control.lqr`
        with ``Q``, ``R``).
    F : ndarray, shape (n, n_y)
        Observer gain: the network sees the error mode ``A - sigma F C``.
        ``F = S C^T RN^{-1}`` (discrete: ``A S C^T (RN + C S C^T)^{-1}``),
        ``F^T`` the gain of :func:`consensus_gain` for the dual pair
        ``(A^T, C^T)`` with ``QN``, ``RN``.
    P : ndarray, shape (n, n)
        Stabilizing solution of the control Riccati equation.
    S : ndarray, shape (n, n)
        Stabilizing solution of the filter Riccati equation
        ``A S + S A^T - S C^T RN^{-1} C S + QN = 0`` (discrete:
        ``A S A^T - S - A S C^T (RN + C S C^T)^{-1} C S A^T + QN = 0``).
    E : ndarray, shape (n,)
        Eigenvalues of ``A - B K`` (every mode has them).
    E_obs : ndarray, shape (n,)
        Eigenvalues of ``A - F C`` (the error mode at ``sigma = 1``).
    dt : 0, True or float
        Sampling time (python-control's meaning).
    radius : float
        Discrete time: ``A - sigma F C`` is Schur for every complex
        ``sigma`` with ``|1 - sigma| < radius``; nan in continuous time,
        where the region is ``Re sigma >= 1/2``.
    bounds : CouplingBounds or None
        The coupling bounds on the network ``net`` (None without one):
        continuous time ``.group = 1 / (2 min Re lambda(L-hat))`` and
        ``.pattern = 1 / (2 lambda_underline)`` (the same numbers as (17)
        and (23)); discrete time the intervals ``|1 - delta lambda| <
        radius``.
    port_inputs, port_outputs : tuple of str
        The names of the port signals ``w[i]`` and ``z[i]`` in ``sys``.
    """

    sys: object
    K: np.ndarray
    F: np.ndarray
    P: np.ndarray = field(repr=False)
    S: np.ndarray = field(repr=False)
    E: np.ndarray = field(repr=False)
    E_obs: np.ndarray = field(repr=False)
    dt: object = 0
    radius: float = math.nan
    bounds: object = None
    port_inputs: tuple = ()
    port_outputs: tuple = ()

    _dict_omit = ("sys",)
    _repr_fields = ("K", "F", "dt")

    def __iter__(self):
        return iter((self.sys, self.K, self.F))

    def __getitem__(self, index):
        return (self.sys, self.K, self.F)[index]

    def __len__(self):
        return 3

    @property
    def port(self):
        """The agent with its network port (``inputs="w"``, ``outputs="z"``), an
        :class:`~gcons_control.protocol.agent.AgentPort`: every tool takes
        this result (or ``.port``) in place of an agent."""
        return agent_port(self.sys, inputs=list(self.port_inputs),
                          outputs=list(self.port_outputs))

    @property
    def port_matrices(self):
        """``(A_agent, B_w, C_z)``: the agent in the form ``(A, B, K)`` of
        the static protocol, whose closed loop ``I (x) A_agent - delta L (x)
        B_w C_z`` is this agent's, so every ``(A, B, K)`` tool applies
        (``gc.simulate(*obs.port_matrices, net, delta, timepts, x0)``)."""
        sys = self.sys
        n2, p = sys.nstates, len(self.port_inputs)
        return (np.array(sys.A), np.array(sys.B[:, :p]), np.array(sys.C[:p, :n2]))

    def mode(self, sigma):
        """The mode ``M(sigma) = A_agent - sigma B_w C_z`` (``2n x 2n``,
        complex for complex ``sigma``)."""
        A, Bw, Cz = self.port_matrices
        return A - sigma * (Bw @ Cz)

    def error_mode(self, sigma):
        """The observer error mode ``A - sigma F C`` (``n x n``)."""
        n = self.K.shape[1]
        A = np.array(self.sys.A[:n, :n])
        C = -np.array(self.sys.C[:len(self.port_outputs), n:])
        return A - sigma * (self.F @ C)

    def __str__(self):
        kind = "discrete-time" if self.dt else "continuous-time"
        def rnd(M):
            return np.array2string(np.asarray(M), precision=5, separator=", ")

        out = [f"Observer-based consensus agent ({kind}; Li, Duan, Chen & Huang 2010)",
               (f"  {self.sys.nstates} states [x; v], port w -> z = y - C v, "
                f"{self.sys.noutputs - len(self.port_outputs)} measured outputs y"),
               f"  K = {rnd(self.K)}   (u = -K v)",
               f"  F = {rnd(self.F.T)}^T   (error mode A - sigma F C)",
               ("  error mode Schur for |1 - sigma| < " f"{self.radius:.6g}" if self.dt
                else "  error mode Hurwitz for Re sigma >= 1/2")]
        if self.bounds is not None:
            out += ["", str(self.bounds)]
        return "\n".join(out)


def _plant(sys_or_A, B, C, dt):
    """``(A, B, C, D, dt)`` as float arrays from a StateSpace or arrays."""
    if isinstance(sys_or_A, control.TransferFunction):
        sys_or_A = control.tf2ss(sys_or_A)
    if isinstance(sys_or_A, control.InputOutputSystem) and \
            not isinstance(sys_or_A, control.StateSpace):
        raise ParameterTypeError(
            "observer_protocol needs a linear agent (control.StateSpace or "
            f"TransferFunction); got {type(sys_or_A).__name__}: the theory is linear")
    if isinstance(sys_or_A, control.StateSpace):
        if C is not None:
            raise ParameterError(
                "C must be None when the agent is a StateSpace (its C is used)")
        sys = sys_or_A
        A, B, dt = check_agent(sys, None, dt)
        C = np.array(sys.C, dtype=float)
        D = np.array(sys.D, dtype=float)
    else:
        A, B, dt = check_agent(sys_or_A, B, dt)
        if C is None:
            raise ParameterError(
                "C (the measurement matrix, y = C x) is required: observer_protocol "
                "is output feedback")
        C = as_matrix(C, "C", vector="row")
        D = np.zeros((C.shape[0], B.shape[1]))
    if C.shape[1] != A.shape[0]:
        raise shape_error("C", (C.shape[0], A.shape[0]), C.shape)
    return A, B, C, D, dt


def observer_protocol(sys_or_A, B=None, C=None, net=None, *, Q=None, R=None, QN=None,
                      RN=None, dt=None, method="auto", dense_limit=None, pbh_tol=None,
                      weight_tol=None):
    r"""Observer-based consensus agent for outputs ``y = C x``: gains and bounds.

    Designs the protocol of Li, Duan, Chen & Huang (2010) for agents that
    measure ``y = C x + D u`` only: each agent runs the observer ``v' = A v
    + B u - F w`` with ``u = -K v`` and sends ``z = y - C v - D u = C (x -
    v)`` over the network, which returns ``w_l = delta sum_k w_lk (z_k -
    z_l)``.  ``K`` is the Riccati gain of the agent alone
    (:func:`consensus_gain`, `control.care`), ``F^T`` the Riccati gain of
    the dual pair ``(A^T, C^T)`` (`control.care(A.T, C.T, QN, RN)`), so
    ``F = S C^T RN^{-1}`` with ``A S + S A^T - S C^T RN^{-1} C S + QN = 0``.

    With ``e = x - v`` the mode of the network eigenvalue ``lambda``
    (``sigma = delta lambda``) is ``[[A - BK, BK], [0, A - sigma F C]]``,
    and ``A - sigma F C`` is Hurwitz for every ``Re sigma >= 1/2`` (the dual
    of eq. (18); proof in the *Output feedback* page), so the bounds (17)
    and (23) hold unchanged; the final states are eq. (24) applied to
    ``x(0) - v(0)``.

    **Discrete time** (``dt > 0`` or ``True``, or a discrete StateSpace):
    the discrete Riccati gain ``K`` and the predictor observer ``v(k+1) = A
    v + B u - F w`` with ``F = A S C^T (RN + C S C^T)^{-1}``, ``S`` from
    `control.dare(A.T, C.T, QN, RN)`; the disc of Hengster-Movric et al.
    (2013) applies to the dual pair, and the intervals of ``delta`` are
    those of :func:`coupling_bounds` with its radius.

    Parameters
    ----------
    sys_or_A : control.StateSpace, control.TransferFunction or array_like
        The agent ``x' = A x + B u``, ``y = C x + D u``: a StateSpace
        (continuous or discrete; a TransferFunction is converted with
        `control.tf2ss`), or its state matrix ``A``.
    B, C : array_like, optional
        Input and measurement matrices when ``sys_or_A`` is ``A``
        (``D = 0``); None with a StateSpace.
    net : ClusteredNetwork, optional
        When given, ``.bounds`` holds the coupling bounds on it.
    Q, R : array_like, optional
        Weights of the control Riccati equation (default identities).
    QN, RN : array_like, optional
        Weights of the filter Riccati equation, python-control's names of
        `control.lqe` (default identities).
    dt : None, 0, True or float, optional
        Sampling time with python-control's meaning (default: the
        StateSpace's, else 0).
    method, dense_limit : optional
        Passed to the graph layer's spectral routines for the bounds (as in
        :func:`coupling_bounds`).
    pbh_tol, weight_tol : float, optional
        Tolerances of the stabilizability / detectability test and of the
        weight checks, as in :func:`consensus_gain`.

    Returns
    -------
    ObserverProtocol
        Unpacks as ``sys, K, F``; also ``.P``, ``.S``, ``.E``, ``.E_obs``,
        ``.radius``, ``.bounds``, ``.port_inputs``, ``.port_outputs`` and
        ``.port_matrices``.

    Raises
    ------
    ParameterError
        If ``(A, B)`` is not stabilizable or ``(A, C)`` not detectable (the
        message names the failing modes), if ``C`` is missing, given with a StateSpace, a weight is not
        symmetric positive definite, or a Riccati solution fails its
        verification.
    ParameterTypeError
        If the agent is a nonlinear system (the theory is linear), or
        ``net`` is not a `ClusteredNetwork`.
    DimensionError
        If a matrix has the wrong shape.

    See Also
    --------
    consensus_gain, coupling_bounds, control.lqr, control.lqe


    Examples
    --------
    The paper's oscillators measuring their position only:

    >>> import numpy as np
    >>> import gcons_control as gc
    >>> A, B = gc.harmonic_oscillator()
    >>> obs = gc.observer_protocol(A, B, [[1.0, 0.0]], gc.paper_network())
    >>> sys, K, F = obs
    >>> sys.nstates, sys.input_labels, sys.output_labels
    (4, ['w[0]'], ['z[0]', 'y[0]'])
    >>> K.round(4), F.T.round(4)
    (array([[0.4142, 1.3522]]), array([[1.3522, 0.4142]]))
    >>> round(obs.bounds.group, 4), round(obs.bounds.pattern, 4)
    (0.4587, 2.5)
    >>> M = obs.mode(0.7 + 2j)                    # Re sigma >= 1/2: Hurwitz
    >>> bool(np.linalg.eigvals(M).real.max() < 0)
    True
    """
    A, B, C, D, dt = _plant(sys_or_A, B, C, dt)
    check_choice(method, "method", ("auto", "dense", "sparse"))
    if net is not None:
        check_network(net)
    discrete = is_discrete(dt)
    if discrete and method == "sparse":
        raise ParameterError(
            "method='sparse' is not available in discrete time: the discrete bound "
            "needs every eigenvalue of L-hat and L_G (method='auto' or 'dense')")
    n, p = A.shape[0], C.shape[0]
    pbh_tol = check_tol(pbh_tol, "pbh_tol", PBH_RTOL)
    weight_tol = check_tol(weight_tol, "weight_tol", WEIGHT_RTOL)
    QN = np.eye(n) if QN is None else _check_weight(QN, n, "QN", weight_tol)
    RN = np.eye(p) if RN is None else _check_weight(RN, p, "RN", weight_tol)
    bad = _uncontrollable_unstable_modes(A.T, C.T, pbh_tol, discrete)
    if bad:
        modes = ", ".join(f"{z:.6g}" for z in bad)
        raise ParameterError(
            f"(A, C) is not detectable: the eigenvalue(s) {modes} of A fail the PBH "
            "rank test rank [A - lambda I; C] = n, so no observer gain F makes the "
            "error mode A - sigma F C stable")
    K, P, _, _ = _riccati_gain(A, B, Q, R, dt, pbh_tol, weight_tol)
    with warnings.catch_warnings():
        # A^T is as stable as A: the control design has already warned
        warnings.simplefilter("ignore", HurwitzWarning)
        Kd, S, QN, RN = _riccati_gain(A.T, C.T, QN, RN, dt, pbh_tol, weight_tol)
    F = Kd.T
    radius = _disc_radius(A.T, C.T, QN, RN, S) if discrete else math.nan
    bounds = None
    if net is not None:
        bounds = _network_bounds(net, dt, radius, None, method, dense_limit)

    Z = np.zeros((n, n))
    A_ag = np.block([[A, -B @ K], [Z, A - B @ K]])
    B_w = np.vstack([np.zeros((n, p)), -F])
    C_z = np.hstack([C, -C])
    C_y = np.hstack([C, -D @ K])
    inputs = tuple(f"w[{i}]" for i in range(p))
    outputs = tuple(f"z[{i}]" for i in range(p))
    sys = control.ss(A_ag, B_w, np.vstack([C_z, C_y]), np.zeros((2 * p, p)),
                     dt=dt if discrete else 0, inputs=list(inputs),
                     outputs=list(outputs) + [f"y[{j}]" for j in range(p)],
                     states=[f"x[{i}]" for i in range(n)] + [f"v[{i}]" for i in range(n)],
                     name="observer_agent")
    return ObserverProtocol(
        sys=sys, K=K, F=F, P=P, S=S, E=np.linalg.eigvals(A - B @ K),
        E_obs=np.linalg.eigvals(A - F @ C), dt=dt, radius=radius, bounds=bounds,
        port_inputs=inputs, port_outputs=outputs)
