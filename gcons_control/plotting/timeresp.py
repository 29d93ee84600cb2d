r"""Time responses: agent trajectories, cluster separation, consensus groups.

* :func:`plot_trajectories` -- a response against time, one colour per
  cluster, as ONE figure for every ``outputs=`` selection of
  :func:`~gcons_control.protocol.simulation.simulate`: agents' states
  (Figs. 3-4 of the paper), cluster means, cluster means with spread
  bands, spreads (log scale), chosen agents; long horizons are drawn as
  per-cluster envelopes of the oscillation instead of unreadable lines;
* :func:`plot_cluster_separation` -- on a log scale, the distance from
  each cluster's consensus state to the nearest other cluster's and the
  intra-cluster spread: merging clusters and intra-cluster consensus show
  as straight lines whose slopes are the decay rates;
* :func:`plot_consensus_groups` -- the consensus state of every cluster at
  one instant (a :class:`~gcons_control.protocol.groups.ConsensusGroups`),
  coloured by group, with the intra-cluster error; ``ConsensusGroups.plot()``
  delegates here.

What a response holds is read from it, never from its signal labels:

* a ``ConsensusResponse`` (from ``simulate``; ``.plot()`` delegates to
  :func:`plot_trajectories`) says it with ``outputs_kind`` and carries
  ``net``, ``agents``, ``n_agent_states`` and ``dt``; its output rows are
  ``"states"``: row ``l*n + j`` = component j of agent l;
  ``"cluster_means"`` / ``"cluster_spread"``: row ``i*n + j`` = cluster i;
  ``"cluster_stats"``: the ``N*n`` mean rows, then the ``N*n`` spread rows;
  ``"agents"``: row ``k*n + j`` = component j of agent ``agents[k]``;
* any other :class:`control.TimeResponseData` (e.g.
  ``control.initial_response(closed_loop(...))``, or of an ``interconnect``
  holding the team) is read through its state labels: the agents' states
  are those labelled ``x_<node>[j]`` (or ``<subsystem>_x_<node>[j]``), the
  others are ignored;
* a ``(time, states)`` pair holds the stacked states, **agent-major**: row
  ``l*n + j`` is component j of agent l (the order of ``I_L (x) A`` in
  eq. (4)).

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under
Nonnegative Directed Graphs", Definition 1, eqs. (4), (9), Figs. 3-4.
"""

from dataclasses import dataclass
import numbers

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch
from scipy.ndimage import maximum_filter1d, minimum_filter1d, uniform_filter1d

from ..exceptions import DimensionError, ParameterError, ParameterTypeError
from .._validation import check_int
from ..protocol._signals import agent_state_rows
from ._figure import (TIME_LABEL, ConsensusPlot, artist_keys, cluster_colors, cluster_key,
                      cluster_labels, figure_and_axes, line_array, split_kw)

__all__ = ["plot_trajectories", "plot_cluster_separation", "plot_consensus_groups"]

#: The ``outputs_kind`` values of a ``ConsensusResponse`` (what its rows hold).
OUTPUT_KINDS = ("states", "cluster_means", "cluster_errors", "cluster_spread", "cluster_stats",
                "agents")

#: Markers of :func:`coinciding_styles`, one per cluster (cycled).
_MARKERS = "os^vDP*Xph<>"


def coinciding_styles(N, T, linewidth, *, marks=12, max_clusters=12):
    """Line styles of ``N`` per-cluster curves of ``T`` points that may coincide.

    Merging clusters draw equal curves (each is the other's nearest, or
    their means agree); so that every colour stays visible, earlier curves
    are wider and each curve carries ``marks`` markers shifted by ``i / N``
    of their spacing, interleaved with the other curves' markers.  Above
    ``max_clusters`` plain lines of ``linewidth``.
    """
    if N > max_clusters:
        return [dict(linewidth=linewidth)] * N
    step = max(T // marks, 1)
    return [dict(linewidth=linewidth * (1 + 1.5 * (N - 1 - i) / max(N - 1, 1)),
                 marker=_MARKERS[i % len(_MARKERS)], markersize=3 + 2.5 * (N - 1 - i)
                 / max(N - 1, 1), markevery=(i * step // N, step))
            for i in range(N)]


#: ``envelope="auto"`` draws envelopes when the plotted window holds more
#: than this many oscillation periods (local maxima per line).
AUTO_ENVELOPE_PERIODS = 20


# ---------------------------------------------------------------------------
# reading a response
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class _Curves:
    """What a response holds, as arrays over its time points.

    ``states``: (k, n, T) states of the agents at positions ``agents``
    (every agent for kind "states"), else None; ``means`` and ``spreads``:
    (N, n, T) per cluster, or None when the response does not hold them.
    """

    kind: str
    net: object
    time: np.ndarray
    n: int
    dt: float
    agents: np.ndarray
    states: np.ndarray = None
    means: np.ndarray = None
    spreads: np.ndarray = None

    def cluster_means(self, what):
        """(N, n, T) cluster means, from the states when needed."""
        if self.means is not None:
            return self.means
        if self.kind == "states":
            return _cluster_means(self.states, self.net)
        raise ParameterError(
            f"{what} needs the cluster means, which a response with outputs_kind="
            f"{self.kind!r} does not hold; simulate with outputs='cluster_stats' (or "
            "'cluster_means', or 'states')")


def _raw_rows(response, trace):
    """(time (T,), rows (m, T)) of the data a response holds."""
    if isinstance(response, tuple) and len(response) == 2:
        t, y = response
    elif hasattr(response, "outputs_kind"):
        t, y = response.time, getattr(response, "y", None)
        if y is None:
            y = response.outputs
    elif hasattr(response, "time") and hasattr(response, "states"):
        t = response.time
        y = getattr(response, "x", None)
        if y is None:   # not a control.TimeResponseData: use .states as is
            y = response.states
    else:
        raise ParameterTypeError(
            "response must be a control.TimeResponseData (or have .time and "
            f".states), or a (time, states) pair; got {type(response).__name__}")
    t = np.asarray(t, dtype=float).ravel()
    if y is None:
        raise ParameterError("response has no states (was it computed with return_x?)")
    y = np.asarray(y)
    if y.ndim == 3:
        if trace is None:
            if y.shape[1] != 1:
                raise ParameterError(
                    f"response holds {y.shape[1]} traces; pick one with trace=")
            trace = 0
        y = y[:, trace, :]
    elif trace not in (None, 0):
        raise ParameterError(f"response holds one trace, got trace={trace!r}")
    if y.ndim != 2 or y.shape[1] != t.size:
        raise DimensionError(
            f"states must have shape (nstates, {t.size}) (one column per time "
            f"point), got {y.shape}")
    return t, y


def _response_net(response, net, what):
    if net is None:
        net = getattr(response, "net", None)
    if net is None:
        raise ParameterError(
            f"{what} needs net= (the ClusteredNetwork): only a ConsensusResponse "
            "from simulate carries it")
    if not hasattr(net, "clusters") or not hasattr(net, "n_agents"):
        raise ParameterTypeError(f"net must be a ClusteredNetwork, got {type(net).__name__}")
    return net


def _read_curves(response, net, trace, what):
    """The response as :class:`_Curves`; its kind from ``outputs_kind``."""
    net = _response_net(response, net, what)
    t, y = _raw_rows(response, trace)
    L, N, m = net.n_agents, net.n_clusters, y.shape[0]
    kind = getattr(response, "outputs_kind", None)
    dt = getattr(response, "dt", 0) if kind is not None else 0
    dt = float(dt) if dt not in (None, False) else 0.0
    if kind is None and getattr(response, "state_labels", None) is not None \
            and getattr(response, "x", None) is not None:
        # a python-control response: the agents' states by their labels x_<node>[j]
        rows = agent_state_rows(response.state_labels, net, f"{what}: response")
        return _Curves("states", net, t, rows.shape[1], dt, np.arange(L),
                       states=y[rows.ravel()].reshape(L, rows.shape[1], t.size))
    if kind is None:
        if m == 0 or m % L:
            raise DimensionError(
                f"response has {m} states, not a positive multiple of the {L} agents "
                "of net (a TimeResponseData is read as the stacked states of eq. (4))")
        return _Curves("states", net, t, m // L, dt, np.arange(L),
                       states=y.reshape(L, m // L, t.size))
    if kind not in OUTPUT_KINDS:
        raise ParameterError(f"outputs_kind must be one of {OUTPUT_KINDS}, got {kind!r}")
    n = int(response.n_agent_states)
    agents = (np.asarray(response.agents, dtype=np.intp).ravel() if kind == "agents"
              else np.asarray(net.nonrepresentatives, dtype=np.intp)
              if kind == "cluster_errors" else np.arange(L))
    rows = {"states": L, "agents": agents.size, "cluster_errors": agents.size,
            "cluster_means": N,
            "cluster_spread": N, "cluster_stats": 2 * N}[kind]
    if m != rows * n:
        raise DimensionError(
            f"a response with outputs_kind={kind!r} of a network of {L} agents in "
            f"{N} clusters and {n} states per agent has {rows * n} rows, got {m}")
    Y = y.reshape(rows, n, t.size)
    parts = {"states": dict(states=Y), "agents": dict(states=Y),
             "cluster_errors": dict(states=Y),
             "cluster_means": dict(means=Y), "cluster_spread": dict(spreads=Y),
             "cluster_stats": dict(means=Y[:N], spreads=Y[N:])}[kind]
    return _Curves(kind, net, t, n, dt, agents, **parts)


def _time_mask(t, time_window):
    mask = np.ones(t.size, dtype=bool)
    if time_window is not None:
        t0, t1 = time_window
        if t0 is not None:
            mask &= t >= t0
        if t1 is not None:
            mask &= t <= t1
        if not mask.any():
            raise ParameterError(f"time_window {time_window!r} holds no time point "
                                 f"of the response ({t[0]:g}..{t[-1]:g})")
    return mask


def _components(components, n):
    comps = list(range(n)) if components is None else [int(j) for j in np.atleast_1d(components)]
    if not comps or any(j < 0 or j >= n for j in comps):
        raise ParameterError(f"components must be indices in range({n}), got {components!r}")
    return comps


def _cluster_means(X, net):
    """(N, n, T) means over each cluster's agents of ``X`` (L, n, T)."""
    labels = np.asarray(net.labels)
    sums = np.zeros((net.n_clusters,) + X.shape[1:])
    np.add.at(sums, labels, X)
    return sums / np.bincount(labels, minlength=net.n_clusters)[:, None, None]


# ---------------------------------------------------------------------------
# envelopes of oscillating lines
# ---------------------------------------------------------------------------

def _local_maxima(y):
    """Indices of the strict-left local maxima of every row of ``y``."""
    return [np.flatnonzero((r[1:-1] > r[:-2]) & (r[1:-1] >= r[2:])) + 1 for r in y]


def _oscillation_period(t, Y):
    """Typical time between successive local maxima of the rows of ``Y``
    (the median over the rows that have at least 3), or None when fewer
    than half of the rows oscillate."""
    periods = [float(np.median(np.diff(t[m]))) for m in _local_maxima(Y) if m.size >= 3]
    if len(periods) < max(1, Y.shape[0] / 2):
        return None
    return float(np.median(periods))


def _envelope(lo, hi, width):
    """Running min of ``lo`` and max of ``hi`` over a centred window of
    ``width`` samples, each then averaged over the same window (so that a
    decaying oscillation gives a ramp rather than a staircase).  Within one
    window of either end, where the windows are cut short, the value one
    window in is held, widened to the running extremum itself where that
    lies outside (so the band never cuts off an end)."""
    w = max(int(width), 1)
    out = []
    for y, extremum, wider in ((lo, minimum_filter1d, np.minimum),
                               (hi, maximum_filter1d, np.maximum)):
        raw = extremum(y, w, mode="nearest")
        e = uniform_filter1d(raw, w, mode="nearest")
        h = min(w, (e.size - 1) // 2)
        if h:
            e[:h] = wider(e[h], raw[:h])
            e[-h:] = wider(e[-h - 1], raw[-h:])
        out.append(e)
    return out


def _check_envelope(envelope):
    """The envelope window (s) of ``envelope=`` when it is a length, else None."""
    if envelope is True or envelope is False or (isinstance(envelope, str)
                                                  and envelope == "auto"):
        return None
    if isinstance(envelope, numbers.Real) and np.isfinite(envelope) and envelope > 0:
        return float(envelope)
    raise ParameterError(f"envelope must be True, False, 'auto' or a positive window "
                         f"length (s), got {envelope!r}")


def _envelope_width(tw, Y, envelope, window):
    """Window (samples, seconds) of the envelopes, or None for lines
    (``window``: the length given, else None)."""
    if envelope is False or tw.size < 3:
        return None
    span = float(tw[-1] - tw[0])
    dt = float(np.median(np.diff(tw)))
    if window is None:
        period = _oscillation_period(tw, Y)
        if envelope == "auto" and (period is None
                                   or span < AUTO_ENVELOPE_PERIODS * period):
            return None
        window = period if period is not None else span / 100
    width = int(np.ceil(window / dt)) if dt > 0 else 1
    return (width | 1), window


# ---------------------------------------------------------------------------
# trajectories
# ---------------------------------------------------------------------------

def _panel_series(curves, j, mask):
    """What one panel of component ``j`` draws: (rows (r, T'), cluster of
    each row, half-widths (r, T') or None)."""
    kind, labels = curves.kind, np.asarray(curves.net.labels)
    if kind in ("states", "agents", "cluster_errors"):
        return curves.states[:, j][:, mask], labels[curves.agents], None
    clusters = np.arange(curves.net.n_clusters)
    if kind == "cluster_spread":
        return curves.spreads[:, j][:, mask], clusters, None
    half = curves.spreads[:, j][:, mask] if kind == "cluster_stats" else None
    return curves.means[:, j][:, mask], clusters, half


def _default_ylabel(kind, j, one_based):
    k = j + (1 if one_based else 0)
    return {"states": f"$x_{{{k}l}}(t)$", "agents": f"$x_{{{k}l}}(t)$",
            "cluster_errors": f"$x_{{{k}l}}(t) - x_{{{k}r(l)}}(t)$",
            "cluster_means": f"cluster mean $\\bar x_{{{k}}}(t)$",
            "cluster_stats": f"$\\bar x_{{{k}}}(t)$ ± spread",
            "cluster_spread": f"spread of $x_{{{k}}}$"}[kind]


def _draw_panel(a, tw, Y, owner, half, colors, env, style, linewidth, line_kw):
    """Draw one panel; returns (its Line2D list, its bands, one handle per
    cluster drawn)."""
    kw = dict(line_kw)
    if style["steps"]:
        kw.setdefault("drawstyle", "steps-post")
    step = "post" if kw.get("drawstyle", "").startswith("steps") else None
    lines, bands, handles = [], [], {}
    if env is not None:
        lo_all = Y if half is None else Y - half
        hi_all = Y if half is None else Y + half
        for i in np.unique(owner).tolist():
            rows = owner == i
            lo, hi = _envelope(lo_all[rows].min(axis=0), hi_all[rows].max(axis=0), env[0])
            bands.append(a.fill_between(tw, lo, hi, color=colors[i], alpha=0.07,
                                        linewidth=0, label=f"_band {i}", step=step))
            for edge in (hi, lo):
                (ln,) = a.plot(tw, edge, color=colors[i], linewidth=linewidth,
                               label=f"_envelope {i}", **kw)
                lines.append(ln)
            handles[i] = Patch(facecolor=colors[i], alpha=0.5, edgecolor=colors[i])
        return lines, bands, handles
    for r, i in enumerate(owner.tolist()):
        y = Y[r]
        if style["log"]:
            y = np.where(y > 0, y, np.nan)       # a zero spread has no log
        if half is not None:       # fainter the more bands overlap
            bands.append(a.fill_between(tw, Y[r] - half[r], Y[r] + half[r], color=colors[i],
                                        alpha=float(np.clip(2.0 / len(owner), 0.03, 0.25)),
                                        linewidth=0, label=f"_spread {i}", step=step))
        (ln,) = a.plot(tw, y, color=colors[i], linewidth=linewidth, label=f"_row {r}", **kw)
        lines.append(ln)
        handles.setdefault(i, ln)
    return lines, bands, handles


def plot_trajectories(response, ax=None, *, net=None, components=None, time_window=None,
                      trace=None, envelope="auto", one_based=False, label=None, title=None,
                      legend_loc=None, figsize=None, line_kw=None, cluster_kw=None):
    r"""Plot a response against time, one colour per cluster: Figs. 3-4.

    One panel per state component ``j`` (the paper's ``x_{1l}``,
    ``x_{2l}``), coloured by cluster (:func:`cluster_colors`), with one
    legend entry per cluster (a colour bar of the cluster index above 20
    clusters).  Whatever the response holds (see the module docstring), it
    is drawn as one figure:

    * agents' states (``"states"``; a plain ``TimeResponseData``): one line
      per agent, in its cluster's colour;
    * chosen agents (``"agents"``): one line per chosen agent, in its
      cluster's colour; the legend lists their clusters;
    * cluster means (``"cluster_means"``): one line per cluster;
    * cluster means with spread (``"cluster_stats"``): one line per cluster
      and a band ``mean -+ spread`` around it -- a 10^4-agent run reduced
      by ``simulate(..., outputs="cluster_stats")`` reads as one figure;
    * spreads (``"cluster_spread"``): one line per cluster on a log scale
      (exponential decay to consensus is a straight line; a zero spread,
      e.g. of a one-agent cluster, is not drawn).

    Over a long window (many oscillation periods) lines would blur into a
    solid block, so each cluster is drawn instead as the band between the
    *envelopes* of its lines (for ``"cluster_stats"``, of ``mean -+
    spread``): at every time, the smallest and the largest value over a
    centred window of one oscillation period.  A cluster reaching consensus
    keeps one band; two clusters whose bands coincide oscillate with the
    same amplitude.  A discrete-time response (``dt > 0``) is drawn as
    steps held over each sampling period (``drawstyle="steps-post"``;
    override with ``line_kw={"drawstyle": ...}``).  Axis labels, limits
    and titles of the panels are set on the returned ``axes`` as usual.

    Parameters
    ----------
    response : ConsensusResponse, control.TimeResponseData or (time, states)
        A ``ConsensusResponse`` of :func:`~gcons_control.protocol.simulation.simulate`
        (any ``outputs=``; ``net`` taken from it), a python-control response
        whose agents' states are labelled ``x_<node>[j]`` (as
        :func:`gcons_control.protocol.closedloop.closed_loop` names them;
        other states are ignored), or a ``(time, states)`` pair of stacked
        agent-major states of shape ``(n L, T)``: row ``l*n + j`` is
        component j of agent l (eq. (4)).
    ax : Axes or array_like of Axes, optional
        One axes per plotted component; new stacked panels (shared time
        axis) when None.
    net : ClusteredNetwork, optional
        Default ``response.net``; needed for any other response.
    components : sequence of int, optional
        Components j to plot (zero-based), default all ``range(n)``.
    time_window : (float or None, float or None), optional
        Only plot ``t0 <= t <= t1`` (None: open end); the lines hold only
        those samples.
    trace : int, optional
        Trace to plot when the response holds several.
    envelope : {"auto", True, False} or float
        ``False``: the lines (and bands) themselves.  ``True``: one
        envelope band per cluster, over a window of one oscillation period
        (the median time between successive local maxima of the lines;
        1/100 of the plotted window when they do not oscillate).  A
        positive float: envelopes over a window of that length (s).
        ``"auto"`` (default): envelopes when the plotted window holds more
        than :data:`AUTO_ENVELOPE_PERIODS` (20) oscillation periods, else
        lines.  Spreads (``"cluster_spread"``) are never enveloped.
    one_based : bool
        Paper numbering: clusters ``C1..``, components ``x_{1l}, x_{2l}``.
    label : str or sequence of str, optional
        Legend labels, one per cluster (default :func:`cluster_labels`), as
        python-control's ``label=``.
    title : str, optional
        Figure title (``suptitle``), as in `control.time_response_plot`.
    legend_loc : str, int or False, optional
        As in `control.time_response_plot`: a matplotlib location puts the
        legend inside the first panel; False draws no legend; None
        (default) one legend row above the first panel, one entry per
        cluster drawn (a colour bar of the cluster index above 20 clusters).
    figsize : (float, float), optional
        Size of the new figure (default 6.4 wide, 1.9 per panel + 0.6).
    line_kw : dict, optional
        Keywords of every line (`matplotlib.lines.Line2D`: ``linewidth``,
        default 1.0, ``linestyle``, ``drawstyle``, ``alpha``, ...).
    cluster_kw : dict, optional
        ``cmap``: the cluster colours (:func:`cluster_colors`);
        ``max_drawn``: above this many clusters (default 20) only an
        evenly spaced sample of ``max_drawn`` clusters is drawn (a block
        of hundreds of curves reads as nothing) and the legend's title
        says so; None draws every cluster.  For the spread of every
        cluster, use :func:`plot_cluster_separation` or
        ``outputs="cluster_spread"``.

    Returns
    -------
    ConsensusPlot
        ``lines[p, 0]`` (or shaped like the given ``ax``) lists the Line2D
        of panel p: one per row in row order (agents, chosen agents or
        clusters), or, with envelopes, two per cluster drawn (upper,
        lower) in cluster order.  ``legend`` is the legend or None.
        ``artists``: ``"kind"`` (what was drawn, an ``outputs_kind``),
        ``"components"`` (the j of each panel), ``"clusters"`` (the
        clusters drawn), ``"legend_handles"`` (the artist standing for
        each of them), ``"envelope"`` (bool), ``"envelope_window"``
        (seconds, or None), ``"bands"`` (per panel, the filled bands:
        envelopes, or the ``mean -+ spread`` bands of ``"cluster_stats"``)
        and ``"colorbar"`` (above 20 clusters, else None).

    Raises
    ------
    DimensionError
        The rows do not match the network (a plain response: not a
        multiple of ``net.n_agents``).
    ParameterError
        No ``net`` for a response that does not carry one, a bad component
        index, an empty time window, a wrong number of axes, an unknown
        ``envelope`` (or envelopes asked for spreads), an unknown key of
        ``line_kw`` or ``cluster_kw``.
    ParameterTypeError
        ``response`` is not a time response; ``line_kw`` or ``cluster_kw``
        not a dict.

    See Also
    --------
    plot_cluster_separation, plot_consensus_groups,
    gcons_control.protocol.simulation.simulate, control.time_response_plot

    Notes
    -----
    In the paper: eqs. (4), (9), Figs. 3-4.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np, control
    >>> from gcons_control import paper_network, harmonic_oscillator
    >>> from gcons_control.plotting import plot_trajectories
    >>> net = paper_network(); A, B = harmonic_oscillator()
    >>> K = control.care(A, B, np.eye(2))[2]
    >>> L = np.asarray(net.laplacian)
    >>> Acl = np.kron(np.eye(10), A) - 2.5 * np.kron(L, B @ K)       # eq. (4)
    >>> sys = control.ss(Acl, np.zeros((20, 1)), np.eye(20), 0,
    ...                  states=[f"x_{l}[{j}]" for l in net.nodes for j in range(2)])
    >>> x0 = np.random.default_rng(1).uniform(-1, 1, 20)
    >>> resp = control.initial_response(sys, np.linspace(0, 20, 201), x0)
    >>> out = plot_trajectories(resp, net=net, one_based=True)
    >>> out.axes.shape, len(out.lines[0, 0]), out.artists["kind"]
    ((2, 1), 10, 'states')
    >>> [t.get_text() for t in out.legend.get_texts()]
    ['C1', 'C2', 'C3', 'C4', 'C5']
    >>> out.axes[1, 0].get_xlabel()
    'Time [s]'
    >>> plt.close(out.figure)
    """
    if title is not None and not isinstance(title, str):
        raise ParameterTypeError(f"title must be a string, got {type(title).__name__}")
    line = split_kw(line_kw, "line_kw", {"linewidth": 1.0}, artist_keys(Line2D))
    clus = split_kw(cluster_kw, "cluster_kw", {"cmap": None, "max_drawn": 20}, set())
    max_drawn = clus["max_drawn"]
    window = _check_envelope(envelope)
    curves = _read_curves(response, net, trace, "plot_trajectories")
    net, kind = curves.net, curves.kind
    comps = _components(components, curves.n)
    mask = _time_mask(curves.time, time_window)
    tw = curves.time[mask]
    colors = cluster_colors(net.n_clusters, clus["cmap"])
    cnames = cluster_labels(net, one_based=one_based,
                            labels=[label] if isinstance(label, str) else label)
    if kind == "cluster_spread" and envelope not in (False, "auto"):
        raise ParameterError(f"envelope={envelope!r} does not apply to spreads "
                             "(outputs_kind='cluster_spread', drawn on a log scale)")
    series = [_panel_series(curves, j, mask) for j in comps]
    sample_note = None
    if max_drawn is not None and net.n_clusters > check_int(
            max_drawn, "cluster_kw['max_drawn']", minimum=1):
        keep = np.unique(np.linspace(0, net.n_clusters - 1, max_drawn).round()
                         .astype(np.intp))
        series = [(Y[np.isin(owner, keep)], owner[np.isin(owner, keep)],
                   None if half is None else half[np.isin(owner, keep)])
                  for Y, owner, half in series]
        sample_note = (f"{keep.size} of {net.n_clusters} clusters shown, evenly spaced "
                       "(cluster_kw={'max_drawn': None} draws all)")
    env = None if kind == "cluster_spread" else _envelope_width(
        tw, np.concatenate([Y for Y, _, _ in series]), envelope, window)
    fig, axs = figure_and_axes(ax, len(comps), 1, figsize or (6.4, 0.6 + 1.9 * len(comps)),
                               "plot_trajectories", sharex=True)
    lines = line_array(axs.shape)
    bands, handles = [], {}
    idxs = list(np.ndindex(axs.shape))[:len(comps)]
    style = {"steps": curves.dt > 0, "log": kind == "cluster_spread"}
    for p, (idx, (Y, owner, half)) in enumerate(zip(idxs, series)):
        a = axs[idx]
        lines[idx], panel, h = _draw_panel(a, tw, Y, owner, half, colors, env, style,
                                           line["linewidth"], line["artist"])
        bands.append(panel)
        for i, artist in h.items():
            handles.setdefault(i, artist)
        if style["log"]:
            a.set_yscale("log")
        a.set_ylabel(_default_ylabel(kind, comps[p], one_based))
        a.set_xlim(tw[0], tw[-1])
    axs[idxs[-1]].set_xlabel(TIME_LABEL)
    shown = sorted(handles)
    leg, cbar = (cluster_key(fig, axs, axs[idxs[0]], colors, cnames, handles, shown,
                             legend_loc) if legend_loc is not False else (None, None))
    if sample_note is not None and leg is not None:
        leg.set_title(sample_note, prop={"size": "small"})
    elif sample_note is not None:
        axs[idxs[0]].set_title(sample_note, fontsize="small", loc="left")
    if title is not None:
        fig.suptitle(title)
    return ConsensusPlot(lines, axs, fig, leg, artists={
        "kind": kind, "components": comps, "clusters": shown,
        "legend_handles": [handles[i] for i in shown], "envelope": env is not None,
        "envelope_window": None if env is None else env[1], "bands": bands,
        "colorbar": cbar})


# ---------------------------------------------------------------------------
# separation of the clusters on a log scale
# ---------------------------------------------------------------------------

def _separations(M):
    """(N, T) distance from each cluster mean to the nearest other, for
    means ``M`` (N, n, T); O(N n T) memory."""
    N = M.shape[0]
    sep = np.empty((N, M.shape[2]))
    for i in range(N):
        d = np.sqrt(((M - M[i]) ** 2).sum(axis=1))               # (N, T)
        d[i] = np.inf
        sep[i] = d.min(axis=0)
    return sep


def _spread_norms(curves, M, mask):
    """(N, T) spread of each cluster, or None when the response has none:
    ``max_{l in C_i} ||x_l - xbar_i||_2`` from states, the 2-norm over the
    components of the recorded per-component spreads otherwise."""
    if curves.kind == "states":
        X = curves.states[..., mask]
        dev = np.sqrt(((X - M[np.asarray(curves.net.labels)]) ** 2).sum(axis=1))
        out = np.zeros((curves.net.n_clusters, dev.shape[1]))
        np.maximum.at(out, np.asarray(curves.net.labels), dev)
        return out
    if curves.spreads is None:
        return None
    return np.sqrt((curves.spreads[..., mask] ** 2).sum(axis=1))


def _check_rates(rates):
    ref = {}
    for name, r in dict(rates or {}).items():
        try:
            ref[str(name)] = float(r)
        except (TypeError, ValueError):
            raise ParameterError(f"rates[{name!r}] must be a number, got {r!r}") from None
        if not np.isfinite(ref[str(name)]):
            raise ParameterError(f"rates[{name!r}] must be finite, got {r!r}")
    return ref


def plot_cluster_separation(response, ax=None, *, net=None, time_window=None,
                            spread=None, rates=None, trace=None, one_based=False,
                            cmap=None, labels=None, legend=True, legend_loc="lower left",
                            xlabel=TIME_LABEL, linewidth=1.2, figsize=None):
    r"""How far apart the clusters are, against time, on a log scale.

    For every cluster ``i`` (solid line, its colour): the distance
    ``min_{k != i} ||xbar_i(t) - xbar_k(t)||_2`` from its consensus state
    ``xbar_i`` (the mean of its agents' states) to the nearest other
    cluster's.  It tends to 0 when cluster ``i`` merges with another into
    one group and stays away from 0 when its group is its own.  With
    ``spread``, also (dashed) the intra-cluster spread, which tends to 0
    under group consensus (Definition 1): ``max_{l in C_i} ||x_l(t) -
    xbar_i(t)||_2`` from states; from a ``"cluster_stats"`` response the
    2-norm over the components of its per-component spreads (for
    ``spread="max"`` an upper bound of the former, for ``"rms"`` the rms
    distance).  Exponential decays are straight lines; their slopes are
    the decay rates of the modes (``modal_stability``), which ``rates``
    can draw for comparison.  Long horizons stay readable: the oscillation
    of the agents cancels out of these distances.

    Parameters
    ----------
    response : ConsensusResponse, control.TimeResponseData or (time, states)
        Anything that holds the cluster means: states (as for
        :func:`plot_trajectories`), or a ``ConsensusResponse`` with
        ``outputs_kind`` ``"cluster_means"`` or ``"cluster_stats"``.
    ax : Axes, optional
    net : ClusteredNetwork, optional
        At least two clusters; default ``response.net``.
    time_window : (float or None, float or None), optional
    spread : bool, optional
        Draw the intra-cluster spreads (dashed).  Default: when the
        response holds them (not for ``"cluster_means"``).
    rates : mapping {label: rate}, optional
        Reference lines ``c exp(-rate t)`` (grey, each its own dash
        pattern and shade), each anchored at the largest plotted value at
        the first time point; e.g. ``{"inter-cluster modes": 0.062}``.
    legend_loc : str
        Location of the legend in the axes, or ``"outside"``: to the right
        of the axes, clear of the curves.
    trace, one_based, cmap, labels, legend, xlabel, linewidth, figsize
        As in :func:`plot_trajectories`.  Up to 12 clusters, earlier
        clusters are drawn wider, so that two clusters at the same distance
        from each other (merging ones) both stay visible.

    Returns
    -------
    ConsensusPlot
        ``artists``: ``"separation"`` and ``"spread"`` (one Line2D per
        cluster, cluster order; ``spread`` empty when not drawn),
        ``"rates"`` (Line2D list).  ``ydata`` of ``separation[i]`` is the
        distance above at the plotted times.

    Raises
    ------
    DimensionError
        The rows do not match the network.
    ParameterError
        The response does not hold the cluster means (``"cluster_spread"``,
        chosen ``"agents"``) or, with ``spread=True``, the spreads
        (``"cluster_means"``): the message names the ``outputs=`` that
        does; fewer than two clusters; an empty time window; a rate that
        is not a finite number; no ``net``.

    See Also
    --------
    plot_trajectories, gcons_control.protocol.modal.modal_stability

    Notes
    -----
    In the paper: Definition 1, eqs. (9), (24), Theorem 3.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> import gcons_control as gc
    >>> from gcons_control.plotting import plot_cluster_separation
    >>> net = gc.paper_network(); A, B = gc.harmonic_oscillator()
    >>> K, _, _ = gc.consensus_gain(A, B)
    >>> x0 = gc.random_initial_state(net, 2, seed=1)
    >>> resp = gc.simulate(A, B, K, net, 2.5, np.linspace(0, 60, 601), x0)
    >>> out = plot_cluster_separation(resp, net=net, one_based=True)
    >>> len(out.artists["separation"]), out.axes[0, 0].get_yscale()
    (5, 'log')
    >>> plt.close(out.figure)
    """
    curves = _read_curves(response, net, trace, "plot_cluster_separation")
    net = curves.net
    N = net.n_clusters
    if N < 2:
        raise ParameterError("plot_cluster_separation needs at least two clusters, "
                             f"net has {N}")
    mask = _time_mask(curves.time, time_window)
    tw = curves.time[mask]
    ref = _check_rates(rates)
    M = curves.cluster_means("plot_cluster_separation")[..., mask]      # (N, n, T)
    sep = _separations(M)
    spreads = None if spread is False else _spread_norms(curves, M, mask)
    if spread and spreads is None:
        raise ParameterError(
            f"spread=True needs the intra-cluster spreads, which a response with "
            f"outputs_kind={curves.kind!r} does not hold; simulate with "
            "outputs='cluster_stats' (or 'states')")
    colors = cluster_colors(N, cmap)
    cnames = cluster_labels(net, one_based=one_based, labels=labels)
    fig, axs = figure_and_axes(ax, 1, 1, figsize or (6.4, 3.4), "plot_cluster_separation")
    a = axs[0, 0]
    lines = line_array(axs.shape)
    sep_lines, spread_lines, rate_lines = [], [], []
    styles = coinciding_styles(N, tw.size, linewidth)
    for i in range(N):
        (ln,) = a.plot(tw, sep[i], color=colors[i], **styles[i],
                       label=f"{cnames[i]}: to nearest cluster")
        sep_lines.append(ln)
        if spreads is not None:
            (ln,) = a.plot(tw, spreads[i], color=colors[i], linewidth=0.8 * linewidth,
                           linestyle="--", label=f"_{cnames[i]} spread")
            spread_lines.append(ln)
    vals = np.concatenate([sep.ravel()] + ([] if spreads is None else [spreads.ravel()]))
    vals = vals[np.isfinite(vals) & (vals > 0)]
    top = float(vals.max()) if vals.size else 1.0
    styles = [(":", "0.1"), ("-.", "0.45"), ((0, (6, 2)), "0.3"), ((0, (1, 3)), "0.6")]
    for k, (name, r) in enumerate(ref.items()):
        dash, shade = styles[k % len(styles)]
        (ln,) = a.plot(tw, top * np.exp(-r * (tw - tw[0])), color=shade, linestyle=dash,
                       linewidth=1.4, label=f"exp(-{r:.3g} t): {name}")
        rate_lines.append(ln)
    lines[0, 0] = sep_lines + spread_lines + rate_lines
    a.set_yscale("log")
    if vals.size:
        a.set_ylim(max(float(vals.min()), top * 1e-12) / 3, top * 3)
    a.set_xlim(tw[0], tw[-1])
    a.set_xlabel(xlabel)
    a.set_ylabel("distance")
    a.set_title("consensus state to the nearest other cluster's (solid)"
                + (", intra-cluster spread (dashed)" if spreads is not None else ""),
                fontsize="medium")
    leg = None
    if legend:
        handles = sep_lines + rate_lines
        where = (dict(loc="upper left", bbox_to_anchor=(1.01, 1.0), ncol=1)
                 if legend_loc == "outside" else
                 dict(loc=legend_loc, ncol=2 if len(handles) > 4 else 1))
        leg = a.legend(handles, [h.get_label().replace(": to nearest cluster", "")
                                 for h in handles], fontsize="small", **where)
    return ConsensusPlot(lines, axs, fig, leg, artists={
        "separation": sep_lines, "spread": spread_lines, "rates": rate_lines})


# ---------------------------------------------------------------------------
# consensus groups at one instant
# ---------------------------------------------------------------------------

def _group_colors(groups, n_clusters, cmap):
    """Each group in the colour of its first (smallest) cluster."""
    colors = cluster_colors(n_clusters, cmap)
    out = np.empty((n_clusters, 4))
    for g in groups:
        out[list(g)] = colors[min(g)]
    return out


def plot_consensus_groups(result, ax=None, *, net=None, components=(0, 1),
                          one_based=False, labels=None, cmap=None, legend=True,
                          legend_loc="best", figsize=None):
    r"""The consensus state of every cluster at one instant, by group.

    Draws ``result.cluster_states`` (the mean of each cluster's agents,
    from :func:`~gcons_control.protocol.simulation.consensus_groups`): for
    ``n >= 2`` state components, one point per cluster in the plane of two
    components, with a dashed circle of radius its intra-cluster error
    ``max_{l in C_i} ||x_l - xbar_i||`` (every agent of the cluster lies in
    it); for ``n = 1``, one point per cluster against its name with an
    error bar.  Clusters of one group share its colour (that of its first
    cluster in :func:`cluster_colors`) and one label listing them; the
    legend gives each group's largest intra-cluster error.  Groups found
    from a reduced response without spreads (``outputs="cluster_means"``)
    have no intra-cluster errors (None or NaN): the points are drawn
    without circles, and the title and legend say that the errors are not
    in the response.  The title is the result's verdict
    (``ConsensusGroups.headline``: NO group consensus first when
    intra-cluster consensus fails, and the growth of the state norm over a
    response).  ``ConsensusGroups.plot()`` delegates here.

    Parameters
    ----------
    result : ConsensusGroups
        Groups, cluster states and (possibly unknown) intra-cluster errors
        at one instant.
    ax : Axes, optional
    net : ClusteredNetwork, optional
        Names the clusters as :func:`cluster_labels` does (default names
        ``C0, C1, ...`` or ``C1, ...`` with ``one_based``).
    components : (int, int)
        The two state components drawn when ``n >= 2`` (zero-based).
    one_based : bool
        Paper numbering of clusters and components.
    labels : sequence of str, optional
        Cluster names (override ``net``).
    cmap, legend, legend_loc, figsize
        Cluster colours (:func:`cluster_colors`), a legend (one entry per
        group) at ``legend_loc``, the size of a new figure.

    Returns
    -------
    ConsensusPlot
        ``artists``: ``"states"`` (PathCollection, offset i = cluster i's
        drawn state), ``"errors"`` (one Circle per cluster, radius its
        intra-cluster error, None where it is unknown; or the
        ErrorbarContainer for ``n = 1``),
        ``"group_labels"`` (one Text per group) and ``"groups"``.

    Raises
    ------
    ParameterTypeError
        ``result`` is not a ConsensusGroups.
    ParameterError
        ``components`` not two distinct indices of the state, wrong number
        of ``labels``.

    See Also
    --------
    gcons_control.protocol.groups.consensus_groups, plot_trajectories

    Notes
    -----
    In the paper: Definition 1 (group consensus at one instant), Figs. 3-4.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork, consensus_groups
    >>> from gcons_control.plotting import plot_consensus_groups
    >>> W = np.zeros((4, 4))
    >>> W[1, 0] = W[3, 2] = 1.0; W[2, 0] = W[3, 0] = 0.5
    >>> net = ClusteredNetwork(W, [(0, 1), (2, 3)])
    >>> cg = consensus_groups([[1.0, 0.0], [1.0, 0.0], [0.0, 2.0], [0.0, 2.2]], net)
    >>> out = plot_consensus_groups(cg, net=net, one_based=True)
    >>> out.artists["states"].get_offsets().tolist()
    [[1.0, 0.0], [0.0, 2.1]]
    >>> [round(float(c.get_radius()), 3) for c in out.artists["errors"]]
    [0.0, 0.1]
    >>> [t.get_text() for t in out.artists["group_labels"]]
    ['C1', 'C2']
    >>> plt.close(out.figure)
    """
    need = ("groups", "cluster_states", "intra_cluster_errors", "headline")
    if not all(hasattr(result, k) for k in need):
        raise ParameterTypeError("result must be a ConsensusGroups (from consensus_groups), "
                                 f"got {type(result).__name__}")
    S = np.atleast_2d(np.asarray(result.cluster_states, dtype=float))
    N, n = S.shape
    err = (np.full(N, np.nan) if result.intra_cluster_errors is None
           else np.asarray(result.intra_cluster_errors, dtype=float).ravel())
    known = np.isfinite(err)
    groups = tuple(tuple(int(i) for i in g) for g in result.groups)
    if labels is not None or net is None:
        if labels is None:
            off = 1 if one_based else 0
            labels = [f"C{i + off}" for i in range(N)]
        names = [str(s) for s in labels]
        if len(names) != N:
            raise ParameterError(f"labels must have one entry per cluster ({N}), "
                                 f"got {len(names)}")
    else:
        names = cluster_labels(net, one_based=one_based)
    colors = _group_colors(groups, N, cmap)
    off = 1 if one_based else 0
    fig, axs = figure_and_axes(ax, 1, 1, figsize or (4.8, 4.2), "plot_consensus_groups")
    a = axs[0, 0]
    lines = line_array(axs.shape)
    if n >= 2:
        c = [int(j) for j in components]
        if len(c) != 2 or c[0] == c[1] or any(j < 0 or j >= n for j in c):
            raise ParameterError(f"components must be two distinct indices in range({n}), "
                                 f"got {components!r}")
        P = S[:, c]
        errors = []
        for i in range(N):
            circ = None
            if known[i]:
                circ = Circle(tuple(P[i]), err[i], fill=False, linestyle="--",
                              linewidth=1.0, edgecolor=colors[i], zorder=2)
                a.add_patch(circ)
                lines[0, 0].append(circ)
            errors.append(circ)
        a.set_xlabel(f"$\\bar x_{{{c[0] + off}}}$")
        a.set_ylabel(f"$\\bar x_{{{c[1] + off}}}$")
        a.set_aspect("equal", adjustable="datalim")
    else:
        P = np.column_stack([np.arange(N, dtype=float), S[:, 0]])
        errors = a.errorbar(P[:, 0], P[:, 1], yerr=np.where(known, err, 0.0), fmt="none",
                            ecolor=colors, capsize=4, zorder=2)
        a.set_xticks(np.arange(N), names)
        a.set_ylabel(f"$\\bar x_{{{off}}}$" if one_based else "$\\bar x_0$")
    pts = a.scatter(P[:, 0], P[:, 1], s=60, c=colors, edgecolors="0.1", linewidths=0.8,
                    zorder=3)
    lines[0, 0].insert(0, pts)
    texts, handles = [], []
    for g in groups:
        xy = P[list(g)].mean(axis=0)
        texts.append(a.annotate(", ".join(names[i] for i in g), xy, xytext=(7, 7),
                                textcoords="offset points", fontsize="small",
                                color=colors[g[0]], zorder=4))
        g_err = err[list(g)]
        what = (f"error {float(g_err.max()):.2g}" if np.isfinite(g_err).all()
                else "error not in the response")
        handles.append(Patch(facecolor=colors[g[0]], edgecolor="0.1",
                             label=f"{{{','.join(names[i] for i in g)}}}: {what}"))
    lines[0, 0] += texts
    note = "" if known.all() else "\n(intra-cluster errors not in the response)"
    a.set_title(result.headline(brief=True) + note, fontsize="medium")
    a.margins(0.15)
    leg = a.legend(handles=handles, loc=legend_loc, fontsize="small") if legend else None
    return ConsensusPlot(lines, axs, fig, leg, artists={
        "states": pts, "errors": errors, "group_labels": texts, "groups": groups})
