"""Simulation of the closed loop (4) and the final-state prediction (24).

* :func:`simulate` -- ``x(t) = e^{M (t - t_0)} x(0) + int e^{M (t - s)} B_cl
  u(s) ds``, ``M = I_L (x) A - delta L (x) BK``, by python-control's dense
  `control.initial_response` / `control.forced_response` or, without any
  dense matrix, by a restarted Krylov integrator; in discrete time (``dt=h``) ``x(k+1) = M x(k) + B_cl u(k)`` by the
  sparse recursion.  ``method="auto"`` takes the fastest exact one for the
  size (:func:`gcons_control._routes.simulation_route`, ``forced_route``,
  ``discrete_route``).  Outputs can be reduced on the fly to per-cluster
  means and spreads or to chosen agents, so a 1e5-agent run never holds
  ``n L x T`` numbers.  The result is a :class:`ConsensusResponse`, a
  `control.TimeResponseData` that knows its network.
* :func:`predicted_trajectory` -- ``(Pi (x) e^{At}) x(0)`` (``Pi (x) A^k``
  in discrete time), the trajectory the states approach when ``delta >=
  1/(2 lambda_underline)`` (Theorem 3).
* :func:`random_initial_state` -- seeded random ``x(0)``, stacked ``(n L,)``.

States are stacked agent by agent, ``x = [x_0^T, ..., x_{L-1}^T]^T``, and
labelled ``x_<node>[j]`` as in
:func:`gcons_control.protocol.closedloop.closed_loop`.

The routes and their measured crossovers: ``docs/architecture.md``,
*Simulation routes*.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs", eqs. (4), (24), Theorem 3 and Section IV-B.  Y. Saad,
"Analysis of some Krylov subspace approximations to the matrix exponential
operator", SIAM J. Numer. Anal. 29 (1992).  R. B. Sidje, "Expokit: a software
package for computing matrix exponentials", ACM TOMS 24 (1998).
"""

import math
import numbers
import warnings

import numpy as np
import scipy.linalg
import scipy.sparse as sp

import control

from .. import _routes, _tolerances
from .._memo import NetworkMemo
from .._progress import honours_progress, progress_bar
from .._validation import (
    as_float_array,
    check_agent,
    check_choice,
    check_delta,
    check_network,
    check_progress,
    check_timepts,
    check_tol,
    check_x0,
    is_discrete,
    warn_if_stable,
)
from ..exceptions import (DenseTooLargeError, DimensionError, DivergenceWarning, ParameterError,
                          ParameterTypeError)
from .agent import AgentPort, agent_arguments
from ._integrators import (
    CHUNK_NUMBERS,
    Forcing,
    krylov_run,
    recursion_run,
)
from .closedloop import KroneckerOperator
from ._signals import NONLINEAR_OUTPUTS, OUTPUT_KINDS, InputMap, Signals, agent_positions, closed_loop_ss
from ._spectra import dense

__all__ = [
    "simulate",
    "predicted_trajectory",
    "random_initial_state",
    "ConsensusResponse",
    "OUTPUT_LIMIT_BYTES",
    "OUTPUT_MODES",
]

#: Largest output array :func:`simulate` allocates (bytes, 2 GiB); above
#: it a ``DenseTooLargeError`` suggests a reduced ``outputs``.
OUTPUT_LIMIT_BYTES = 2 * 2**30

#: The named output modes of :func:`simulate` (besides chosen agents): the
#: vocabulary of ``closed_loop(outputs=...)`` plus the statistics that are
#: not linear in the states.
OUTPUT_MODES = OUTPUT_KINDS + NONLINEAR_OUTPUTS

_CONTINUOUS = ("auto", "initial_response", "krylov")
_DISCRETE = ("auto", "initial_response", "recursion")
_DEFAULT_KRYLOV_DIM = 30
_memo = NetworkMemo()         # per network: is L defective (the auto route)
_EXPM_CHUNK = 256


# ---------------------------------------------------------------------------
# The response
# ---------------------------------------------------------------------------

class ConsensusResponse(control.TimeResponseData):
    """A `control.TimeResponseData` of the closed loop (4) that knows its network.

    Returned by :func:`simulate` and :func:`predicted_trajectory`; every
    attribute and method of python-control's class works as usual
    (``.time``, ``.outputs`` and ``.states`` with label indexing such as
    ``resp.outputs["mean_C1[0]"]``, ``t, y = resp``, ``resp[0]``, calling
    ``resp(squeeze=...)`` (a copy that keeps the attributes below),
    ``to_pandas()`` when pandas is installed, and
    `control.time_response_plot`, which draws python-control's generic
    plot, one panel per output).

    Attributes
    ----------
    net : ClusteredNetwork
        The network simulated.
    outputs_kind : {"states", "cluster_means", "cluster_spread", "cluster_stats", "agents"}
        What the output rows are (``n = n_agent_states``): ``"states"``
        agent by agent (row ``l*n + j`` is state ``j`` of agent ``l``;
        ``.states`` is the same array); ``"cluster_means"`` and
        ``"cluster_spread"`` cluster by cluster (row ``i*n + j``);
        ``"cluster_stats"`` the ``N n`` mean rows, then the ``N n`` spread
        rows; ``"agents"`` row ``k*n + j`` for agent ``agents[k]``.
        Reduced outputs have an empty ``(0, T)`` state array.
    agents : int ndarray or None
        Node positions of the agents of ``outputs_kind="agents"``.
    n_agent_states : int
        ``n``, the state dimension of one agent.
    dt : 0, True or float
        0 in continuous time, else the sampling period (python-control's
        meaning; ``True``: unspecified period, one step per time unit).

    Methods
    -------
    plot(**kwargs)
        :func:`gcons_control.plotting.plot_trajectories` of this response
        (its network and outputs kind are read from the response).
    """

    def __init__(self, time, outputs, *, net, outputs_kind, n_agent_states,
                 output_labels, states=None, state_labels=None, inputs=None,
                 input_labels=None, agents=None, dt=0, title=None, sysname=None,
                 params=None):
        T = np.size(time)
        empty = np.zeros((0, T))
        # the (possibly large) arrays are set below without the copies
        # TimeResponseData.__init__ makes
        super().__init__(time, empty, empty, inputs, issiso=False,
                         input_labels=input_labels, title=title, sysname=sysname,
                         params=params)
        self.y = outputs
        self.noutputs = outputs.shape[0]
        self.output_labels = list(output_labels)
        if states is not None:
            self.x = states
            self.nstates = states.shape[0]
            self.state_labels = list(state_labels)
        else:
            self.state_labels = []
        self.net = net
        self.outputs_kind = outputs_kind
        self.agents = agents
        self.n_agent_states = int(n_agent_states)
        self.dt = dt

    @property
    def growth(self):
        """``||y(T)|| / ||y(t0)||`` of the agents' states (the cluster means
        for cluster outputs, the spreads for ``"cluster_spread"``): a run
        that diverges shows it here (``inf`` from zero, None when both are
        zero or there is one time point)."""
        y = np.asarray(self.y)
        if y.ndim != 2 or y.shape[1] < 2:
            return None
        if self.outputs_kind == "cluster_stats":
            y = y[:y.shape[0] // 2]
        a, b = float(np.linalg.norm(y[:, 0])), float(np.linalg.norm(y[:, -1]))
        if a == 0:
            return None if b == 0 else math.inf
        return b / a

    def __str__(self):
        t = np.asarray(self.time)
        grew = self.growth
        return (f"ConsensusResponse: {self.net.n_agents} agents in {self.net.n_clusters} "
                f"clusters, outputs {self.outputs_kind!r}, t = {t[0]:.4g} .. {t[-1]:.4g} "
                f"({t.size} points{', dt = ' + str(self.dt) if self.dt else ''})"
                + ("" if grew is None else f"; state norm x {grew:.3g} since the start"))

    def __repr__(self):
        t = np.asarray(self.time)
        return (f"ConsensusResponse(outputs_kind={self.outputs_kind!r}, "
                f"n_agents={self.net.n_agents}, points={t.size})")

    def _repr_pretty_(self, p, cycle):
        p.text(repr(self) if cycle else str(self))

    def _repr_html_(self):
        import html

        return f"<pre>{html.escape(str(self))}</pre>"

    def to_dict(self):
        """A JSON-ready summary (not the arrays): sizes, outputs kind, time
        span, method and ``growth``."""
        from .._results import to_json

        t = np.asarray(self.time)
        params = self.params if isinstance(self.params, dict) else {}
        return to_json({"n_agents": self.net.n_agents, "n_clusters": self.net.n_clusters,
                        "outputs_kind": self.outputs_kind,
                        "n_agent_states": self.n_agent_states, "dt": self.dt,
                        "t0": float(t[0]), "t_end": float(t[-1]), "n_points": int(t.size),
                        "method": params.get("method"), "growth": self.growth})

    def plot(self, **kwargs):
        """Plot the response: :func:`gcons_control.plotting.plot_trajectories`
        ``(self, **kwargs)`` (every outputs kind; e.g. cluster means with
        spread bands for ``"cluster_stats"``), ``net`` defaulting to
        :attr:`net`."""
        from ..plotting import plot_trajectories

        kwargs.setdefault("net", self.net)
        return plot_trajectories(self, **kwargs)


# ---------------------------------------------------------------------------
# Output reductions
# ---------------------------------------------------------------------------

class _Outputs:
    """Reduce blocks of states (cluster-ordered rows) into the requested outputs."""

    def __init__(self, net, n, T, outputs, spread):
        L = net.n_agents
        self.net = net
        self.order = np.asarray(net.cluster_order, dtype=np.intp)   # row r = node order[r]
        self.inv = np.empty(L, dtype=np.intp)
        self.inv[self.order] = np.arange(L)
        self.offsets = np.r_[0, np.cumsum(net.cluster_sizes)].astype(np.intp)
        self.sizes = np.asarray(net.cluster_sizes, dtype=float)
        self.n, self.L, self.T, self.N = n, L, T, net.n_clusters
        self.spread_kind = check_choice(spread, "spread", ("max", "rms"))
        if isinstance(outputs, str):
            if outputs not in OUTPUT_MODES:
                raise ParameterError(
                    f"outputs must be one of {OUTPUT_MODES} or a sequence of agents "
                    f"(node names, net.nodes), got {outputs!r}")
            self.mode, self.agents = outputs, None
        else:
            self.mode, self.agents = "agents", agent_positions(net, outputs, "outputs")
        self.nonrep = np.asarray(net.nonrepresentatives, dtype=np.intp)
        self.rep = np.asarray(net.representatives, dtype=np.intp)[
            np.asarray(net.labels)[self.nonrep]]
        if self.mode == "cluster_errors" and self.nonrep.size == 0:
            raise ParameterError(
                "outputs='cluster_errors': every cluster of net is a singleton (L = N), "
                "so there is no intra-cluster error (eq. (9))")
        rows = {"states": L, "agents": 0 if self.agents is None else self.agents.size,
                "cluster_errors": self.nonrep.size,
                "cluster_means": self.N, "cluster_spread": self.N,
                "cluster_stats": 2 * self.N}[self.mode]
        nbytes = rows * n * T * 8
        if nbytes > OUTPUT_LIMIT_BYTES:
            raise DenseTooLargeError(
                f"outputs={self.mode!r} would hold {rows * n} x {T} numbers "
                f"({nbytes / 2**30:.2f} GiB, above OUTPUT_LIMIT_BYTES = "
                f"{OUTPUT_LIMIT_BYTES / 2**30:.0f} GiB); use outputs='cluster_stats' "
                "(per-cluster mean and spread), a sequence of agents, or fewer "
                "time points")
        self.rows = rows
        self.data = None

    def allocate(self):
        """The output array (after every check)."""
        self.data = np.empty((self.rows, self.n, self.T))

    def add(self, S, c0):
        """S: (L, n, k) states in cluster order for time columns c0 .. c0+k-1."""
        cols = slice(int(c0), int(c0) + S.shape[2])
        mode = self.mode
        if mode == "states":
            self.data[self.order, :, cols] = S
            return
        if mode == "agents":
            self.data[:, :, cols] = S[self.inv[self.agents]]
            return
        if mode == "cluster_errors":
            self.data[:, :, cols] = S[self.inv[self.nonrep]] - S[self.inv[self.rep]]
            return
        reduce = self._reducer(S)
        mean = reduce(np.add, S) / self.sizes[:, None, None]
        if mode in ("cluster_means", "cluster_stats"):
            self.data[:self.N, :, cols] = mean
        if mode in ("cluster_spread", "cluster_stats"):
            if self.spread_kind == "max":
                # max_l |x_l - m| = max(max_l x_l - m, m - min_l x_l): no temporaries
                spr = np.maximum(reduce(np.maximum, S) - mean, mean - reduce(np.minimum, S))
            else:
                D = S - np.repeat(mean, np.diff(self.offsets), axis=0)
                np.square(D, out=D)
                spr = np.sqrt(reduce(np.add, D) / self.sizes[:, None, None])
            self.data[self.rows - self.N:, :, cols] = spr

    def _reducer(self, S):
        """``ufunc`` over each cluster's rows of ``S``: one ``reduce`` of an
        ``(N, size, n, k)`` view when every cluster has the same size
        (several times faster), else ``reduceat``."""
        if self.sizes.size and np.all(self.sizes == self.sizes[0]):
            V = S.reshape(self.N, -1, *S.shape[1:])
            return lambda ufunc, X: ufunc.reduce(X.reshape(V.shape), axis=1)
        starts = self.offsets[:-1]
        return lambda ufunc, X: ufunc.reduceat(X, starts, axis=0)

    @property
    def linear(self):
        """True when the outputs are a linear map of the states (means,
        chosen agents): the Krylov basis is then projected once per window
        instead of materializing every state."""
        return self.mode in ("cluster_means", "cluster_errors", "agents")

    def project(self, V):
        """Apply the linear output map to each basis row: (m, L*n) ->
        (m, rows, n)."""
        m = V.shape[0]
        V3 = V.reshape(m, self.L, self.n)
        if self.mode == "agents":
            return V3[:, self.inv[self.agents], :]
        if self.mode == "cluster_errors":
            return V3[:, self.inv[self.nonrep], :] - V3[:, self.inv[self.rep], :]
        return (np.add.reduceat(V3, self.offsets[:-1], axis=1)
                / self.sizes[None, :, None])

    def add_projected(self, P, Y, c0):
        """P: (m, rows, n) projected basis, Y: (m, k) coefficients."""
        k = Y.shape[1]
        self.data[:, :, int(c0):int(c0) + k] = np.einsum("mrj,mk->rjk", P, Y)

    def labels(self):
        sig, n = Signals(self.net), self.n
        if self.mode == "states":
            return sig.agents("x", range(self.L), n)
        if self.mode == "agents":
            return sig.agents("x", self.agents.tolist(), n)
        if self.mode == "cluster_errors":
            return sig.agents("e", self.nonrep.tolist(), n)
        mean = sig.clusters("mean", range(self.N), n)
        spr = sig.clusters("spread", range(self.N), n)
        return {"cluster_means": mean, "cluster_spread": spr,
                "cluster_stats": mean + spr}[self.mode]

    def response(self, t, sysname, title, params, *, dt, U=None, input_labels=None):
        Y = self.data.reshape(self.rows * self.n, self.T)
        labels = self.labels()
        full = self.mode == "states"
        return ConsensusResponse(
            t, Y, states=Y if full else np.zeros((0, self.T)),
            state_labels=labels if full else [], output_labels=labels,
            inputs=U, input_labels=input_labels, net=self.net, outputs_kind=self.mode,
            agents=self.agents, n_agent_states=self.n, dt=dt, title=title,
            sysname=sysname, params=params)


# ---------------------------------------------------------------------------
# simulate
# ---------------------------------------------------------------------------

def _warn_if_diverging(A, B, K, net, delta, dt):
    """DivergenceWarning when the error modes ``A - delta lambda BK``
    (``lambda`` in sigma(L-hat), eq. (12)) are unstable: known cheaply on
    the dense routes (the spectrum of L-hat is memoized per network)."""
    from .modal import unstable_error_modes

    unstable, abscissa = unstable_error_modes(A, B, K, net, delta, is_discrete(dt))
    if unstable:
        kind = "spectral radius" if is_discrete(dt) else "abscissa"
        warnings.warn(
            f"the error modes A - delta*lambda*BK (lambda in sigma(L-hat)) are unstable "
            f"at delta={delta:g} ({kind} {abscissa:.4g}): the states leave the group "
            "consensus manifold and grow without bound; admissible_coupling(...) gives "
            "the coupling strengths that work", DivergenceWarning, stacklevel=3)


def _check_krylov_dim(krylov_dim):
    if krylov_dim is None:
        return _DEFAULT_KRYLOV_DIM
    if isinstance(krylov_dim, bool) or not isinstance(krylov_dim, (int, np.integer)) \
            or krylov_dim < 2:
        raise ParameterError(f"krylov_dim must be an int >= 2, got {krylov_dim!r}")
    return int(krylov_dim)


def _check_input_signal(U, ins, T):
    """``U`` as a float (m, T) array (a scalar: constant; (T,) for m = 1)."""
    if U is None:
        return None
    if ins.kind is None:
        raise ParameterError("inputs is given but input_kind=None (no input channels); "
                             "choose input_kind='states', 'agents', 'clusters' or agents")
    arr = as_float_array(U, "inputs")
    m = ins.m
    if arr.ndim == 0:
        return np.full((m, T), float(arr))
    if arr.shape == (m, T):
        return arr
    if m == 1 and arr.shape == (T,):
        return arr.reshape(1, T)
    raise DimensionError(
        f"Incompatible dimensions of inputs; expected ({m}, {T}) (one row per input "
        f"of input_kind={ins.kind if ins.kind != 'chosen' else 'agents list'!r}: "
        f"{ins.labels[0]}, ...; one column per time point) but found {arr.shape}")


def _one_of(positional, keyword, name, alias=None):
    """The argument given once, positionally or by keyword (or its alias)."""
    if positional is not None and keyword is not None:
        raise ParameterTypeError(
            f"{name} is given twice ({'as ' + alias + ' and ' if alias else ''}"
            f"{'positionally and by keyword' if not alias else name})")
    value = keyword if positional is None else positional
    if value is None and alias is None:
        raise ParameterTypeError(f"{name} is required")
    return value


def _check_initial_state(x0, timepts, L, n):
    """``check_x0`` with a hint when the time points and the initial state
    look exchanged (the order is python-control's: timepts first)."""
    try:
        return check_x0(x0, L, n, name="initial_state")
    except DimensionError:
        if np.shape(timepts) in ((L, n), (L * n,)):
            raise DimensionError(
                f"initial_state has shape {np.shape(x0)} and timepts {np.shape(timepts)}: "
                "they look exchanged; simulate takes timepts before initial_state, as "
                "control.initial_response(sys, timepts, initial_state) does") from None
        raise


def _discrete_steps(t, dt):
    """Step numbers of the time points (each a multiple of the period)."""
    h = 1.0 if dt is True else float(dt)
    steps, bad = _routes.sample_steps(t, h)
    if steps is None:
        raise ParameterError(
            f"timepts[{bad}] = {float(t[bad])!r} is not a multiple of the sampling period "
            f"dt = {h!r}; in discrete time every time point must be k * dt for an "
            "integer k")
    return steps, h


@honours_progress
def simulate(*args, timepts=None, initial_state=None, X0=None, inputs=None,
             input_kind="states", method="auto", outputs="states", spread="max", rtol=None,
             krylov_dim=None, name=None, dense_limit=None, dt=None, progress=True):
    r"""Simulate the closed-loop network (4) from ``initial_state``, with an optional input.

    ``simulate(agent, net, delta, timepts, initial_state)`` or
    ``simulate(A, B, K, net, delta, timepts, initial_state)``: time points
    before the initial state and python-control's names, as in
    ``control.initial_response(sys, timepts, initial_state)`` and
    ``control.forced_response(sys, timepts, inputs, initial_state)``.

    Continuous time: ``x(t) = e^{M (t - t_0)} x(t_0) + int_{t_0}^t e^{M (t -
    s)} B_cl u(s) ds`` with ``M = I_L (x) A - delta L (x) BK``; discrete
    time (``dt=h``): ``x(k+1) = M x(k) + B_cl u(k)``.  The requested
    outputs come back as a :class:`ConsensusResponse` (a
    `control.TimeResponseData`), whatever the method.

    Parameters
    ----------
    agent : control.StateSpace, control.TransferFunction or AgentPort
        The agent with its network port (:func:`gcons_control.agent_port`);
        exogenous inputs of the agent are held at zero (use
        :func:`gcons_control.closed_loop` and `control.forced_response` to
        drive them).  Or, in its place, the paper's arrays
    A, B, K : array_like
        Agent model (eq. (1)) and gain, shapes (n, n), (n, n_u), (n_u, n)
        (the agent ``control.ss(A, B, K, 0)``).
    net : ClusteredNetwork
        Equitable clustered network (dense or sparse).
    delta : float
        Coupling strength, finite and > 0.
    timepts : array_like, 1-D
        Strictly increasing time points (equally spaced for
        ``method="initial_response"``; in discrete time each a multiple
        ``k h`` of the sampling period, not necessarily consecutive).
        Positional or keyword.
    initial_state : array_like, shape (n L,) or (L, n)
        Initial state at ``timepts[0]``: entries ``l*n:(l+1)*n`` (or row
        ``l``) are agent ``l``'s state.  Not modified.  Positional or
        keyword; ``X0`` is an alias, as in python-control.
    inputs : array_like, shape (m, len(timepts)), optional
        The exogenous input at the time points (a scalar: constant; shape
        ``(len(timepts),)`` when ``m = 1``), as `control.forced_response`'s
        ``inputs``: one row per input of ``input_kind``, in the order of
        ``closed_loop(..., inputs=input_kind)``'s ``input_labels``.  Between
        time points the input is linear (first-order hold), as in
        `control.forced_response` (and ``scipy.signal.dlsim`` in discrete
        time): a step is a ramp over the interval where it jumps.
    input_kind : {"states", "agents", "clusters"} or sequence of agents
        Where ``inputs`` enter, as ``inputs=`` of
        :func:`gcons_control.protocol.closedloop.closed_loop` (default
        ``"states"``, ``B_cl = I``; ``"agents"`` through ``B``;
        ``"clusters"`` a leader input per cluster into every member).
    method : str
        Continuous time: {"auto", "initial_response", "krylov"}.
        ``"initial_response"``: python-control's
        `control.initial_response` (with ``inputs``: `control.forced_response`)
        of the dense :func:`~gcons_control.protocol.closedloop.closed_loop`
        (``n L`` up to ``dense_limit``, uniform grid).  ``"krylov"``:
        restarted Arnoldi on the sparse Kronecker operator, to the accuracy
        ``rtol`` (never dense; large networks, non-uniform grids).
        Discrete time: {"auto", "initial_response", "recursion"};
        ``"recursion"`` applies the sparse ``M`` step by step (any size),
        ``"initial_response"`` python-control's dense route.
        ``"auto"`` (default): the fastest exact method for the size -- the
        dense python-control route for a few hundred states on a uniform
        grid, ``"krylov"`` (``"recursion"`` in discrete time) otherwise.
    outputs : str or sequence of agents
        ``"states"``: every state, ``(n L, T)`` (also in ``.states``), rows
        ``x_<node>[j]``.
        ``"cluster_means"``: ``mean_<cluster>[j]`` = mean over the agents of
        a cluster of state component j, ``(n N, T)``.
        ``"cluster_spread"``: ``spread_<cluster>[j]`` = intra-cluster spread
        of component j: with ``spread="max"`` the largest distance
        ``max_{l in C_i} |x_{l,j} - mean_i[j]|``, with ``spread="rms"`` the
        root-mean-square distance; it tends to 0 exactly when cluster i
        reaches consensus in component j.
        ``"cluster_stats"``: means then spreads, ``(2 n N, T)``.
        ``"cluster_errors"``: ``e_<node>[j] = x_l - x_{r(l)}`` for the
        non-representative nodes ``l`` (eq. (9)), ``(n (L - N), T)``, as in
        :func:`gcons_control.closed_loop`: the names shared with
        ``closed_loop(outputs=...)`` mean the same outputs there.
        A sequence of agents by node name (``net.nodes``; an integer is a
        name, never a position): their states ``x_<node>[j]``, ``(n k, T)``.
        Only these are stored (states are materialized in chunks of at most
        32 MB).
    spread : {"max", "rms"}
        Spread statistic (see `outputs`).
    rtol : float, optional
        Accuracy target of ``"krylov"``, relative to the norm of the state
        (default ``1e-10``).
    krylov_dim : int, optional
        Krylov dimension m (default 30).
    name : str, optional
        ``sysname`` of the response (and name of the dense system).
    dense_limit : int, optional
        The dense-size guard of ``"initial_response"`` (``n L`` states);
        default ``gcons_control._tolerances.DENSE_LIMIT``.
    dt : None, 0, True or float, optional
        Sampling time, python-control's meaning (0 continuous; ``h > 0`` or
        True discrete, True meaning one step per time unit); default the
        agent model's ``dt`` when ``A`` is a `control.StateSpace`, else 0.
    progress : bool
        Show a progress bar (time points done) on long simulations
        (default True; it appears after 2 s).

    Returns
    -------
    ConsensusResponse
        A `control.TimeResponseData`: ``.time`` and ``.outputs`` (rows
        labelled as above); ``.states`` is ``.outputs`` for
        ``outputs="states"``, else an empty ``(0, T)`` array (nothing of
        size ``n L x T`` is kept); ``.inputs`` is ``inputs`` (labelled as
        ``closed_loop``'s inputs) when given; ``.params["method"]`` is the
        method used (plus work counters); ``.net``, ``.outputs_kind``,
        ``.agents``, ``.n_agent_states``, ``.dt`` and ``.plot()`` as
        documented in :class:`ConsensusResponse`.

    Raises
    ------
    DimensionError, ParameterError, ParameterTypeError, NotEquitableError
        Bad arguments (checked before any work), e.g. a time point that is
        not a multiple of the sampling period (named in the message), a
        method of the other time domain, ``inputs`` of the wrong shape,
        ``timepts`` and ``initial_state`` exchanged.
    DenseTooLargeError
        ``outputs`` would exceed :data:`OUTPUT_LIMIT_BYTES`, or a dense
        method above ``dense_limit``.
    ConvergenceError
        The Krylov error estimate cannot be met.

    Warns
    -----
    HurwitzWarning
        If ``A`` is Hurwitz (Schur in discrete time).

    See Also
    --------
    predicted_trajectory, gcons_control.protocol.groups.consensus_groups,
    random_initial_state, gcons_control.protocol.closedloop.closed_loop,
    gcons_control.protocol.closedloop.closed_loop_operator,
    control.initial_response, control.forced_response

    Notes
    -----
    In the paper: eq. (4) and Section IV-B. Saad (1992); Sidje (1998) (module
    docstring).

    Examples
    --------
    >>> import numpy as np
    >>> import gcons_control as gc
    >>> net = gc.paper_network()
    >>> A, B = gc.harmonic_oscillator()
    >>> K, _, _ = gc.consensus_gain(A, B)
    >>> x0 = gc.random_initial_state(net, 2, seed=0)
    >>> t = np.linspace(0, 40, 401)
    >>> resp = gc.simulate(A, B, K, net, 2.5, t, x0)
    >>> resp.states.shape, resp.output_labels[:2]
    ((20, 401), ['x_1[0]', 'x_1[1]'])
    >>> gc.consensus_groups(resp).groups            # Fig. 3
    ((0, 1, 3), (2,), (4,))
    >>> kry = gc.simulate(A, B, K, net, 2.5, t, x0, method="krylov")
    >>> bool(np.allclose(kry.states, resp.states, atol=1e-8))
    True
    >>> r = gc.simulate(A, B, K, net, 2.5, t, x0, outputs="cluster_stats")
    >>> r.outputs.shape, r.output_labels[:2], r.outputs_kind
    ((20, 401), ['mean_C1[0]', 'mean_C1[1]'], 'cluster_stats')

    A leader input into cluster C1 (``input_kind="clusters"``: one row per
    cluster), and a sampled agent (``dt``):

    >>> U = np.zeros((5, t.size)); U[0] = 1.0
    >>> f = gc.simulate(A, B, K, net, 2.5, t, x0, inputs=U, input_kind="clusters")
    >>> f.input_labels[:2]
    ['u_C1[0]', 'u_C2[0]']
    >>> d = gc.simulate(A, B, K, net, 0.5, [0.0, 0.5, 1.0, 5.0], x0, dt=0.5)
    >>> d.dt, d.params["method"], d.params["steps"]
    (0.5, 'recursion', 10)
    """
    port, (net, delta, t_pos, x_pos) = agent_arguments(
        args, ("net", "delta", "timepts", "initial_state"), "simulate", dt=dt, optional=2)
    timepts = _one_of(t_pos, timepts, "timepts")
    x0 = _one_of(x_pos, _one_of(initial_state, X0, "initial_state", alias="X0"),
                 "initial_state")
    A, B, K, dt = port.A, port.B_w, port.C_z, port.dt
    delta = check_delta(delta)
    check_network(net)
    discrete = is_discrete(dt)
    check_choice(method, "method", _DISCRETE if discrete else _CONTINUOUS)
    progress = check_progress(progress)
    n, L = A.shape[0], net.n_agents
    X0 = _check_initial_state(x0, timepts, L, n)
    t = check_timepts(timepts, equal=method == "initial_response")
    steps, h = _discrete_steps(t, dt) if discrete else (None, None)
    rtol = check_tol(rtol, "rtol", _tolerances.KRYLOV_RTOL)
    m = _check_krylov_dim(krylov_dim)
    ins = InputMap(net, B, n, input_kind, name="input_kind")
    U = _check_input_signal(inputs, ins, t.size)
    forced = U is not None and bool(np.any(U))       # (a zero U is kept as .inputs)
    out = _Outputs(net, n, t.size, outputs, spread)      # validated before any work
    how = method
    uniform = _routes.uniform_step(t) is not None
    if method == "auto":
        if discrete:
            how = _routes.discrete_route(n * L, uniform, dense_limit=dense_limit)
        elif forced:
            how = _routes.forced_route(n * L, uniform, dense_limit=dense_limit)
        else:
            how = _routes.simulation_route(
                n * L, uniform, dense_limit=dense_limit,
                defective=lambda: _memo.get(
                    net, "laplacian_defective",
                    lambda: _routes.laplacian_defective(net.laplacian)))
    if how == "initial_response":
        _routes.check_dense_size(n * L, what="simulate(method='initial_response')",
                                 alternative="method='recursion'" if discrete
                                 else "method='krylov'", dense_limit=dense_limit)
    warn_if_stable(A, dt)
    if how == "initial_response" and net.is_consensusable():
        _warn_if_diverging(A, B, K, net, delta, dt)
    out.allocate()
    sysname = name or "closed_loop"
    title = "Closed loop (4)" + (f", dt = {dt}" if discrete else "")
    finish = dict(dt=dt, U=U, input_labels=ins.labels if U is not None else None)
    if how == "initial_response":
        stats = _dense_run(A, B, K, net, delta, X0, t, out, name,
                           ins if forced else None, U, h)
        return out.response(t, sysname, title, stats, **finish)
    order = out.order
    lap = sp.csr_array(net.laplacian, dtype=np.float64)
    lap_perm = sp.csr_array(lap[order][:, order])
    Xp = X0[order]
    forcing = Forcing(ins, U, steps if discrete else t, order) if forced else None
    stats = {"method": how}
    op = KroneckerOperator(A, B, K, lap_perm, delta)
    total = int(steps[-1] - steps[0]) if discrete else t.size
    unit = "steps" if discrete else "points"
    with progress_bar(total, desc="simulate", unit=unit, enabled=progress) as bar:
        if how == "recursion":
            stats.update(steps=0)
            recursion_run(op, Xp, steps, out, stats, forcing, bar)
        else:
            stats.update(matvecs=0, restarts=0, eig_windows=0, krylov_dim=m, rtol=rtol)
            krylov_run(op, Xp, t, out, rtol, m, stats, forcing, bar)
    return out.response(t, sysname, title, stats, **finish)


def _dense_run(A, B, K, net, delta, X0, t, out, name, ins, U, h):
    """python-control's dense route (`control.initial_response`, or
    `control.forced_response` with the inputs ``ins``) on the dense closed
    loop (sampling period ``h`` in discrete time), reduced into ``out``;
    returns the response's params."""
    sys = closed_loop_ss(A, B, K, net, delta, inputs=ins, name=name,
                         dt=0 if h is None else h)
    if ins is not None:
        resp = control.forced_response(sys, timepts=t, inputs=U, initial_state=X0.reshape(-1))
    else:
        resp = control.initial_response(sys, timepts=t, initial_state=X0.reshape(-1))
    L, n = X0.shape
    X = np.asarray(resp.states).reshape(L, n, t.size)
    chunk = max(1, CHUNK_NUMBERS // (L * n))
    for c0 in range(0, t.size, chunk):
        out.add(X[out.order, :, c0:c0 + chunk], c0)
    return {"method": "initial_response"}


# ---------------------------------------------------------------------------
# Theorem 3's prediction and random initial states
# ---------------------------------------------------------------------------

def _expm_batch(A, t):
    """``expm(A * t_k)`` for every ``t_k``, shape (len(t), n, n); each
    computed independently by scipy's scaling-and-squaring (no error
    accumulation along the time axis)."""
    n = A.shape[0]
    out = np.empty((t.size, n, n))
    for s in range(0, t.size, _EXPM_CHUNK):
        tc = t[s:s + _EXPM_CHUNK]
        out[s:s + tc.size] = scipy.linalg.expm(A[None, :, :] * tc[:, None, None])
    return out


def _power_batch(A, k):
    """``A^{k_i}`` for every step count ``k_i >= 0``, shape (len(k), n, n),
    each by repeated squaring (``numpy.linalg.matrix_power``; no error
    accumulation along the time axis)."""
    out = np.empty((k.size, A.shape[0], A.shape[0]))
    for i, ki in enumerate(k.tolist()):
        out[i] = np.linalg.matrix_power(A, int(ki))
    return out


def predicted_trajectory(A, net, timepts=None, initial_state=None, *, X0=None, dt=None):
    r"""Final-state prediction of Theorem 3: ``(Pi (x) e^{A t}) x(0)``, eq. (24).

    Agent ``l`` is predicted at ``e^{A t} sum_k Pi_lk x_k(0)``, with ``Pi =
    U V^T`` from ``net.final_state_factors()``.  The simulated states
    approach this trajectory as ``t -> infinity`` when ``delta >= 1 / (2
    lambda_underline)`` (eq. (23)) and ``K`` is the gain of
    `consensus_gain`; the prediction does not depend on ``B``, ``K`` or
    ``delta``.  In discrete time (``dt=h``) it is ``(Pi (x) A^k) x(0)``:
    Theorem 3's ``Pi`` applied to ``A^k``, ``k`` the number of steps since
    ``timepts[0]`` (the modes of ``L`` with ``lambda != 0`` decay when
    every ``A - delta lambda BK`` is Schur, those with ``lambda = 0`` move
    by ``A^k``).

    ``e^{A t}`` (``A^k``) is computed by `scipy.linalg.expm` (repeated
    squaring) independently at every time point, which is accurate for
    defective ``A`` and non-uniform ``timepts`` and does not accumulate
    error over time.

    Parameters
    ----------
    A : array_like, shape (n, n), or an agent
        Agent dynamics matrix, or a python-control agent (control.StateSpace,
        control.TransferFunction or AgentPort; its ``A`` and ``dt`` are used).
    net : ClusteredNetwork
        Equitable, group-consensusable clustered network.
    timepts : array_like, 1-D
        Strictly increasing time points (need not be equally spaced; in
        discrete time multiples of the sampling period).
    initial_state : array_like, shape (n L,) or (L, n)
        Initial state, the state at ``timepts[0]`` (the prediction uses
        ``e^{A (t - timepts[0])}``, matching `control.initial_response`);
        ``X0`` is an alias.
    dt : None, 0, True or float, optional
        Sampling time, python-control's meaning (as in :func:`simulate`).

    Returns
    -------
    ConsensusResponse
        ``.states`` and ``.outputs`` of shape ``(n L, len(timepts))``,
        labelled ``x_<node>[j]`` like :func:`simulate` (``outputs_kind``
        ``"states"``), so the two can be plotted and compared directly;
        ``sysname`` is ``"prediction"``.

    Raises
    ------
    DimensionError
        If ``A`` is not square or ``x0`` has the wrong size.
    ParameterError
        A bad ``dt``, or a time point that is not a multiple of it.
    NotEquitableError
        If the clustering violates Assumption 1.
    NotConsensusableError
        If the network is not group consensusable (no ``Pi``; raised by
        ``net.final_state_factors()``).

    See Also
    --------
    simulate, gcons_control.graph.network.ClusteredNetwork.final_state_groups,
    gcons_control.protocol.design.coupling_bounds

    Notes
    -----
    In the paper: eq. (24) and Theorem 3.

    Examples
    --------
    >>> import numpy as np
    >>> import gcons_control as gc
    >>> net = gc.paper_network()
    >>> A, _ = gc.harmonic_oscillator()
    >>> x0 = np.zeros((10, 2)); x0[4] = x0[5] = [1.0, 0.0]
    >>> pred = gc.predicted_trajectory(A, net, [0.0, np.pi / 2], x0)
    >>> X = np.asarray(pred.states)          # (n L, len(timepts))
    >>> X[8:12, 0]                           # C3 = {4, 5} (a root) keeps its state
    array([1., 0., 1., 0.])
    >>> X[8:10, 1].round(12) + 0.0           # rotated by e^{A pi/2}
    array([ 0., -1.])
    >>> Ad = np.array([[1.0, 0.1], [0.0, 1.0]])
    >>> x0[4] = x0[5] = [0.0, 1.0]
    >>> d = gc.predicted_trajectory(Ad, net, [0.0, 0.2, 0.5], x0, dt=0.1)
    >>> np.asarray(d.states)[8:10, 2].round(12)      # A^5 [0, 1]
    array([0.5, 1. ])
    """
    if isinstance(A, (AgentPort, control.TransferFunction)):
        port, _ = agent_arguments((A,), (), "predicted_trajectory", dt=dt)
        A, dt = port.A, port.dt
    A, _, dt = check_agent(A, None, dt, need_B=False)
    check_network(net)
    timepts = _one_of(None, timepts, "timepts")
    x0 = _one_of(None, _one_of(initial_state, X0, "initial_state", alias="X0"),
                 "initial_state")
    n, L = A.shape[0], net.n_agents
    X0 = _check_initial_state(x0, timepts, L, n)
    t = check_timepts(timepts)
    if is_discrete(dt):
        steps, _ = _discrete_steps(t, dt)
        E = _power_batch(A, steps - steps[0])           # (T, n, n)
    else:
        E = _expm_batch(A, t - t[0])                    # (T, n, n)
    U_, V_ = net.final_state_factors()
    Y0 = dense(U_) @ (dense(V_).T @ X0)                 # Pi x(0), shape (L, n)
    X = np.einsum("tjk,lk->ljt", E, Y0).reshape(L * n, t.size)
    labels = Signals(net).agents("x", range(L), n)
    return ConsensusResponse(
        t, X, states=X, state_labels=labels, output_labels=labels, net=net,
        outputs_kind="states", n_agent_states=n, dt=dt,
        title="Theorem 3 prediction, eq. (24)", sysname="prediction")


def random_initial_state(net, n, *, seed=None, scale=1.0):
    """Seeded random initial state, stacked agent by agent.

    Parameters
    ----------
    net : ClusteredNetwork
        The network (only ``net.n_agents`` is used).
    n : int
        State dimension of one agent (>= 1).
    seed : None, int or numpy.random.Generator, optional
        Passed to `numpy.random.default_rng`; the same seed gives the same
        state.
    scale : float, optional
        Standard deviation of the i.i.d. normal entries (> 0, default 1).

    Returns
    -------
    ndarray, shape (n L,)
        Entries ``l*n:(l+1)*n`` are agent ``l``'s state (the stacking of
        eq. (4)): what `control.initial_response` of
        :func:`~gcons_control.protocol.closedloop.closed_loop` accepts as
        its initial state, and :func:`simulate` and
        :func:`predicted_trajectory` as ``x0`` (they also accept ``(L,
        n)``; ``x0.reshape(L, n)`` gives one row per agent).

    Raises
    ------
    ParameterError
        If ``n`` is not a positive integer or ``scale`` not finite and > 0.
    ParameterTypeError
        If ``net`` is not a ClusteredNetwork.

    See Also
    --------
    simulate

    Notes
    -----
    In the paper: Section IV-B ("randomly generated initial states").

    Examples
    --------
    >>> import numpy as np
    >>> import control as ct
    >>> import gcons_control as gc
    >>> net = gc.paper_network()
    >>> x0 = gc.random_initial_state(net, 2, seed=1)
    >>> x0.shape
    (20,)
    >>> bool(np.array_equal(x0, gc.random_initial_state(net, 2, seed=1)))
    True
    >>> A, B = gc.harmonic_oscillator()
    >>> sys = gc.closed_loop(A, B, gc.consensus_gain(A, B)[0], net, 2.5)
    >>> ct.initial_response(sys, np.linspace(0, 1, 11), x0).states.shape
    (20, 11)
    """
    check_network(net, equitable=False)
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
        raise ParameterError(f"n (state dimension) must be an integer >= 1, "
                             f"got {n!r}")
    if isinstance(scale, bool) or not isinstance(scale, numbers.Real) \
            or not math.isfinite(scale) or scale <= 0:
        raise ParameterError(f"scale must be finite and > 0, got {scale!r}")
    rng = np.random.default_rng(seed)
    return float(scale) * rng.standard_normal((int(net.n_agents), int(n))).ravel()
