r"""Observer-based output feedback: agents that measure ``y = C x`` only.

The agents ``x_l' = A x_l + B u_l``, ``y_l = C x_l + D u_l`` run a local
observer driven by the relative outputs over the network (Li, Duan, Chen &
Huang 2010):

.. math::
    v_l' &= A v_l + B u_l - F w_l, \qquad u_l = -K v_l, \\
    z_l &= y_l - C v_l - D u_l = C (x_l - v_l), \qquad
    w_l = \delta \sum_k w_{lk} (z_k - z_l).

The agent of the network is the ``2n``-state system with state ``[x; v]``,
port input ``w`` and port output ``z``.  With ``e = x - v`` its mode for
the network eigenvalue ``lambda`` (``sigma = delta lambda``) is block
triangular, the separation principle of the consensus observer:

.. math::
    M(\sigma) = \begin{bmatrix} A & -BK \\ \sigma F C & A - BK - \sigma F C
    \end{bmatrix} \sim \begin{bmatrix} A - BK & BK \\ 0 & A - \sigma F C
    \end{bmatrix},

so ``sigma(M(sigma)) = sigma(A - BK) u sigma(A - sigma F C)``: the gain
``K`` is designed for the agent alone, and the network sees only the
observer error mode ``A - sigma F C``, the dual of the full-state mode
``A - sigma B K`` of eq. (16).  :func:`observer_protocol` designs both gains
from Riccati equations (`control.care`; `control.dare` for ``dt > 0``) and
the coupling bounds analogous to (17) and (23).

References
----------
Z. Li, Z. Duan, G. Chen and L. Huang, "Consensus of multiagent systems and
synchronization of complex networks: a unified viewpoint", IEEE Trans.
Circuits Syst. I 57(1):213-224, 2010.

Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs", eqs. (16)-(18), (23).
"""

import math
import warnings
from dataclasses import dataclass, field

import control
import numpy as np

from .._validation import (
    as_matrix,
    check_agent,
    check_network,
    check_tol,
    is_discrete,
    shape_error,
)
from ..exceptions import (
    HurwitzWarning,
    ParameterError,
    ParameterTypeError,
    StabilizabilityError,
)
from . import design
from ._common import check_choice, json_float

__all__ = ["ObserverProtocol", "observer_protocol"]


@dataclass(frozen=True)
class ObserverProtocol:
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

    def __iter__(self):
        return iter((self.sys, self.K, self.F))

    @property
    def port_matrices(self):
        """``(A_agent, B_w, C_z)``: the agent in the form ``(A, B, K)`` of
        the static protocol, whose closed loop ``I (x) A_agent - delta L (x)
        B_w C_z`` is this agent's, so every ``(A, B, K)`` tool applies
        (``gc.simulate(*obs.port_matrices, net, delta, x0, timepts)``)."""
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
        rnd = lambda M: np.array2string(np.asarray(M), precision=5, separator=", ")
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

    def to_dict(self):
        """JSON-safe plain data (complex numbers as ``[re, im]``)."""
        def cplx(z):
            return [[float(v.real), float(v.imag)] for v in np.asarray(z)]

        return {
            "dt": self.dt if self.dt is True else float(self.dt),
            "K": np.asarray(self.K).tolist(), "F": np.asarray(self.F).tolist(),
            "P": np.asarray(self.P).tolist(), "S": np.asarray(self.S).tolist(),
            "E": cplx(self.E), "E_obs": cplx(self.E_obs),
            "radius": json_float(self.radius),
            "port_inputs": list(self.port_inputs), "port_outputs": list(self.port_outputs),
            "bounds": None if self.bounds is None else self.bounds.to_dict(),
        }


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

    **Mode separation.**  With ``e = x - v`` the mode of the network
    eigenvalue ``lambda`` (``sigma = delta lambda``) is
    ``[[A - BK, BK], [0, A - sigma F C]]``: its eigenvalues are those of
    ``A - BK`` (Hurwitz, whatever ``sigma``) and of the error mode ``A -
    sigma F C``.

    **Bounds, continuous time.**  For every complex ``sigma`` with ``Re
    sigma >= 1/2`` the error mode is Hurwitz: with ``M = A - sigma F C``,

    .. math::
        M S + S M^H = -QN - (2 \operatorname{Re}\sigma - 1)\,
        S C^T RN^{-1} C S \prec 0,

    and for a left eigenvector ``u^H M = mu u^H``, ``2 Re(mu) u^H S u =
    u^H (M S + S M^H) u < 0`` with ``S > 0``, so ``Re mu < 0`` (the dual of
    eq. (18)).  Hence the bounds of (17) and (23) hold unchanged: any
    ``delta >= 1 / (2 min Re lambda(L-hat))`` gives group consensus, any
    ``delta >= 1 / (2 lambda_underline)`` also the final states of Theorem
    3, ``x_l(t) - sum_k Pi_lk e^{At} (x_k(0) - v_k(0)) -> 0`` with ``v_l ->
    0`` (the consensus mode ``sigma = 0`` has ``e' = A e`` and ``x - e ->
    0``; eq. (24) with ``x(0) - v(0)`` for ``x(0)``).

    **Discrete time** (``dt > 0`` or ``True``, or a discrete StateSpace):
    ``u = -K v`` with the discrete Riccati gain of :func:`consensus_gain`
    and the predictor observer ``v(k+1) = A v + B u - F w`` with ``F = A S
    C^T (RN + C S C^T)^{-1}``, ``S`` from `control.dare(A.T, C.T, QN, RN)`.
    ``A - sigma F C`` is the transpose of the dual mode ``A^T - sigma C^T
    F^T``, so the disc of Hengster-Movric et al. (2013) applies to the dual
    pair: Schur for ``|1 - sigma| < r`` with ``r = 1 / sqrt(sigma_max(
    QN^{-1/2} A S C^T (C S C^T + RN)^{-1} C S A^T QN^{-1/2}))``, and the
    intervals of ``delta`` are those of :func:`coupling_bounds` with this
    radius.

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
    StabilizabilityError
        If ``(A, B)`` is not stabilizable or ``(A, C)`` not detectable (the
        message names the failing modes).
    ParameterError
        If ``C`` is missing, given with a StateSpace, a weight is not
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

    References
    ----------
    Z. Li, Z. Duan, G. Chen and L. Huang, "Consensus of multiagent systems
    and synchronization of complex networks: a unified viewpoint", IEEE
    Trans. Circuits Syst. I 57(1):213-224, 2010.

    Liu & Wong, "Group Consensus of Linear Multi-agent Systems under
    Nonnegative Directed Graphs", eqs. (16)-(18), (23), (24).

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
    pbh_tol = check_tol(pbh_tol, "pbh_tol", design.DEFAULT_PBH_RTOL)
    weight_tol = check_tol(weight_tol, "weight_tol", design.DEFAULT_WEIGHT_RTOL)
    QN = np.eye(n) if QN is None else design._check_weight(QN, n, "QN", weight_tol)
    RN = np.eye(p) if RN is None else design._check_weight(RN, p, "RN", weight_tol)
    bad = design._uncontrollable_unstable_modes(A.T, C.T, pbh_tol, discrete)
    if bad:
        modes = ", ".join(f"{z:.6g}" for z in bad)
        raise StabilizabilityError(
            f"(A, C) is not detectable: the eigenvalue(s) {modes} of A fail the PBH "
            "rank test rank [A - lambda I; C] = n, so no observer gain F makes the "
            "error mode A - sigma F C stable")
    K, P, _, _ = design._riccati_gain(A, B, Q, R, dt, pbh_tol, weight_tol)
    with warnings.catch_warnings():
        # A^T is as stable as A: the control design has already warned
        warnings.simplefilter("ignore", HurwitzWarning)
        Kd, S, QN, RN = design._riccati_gain(A.T, C.T, QN, RN, dt, pbh_tol, weight_tol)
    F = Kd.T
    radius = design._disc_radius(A.T, C.T, QN, RN, S) if discrete else math.nan
    bounds = None
    if net is not None:
        bounds = design._network_bounds(net, dt, radius, None, method, dense_limit)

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
