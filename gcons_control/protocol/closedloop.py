"""Closed-loop systems of the group consensus protocol, eqs. (4) and (9).

States are stacked agent by agent, ``x = [x_0^T, ..., x_{L-1}^T]^T``.  Every
signal of one agent shares one base indexed ``[0..n-1]``, so
python-control's range syntax (``"x_3[0:2]"`` or ``"x_3"``) selects one agent:

==========================  ==============================================
``x_<node>[j]``             state ``j`` of an agent
``e_<node>[j]``             ``x_l - x_{r(l)}``, eq. (9)
``u_<node>[k]``             input ``k`` of an agent, through ``B``
``u_<cluster>[k]``          input ``k`` of a cluster (into every member)
``w_<node>[j]``             input on state equation ``j`` of an agent
``mean_<cluster>[j]``       mean of state ``j`` over a cluster's agents
==========================  ==============================================

``<node>`` is the node name when every ``str(name)`` is an identifier and no
two coincide, else ``p<position>`` for all; ``<cluster>`` likewise.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs".
"""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import control

from .. import _routes
from .._validation import check_choice, check_delta, check_network, warn_if_stable
from ..exceptions import ParameterError
from ._signals import (InputMap, OutputMap, Signals, autonomous_ss, closed_loop_ss,
                       state_matrix, state_space)
from .agent import agent_arguments

__all__ = ["closed_loop", "error_system", "closed_loop_operator", "KroneckerOperator"]


def _check_states(nstates, what, dense_limit):
    _routes.check_dense_size(
        nstates, what=f"{what} (state matrix)",
        alternative="modal_stability() for stability (n x n matrices, mode by "
                    "mode), closed_loop_operator() or simulate() (never dense)",
        dense_limit=dense_limit)


def _arguments(args, what, dt=None):
    """``(port, A, B, K, net, delta)`` of a closed-loop call, checked."""
    port, (net, delta) = agent_arguments(args, ("net", "delta"), what, dt=dt)
    delta = check_delta(delta)
    check_network(net)
    return port, port.A, port.B_w, port.C_z, net, delta


def closed_loop(*args, inputs="states", outputs="states", name=None, dense_limit=None,
                dt=None):
    """Closed-loop network of eq. (4) as a `control.StateSpace`.

    ``x' = (I_L (x) A - delta L (x) BK) x + B_cl u``, ``y = C x`` (``x(k+1)``
    in discrete time), labelled as in the module docstring.

    Parameters
    ----------
    agent : control.StateSpace, control.TransferFunction or AgentPort
        The agent, or in its place ``A, B, K``; see :mod:`~gcons_control.protocol.agent`.
    A, B, K : array_like (A also a control.StateSpace agent model)
        Agent model (eq. (1)) and gain, shapes (n, n), (n, n_u), (n_u, n).
    net : ClusteredNetwork
        Equitable clustered network.
    delta : float
        Coupling strength of eq. (2), finite and > 0.
    inputs : {"states", "agents", "clusters"}, sequence of agents, or None
        The exogenous inputs: ``w_<node>[j]`` on every state equation (default, a square
        system for `control.pole_zero_plot`), ``u_<node>[k]`` through ``B``, one leader
        input ``u_<cluster>[k]`` per cluster, the agents named, or none.
    outputs : {"states", "cluster_means", "cluster_errors"} or sequence of agents
        Every state (default), the cluster means, the errors of eq. (9), or the
        states of the agents named.
    name : str, optional
    dense_limit : int, optional
        Largest number of states ``n L`` accepted.
    dt : None, 0, True or float, optional
        Sampling time, python-control's meaning (default the agent model's).

    Returns
    -------
    control.StateSpace
        ``n L`` states, the chosen inputs and outputs, and ``dt``.

    Raises
    ------
    DimensionError, ParameterError, ParameterTypeError
        Bad arguments, named in the message.
    NotEquitableError
        If the clustering violates Assumption 1.
    DenseTooLargeError
        If ``n L`` exceeds ``dense_limit``.

    Warns
    -----
    HurwitzWarning
        If ``A`` is already stable, the trivial case the paper excludes.

    Examples
    --------
    >>> import gcons_control as gc
    >>> A, B = gc.harmonic_oscillator()
    >>> sys = gc.closed_loop(A, B, gc.consensus_gain(A, B)[0], gc.paper_network(), 2.5)
    >>> sys.nstates, sys.state_labels[:2], sys.find_states("x_3")
    (20, ['x_1[0]', 'x_1[1]'], [4, 5])

    See Also
    --------
    error_system, closed_loop_operator, modal_stability, simulate, control.interconnect
    """
    port, A, B, K, net, delta = _arguments(args, "closed_loop", dt)
    dt = port.dt
    n = A.shape[0]
    ins = InputMap(net, B, n, inputs)
    outs = OutputMap(net, n, outputs)
    _check_states(n * net.n_agents, "closed_loop", dense_limit)
    warn_if_stable(A, dt)
    sys = closed_loop_ss(A, B, K, net, delta, inputs=ins, outputs=outs, name=name, dt=dt)
    if port.B_d.shape[1] or port.C_y.shape[0]:
        sys = _with_exogenous(sys, port, net, delta, ins, name)
    return sys


def _with_exogenous(sys, port, net, delta, ins, name):
    """The closed loop ``sys`` with the agent's exogenous ``d_<node>[k]`` and ``y_<node>[j]``."""
    L = net.n_agents
    lap = np.asarray(net.laplacian.toarray() if sp.issparse(net.laplacian)
                     else net.laplacian, dtype=float)
    eye = np.eye(L)
    Bd = np.kron(eye, port.B_d) - delta * np.kron(lap, port.B_w @ port.D_zd)
    Cy = np.kron(eye, port.C_y) - delta * np.kron(lap, port.D_yw @ port.C_z)
    Dyd = np.kron(eye, port.D_yd) - delta * np.kron(lap, port.D_yw @ port.D_zd)
    m = len(ins.labels)
    Dyu = (np.zeros((Cy.shape[0], m)) if ins.kind in (None, "states")
           else np.kron(ins.selector().toarray(), port.D_yw))
    sig = Signals(net)
    d_labels = sig.agents("d", range(L), port.B_d.shape[1])
    y_labels = sig.agents("y", range(L), port.C_y.shape[0])
    B = np.hstack([np.asarray(sys.B).reshape(sys.nstates, -1), Bd])
    C = np.vstack([np.asarray(sys.C), Cy])
    D = np.block([[np.zeros((sys.noutputs, m)), np.zeros((sys.noutputs, Bd.shape[1]))],
                  [Dyu, Dyd]])
    kw = {} if name is None else {"name": name}
    return control.StateSpace(sys.A, B, C, D, sys.dt, states=sys.state_labels,
                              inputs=list(sys.input_labels[:m]) + d_labels,
                              outputs=list(sys.output_labels) + y_labels, **kw)


def error_system(*args, inputs="states", name=None, dense_limit=None, dt=None):
    """Intra-cluster error system of eq. (9) as a `control.StateSpace`.

    The states ``e_l = x_l - x_{r(l)}`` of the non-representative nodes; the
    state matrix ``I_{L-N} (x) A - delta L-hat (x) BK`` is Hurwitz (Schur) iff
    group consensus holds (Theorem 1).

    Parameters
    ----------
    agent, A, B, K, net, delta
        As in :func:`closed_loop`.
    inputs : {"states", None}
        An input ``w_<node>[j]`` on every error state equation (default), or none.
    name, dt
        As in :func:`closed_loop`.
    dense_limit : int, optional
        Largest number of states ``n (L - N)`` accepted.

    Returns
    -------
    control.StateSpace
        Outputs = states, labelled ``e_<node>[j]``.

    Raises
    ------
    DimensionError, ParameterError, ParameterTypeError, NotEquitableError, DenseTooLargeError
        As in :func:`closed_loop`; ParameterError also when every cluster is a
        singleton.

    Examples
    --------
    >>> import gcons_control as gc
    >>> A, B = gc.harmonic_oscillator()
    >>> err = gc.error_system(A, B, gc.consensus_gain(A, B)[0], gc.paper_network(), 0.5)
    >>> err.nstates, bool((err.poles().real < 0).all())     # 0.5 > 0.4587
    (10, True)

    See Also
    --------
    closed_loop, modal_stability
    """
    port, A, B, K, net, delta = _arguments(args, "error_system", dt)
    dt = port.dt
    if inputs not in ("states", None):
        raise ParameterError(f"inputs must be 'states' or None, got {inputs!r}")
    n = A.shape[0]
    m_err = net.n_agents - net.n_clusters
    if m_err == 0:
        raise ParameterError(
            "every cluster of net is a singleton (L = N): there is no "
            "intra-cluster error, so the error system (9) is empty")
    _check_states(n * m_err, "error_system", dense_limit)
    warn_if_stable(A, dt)
    lhat = net.reduced_laplacian_sparse().toarray()
    A_e = state_matrix(A, B @ K, lhat, delta)
    sig = Signals(net)
    nodes = np.asarray(net.nonrepresentatives).tolist()
    states = sig.agents("e", nodes, n)
    if inputs is None:
        return autonomous_ss(A_e, states, name, dt)
    return state_space(A_e, np.eye(n * m_err), np.eye(n * m_err), states=states,
                       inputs=sig.agents("w", nodes, n), outputs=states, name=name, dt=dt)


# The operator (large networks)

class KroneckerOperator(spla.LinearOperator):
    """``M = I_L (x) A - delta L (x) BK`` as a LinearOperator on the Kronecker structure, O(nnz(L) + n L).

    Attributes
    ----------
    A, B, K : ndarray
        Agent model and gain (copies).
    delta : float
        Coupling strength.
    laplacian : scipy.sparse.csr_array
        ``(L, L)`` Laplacian.
    n_agents, n_states : int
        ``L`` and ``n``.
    """

    def __init__(self, A, B, K, laplacian, delta):
        A = np.array(A, dtype=np.float64)
        B = np.array(B, dtype=np.float64)
        K = np.array(K, dtype=np.float64)
        n, L = A.shape[0], laplacian.shape[0]
        super().__init__(dtype=np.dtype(np.float64), shape=(n * L, n * L))
        self.A, self.B, self.K, self.delta = A, B, K, float(delta)
        self.laplacian = sp.csr_array(laplacian, dtype=np.float64)
        self.n_agents, self.n_states = L, n
        self._AT = np.ascontiguousarray(A.T)
        self._low_rank = B.shape[1] < n
        self._KT = np.ascontiguousarray(K.T)
        self._dBT = np.ascontiguousarray(self.delta * B.T)
        self._dBKT = np.ascontiguousarray(self.delta * (B @ K).T)
        self._lapT = None

    def __reduce__(self):
        return (KroneckerOperator,
                (self.A, self.B, self.K, self.laplacian, self.delta))

    def apply(self, X):
        """``M`` on the agent layout ``X`` of shape (L, n) or (L, n, k)."""
        L, n = self.n_agents, self.n_states
        if X.ndim == 2:
            if self._low_rank:
                return X @ self._AT - (self.laplacian @ (X @ self._KT)) @ self._dBT
            return X @ self._AT - (self.laplacian @ X) @ self._dBKT
        k = X.shape[2]
        Xt = np.ascontiguousarray(np.moveaxis(X, 2, 1)).reshape(L * k, n)
        drift = (Xt @ self._AT).reshape(L, k, n)
        if self._low_rank:
            Z = (Xt @ self._KT).reshape(L, -1)
            C = (self.laplacian @ Z).reshape(L * k, -1) @ self._dBT
        else:
            C = (self.laplacian @ Xt.reshape(L, k * n)).reshape(L * k, n) @ self._dBKT
        return np.moveaxis(drift - C.reshape(L, k, n), 1, 2)

    def _matvec(self, x):
        x = np.asarray(x, dtype=np.float64).reshape(self.n_agents, self.n_states)
        return self.apply(x).reshape(-1)

    def _matmat(self, X):
        X = np.asarray(X, dtype=np.float64)
        k = X.shape[1]
        out = self.apply(X.reshape(self.n_agents, self.n_states, k))
        return out.reshape(-1, k)

    def _rmatvec(self, y):
        # M^T = I (x) A^T - delta L^T (x) (BK)^T
        if self._lapT is None:
            self._lapT = sp.csr_array(self.laplacian.T)
        Y = np.asarray(y, dtype=np.float64).reshape(self.n_agents, self.n_states)
        out = Y @ self.A - self.delta * (self._lapT @ (Y @ self.B)) @ self.K
        return out.reshape(-1)

    def _adjoint(self):
        return spla.LinearOperator(self.shape, matvec=self._rmatvec,
                                   rmatvec=self._matvec, dtype=self.dtype)

    def tocsr(self):
        """``M`` as a ``scipy.sparse.csr_array``."""
        L = self.n_agents
        A = sp.csr_array(self.A)
        BK = sp.csr_array(self.B @ self.K)
        M = sp.kron(sp.eye_array(L, format="csr"), A, format="csr") \
            - self.delta * sp.kron(self.laplacian, BK, format="csr")
        M = sp.csr_array(M)
        M.eliminate_zeros()
        return M

    def todense(self, *, dense_limit=None):
        """``M`` as a dense array (``DenseTooLargeError`` above ``dense_limit`` states)."""
        _routes.check_dense_size(self.shape[0], what="KroneckerOperator.todense()",
                                 alternative="the operator itself or .tocsr()",
                                 dense_limit=dense_limit)
        return self.tocsr().toarray()

    def onenorm_bound(self):
        """``||A||_1 + delta ||L||_1 ||BK||_1``, a bound on ``||M||_1``."""
        lap = self.laplacian
        col = np.asarray(abs(lap).sum(axis=0)).ravel()
        nl = float(col.max()) if col.size else 0.0
        return float(np.abs(self.A).sum(axis=0).max()
                     + self.delta * nl * np.abs(self.B @ self.K).sum(axis=0).max())

    def onenorm(self):
        """The exact 1-norm of ``M``."""
        M = self.tocsr()
        return float(abs(M).sum(axis=0).max()) if M.nnz else 0.0


def closed_loop_operator(*args, kind="operator"):
    """The closed-loop matrix of eq. (4), ``I_L (x) A - delta L (x) BK``, never dense.

    Parameters
    ----------
    agent, A, B, K, net, delta
        As in :func:`closed_loop`.
    kind : {"operator", "csr"}
        A :class:`KroneckerOperator` (default) or a ``scipy.sparse.csr_array``.

    Returns
    -------
    KroneckerOperator or scipy.sparse.csr_array
        Shape ``(n L, n L)``.

    Raises
    ------
    DimensionError, ParameterError, ParameterTypeError, NotEquitableError
        As :func:`closed_loop`.

    Examples
    --------
    >>> import gcons_control as gc
    >>> A, B = gc.harmonic_oscillator()
    >>> gc.closed_loop_operator(A, B, [[0.4, 1.4]], gc.paper_network(), 2.0).shape
    (20, 20)

    See Also
    --------
    closed_loop
    """
    check_choice(kind, "kind", ("operator", "csr"))
    _, A, B, K, net, delta = _arguments(args, "closed_loop_operator")
    op = KroneckerOperator(A, B, K, sp.csr_array(net.laplacian, dtype=np.float64), delta)
    return op if kind == "operator" else op.tocsr()
