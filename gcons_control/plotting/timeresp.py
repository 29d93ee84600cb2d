r"""Time responses: agent trajectories, cluster separation, consensus groups.

What a response holds is read from it, never from its signal labels: a
``ConsensusResponse`` (from ``simulate``) says it with ``outputs_kind`` and
carries ``net``, ``agents``, ``n_agent_states`` and ``dt``; any other
:class:`control.TimeResponseData` is read through its state labels
``x_<node>[j]`` (or ``<subsystem>_x_<node>[j]``; other states are ignored); a
``(time, states)`` pair holds the stacked states, agent-major (row ``l*n + j``
is component j of agent l, the order of ``I_L (x) A`` in eq. (4)).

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
from .._validation import check_int, check_real
from ..protocol._signals import NONLINEAR_OUTPUTS, OUTPUT_KINDS as _LINEAR, agent_state_rows
from ._figure import (TIME_LABEL, ConsensusPlot, artist_keys, cluster_colors, cluster_key,
                      cluster_labels, figure_and_axes, legend_loc_of, line_array,
                      names_or_label, place_legend, set_title, single_axes, split_kw)

__all__ = ["plot_trajectories", "plot_cluster_separation", "plot_consensus_groups"]

#: The ``outputs_kind`` values of a ``ConsensusResponse`` (what its rows hold).
OUTPUT_KINDS = _LINEAR + NONLINEAR_OUTPUTS + ("agents",)

#: Markers of :func:`coinciding_styles`, one per cluster (cycled).
_MARKERS = "os^vDP*Xph<>"


def coinciding_styles(N, T, linewidth, *, marks=12, max_clusters=12):
    """Line styles of ``N`` per-cluster curves of ``T`` points that may coincide:
    earlier curves wider, with interleaved markers (plain lines above
    ``max_clusters``)."""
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


@dataclass(frozen=True)
class _Curves:
    """A response's ``states`` (k, n, T) of ``agents``, ``means``, ``spreads`` (N, n, T) or None."""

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
            "cluster_means": N, "cluster_spread": N, "cluster_stats": 2 * N}[kind]
    if m != rows * n:
        raise DimensionError(
            f"a response with outputs_kind={kind!r} of a network of {L} agents in "
            f"{N} clusters and {n} states per agent has {rows * n} rows, got {m}")
    Y = y.reshape(rows, n, t.size)
    parts = {"cluster_means": dict(means=Y), "cluster_spread": dict(spreads=Y),
             "cluster_stats": dict(means=Y[:N], spreads=Y[N:])}.get(kind, dict(states=Y))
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


def _oscillation_period(t, Y):
    """Median time between local maxima of ``Y``'s rows; None if under half oscillate."""
    maxima = (np.flatnonzero((r[1:-1] > r[:-2]) & (r[1:-1] >= r[2:])) + 1 for r in Y)
    periods = [float(np.median(np.diff(t[m]))) for m in maxima if m.size >= 3]
    return None if len(periods) < max(1, Y.shape[0] / 2) else float(np.median(periods))


def _envelope(lo, hi, width):
    """Running min of ``lo``, max of ``hi`` over ``width`` samples, each averaged likewise."""
    # averaging turns a decaying oscillation's staircase into a ramp; within
    # one window of either end the value one window in is held, widened to
    # the running extremum where that lies outside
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
    """Window (samples, seconds) of the envelopes, or None for lines."""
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


def _panel_series(curves, j, mask):
    """(rows, cluster of each row, half-widths or None) of component ``j``."""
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
    """Draw one panel: (its Line2D list, its bands, a handle per cluster)."""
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
    r"""Plot a response against time, one colour per cluster (Figs. 3-4).

    One panel per state component, one legend entry per cluster (a colour bar above
    20): a line per agent, or per cluster for means (with a band ``mean -+ spread``
    for ``"cluster_stats"``) and spreads (log scale).  Over many oscillation periods a
    cluster is the band between its envelopes; discrete time is drawn as steps.

    Parameters
    ----------
    response : ConsensusResponse, control.TimeResponseData or (time, states)
        A ``ConsensusResponse`` of :func:`~gcons_control.protocol.simulation.simulate`
        (any ``outputs=``), a python-control response whose agents' states
        are labelled ``x_<node>[j]``, or a ``(time, states)`` pair of stacked
        agent-major states of shape ``(n L, T)`` (eq. (4)).
    ax : Axes or array_like of Axes, optional
        One axes per plotted component; new stacked panels when None.
    net : ClusteredNetwork, optional
        Default ``response.net``; needed for any other response.
    components : sequence of int, optional
        Components j to plot (zero-based), default all.
    time_window : (float or None, float or None), optional
        Only plot ``t0 <= t <= t1`` (None: open end).
    trace : int, optional
        Trace to plot when the response holds several.
    envelope : {"auto", True, False} or float
        ``False``: the lines; ``True``: one envelope band per cluster over a
        window of one oscillation period; a float: over a window of that
        length (s); ``"auto"``: envelopes when the window holds more than
        :data:`AUTO_ENVELOPE_PERIODS` (20) periods.  Never for spreads.
    one_based : bool
        Paper numbering: clusters ``C1..``, components ``x_{1l}, x_{2l}``.
    label : str or sequence of str, optional
        Cluster names, one per cluster (default :func:`cluster_labels`).
    title : str, optional
        Figure title (``suptitle``).
    legend_loc : str, int or bool, optional
        A matplotlib location inside the first panel; False: no legend;
        None or True: one legend row above the first panel.
    figsize : (float, float), optional
    line_kw : dict, optional
        `matplotlib.lines.Line2D` keywords of every line (``linewidth`` default 1.0).
    cluster_kw : dict, optional
        ``cmap`` (:func:`cluster_colors`); ``max_drawn``: above this many
        clusters (default 20; None: all) an evenly spaced sample is drawn,
        as the legend's title says.

    Returns
    -------
    ConsensusPlot
        ``lines[p, 0]``: the Line2D of panel p, one per row (or, with envelopes, upper
        and lower per cluster drawn).  ``artists``: ``"kind"``, ``"components"``,
        ``"clusters"`` (drawn), ``"legend_handles"``, ``"envelope"`` (bool),
        ``"envelope_window"`` (s or None), ``"bands"`` (per panel) and ``"colorbar"``.

    Raises
    ------
    DimensionError
        The rows do not match the network.
    ParameterError
        No ``net``, a bad component, an empty time window, a wrong number of axes, a bad
        ``envelope``, an unknown key of ``line_kw`` or ``cluster_kw``.
    ParameterTypeError
        ``response`` is not a time response; ``line_kw``, ``cluster_kw`` not
        dicts; ``title`` not a string.

    See Also
    --------
    plot_cluster_separation, plot_consensus_groups,
    gcons_control.protocol.simulation.simulate, control.time_response_plot

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> import gcons_control as gc
    >>> from gcons_control.plotting import plot_trajectories
    >>> net = gc.paper_network(); A, B = gc.harmonic_oscillator()
    >>> K, _, _ = gc.consensus_gain(A, B)
    >>> x0 = gc.random_initial_state(net, 2, seed=1)
    >>> resp = gc.simulate(A, B, K, net, 2.5, np.linspace(0, 20, 201), x0)
    >>> out = plot_trajectories(resp, one_based=True)
    >>> out.axes.shape, len(out.lines[0, 0]), out.artists["kind"]
    ((2, 1), 10, 'states')
    >>> [t.get_text() for t in out.legend.get_texts()]
    ['C1', 'C2', 'C3', 'C4', 'C5']
    >>> plt.close(out.figure)
    """
    loc = legend_loc_of(legend_loc, title, "above")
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
    cnames = cluster_labels(net, one_based=one_based, label=label)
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
                             None if loc == "above" else loc)
                 if loc is not None else (None, None))
    if sample_note is not None and leg is not None:
        leg.set_title(sample_note, prop={"size": "small"})
    elif sample_note is not None:
        axs[idxs[0]].set_title(sample_note, fontsize="small", loc="left")
    if title is not None:                       # python-control's: the suptitle
        fig.suptitle(title)
    return ConsensusPlot(lines, axs, fig, leg, artists={
        "kind": kind, "components": comps, "clusters": shown,
        "legend_handles": [handles[i] for i in shown], "envelope": env is not None,
        "envelope_window": None if env is None else env[1], "bands": bands,
        "colorbar": cbar})


def _separations(M):
    """(N, T) distance from each cluster mean of ``M`` (N, n, T) to the nearest other."""
    N = M.shape[0]
    sep = np.empty((N, M.shape[2]))
    for i in range(N):
        d = np.sqrt(((M - M[i]) ** 2).sum(axis=1))               # (N, T)
        d[i] = np.inf
        sep[i] = d.min(axis=0)
    return sep


def _spread_norms(curves, M, mask):
    """(N, T) spread of each cluster (None when the response has none)."""
    if curves.kind == "states":
        X = curves.states[..., mask]
        dev = np.sqrt(((X - M[np.asarray(curves.net.labels)]) ** 2).sum(axis=1))
        out = np.zeros((curves.net.n_clusters, dev.shape[1]))
        np.maximum.at(out, np.asarray(curves.net.labels), dev)
        return out
    return (None if curves.spreads is None
            else np.sqrt((curves.spreads[..., mask] ** 2).sum(axis=1)))


def plot_cluster_separation(response, ax=None, *, net=None, time_window=None,
                            spread=None, rates=None, trace=None, one_based=False,
                            label=None, title=None, legend_loc=None, figsize=None,
                            line_kw=None, cluster_kw=None):
    r"""How far apart the clusters are, against time, on a log scale.

    Solid, per cluster ``i``: ``min_{k != i} ||xbar_i(t) - xbar_k(t)||_2`` from its
    mean state to the nearest other cluster's (0 when it merges into a group).  Dashed,
    with ``spread``: ``max_{l in C_i} ||x_l - xbar_i||_2`` (0 under group consensus,
    Definition 1; from ``"cluster_stats"``, the 2-norm of its spreads).  ``rates``
    draws exponential decays for comparison.

    Parameters
    ----------
    response : ConsensusResponse, control.TimeResponseData or (time, states)
        States (as for :func:`plot_trajectories`), or a ``ConsensusResponse``
        with ``outputs_kind`` ``"cluster_means"`` or ``"cluster_stats"``.
    ax : Axes, optional
    net : ClusteredNetwork, optional
        At least two clusters; default ``response.net``.
    time_window : (float or None, float or None), optional
    spread : bool, optional
        Draw the intra-cluster spreads; default: when the response holds them.
    rates : mapping {label: rate}, optional
        Reference lines ``c exp(-rate t)`` anchored at the largest plotted
        value, e.g. ``{"inter-cluster modes": 0.062}``.
    trace, one_based, label, figsize, cluster_kw
        As in :func:`plot_trajectories` (``cluster_kw``: ``cmap``).
    title : str, optional
        Axes title (default: what the lines are).
    legend_loc : str, int or bool, optional
        Default ``"lower left"``; ``"outside"``: right of the axes; False: none.
    line_kw : dict, optional
        `matplotlib.lines.Line2D` keywords of the separation lines (``linewidth``
        default 1.2, the last cluster's; earlier clusters' lines are wider, up to 2.5
        times, so coinciding curves stay visible; the spreads are 0.8 times as wide).

    Returns
    -------
    ConsensusPlot
        ``artists``: ``"separation"`` and ``"spread"`` (one Line2D per
        cluster; ``spread`` empty when not drawn) and ``"rates"``.

    Raises
    ------
    DimensionError
        The rows do not match the network.
    ParameterError
        The response lacks the cluster means (or, with ``spread=True``, the
        spreads); fewer than two clusters; an empty time window; a rate that
        is not finite; no ``net``; an unknown style key.
    ParameterTypeError
        A rate that is not a real number.

    See Also
    --------
    plot_trajectories, gcons_control.protocol.modal.modal_stability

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
    line = split_kw(line_kw, "line_kw", {"linewidth": 1.2}, artist_keys(Line2D))
    clus = split_kw(cluster_kw, "cluster_kw", {"cmap": None}, set())
    loc = legend_loc_of(legend_loc, title, "lower left")
    linewidth = line["linewidth"]
    mask = _time_mask(curves.time, time_window)
    tw = curves.time[mask]
    ref = {str(k): check_real(r, f"rates[{k!r}]") for k, r in dict(rates or {}).items()}
    M = curves.cluster_means("plot_cluster_separation")[..., mask]      # (N, n, T)
    sep = _separations(M)
    spreads = None if spread is False else _spread_norms(curves, M, mask)
    if spread and spreads is None:
        raise ParameterError(
            f"spread=True needs the intra-cluster spreads, which a response with "
            f"outputs_kind={curves.kind!r} does not hold; simulate with "
            "outputs='cluster_stats' (or 'states')")
    colors = cluster_colors(N, clus["cmap"])
    cnames = cluster_labels(net, one_based=one_based, label=label)
    fig, axs, a, lines = single_axes(ax, figsize or (6.4, 3.4), "plot_cluster_separation")
    sep_lines, spread_lines, rate_lines = [], [], []
    styles = coinciding_styles(N, tw.size, linewidth)
    for i in range(N):
        (ln,) = a.plot(tw, sep[i], **{"color": colors[i], **styles[i], **line["artist"]},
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
    a.set_xlabel(TIME_LABEL)
    a.set_ylabel("distance")
    set_title(fig, axs, title, "consensus state to the nearest other cluster's (solid)"
              + (", intra-cluster spread (dashed)" if spreads is not None else ""),
              fontsize="medium")
    handles = sep_lines + rate_lines
    leg = place_legend(a, loc, handles, [h.get_label().replace(": to nearest cluster", "")
                                         for h in handles], fontsize="small",
                       ncol=2 if len(handles) > 4 and loc != "outside" else 1)
    return ConsensusPlot(lines, axs, fig, leg, artists={
        "separation": sep_lines, "spread": spread_lines, "rates": rate_lines})


def plot_consensus_groups(result, ax=None, *, net=None, components=(0, 1),
                          one_based=False, label=None, title=None, legend_loc=None,
                          figsize=None, cluster_kw=None):
    r"""The consensus state of every cluster at one instant, by group.

    A point per cluster in the plane of two components, circled by its intra-cluster
    error ``max_{l in C_i} ||x_l - xbar_i||`` (Definition 1); for ``n = 1`` an error
    bar.  A group has its first cluster's colour and one label; errors the response
    lacks are not drawn (the title says so).  Default title: the result's verdict.

    Parameters
    ----------
    result : ConsensusGroups
        From :func:`~gcons_control.protocol.groups.consensus_groups`.
    ax : Axes, optional
    net : ClusteredNetwork, optional
        Names the clusters as :func:`cluster_labels` does.
    components : (int, int)
        The two state components drawn when ``n >= 2`` (zero-based).
    one_based, label, title, figsize
        As in :func:`plot_cluster_separation`.
    legend_loc : str, int or bool, optional
        One entry per group; default ``"best"``; False: no legend.
    cluster_kw : dict, optional
        ``cmap``: the cluster colours (:func:`cluster_colors`).

    Returns
    -------
    ConsensusPlot
        ``artists``: ``"states"`` (PathCollection, offset i = cluster i), ``"errors"``
        (one Circle per cluster, None where unknown; or the ErrorbarContainer for ``n =
        1``), ``"group_labels"`` (one Text per group) and ``"groups"``.

    Raises
    ------
    ParameterTypeError
        ``result`` is not a ConsensusGroups.
    ParameterError
        ``components`` not two distinct indices of the state, a wrong number
        of ``label`` entries, an unknown ``cluster_kw`` key.

    See Also
    --------
    gcons_control.protocol.groups.consensus_groups, plot_trajectories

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
    names = names_or_label(N, None if net is None else tuple(net.cluster_names),
                           one_based, label)
    clus = split_kw(cluster_kw, "cluster_kw", {"cmap": None}, set())
    loc = legend_loc_of(legend_loc, title, "best")
    base, colors = cluster_colors(N, clus["cmap"]), np.empty((N, 4))
    for g in groups:                          # a group in its first cluster's colour
        colors[list(g)] = base[min(g)]
    off = 1 if one_based else 0
    c = [int(j) for j in components] if n >= 2 else []
    if n >= 2 and (len(c) != 2 or c[0] == c[1] or any(j < 0 or j >= n for j in c)):
        raise ParameterError(f"components must be two distinct indices in range({n}), "
                             f"got {components!r}")
    fig, axs, a, lines = single_axes(ax, figsize or (4.8, 4.2), "plot_consensus_groups")
    if n >= 2:
        P = S[:, c]
        errors = [Circle(tuple(P[i]), err[i], fill=False, linestyle="--", linewidth=1.0,
                         edgecolor=colors[i], zorder=2) if known[i] else None for i in range(N)]
        for circ in (c for c in errors if c is not None):
            a.add_patch(circ)
            lines[0, 0].append(circ)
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
    set_title(fig, axs, title, result.headline(brief=True) + note, fontsize="medium")
    a.margins(0.15)
    leg = place_legend(a, loc, handles=handles, fontsize="small") if loc is not None else None
    return ConsensusPlot(lines, axs, fig, leg, artists={
        "states": pts, "errors": errors, "group_labels": texts, "groups": groups})
