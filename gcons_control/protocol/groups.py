"""Groups of clusters that share a consensus state in a simulated response.

:func:`consensus_groups` finds which clusters agree at the end of a response
-- the groups of the paper's Figs. 3-4 -- in the canonical form of
``net.final_state_groups()`` and
:func:`~gcons_control.protocol.pattern.asymptotic_pattern`, so the three
compare with ``==``.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs".
"""

from dataclasses import dataclass

import numpy as np

import control

from .. import _grouping, _tolerances
from .._validation import as_float_array, check_network, check_tol
from .._results import Result, readonly
from ..exceptions import DimensionError, ParameterError, ParameterTypeError
from ._signals import agent_state_rows
from .simulation import ConsensusResponse, norm_ratio

__all__ = ["consensus_groups", "ConsensusGroups"]

_UNKNOWN_INTRA = ("intra-cluster consensus unknown: outputs='cluster_means' holds no "
                  "intra-cluster spread (simulate with outputs='cluster_stats' or "
                  "'states' to judge it)")


@dataclass(frozen=True, eq=False, repr=False)
class ConsensusGroups(Result):
    """Which clusters share a consensus state at one time instant.

    Attributes
    ----------
    groups : tuple of tuple of int
        Groups of cluster indices whose states agree, each sorted, ordered by
        their smallest cluster.
    labels : ndarray of int, shape (N,)
        Group index of each cluster.
    cluster_states : ndarray, shape (N, n)
        Consensus state of each cluster: the mean of its agents' states.
    intra_cluster_errors : ndarray, shape (N,)
        ``max_{l in C_i} ||x_l - mean_i||_2`` per cluster; NaN where unknown.
    intra_cluster_consensus : bool or None
        Every error is ``<= group_tol * scale`` and, for a response, has not
        grown beyond the start's tolerance; None when the input cannot tell.
    scale, group_tol : float
        Reference magnitude ``max_l ||x_l||_2`` (or the one given) and the
        relative tolerance: states agree within ``group_tol * scale``.
    time : float or None
        Time instant of the states (None for raw states).
    cluster_names : tuple
        The user's cluster names, by index.
    source, note : str
        What was read (``"array"``, ``"states"``, ``"agents"``,
        ``"cluster_means"``, ``"cluster_stats"``) and what it could not tell.
    growth, error_growth : float or None
        ``||x(T)|| / ||x(t0)||`` of a response, and the same ratio of its
        largest intra-cluster errors.
    """

    groups: tuple
    labels: np.ndarray
    cluster_states: np.ndarray
    intra_cluster_errors: np.ndarray
    intra_cluster_consensus: object
    scale: float
    group_tol: float
    time: float = None
    cluster_names: tuple = None
    source: str = "states"
    note: str = ""
    growth: float = None
    error_growth: float = None

    _dict_add = ("group_names",)
    _repr_fields = ("groups", "intra_cluster_consensus", "time")

    @property
    def n_groups(self):
        """Number of distinct consensus states."""
        return len(self.groups)

    def _names(self):
        return (tuple(range(len(self.labels))) if self.cluster_names is None
                else tuple(self.cluster_names))

    @property
    def group_names(self):
        """``groups`` with the user's cluster names in place of indices."""
        names = self._names()
        return tuple(tuple(names[i] for i in g) for g in self.groups)

    def matches(self, groups):
        """True if ``groups`` (a ConsensusGroups or tuples of cluster indices) is the same partition."""
        other = groups.groups if isinstance(groups, ConsensusGroups) else groups
        canon = tuple(sorted(tuple(sorted(int(i) for i in g)) for g in other))
        return canon == self.groups

    def plot(self, ax=None, **kwargs):
        """Draw the cluster states and their groups (:func:`gcons_control.plotting.plot_consensus_groups`)."""
        from ..plotting import plot_consensus_groups

        return plot_consensus_groups(self, ax=ax, **kwargs)

    def headline(self, *, brief=False):
        """The verdict line of ``str(self)``.

        Parameters
        ----------
        brief : bool
            Without the tolerance, one part per line (the title of :meth:`plot`).

        Returns
        -------
        str
        """
        at = ("" if self.time is None else
              f" at t = {self.time:.4g} s" if brief else f" at t = {self.time:.6g}")
        tol = "" if brief else f" (group_tol {self.group_tol:g} x scale {self.scale:.4g})"
        grew = ("" if self.growth is None
                else f"state norm x {self.growth:.3g} since the start")
        if self.error_growth is not None and self.error_growth > 1:
            grew += (", " if grew else "") + (
                f"intra-cluster errors x {self.error_growth:.3g}")
        if self.intra_cluster_consensus is False:
            # the verdict first: groups of cluster means say nothing without it
            parts = [f"NO group consensus{at}: intra-cluster consensus does NOT hold", grew,
                     f"the cluster means form {self.n_groups} group(s){tol}"]
        else:
            verdict = ("unknown" if self.intra_cluster_consensus is None else "holds")
            parts = [f"{self.n_groups} consensus group(s){at}{tol}",
                     "" if brief else f"intra-cluster consensus {verdict}", grew]
        return ("\n" if brief else "; ").join(p for p in parts if p)

    def __str__(self):
        names = self._names()
        named = tuple(names) != tuple(range(len(names)))
        rows = []
        for g, members in enumerate(self.groups):
            txt = ", ".join(str(names[i]) for i in members)
            if named:
                txt += f"  (index {', '.join(str(i) for i in members)})"
            err = self.intra_cluster_errors[list(members)]
            e = "unknown" if np.all(np.isnan(err)) else f"{float(np.nanmax(err)):.3g}"
            rows.append((g, txt, e))
        width = max([24] + [len(r[1]) for r in rows])
        head = self.headline()
        lines = [head,
                 f"{'group':>5}  {'clusters':<{width}} {'max intra-cluster error':>24}"]
        lines += [f"{g:>5}  {txt:<{width}} {e:>24}" for g, txt, e in rows]
        if self.note:
            lines.append(f"note: {self.note}")
        return "\n".join(lines)

    def _to_dict(self, d):
        d["cluster_names"] = self._names()
        return d


# reading a response

def _last_column(Y, what, col=-1):
    Y = np.asarray(Y, dtype=float)
    if Y.ndim == 3:
        raise DimensionError(
            "response has several traces; pass a single-trace response or its "
            "final states")
    if Y.ndim == 1:  # a single signal
        Y = Y[None, :]
    return Y[:, col]


def _same_network(resp_net, net):
    return resp_net is net or (resp_net.n_agents == net.n_agents and np.array_equal(
        np.asarray(resp_net.labels), np.asarray(net.labels)))


def _from_agents(X, net, positions):
    """Cluster states and errors from the states of agents at ``positions``."""
    lab = np.asarray(net.labels)[positions]
    missing = np.setdiff1d(np.arange(net.n_clusters), lab)
    if missing.size:
        names = [net.cluster_names[i] for i in missing[:10]]
        raise ParameterError(
            f"the response's agents represent no agent of cluster(s) {names} "
            f"(index {missing[:10].tolist()}), so their consensus states are unknown; "
            "simulate with outputs='cluster_stats', 'cluster_means' or 'states', "
            "or choose at least one agent of every cluster")
    C = np.stack([X[lab == i].mean(axis=0) for i in range(net.n_clusters)])
    errs = np.array([float(np.max(np.linalg.norm(X[lab == i] - C[i], axis=1)))
                     for i in range(net.n_clusters)])
    note = "" if positions.size == net.n_agents else (
        f"cluster states and intra-cluster errors from the {positions.size} simulated "
        f"agents only (of {net.n_agents})")
    return C, errs, float(np.max(np.linalg.norm(X, axis=1))), note


def _read_response(resp, net):
    """``(source, C, errs, scale, time, note, growth, (errs0, scale0))`` of a ConsensusResponse."""
    kind, n, N = resp.outputs_kind, resp.n_agent_states, net.n_clusters
    y = _last_column(resp.y, "outputs")
    y0 = _last_column(resp.y, "outputs", 0)
    time = float(np.asarray(resp.t)[-1])
    if kind in ("states", "agents"):
        pos = (np.arange(net.n_agents) if kind == "states" else np.asarray(resp.agents))
        C, errs, scale, note = _from_agents(y.reshape(-1, n), net, pos)
        _, errs0, scale0, _ = _from_agents(y0.reshape(-1, n), net, pos)
        return kind, C, errs, scale, time, note, norm_ratio(y0, y), (errs0, scale0)
    if kind == "cluster_spread":
        raise ParameterError(
            "a response with outputs='cluster_spread' holds no cluster means, so the "
            "consensus groups are unknown; simulate with outputs='cluster_stats' (means "
            "and spreads), 'cluster_means' or 'states'")
    C = y[:N * n].reshape(N, n)
    scale = float(np.max(np.linalg.norm(C, axis=1)))
    grew = norm_ratio(y0[:N * n], y[:N * n])
    if kind == "cluster_means":
        return "cluster_means", C, None, scale, time, _UNKNOWN_INTRA, grew, None
    S = y[N * n:].reshape(N, n)
    S0 = y0[N * n:].reshape(N, n)
    scale0 = float(np.max(np.linalg.norm(y0[:N * n].reshape(N, n), axis=1)))
    return ("cluster_stats", C, np.linalg.norm(S, axis=1), scale, time, "", grew,
            (np.linalg.norm(S0, axis=1), scale0))


def _end_states(obj, net):
    """``(source, X (L, n), time, growth, X0)`` of a python-control response or final states."""
    L = net.n_agents
    if isinstance(obj, control.TimeResponseData):
        # the agents' states by their labels x_<node>[j]: never by their count
        has_x = obj.x is not None and np.size(obj.x)
        if has_x:
            rows = agent_state_rows(obj.state_labels, net, "response's states")
        else:
            try:
                rows = agent_state_rows(obj.output_labels, net, "response's outputs")
            except DimensionError as exc:
                raise DimensionError(
                    f"response has no states and its outputs are not the agents' states "
                    f"x_<node>[j]: {exc}; simulate with outputs='states' (or another "
                    "outputs= that consensus_groups reads)") from None
        x_end = _last_column(obj.x if has_x else obj.y, "states")
        x_0 = _last_column(obj.x if has_x else obj.y, "states", 0)
        time = float(np.asarray(obj.t)[-1])
        n = rows.size // L
        return ("states", x_end[rows].reshape(L, n).copy(), time,
                norm_ratio(x_0[rows], x_end[rows]), x_0[rows].reshape(L, n))
    arr = as_float_array(obj, "response_or_states")
    if arr.ndim == 2 and arr.shape[0] == L:
        return "array", arr.copy(), None, None, None
    if arr.ndim == 1 and arr.size == L:
        return "array", arr[:, None].copy(), None, None, None
    flat = (f"; a flat vector of {arr.size} numbers does not say which are the agents' "
            f"states (e.g. {arr.size // L} per agent, or the agents' and others'): pass "
            "them as an (L, n) array, X.reshape(L, n) for agent-major stacking"
            if arr.ndim == 1 else "")
    raise DimensionError(
        f"Incompatible dimensions of response_or_states; expected the final "
        f"states as ({L}, n) (for a trajectory pass states[:, -1] reshaped) but found "
        f"{arr.shape}{flat}")


def consensus_groups(response_or_states, net=None, *, group_tol=None, scale=None):
    """Groups of clusters sharing a consensus state at the end of a response.

    A cluster's state is the mean of its agents'; clusters within ``group_tol *
    scale`` of each other share a group (single linkage), and intra-cluster
    consensus holds when every agent is within ``group_tol * scale`` of its
    cluster's mean.  A ``"cluster_means"`` response tells the groups only.

    Parameters
    ----------
    response_or_states : ConsensusResponse, control.TimeResponseData or array_like
        A response of :func:`simulate`, any python-control response whose
        states (else outputs) include the agents' ``x_<node>[j]``, or final
        states of shape (L, n).
    net : ClusteredNetwork, optional
        The network; default the response's ``.net``.
    group_tol : float, optional
        Relative tolerance (default ``GROUP_RTOL``).
    scale : float, optional
        Reference magnitude replacing ``max_l ||x_l(T)||_2``.

    Returns
    -------
    ConsensusGroups
        ``.groups``, ``.group_names``, ``.intra_cluster_consensus`` and the states.

    Raises
    ------
    DimensionError, ParameterError, ParameterTypeError
        States or labels that do not say which are the agents', a response
        that cannot tell the groups or of another network, bad arguments.

    Examples
    --------
    >>> import gcons_control as gc
    >>> net = gc.ClusteredNetwork([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1],
    ...                            [.5, 0, 1, 0]], ["a", "a", "b", "b"])
    >>> gc.consensus_groups([[1.0], [1.0], [2.0], [2.0]], net).group_names
    (('a',), ('b',))

    See Also
    --------
    simulate, asymptotic_pattern, ClusteredNetwork.final_state_groups
    """
    obj = response_or_states
    is_resp = isinstance(obj, ConsensusResponse)
    if net is None:
        if not is_resp:
            raise ParameterTypeError(
                "net (the ClusteredNetwork) is required unless response_or_states is "
                "a response of simulate() (which carries its network)")
        net = obj.net
    check_network(net, equitable=False)
    if is_resp and not _same_network(obj.net, net):
        raise ParameterError(
            "the response was simulated on another network (different agents or "
            "clusters) than net; pass its own network or none")
    group_tol = check_tol(group_tol, "group_tol", _tolerances.GROUP_RTOL)
    note = ""
    if is_resp:
        source, C, errs, own_scale, time, note, growth, start = _read_response(obj, net)
    else:
        source, X, time, growth, X0 = _end_states(obj, net)
        C, errs, own_scale, _ = _from_agents(X, net, np.arange(net.n_agents))
        start = None if X0 is None else _from_agents(X0, net, np.arange(net.n_agents))[1:3]
    scale = own_scale if scale is None else check_tol(scale, "scale", None)
    thr = group_tol * scale
    groups = _grouping.group_close(C, thr, norm="2")
    labels = _grouping.labels_from_groups(groups, net.n_clusters)
    error_growth = None
    if errs is None:
        errs, icc = np.full(net.n_clusters, np.nan), None
    else:
        icc = bool(np.all(errs <= thr))
        if start is not None:
            errs0, scale0 = start
            e0, e1 = float(np.max(errs0, initial=0.0)), float(np.max(errs, initial=0.0))
            error_growth = norm_ratio(e0, e1)
            # errors that grew beyond the start's own tolerance are no consensus,
            # however fast the states themselves grow
            icc = icc and e1 <= max(e0, group_tol * scale0)
    C, errs = np.array(C, dtype=float), np.array(errs, dtype=float)
    readonly(labels, C, errs)
    return ConsensusGroups(
        groups=groups, labels=labels, cluster_states=C, intra_cluster_errors=errs,
        intra_cluster_consensus=icc, scale=scale, group_tol=group_tol, time=time,
        cluster_names=tuple(net.cluster_names), source=source, note=note, growth=growth,
        error_growth=error_growth)
