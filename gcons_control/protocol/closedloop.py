r"""Closed-loop systems of the group consensus protocol.

* :func:`closed_loop` -- the whole network, eq. (4), as a `control.StateSpace`:
  ``x' = (I_L (x) A - delta L (x) BK) x + B_cl u``, ``y = C x``, with the
  exogenous inputs and the outputs chosen by ``inputs=`` and ``outputs=``;
  in discrete time (``dt=h``) ``x(k+1) = (I_L (x) A - delta L (x) BK) x(k)
  + B_cl u(k)``.
* :func:`error_system` -- the intra-cluster differences, eq. (9):
  ``e' = (I_{L-N} (x) A - delta L-hat (x) BK) e``.
* :func:`closed_loop_operator` -- the matrix of eq. (4) without a dense
  array: a Kronecker-structured :class:`~scipy.sparse.linalg.LinearOperator`
  (:class:`KroneckerOperator`) or a sparse ``csr_array``, for large
  networks (simulation, iterative eigenvalues).

Signal labels (one builder for the whole package,
``gcons_control.protocol._signals.Signals``): every signal of one agent
shares one base indexed ``[0..n-1]``, so python-control's range syntax
(``"x_3[0:2]"`` or the base ``"x_3"``, e.g. in ``control.interconnect``)
selects one agent:

==========================  ==============================================
``x_<node>[j]``             state ``j`` of an agent (and the ``"states"``
                            or chosen-agent outputs)
``e_<node>[j]``             ``x_l - x_{r(l)}``, eq. (9), ``l`` a
                            non-representative node
``u_<node>[k]``             input ``k`` of an agent, through ``B``
``u_<cluster>[k]``          input ``k`` of a cluster (into every member)
``w_<node>[j]``             input on state equation ``j`` of an agent
``mean_<cluster>[j]``       mean of state ``j`` over a cluster's agents
==========================  ==============================================

``<node>`` is the user's node name (``net.nodes``) when every ``str(name)``
is a valid identifier (``\w+``) and no two coincide, else ``p<position>``
(``p0 .. p<L-1>``, never a name's text) for all; ``<cluster>`` likewise from
``net.cluster_names``.  States are stacked agent by agent,
``x = [x_0^T, ..., x_{L-1}^T]^T`` (row-major ``(L, n)`` array ``X`` with
``x = X.ravel()``); then ``M x`` is ``X A^T - delta L X (BK)^T``.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs", eqs. (4), (9).
"""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import control

from .. import _routes
from .._validation import check_choice, check_delta, check_network, warn_if_stable
from ..exceptions import ParameterError
from ._signals import (
    InputMap,
    OutputMap,
    Signals,
    autonomous_ss,
    closed_loop_ss,
    state_matrix,
    state_space,
)
from .agent import agent_arguments

__all__ = [
    "closed_loop",
    "error_system",
    "closed_loop_operator",
    "KroneckerOperator",
]


def _check_states(nstates, what, dense_limit):
    _routes.check_dense_size(
        nstates, what=f"{what} (state matrix)",
        alternative="modal_stability() for stability (n x n matrices, mode by "
                    "mode), closed_loop_operator() or simulate() (never dense)",
        dense_limit=dense_limit)


def closed_loop(*args, inputs="states", outputs="states", name=None, dense_limit=None,
                dt=None):
    r"""Closed-loop network of eq. (4) as a `control.StateSpace`.

    ``x' = (I_L (x) A - delta L (x) BK) x + B_cl u`` and ``y = C x`` (``D =
    0``), with ``x = [x_0^T, ..., x_{L-1}^T]^T`` stacked agent by agent; in
    discrete time (``dt`` a period or True) ``x(k+1) = (I_L (x) A - delta L
    (x) BK) x(k) + B_cl u(k)``, agents ``x_l(k+1) = A x_l(k) + B u_l(k)``
    with the same coupling law (2).

    Signal labels (table in the module docstring) give one base per agent,
    so python-control's range syntax selects one agent
    (``sys.find_states("x_3")``, ``outlist=["plant.x_3[0:2]"]`` in
    `control.interconnect`).

    Parameters
    ----------
    agent : control.StateSpace, control.TransferFunction or AgentPort
        The agent, or in its place ``A, B, K``; see :mod:`~gcons_control.protocol.agent`.
    A : array_like, shape (n, n), or control.StateSpace
        Agent dynamics matrix of eq. (1), or a python-control agent model
        (e.g. from `control.c2d`; then ``B`` must be None and its ``dt`` is
        used).
    B : array_like, shape (n, n_u), or None
        Agent input matrix; a 1-D array is read as a column.
    K : array_like, shape (n_u, n)
        Controller gain (e.g. from `consensus_gain`); a 1-D array is a row.
    net : ClusteredNetwork
        Equitable clustered network; ``net.laplacian`` is used.
    delta : float
        Overall coupling strength of eq. (2), finite and > 0.
    inputs : {"states", "agents", "clusters"}, sequence of agents, or None
        The exogenous inputs ``u`` (``B_cl``):

        * ``"states"`` (default): an input on every state equation,
          ``x_l' = A x_l + B u_l + w_l``, ``B_cl = I_{nL}``, labels
          ``w_<node>[j]``: a square system without transmission zeros,
          so `control.pole_zero_plot` works without slycot and shows the
          poles ``sigma(A - delta lambda BK)``, ``lambda in sigma(L)``;
          `control.step_response` gives the response to a constant
          disturbance on each state.
        * ``"agents"``: ``u_<node>[k]`` (``n_u`` per agent) through ``B``
          next to the protocol, ``x_l' = A x_l + B (u_l + u_ext,l)``,
          ``B_cl = I_L (x) B``.
        * ``"clusters"``: ``u_<cluster>[k]``, one signal per cluster into
          every member through ``B`` (a leader input), ``B_cl = H (x) B``
          (``H`` the ``L x N`` cluster indicator).  It keeps the group
          consensus manifold invariant (Assumption 1).
        * a sequence of agents by node name (``net.nodes``; an integer is a
          name, never a position): ``u_<node>[k]`` into those agents only.
        * None: no inputs (the autonomous system of the paper).
    outputs : {"states", "cluster_means", "cluster_errors"} or sequence of agents
        ``y = C x``: ``"states"`` (default, ``C = I``, labels
        ``x_<node>[j]``); ``"cluster_means"``, ``mean_<cluster>[j]`` the
        mean of state ``j`` over cluster ``i`` (clusters in ``net`` order);
        ``"cluster_errors"``, the intra-cluster disagreement ``e_l = x_l -
        x_{r(l)}`` of eq. (9) for every non-representative node ``l`` (in
        the order of ``net.nonrepresentatives``, ``r(l)`` the first node of
        its cluster), labels ``e_<node>[j]``: all of them tend to 0 exactly
        when group consensus holds; a sequence of agents: their states.
    name : str, optional
        System name (python-control's default ``sys[i]`` if None).
    dense_limit : int, optional
        Largest number of states ``n L`` accepted (default
        ``gcons_control._tolerances.DENSE_LIMIT = 3000``).
    dt : None, 0, True or float, optional
        Sampling time, python-control's meaning: 0 continuous time, True
        or ``h > 0`` discrete time.  Default: the agent model's ``dt``
        when ``A`` is a `control.StateSpace`, else 0.

    Returns
    -------
    control.StateSpace
        ``n L`` states, the chosen inputs and outputs, ``D = 0``, ``dt``.

    Raises
    ------
    DimensionError
        If ``A``, ``B`` or ``K`` have incompatible shapes.
    ParameterError
        If ``delta`` is not finite and > 0, ``inputs`` or ``outputs`` is
        invalid (unknown kind, unknown or repeated agent), ``dt`` invalid
        or different from the agent model's.
    ParameterTypeError
        If ``net`` is not a ClusteredNetwork.
    NotEquitableError
        If the clustering violates Assumption 1 (checked first).
    DenseTooLargeError
        If ``n L`` exceeds ``dense_limit``; use
        :func:`gcons_control.protocol.modal.modal_stability`,
        :func:`closed_loop_operator` or
        :func:`gcons_control.protocol.simulation.simulate`.

    Warns
    -----
    HurwitzWarning
        If ``A`` is Hurwitz (Schur in discrete time): the trivial case
        excluded by the paper.

    See Also
    --------
    error_system, closed_loop_operator, gcons_control.protocol.modal.modal_stability,
    gcons_control.protocol.simulation.simulate, control.interconnect

    Notes
    -----
    In the paper: eqs. (3)-(4), (9).

    Examples
    --------
    >>> import numpy as np
    >>> import control as ct
    >>> import gcons_control as gc
    >>> net = gc.paper_network()
    >>> A, B = gc.harmonic_oscillator()
    >>> K, _, _ = gc.consensus_gain(A, B)
    >>> sys = gc.closed_loop(A, B, K, net, 2.5)
    >>> sys.nstates, sys.ninputs, sys.noutputs
    (20, 20, 20)
    >>> sys.state_labels[:3]              # the paper's agents 1..10
    ['x_1[0]', 'x_1[1]', 'x_2[0]']
    >>> sys.find_states("x_3")            # agent 3, by python-control's range syntax
    [4, 5]

    A leader input into every cluster and the cluster means as outputs: the
    Bode plot of cluster C5's mean position against C1's leader input is
    ``ct.bode_plot(leader["mean_C5[0]", "u_C1[0]"])``.

    >>> leader = gc.closed_loop(A, B, K, net, 2.5, inputs="clusters",
    ...                         outputs="cluster_means")
    >>> leader.input_labels[:2], leader.output_labels[:2]
    (['u_C1[0]', 'u_C2[0]'], ['mean_C1[0]', 'mean_C1[1]'])

    A sampled agent (python-control's `control.c2d`) carries its ``dt``:

    >>> agent = ct.c2d(ct.ss(A, B, [[1.0, 0.0]], 0), 0.1)
    >>> Kd, _, _ = gc.consensus_gain(agent)  # discrete Riccati: K = (R + B^T P B)^-1 B^T P A
    >>> gc.closed_loop(agent, None, Kd, net, 0.5, inputs=None).dt
    0.1
    """
    port, (net, delta) = agent_arguments(args, ("net", "delta"), "closed_loop", dt=dt)
    A, B, K, dt = port.A, port.B_w, port.C_z, port.dt
    delta = check_delta(delta)
    check_network(net)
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
    """Add the agent's exogenous inputs ``d_<node>[k]`` and outputs
    ``y_<node>[j]`` to the closed loop ``sys`` (port ``D_zw = 0``).

    With ``w = -delta (L (x) I) z + u`` (``u`` the chosen inputs at the
    port, zero for ``inputs="states"``) and ``z = (I (x) C_z) x + (I (x)
    D_zd) d``: ``B_d,cl = I (x) B_d - delta L (x) B_w D_zd``, ``C_y,cl = I
    (x) C_y - delta L (x) D_yw C_z``, ``D_yd,cl = I (x) D_yd - delta L (x)
    D_yw D_zd``, and ``D_yu = E (x) D_yw`` for the port inputs ``u``.
    """
    L = net.n_agents
    lap = np.asarray(net.laplacian.toarray() if sp.issparse(net.laplacian)
                     else net.laplacian, dtype=float)
    eye = np.eye(L)
    Bd = np.kron(eye, port.B_d) - delta * np.kron(lap, port.B_w @ port.D_zd)
    Cy = np.kron(eye, port.C_y) - delta * np.kron(lap, port.D_yw @ port.C_z)
    Dyd = np.kron(eye, port.D_yd) - delta * np.kron(lap, port.D_yw @ port.D_zd)
    m = len(ins.labels)
    if ins.kind in (None, "states"):
        Dyu = np.zeros((Cy.shape[0], m))
    else:
        Dyu = np.kron(ins.selector().toarray(), port.D_yw)
    sig = Signals(net)
    d_labels = [f"d_{sig.node_keys[l]}[{k}]" for l in range(L)
                for k in range(port.B_d.shape[1])]
    y_labels = [f"y_{sig.node_keys[l]}[{j}]" for l in range(L)
                for j in range(port.C_y.shape[0])]
    B = np.hstack([np.asarray(sys.B).reshape(sys.nstates, -1), Bd])
    C = np.vstack([np.asarray(sys.C), Cy])
    D = np.block([[np.zeros((sys.noutputs, m)), np.zeros((sys.noutputs, Bd.shape[1]))],
                  [Dyu, Dyd]])
    kw = {} if name is None else {"name": name}
    return control.StateSpace(sys.A, B, C, D, sys.dt, states=sys.state_labels,
                              inputs=list(sys.input_labels[:m]) + d_labels,
                              outputs=list(sys.output_labels) + y_labels, **kw)


def error_system(*args, inputs="states", name=None, dense_limit=None, dt=None):
    r"""Intra-cluster error system of eq. (9) as a `control.StateSpace`.

    ``e_l = x_l - x_{r(l)}`` for every non-representative node ``l``
    (``r(l) = net.cluster_positions[i][0]`` the representative of its cluster),
    stacked in the order of ``net.nonrepresentatives``; the state matrix is
    :math:`I_{L-N} \otimes A - \delta \hat L \otimes BK`.  Group consensus
    holds for every initial state iff this matrix is Hurwitz (Theorem 1;
    Schur in discrete time, by the same argument with the unit circle in
    place of the imaginary axis).

    Parameters
    ----------
    agent : control.StateSpace, control.TransferFunction or AgentPort
        The agent, or in its place ``A, B, K``; see :mod:`~gcons_control.protocol.agent`.
    A, B, K : array_like (A also a control.StateSpace agent model)
        Agent model and gain, as in :func:`closed_loop`.
    net : ClusteredNetwork
        Equitable clustered network; ``net.reduced_laplacian`` (L-hat,
        eqs. (10)-(13)) is used.
    delta : float
        Overall coupling strength, finite and > 0.
    inputs : {"states", None}
        ``"states"`` (default): an input ``w_<node>[j]`` on every error
        state equation (``B_e = I``), which makes the system square so that
        `control.pole_zero_plot` works (see :func:`closed_loop`); None: no
        inputs.
    name : str, optional
        System name.
    dense_limit : int, optional
        Largest number of states ``n (L - N)`` accepted (default
        ``gcons_control._tolerances.DENSE_LIMIT``).
    dt : None, 0, True or float, optional
        Sampling time, as in :func:`closed_loop`.

    Returns
    -------
    control.StateSpace
        Outputs = states, labelled ``e_<node>[j]``: component ``j`` of
        ``x_l - x_{r(l)}`` (``<node>`` as in :func:`closed_loop`); ``dt``.

    Raises
    ------
    DimensionError, ParameterError, ParameterTypeError, NotEquitableError, DenseTooLargeError
        As in :func:`closed_loop`; ParameterError also when every cluster
        is a singleton (``L = N``: there is no intra-cluster error).

    Warns
    -----
    HurwitzWarning
        If ``A`` is Hurwitz (Schur in discrete time).

    See Also
    --------
    closed_loop, gcons_control.protocol.modal.modal_stability

    Notes
    -----
    In the paper: eqs. (8)-(13) and Theorem 1.

    Examples
    --------
    >>> import numpy as np
    >>> import gcons_control as gc
    >>> A, B = gc.harmonic_oscillator()
    >>> err = gc.error_system(A, B, gc.consensus_gain(A, B)[0], gc.paper_network(), 0.5)
    >>> err.nstates, err.state_labels[:3]
    (10, ['e_2[0]', 'e_2[1]', 'e_4[0]'])
    >>> bool(np.all(err.poles().real < 0))       # Theorem 1: delta = 0.5 > 0.4587
    True
    """
    port, (net, delta) = agent_arguments(args, ("net", "delta"), "error_system", dt=dt)
    A, B, K, dt = port.A, port.B_w, port.C_z, port.dt
    delta = check_delta(delta)
    check_network(net)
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


# ---------------------------------------------------------------------------
# The operator (large networks)
# ---------------------------------------------------------------------------

class KroneckerOperator(spla.LinearOperator):
    r"""``M = I_L (x) A - delta L (x) BK`` applied through its Kronecker structure.

    ``M x`` is computed as ``X A^T - delta L (X K^T) B^T`` on the
    ``(L, n)`` layout ``X`` of ``x`` (one sparse product of L with an
    ``(L, n_u)`` block; ``(L X) (delta BK)^T`` when ``n_u >= n``): memory
    O(nnz(L) + n L), never an ``n L x n L`` array.

    Built by :func:`closed_loop_operator`; use :meth:`apply` on ``(L, n)``
    or ``(L, n, k)`` arrays, or the LinearOperator interface (``@``,
    ``matvec``, ``matmat``, ``rmatvec``) on stacked vectors.

    Attributes
    ----------
    A, B, K : ndarray
        Agent model and gain (copies).
    delta : float
        Coupling strength.
    laplacian : scipy.sparse.csr_array
        ``(L, L)`` Laplacian (in the node order of ``net`` unless built
        otherwise).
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
        """``M`` on the agent layout: ``X A^T - delta L X (BK)^T``.

        Parameters
        ----------
        X : ndarray, shape (L, n) or (L, n, k)
            Row ``l`` is agent ``l``'s state (``k`` vectors at once for 3-D).

        Returns
        -------
        ndarray, same shape as ``X``
        """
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
        """``M`` as a sparse matrix.

        Returns
        -------
        scipy.sparse.csr_array, shape (n L, n L)
            Built with ``scipy.sparse.kron``; nnz about ``L nnz(A) +
            nnz(L) nnz(BK)``.
        """
        L = self.n_agents
        A = sp.csr_array(self.A)
        BK = sp.csr_array(self.B @ self.K)
        M = sp.kron(sp.eye_array(L, format="csr"), A, format="csr") \
            - self.delta * sp.kron(self.laplacian, BK, format="csr")
        M = sp.csr_array(M)
        M.eliminate_zeros()
        return M

    def todense(self, *, dense_limit=None):
        """``M`` as a dense array.

        Parameters
        ----------
        dense_limit : int, optional
            Largest side accepted (default ``gcons_control._tolerances.DENSE_LIMIT``).

        Returns
        -------
        ndarray, shape (n L, n L)

        Raises
        ------
        DenseTooLargeError
            Above ``dense_limit`` states.
        """
        _routes.check_dense_size(self.shape[0], what="KroneckerOperator.todense()",
                                 alternative="the operator itself or .tocsr()",
                                 dense_limit=dense_limit)
        return self.tocsr().toarray()

    def onenorm_bound(self):
        """An upper bound of ``||M||_1`` without building a matrix.

        Returns
        -------
        float
            ``||A||_1 + delta ||L||_1 ||BK||_1``.
        """
        lap = self.laplacian
        col = np.asarray(abs(lap).sum(axis=0)).ravel()
        nl = float(col.max()) if col.size else 0.0
        return float(np.abs(self.A).sum(axis=0).max()
                     + self.delta * nl * np.abs(self.B @ self.K).sum(axis=0).max())

    def onenorm(self):
        """The exact 1-norm of ``M``.

        Returns
        -------
        float
            ``||M||_1`` from the sparse form (O(nnz)).
        """
        M = self.tocsr()
        return float(abs(M).sum(axis=0).max()) if M.nnz else 0.0


def closed_loop_operator(*args, kind="operator"):
    r"""The closed-loop matrix of eq. (4), ``I_L (x) A - delta L (x) BK``, never dense.

    Parameters
    ----------
    agent : control.StateSpace, control.TransferFunction or AgentPort
        The agent, or in its place ``A, B, K``; see :mod:`~gcons_control.protocol.agent`.
    A, B, K : array_like
        Agent model (eq. (1)) and gain, shapes (n, n), (n, n_u), (n_u, n);
        ``A`` may be a python-control agent model (then ``B`` is None).  In
        discrete time the same matrix is the one-step map ``x(k+1) = M x(k)``.
    net : ClusteredNetwork
        Equitable clustered network (dense or sparse).
    delta : float
        Coupling strength, finite and > 0.
    kind : {"operator", "csr"}
        ``"operator"``: a :class:`KroneckerOperator` (LinearOperator whose
        matvec uses the ``(L, n)`` layout, memory O(nnz(L) + n L));
        ``"csr"``: a ``scipy.sparse.csr_array`` built with
        ``scipy.sparse.kron``.

    Returns
    -------
    KroneckerOperator or scipy.sparse.csr_array
        Shape ``(n L, n L)``, states stacked agent by agent.

    Raises
    ------
    DimensionError, ValueError, TypeError, NotEquitableError
        As :func:`gcons_control.protocol.closedloop.closed_loop`.

    See Also
    --------
    closed_loop : the dense `control.StateSpace`.

    Notes
    -----
    In the paper: eq. (4).

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> from gcons_control.protocol.closedloop import closed_loop_operator
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    >>> net = ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")
    >>> A, B, K = [[0., 1.], [-1., 0.]], [[0.], [1.]], [[0.4, 1.4]]
    >>> M = closed_loop_operator(A, B, K, net, 2.0)
    >>> M.shape
    (8, 8)
    >>> x = np.arange(8.0)
    >>> bool(np.allclose(M @ x, closed_loop_operator(A, B, K, net, 2.0, kind="csr") @ x))
    True
    """
    check_choice(kind, "kind", ("operator", "csr"))
    port, (net, delta) = agent_arguments(args, ("net", "delta"), "closed_loop_operator")
    A, B, K = port.A, port.B_w, port.C_z
    delta = check_delta(delta)
    check_network(net)
    op = KroneckerOperator(A, B, K, sp.csr_array(net.laplacian, dtype=np.float64), delta)
    return op if kind == "operator" else op.tocsr()
