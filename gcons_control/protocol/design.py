"""Controller design for group consensus: the gain K and the coupling bounds.

The gain is designed for the agent alone from the Riccati equation (16); the
coupling strength ``delta`` is then bounded from the network's spectrum by
(17) (group consensus, Theorem 1) and (23) (the final states (24), Theorem 3).
In discrete time the gain comes from the discrete Riccati equation and the
bounds become the intervals ``|1 - delta lambda| < r`` of Hengster-Movric et
al.; agents measuring only ``y = C x`` get the observer-based protocol of Li
et al. from :func:`observer_protocol`.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs".

K. Hengster-Movric, K. You, F. L. Lewis and L. Xie, "Synchronization of
discrete-time multi-agent systems on graphs using Riccati design",
Automatica 49(2):414-423, 2013.

Z. Li, Z. Duan, G. Chen and L. Huang, "Consensus of multiagent systems and
synchronization of complex networks: a unified viewpoint", IEEE Trans.
Circuits Syst. I 57(1):213-224, 2010.
"""

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

import control

from .. import _riccati, _stability, _tolerances
from .._tolerances import PBH_RTOL, WEIGHT_RTOL
from .._validation import (as_matrix, check_agent, check_choice, check_dt, check_network,
                           check_progress, check_tol, is_discrete, shape_error,
                           warn_if_stable)
from .._progress import honours_progress
from .._results import Result
from .agent import as_statespace, agent_port
from ..exceptions import (HurwitzWarning, NotConsensusableError, ParameterTypeError,
                          ParameterError)
from ..graph.spectral import eigenvalues
from ._spectra import not_consensusable_message, paper_bounds

__all__ = ["consensus_gain", "coupling_bounds", "CouplingBounds", "is_stabilizable",
           "observer_protocol", "ObserverProtocol"]


# Stabilizability and the gain of eq. (16)

def _uncontrollable_unstable_modes(A, B, pbh_tol, discrete=False):
    """Unstable eigenvalues of A failing the PBH test, with B scaled to the size of A."""
    n = A.shape[0]
    eig = np.linalg.eigvals(A)
    na, nb = np.linalg.norm(A, 2), np.linalg.norm(B, 2)
    margin = _tolerances.HURWITZ_RTOL * na
    # outside the open unit disc, or the closed right half-plane (not left of the margin)
    unstable = eig[np.abs(eig) >= 1.0 - margin] if discrete else eig[eig.real >= -margin]
    Bs = B * (na / nb) if na > 0 and nb > 0 else B
    scale = np.linalg.norm(np.hstack([A, Bs]), 2)
    return [complex(lam) for lam in unstable
            if np.linalg.svd(np.hstack([A - lam * np.eye(n), Bs]), compute_uv=False)[-1]
            <= pbh_tol * scale]


def is_stabilizable(A, B=None, *, dt=None, pbh_tol=None):
    """Test whether the pair (A, B) is stabilizable (PBH rank test).

    Parameters
    ----------
    A : array_like, shape (n, n), or control.StateSpace
        Agent dynamics matrix of eq. (1), or the agent model (then ``B`` is None).
    B : array_like, shape (n, n_u)
        Agent input matrix of eq. (1); a 1-D array is read as a column.
    dt : None, 0, True or float, optional
        Sampling time with python-control's meaning (unstable: ``|z| >= 1``).
    pbh_tol : float, optional
        An unstable eigenvalue ``lambda`` is uncontrollable when the smallest
        singular value of ``[A - lambda I, c B]`` is at most ``pbh_tol *
        ||[A, c B]||_2``, ``c = ||A||_2 / ||B||_2``.

    Returns
    -------
    bool
        True when ``rank [A - lambda I, B] = n`` for every unstable eigenvalue.

    Raises
    ------
    DimensionError
        If ``A`` is not square or ``B`` has the wrong number of rows.

    Examples
    --------
    >>> from gcons_control import is_stabilizable
    >>> is_stabilizable([[0, 1], [-1, 0]], [[0], [1]])
    True

    See Also
    --------
    consensus_gain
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
    """Raise unless P is positive definite, its residual small and A - BK stable."""
    eq = _riccati_name(discrete)
    why = None
    if not np.all(np.isfinite(P)):
        why = "P is not finite"
    else:
        lam_min = float(np.linalg.eigvalsh(P)[0])
        res = (_riccati.dare_residual if discrete else _riccati.riccati_residual)(A, B, Q, R, P)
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
    """Controller gain K of the consensus protocol from the Riccati eq. (16).

    ``K = R^{-1} B^T P`` for the stabilizing solution of ``A^T P + P A - P B
    R^{-1} B^T P + Q = 0`` (`control.care`), so that ``A - c B K`` is Hurwitz
    for every ``Re c >= 1/2`` (eq. (18)); in discrete time ``K = (R + B^T P
    B)^{-1} B^T P A`` (`control.dare`).  The solution is verified.

    Parameters
    ----------
    A, B
        As in :func:`is_stabilizable`; also ``consensus_gain(sys, Q, R)`` as
        `control.lqr`.
    Q, R : array_like, optional
        State and input weights, symmetric positive definite (default identities).
    dt : None, 0, True or float, optional
        Sampling time with python-control's meaning (default the model's).
    pbh_tol : float, optional
        Relative tolerance of the stabilizability test (:func:`is_stabilizable`).
    weight_tol : float, optional
        ``Q`` and ``R`` are refused when their asymmetry exceeds, or their
        smallest eigenvalue is at most, ``weight_tol * ||M||_2``.

    Returns
    -------
    K : ndarray, shape (n_u, n)
        Controller gain.
    S : ndarray, shape (n, n)
        Stabilizing solution ``P`` of the Riccati equation.
    E : ndarray, shape (n,)
        Eigenvalues of ``A - B K`` (as `control.lqr` returns ``K, S, E``).

    Raises
    ------
    DimensionError
        If a matrix has the wrong shape.
    ParameterError
        If ``(A, B)`` is not stabilizable, ``Q`` or ``R`` is not symmetric
        positive definite, or the solution fails its verification.

    Warns
    -----
    HurwitzWarning, SamplingWarning
        ``A`` already stable; eigenvalues of ``A`` contradicting the time domain.

    Examples
    --------
    >>> from gcons_control import consensus_gain, harmonic_oscillator
    >>> consensus_gain(*harmonic_oscillator())[0].round(5)
    array([[0.41421, 1.35219]])

    See Also
    --------
    coupling_bounds, control.care, control.dare, control.lqr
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
    """``(K, P, Q, R)`` of :func:`consensus_gain` on checked ``A``, ``B``, ``dt``."""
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
    warn_if_stable(A, dt)
    try:
        P, _, _ = (control.dare if discrete else control.care)(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ParameterError(
            f"{eq} has no stabilizing solution for these "
            f"A, B, Q, R ({exc})") from exc
    P = 0.5 * (P + P.T)
    K = (np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A) if discrete
         else np.linalg.solve(R, B.T @ P))
    _verify_solution(A, B, Q, R, P, K, discrete)
    return K, P, Q, R


# Coupling bounds (17) and (23)

@dataclass(frozen=True, repr=False)
class CouplingBounds(Result):
    """Lower bounds on the coupling strength delta (Theorems 1 and 3).

    Attributes
    ----------
    group, pattern : float
        ``1 / (2 min Re lambda(L-hat))`` (eq. (17)) and ``1 / (2 lambda_underline)``
        (eq. (23)); 0.0 for an empty spectrum, nan in discrete time.
    min_re_reduced, lambda_underline : float
        The values that set them.
    min_re_reduced_eigenvalue, lambda_underline_eigenvalue : complex
        The eigenvalues attaining them.
    method : str
        The spectral method used (``"dense"`` or ``"sparse"``).
    dt : 0, True or float
        Sampling time.
    radius : float
        Discrete time: ``A - sigma B K`` is Schur for ``|1 - sigma| < radius``.
    group_interval, pattern_interval : CouplingIntervals or None
        Discrete time: the ``delta > 0`` with ``|1 - delta lambda| < radius``
        over ``sigma(L-hat)``, and over every nonzero eigenvalue of ``L``.
    gain : ndarray or None
        The gain of :func:`consensus_gain` when an agent was given.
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
            return "\n".join([
                f"Discrete-time coupling intervals (Hengster-Movric et al. 2013), dt = {self.dt}",
                f"disc radius r = {self.radius:.6g}: delta works if "
                "|1 - delta*lambda| < r for every lambda",
                f"group consensus, sigma(L-hat):        {self.group_interval}",
                f"final-state pattern, sigma(L) minus 0: {self.pattern_interval}"])
        rows = [("group consensus, eq. (17)", "min Re lambda(L-hat)", self.min_re_reduced,
                 self.group),
                ("final-state pattern, eq. (23)", "lambda_underline", self.lambda_underline,
                 self.pattern)]
        return "\n".join(["Coupling bounds (Liu & Wong, Theorems 1 and 3)",
                          f"{'bound':<30} {'set by':<22} {'value':>10} {'delta >=':>10}"]
                         + [f"{what:<30} {by:<22} {val:>10.5g} {bound:>10.5g}"
                            for what, by, val, bound in rows])

    def _to_dict(self, d):
        if not self.dt:              # the discrete-time fields are undefined
            for name in ("dt", "radius", "group_interval", "pattern_interval", "gain"):
                del d[name]
        return d


@honours_progress
def coupling_bounds(sys_or_A, B=None, net=None, *, Q=None, R=None, dt=None,
                    method="auto", dense_limit=None, pbh_tol=None, weight_tol=None,
                    progress=True):
    """Coupling-strength bounds of Theorem 1 (eq. (17)) and Theorem 3 (eq. (23)).

    ``1 / (2 x)`` for ``x = min Re lambda(L-hat)`` and ``x = lambda_underline``,
    valid for the gain of :func:`consensus_gain` with any ``Q, R > 0``, so
    ``coupling_bounds(net)`` alone is enough; in discrete time (agent required)
    the intervals of ``delta`` with ``|1 - delta lambda| < r``
    (Hengster-Movric et al.), possibly empty.

    Parameters
    ----------
    sys_or_A : array_like, control.StateSpace or ClusteredNetwork
        The agent's ``A`` (with ``B``), a `control.StateSpace` agent (the
        network second), or the network alone.
    B : array_like, shape (n, n_u), optional
        The agent input matrix when ``sys_or_A`` is an array.
    net : ClusteredNetwork
        Equitable clustered network (Assumption 1).
    Q, R, pbh_tol, weight_tol : optional
        As in :func:`consensus_gain`.
    dt : None, 0, True or float, optional
        Sampling time with python-control's meaning (default continuous time).
    method : {"auto", "dense", "sparse"}, optional
        Spectral method (``"sparse"`` is refused in discrete time).
    dense_limit : int, optional
        The dense-size guard of the spectral functions.
    progress : bool, optional
        Show progress bars on long eigenvalue computations.

    Returns
    -------
    CouplingBounds
        The bounds with the eigenvalues that set them.

    Raises
    ------
    NotEquitableError
        If the clustering violates Assumption 1.
    NotConsensusableError
        If ``L-hat`` has a zero eigenvalue (Theorems 1-2): no bound exists.
    ParameterError, ParameterTypeError, DimensionError
        Bad arguments (also those of :func:`consensus_gain`), named in the message.

    Examples
    --------
    >>> from gcons_control import coupling_bounds, paper_network
    >>> b = coupling_bounds(paper_network())
    >>> round(b.group, 4), round(b.pattern, 4)
    (0.4587, 2.5)

    See Also
    --------
    consensus_gain, modal_stability, admissible_coupling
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
    _check_discrete_method(discrete, method)
    K = radius = None
    if A is not None:
        K, P, Qm, Rm = _riccati_gain(A, B, Q, R, dt, pbh_tol, weight_tol)
        if discrete:
            radius = _disc_radius(A, B, Qm, Rm, P)
    return _network_bounds(net, dt, radius, K, method, dense_limit, progress)


def _check_discrete_method(discrete, method):
    if discrete and method == "sparse":
        raise ParameterError(
            "method='sparse' is not available in discrete time: the discrete bound "
            "needs every eigenvalue of L-hat and L_G (method='auto' or 'dense')")


def _agent_and_network(agent, B, net):
    """``(A, B, net)`` from the call forms ``(A, B, net)``, ``(sys, net)``, ``(net,)``."""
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
    """The :class:`CouplingBounds` of a checked network (discrete with ``radius``)."""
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
        group=group, pattern=pattern, min_re_reduced=float(red), lambda_underline=float(low),
        min_re_reduced_eigenvalue=complex(red.eigenvalue),
        lambda_underline_eigenvalue=complex(low.eigenvalue), method=str(red.method), **extra)


def _disc_radius(A, B, Q, R, P):
    """The disc radius of Hengster-Movric et al.; ``inf`` when the matrix is 0."""
    w, V = np.linalg.eigh(Q)
    Qih = (V / np.sqrt(w)) @ V.T
    BtPA = B.T @ P @ A
    H = Qih @ BtPA.T @ np.linalg.solve(B.T @ P @ B + R, BtPA) @ Qih
    smax = float(np.linalg.eigvalsh(0.5 * (H + H.T))[-1])
    return 1.0 / math.sqrt(smax) if smax > 0 else math.inf


def _disc_interval(lams, r):
    """``{delta > 0 : |1 - delta lambda| < r for every lambda}`` as CouplingIntervals."""
    from .admissible import CouplingIntervals

    lams = np.asarray(lams, dtype=complex).ravel()
    if lams.size == 0 or math.isinf(r):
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


# Observer-based output feedback (Li, Duan, Chen & Huang 2010)
#
# The agent x' = A x + B u, y = C x + D u runs v' = A v + B u - F w, u = -K v
# and sends z = y - C v - D u = C (x - v); the network closes
# w_l = delta sum_k w_lk (z_k - z_l).  In the coordinates (x, e = x - v) the
# mode of sigma = delta lambda is [[A - BK, BK], [0, A - sigma F C]]: the
# separation that makes K a design for the agent alone and leaves the
# network only the error mode A - sigma F C, the dual of A - sigma B K.

@dataclass(frozen=True, eq=False, repr=False)
class ObserverProtocol(Result):
    """An observer-based consensus agent, its gains and its coupling bounds (unpacks as ``sys, K, F``).

    Attributes
    ----------
    sys : control.StateSpace
        The agent: states ``x[i]``, ``v[i]``, port inputs ``w[i]``, port
        outputs ``z[i]`` and the measured outputs ``y[j]``.
    K, F : ndarray
        State-feedback gain (``u = -K v``) and observer gain (the network sees
        the error mode ``A - sigma F C``).
    P, S : ndarray, shape (n, n)
        Stabilizing solutions of the control and the filter Riccati equations.
    E, E_obs : ndarray, shape (n,)
        Eigenvalues of ``A - B K`` and of ``A - F C``.
    dt : 0, True or float
        Sampling time.
    radius : float
        Discrete time: ``A - sigma F C`` is Schur for ``|1 - sigma| < radius``.
    bounds : CouplingBounds or None
        The coupling bounds on the network given.
    port_inputs, port_outputs : tuple of str
        The names of the port signals ``w[i]`` and ``z[i]``.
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
        """The agent with its network port, an :class:`~gcons_control.protocol.agent.AgentPort`."""
        return agent_port(self.sys, inputs=list(self.port_inputs),
                          outputs=list(self.port_outputs))

    @property
    def port_matrices(self):
        """``(A_agent, B_w, C_z)``: the agent in the ``(A, B, K)`` form of the static protocol."""
        sys = self.sys
        n2, p = sys.nstates, len(self.port_inputs)
        return (np.array(sys.A), np.array(sys.B[:, :p]), np.array(sys.C[:p, :n2]))

    def mode(self, sigma):
        """The mode ``A_agent - sigma B_w C_z`` (``2n x 2n``)."""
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
    if isinstance(sys_or_A, control.InputOutputSystem):
        sys_or_A = as_statespace(sys_or_A)
    if isinstance(sys_or_A, control.StateSpace):
        if C is not None:
            raise ParameterError(
                "C must be None when the agent is a StateSpace (its C is used)")
        A, B, dt = check_agent(sys_or_A, None, dt)
        C, D = np.array(sys_or_A.C, dtype=float), np.array(sys_or_A.D, dtype=float)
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
    """Observer-based consensus agent for outputs ``y = C x``: gains and bounds.

    The protocol of Li et al.: each agent runs ``v' = A v + B u - F w``, ``u =
    -K v``, and sends ``z = C (x - v)``; the network returns ``w_l = delta sum_k
    w_lk (z_k - z_l)``.  ``K`` is the gain of :func:`consensus_gain`, ``F^T``
    that of ``(A^T, C^T)``, so the bounds (17) and (23) hold unchanged.

    Parameters
    ----------
    sys_or_A : control.StateSpace, control.TransferFunction or array_like
        The agent ``x' = A x + B u``, ``y = C x + D u``, or its matrix ``A``.
    B, C : array_like, optional
        Input and measurement matrices when ``sys_or_A`` is ``A`` (``D = 0``).
    net : ClusteredNetwork, optional
        When given, ``.bounds`` holds the coupling bounds on it.
    QN, RN : array_like, optional
        Weights of the filter Riccati equation, as in `control.lqe`.
    dt : None, 0, True or float, optional
        Sampling time with python-control's meaning (default the model's).
    Q, R, method, dense_limit, pbh_tol, weight_tol : optional
        As in :func:`coupling_bounds` (the tolerances also for detectability, ``QN``, ``RN``).

    Returns
    -------
    ObserverProtocol
        Unpacks as ``sys, K, F``.

    Raises
    ------
    ParameterError
        If ``(A, B)`` is not stabilizable or ``(A, C)`` not detectable, or as
        in :func:`consensus_gain`.
    DimensionError, ParameterTypeError
        Bad arguments, named in the message.

    Examples
    --------
    >>> import gcons_control as gc
    >>> obs = gc.observer_protocol(*gc.harmonic_oscillator(), [[1.0, 0.0]],
    ...                            gc.paper_network())
    >>> obs.sys.input_labels, obs.sys.output_labels, round(obs.bounds.pattern, 4)
    (['w[0]'], ['z[0]', 'y[0]'], 2.5)

    See Also
    --------
    consensus_gain, coupling_bounds, control.lqe
    """
    A, B, C, D, dt = _plant(sys_or_A, B, C, dt)
    check_choice(method, "method", ("auto", "dense", "sparse"))
    if net is not None:
        check_network(net)
    discrete = is_discrete(dt)
    _check_discrete_method(discrete, method)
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
    bounds = None if net is None else _network_bounds(net, dt, radius, None, method,
                                                      dense_limit)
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
