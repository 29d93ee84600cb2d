"""Simulation of the closed loop (4) and the final-state prediction (24).

:func:`simulate` integrates the closed loop by python-control's dense routes
or, without any dense matrix, by a restarted Krylov integrator (the sparse
recursion in discrete time), reducing the outputs on the fly;
:func:`predicted_trajectory` gives Theorem 3's limit trajectory and
:func:`random_initial_state` a seeded ``x(0)``.  The routes are described in
``docs/architecture.md``, *Simulation routes*.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs".  Y. Saad, "Analysis of some Krylov subspace approximations
to the matrix exponential operator", SIAM J. Numer. Anal. 29 (1992).
R. B. Sidje, "Expokit: a software package for computing matrix exponentials",
ACM TOMS 24 (1998).
"""

import math

import numpy as np
import scipy.linalg
import scipy.sparse as sp

import control

from .. import _routes, _tolerances
from .._memo import NetworkMemo
from .._results import to_json
from .._progress import honours_progress, progress_bar
from .._validation import (as_float_array, check_agent, check_choice, check_delta, check_int,
                           check_network, check_positive, check_progress, check_timepts,
                           check_tol, check_x0, is_discrete, warn_if_stable)
from ..exceptions import (DenseTooLargeError, DimensionError, DivergenceWarning, ParameterError,
                          ParameterTypeError, warn)
from .agent import AgentPort, agent_arguments
from ._integrators import (CHUNK_NUMBERS, Forcing, krylov_run, recursion_run)
from .closedloop import KroneckerOperator
from ._signals import NONLINEAR_OUTPUTS, OUTPUT_KINDS, InputMap, OutputMap, Signals, closed_loop_ss
from ._spectra import dense

__all__ = ["simulate", "predicted_trajectory", "random_initial_state", "ConsensusResponse",
           "OUTPUT_LIMIT_BYTES", "OUTPUT_MODES"]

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


# The response

def norm_ratio(first, last):
    """``||last|| / ||first||`` (inf from zero, None when both are zero)."""
    a, b = float(np.linalg.norm(first)), float(np.linalg.norm(last))
    if a == 0:
        return None if b == 0 else math.inf
    return b / a


class ConsensusResponse(control.TimeResponseData):
    """A `control.TimeResponseData` of the closed loop (4) that knows its network.

    Every attribute and method of python-control's class works as usual.

    Attributes
    ----------
    net : ClusteredNetwork
        The network simulated.
    outputs_kind : str
        What the output rows are: ``"states"`` (agent by agent), a cluster
        statistic (cluster by cluster; ``"cluster_stats"`` the means then the
        spreads), ``"cluster_errors"`` or ``"agents"``; reduced outputs have an
        empty ``(0, T)`` state array.
    agents : int ndarray or None
        Node positions of the agents of ``outputs_kind="agents"``.
    n_agent_states : int
        ``n``, the state dimension of one agent.
    dt : 0, True or float
        0 in continuous time, else the sampling period.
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
        """``||y(T)|| / ||y(t0)||`` of the outputs (the means for ``"cluster_stats"``); None if undefined."""
        y = np.asarray(self.y)
        if y.ndim != 2 or y.shape[1] < 2:
            return None
        if self.outputs_kind == "cluster_stats":
            y = y[:y.shape[0] // 2]
        return norm_ratio(y[:, 0], y[:, -1])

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
        """A JSON-ready summary (not the arrays)."""
        t = np.asarray(self.time)
        params = self.params if isinstance(self.params, dict) else {}
        return to_json({"n_agents": self.net.n_agents, "n_clusters": self.net.n_clusters,
                        "outputs_kind": self.outputs_kind,
                        "n_agent_states": self.n_agent_states, "dt": self.dt,
                        "t0": float(t[0]), "t_end": float(t[-1]), "n_points": int(t.size),
                        "method": params.get("method"), "growth": self.growth})

    def plot(self, **kwargs):
        """Plot the response with :func:`gcons_control.plotting.plot_trajectories`."""
        from ..plotting import plot_trajectories

        kwargs.setdefault("net", self.net)
        return plot_trajectories(self, **kwargs)


# Output reductions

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
        om = OutputMap(net, n, outputs, kinds=OUTPUT_MODES)
        self.mode = "agents" if om.kind == "chosen" else om.kind
        self.agents, self.nonrep, self.rep, self.labels = om.positions, om.nonrep, om.rep, om.labels
        rows = len(om.labels) // n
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
        self.data = np.empty((self.rows, self.n, self.T))

    def add(self, S, c0):
        """Reduce ``S``, (L, n, k) states in cluster order, into time columns ``c0`` on."""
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
        """``ufunc`` over each cluster's rows: one ``reduce`` of a view when sizes are equal."""
        if self.sizes.size and np.all(self.sizes == self.sizes[0]):
            V = S.reshape(self.N, -1, *S.shape[1:])
            return lambda ufunc, X: ufunc.reduce(X.reshape(V.shape), axis=1)
        starts = self.offsets[:-1]
        return lambda ufunc, X: ufunc.reduceat(X, starts, axis=0)

    @property
    def linear(self):
        """True when the outputs are a linear map of the states (project the basis once)."""
        return self.mode in ("cluster_means", "cluster_errors", "agents")

    def project(self, V):
        """The linear output map on each basis row: (m, L*n) -> (m, rows, n)."""
        m = V.shape[0]
        V3 = V.reshape(m, self.L, self.n)
        if self.mode == "agents":
            return V3[:, self.inv[self.agents], :]
        if self.mode == "cluster_errors":
            return V3[:, self.inv[self.nonrep], :] - V3[:, self.inv[self.rep], :]
        return (np.add.reduceat(V3, self.offsets[:-1], axis=1)
                / self.sizes[None, :, None])

    def add_projected(self, P, Y, c0):
        k = Y.shape[1]
        self.data[:, :, int(c0):int(c0) + k] = np.einsum("mrj,mk->rjk", P, Y)

    def response(self, t, sysname, title, params, *, dt, U=None, input_labels=None):
        Y = self.data.reshape(self.rows * self.n, self.T)
        labels = self.labels
        full = self.mode == "states"
        return ConsensusResponse(
            t, Y, states=Y if full else np.zeros((0, self.T)),
            state_labels=labels if full else [], output_labels=labels,
            inputs=U, input_labels=input_labels, net=self.net, outputs_kind=self.mode,
            agents=self.agents, n_agent_states=self.n, dt=dt, title=title,
            sysname=sysname, params=params)


# simulate

def _warn_if_diverging(A, B, K, net, delta, dt):
    """DivergenceWarning when the error modes (eq. (12)) are unstable."""
    from .modal import unstable_error_modes

    unstable, abscissa = unstable_error_modes(A, B, K, net, delta, is_discrete(dt))
    if unstable:
        kind = "spectral radius" if is_discrete(dt) else "abscissa"
        warn(
            f"the error modes A - delta*lambda*BK (lambda in sigma(L-hat)) are unstable "
            f"at delta={delta:g} ({kind} {abscissa:.4g}): the states leave the group "
            "consensus manifold and grow without bound; admissible_coupling(...) gives "
            "the coupling strengths that work", DivergenceWarning)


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
    """``check_x0`` with a hint when timepts and initial_state look exchanged."""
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
    """Simulate the closed-loop network (4) from ``initial_state``, with an optional input.

    ``simulate(agent, net, delta, timepts, initial_state)`` or ``simulate(A, B, K, net,
    delta, timepts, initial_state)``, with python-control's names and order: ``x' = M x
    + B_cl u``, ``M = I_L (x) A - delta L (x) BK`` (``x(k+1)`` in discrete time).

    Parameters
    ----------
    agent, A, B, K, net, delta
        As in :func:`~gcons_control.closed_loop`.
    timepts : array_like, 1-D
        Strictly increasing time points (in discrete time multiples of ``dt``).
    initial_state : array_like, shape (n L,) or (L, n)
        State at ``timepts[0]``, agent by agent (``X0`` is an alias).
    inputs : array_like, shape (m, len(timepts)), optional
        Exogenous input, one row per input of ``input_kind``, linear between points.
    input_kind : {"states", "agents", "clusters"} or sequence of agents
        Where ``inputs`` enter, as ``inputs=`` of :func:`~gcons_control.closed_loop`.
    method : str
        {"auto", "initial_response", "krylov"}, discrete time {"auto",
        "initial_response", "recursion"}: python-control's dense route,
        restarted Krylov to ``rtol``, the sparse recursion, or the fastest.
    outputs : str or sequence of agents
        ``"states"``, ``"cluster_means"``, ``"cluster_spread"``,
        ``"cluster_stats"`` (means then spreads), ``"cluster_errors"`` (eq.
        (9)) or agents by node name; only these are stored.
    spread : {"max", "rms"}
        Spread statistic: the largest or the rms distance from the cluster mean.
    rtol : float, optional
        Accuracy target of ``"krylov"``, relative to the state norm.
    krylov_dim : int, optional
        Krylov dimension (default 30).
    name : str, optional
        ``sysname`` of the response.
    dense_limit : int, optional
        The dense-size guard of ``"initial_response"``.
    dt : None, 0, True or float, optional
        Sampling time, python-control's meaning (default the agent model's).
    progress : bool
        Show a progress bar on long simulations.

    Returns
    -------
    ConsensusResponse
        ``.time``, ``.outputs`` (labelled), ``.states`` (empty unless
        ``outputs="states"``) and ``.params["method"]``.

    Raises
    ------
    DimensionError, ParameterError, ParameterTypeError, NotEquitableError
        Bad arguments, checked before any work.
    DenseTooLargeError
        The outputs exceed :data:`OUTPUT_LIMIT_BYTES`, or a dense route ``dense_limit``.
    ConvergenceError
        The Krylov error estimate cannot be met.

    Warns
    -----
    HurwitzWarning, DivergenceWarning
        ``A`` already stable; unstable error modes at ``delta`` (dense routes).

    Examples
    --------
    >>> import numpy as np
    >>> import gcons_control as gc
    >>> net, (A, B) = gc.paper_network(), gc.harmonic_oscillator()
    >>> x0 = gc.random_initial_state(net, 2, seed=0)
    >>> resp = gc.simulate(A, B, gc.consensus_gain(A, B)[0], net, 2.5,
    ...                    np.linspace(0, 40, 401), x0)
    >>> resp.states.shape, gc.consensus_groups(resp).groups
    ((20, 401), ((0, 1, 3), (2,), (4,)))

    See Also
    --------
    predicted_trajectory, random_initial_state, consensus_groups, closed_loop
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
    m = (_DEFAULT_KRYLOV_DIM if krylov_dim is None
         else check_int(krylov_dim, "krylov_dim", minimum=2))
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
    """python-control's dense route reduced into ``out``; returns the params."""
    sys = closed_loop_ss(A, B, K, net, delta, inputs=ins, name=name,
                         dt=0 if h is None else h)
    resp = (control.initial_response(sys, timepts=t, initial_state=X0.reshape(-1)) if ins is None
            else control.forced_response(sys, timepts=t, inputs=U, initial_state=X0.reshape(-1)))
    L, n = X0.shape
    X = np.asarray(resp.states).reshape(L, n, t.size)
    chunk = max(1, CHUNK_NUMBERS // (L * n))
    for c0 in range(0, t.size, chunk):
        out.add(X[out.order, :, c0:c0 + chunk], c0)
    return {"method": "initial_response"}


# Theorem 3's prediction and random initial states

def _expm_batch(A, t):
    """``expm(A * t_k)`` for every ``t_k``, each independently, shape (len(t), n, n)."""
    n = A.shape[0]
    out = np.empty((t.size, n, n))
    for s in range(0, t.size, _EXPM_CHUNK):
        tc = t[s:s + _EXPM_CHUNK]
        out[s:s + tc.size] = scipy.linalg.expm(A[None, :, :] * tc[:, None, None])
    return out


def _power_batch(A, k):
    """``A^{k_i}`` for every step count, each by repeated squaring, shape (len(k), n, n)."""
    return np.array([np.linalg.matrix_power(A, int(ki)) for ki in k.tolist()]).reshape(
        k.size, *A.shape)


def predicted_trajectory(A, net, timepts=None, initial_state=None, *, X0=None, dt=None):
    """Final-state prediction of Theorem 3: ``(Pi (x) e^{A t}) x(0)``, eq. (24).

    The states approach it when ``delta >= 1 / (2 lambda_underline)`` with the
    gain of `consensus_gain`; ``(Pi (x) A^k) x(0)`` in discrete time.

    Parameters
    ----------
    A : array_like, shape (n, n), or an agent
        Agent dynamics matrix, or a python-control agent (its ``A`` and ``dt``).
    net : ClusteredNetwork
        Equitable, group-consensusable clustered network.
    timepts, initial_state, dt
        As in :func:`simulate` (``X0`` is an alias of ``initial_state``).

    Returns
    -------
    ConsensusResponse
        The predicted states, labelled as by :func:`simulate`.

    Raises
    ------
    DimensionError, ParameterError
        Bad arguments, named in the message.
    NotEquitableError, NotConsensusableError
        The network violates Assumption 1, or is not group consensusable.

    Examples
    --------
    >>> import numpy as np
    >>> import gcons_control as gc
    >>> x0 = np.zeros((10, 2)); x0[4] = x0[5] = [1.0, 0.0]
    >>> pred = gc.predicted_trajectory(gc.harmonic_oscillator()[0], gc.paper_network(),
    ...                                [0.0, np.pi / 2], x0)
    >>> pred.states[8:10, 1].round(12) + 0.0     # C3 (nodes 5, 6) rotated by e^{A pi/2}
    array([ 0., -1.])

    See Also
    --------
    simulate, coupling_bounds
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
    """Seeded random initial state, stacked agent by agent (i.i.d. normal entries).

    Parameters
    ----------
    net : ClusteredNetwork
        The network (only ``net.n_agents`` is used).
    n : int
        State dimension of one agent (>= 1).
    seed : None, int or numpy.random.Generator, optional
        Passed to `numpy.random.default_rng`.
    scale : float, optional
        Standard deviation of the entries (> 0, default 1).

    Returns
    -------
    ndarray, shape (n L,)
        Entries ``l*n:(l+1)*n`` are agent ``l``'s state.

    Raises
    ------
    ParameterError, ParameterTypeError
        A bad ``n`` or ``scale``, or ``net`` not a ClusteredNetwork.

    Examples
    --------
    >>> import gcons_control as gc
    >>> gc.random_initial_state(gc.paper_network(), 2, seed=1).shape
    (20,)

    See Also
    --------
    simulate
    """
    check_network(net, equitable=False)
    n = check_int(n, "n (state dimension)", minimum=1)
    scale = check_positive(scale, "scale")
    rng = np.random.default_rng(seed)
    return float(scale) * rng.standard_normal((int(net.n_agents), int(n))).ravel()
