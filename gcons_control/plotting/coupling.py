r"""Coupling sets: consensus regions, patterns against delta, admissible couplings.

The computation objects' ``.plot()`` methods call these functions, so the
computation modules never import matplotlib.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs".

Z. Li, Z. Duan, G. Chen and L. Huang, "Consensus of multiagent systems and
synchronization of complex networks: a unified viewpoint", IEEE Trans.
Circuits Syst. I, 57(1):213-224, 2010.

K. Hengster-Movric, K. You, F. L. Lewis and L. Xie, "Synchronization of
discrete-time multi-agent systems on graphs using Riccati design",
Automatica 49(2):414-423, 2013.
"""

import math

import numpy as np

from ..exceptions import ParameterError
from .._validation import check_delta, check_positive
from ._figure import (ConsensusPlot, figure_and_axes, legend_loc_of, line_array,
                      place_legend, set_title, single_axes)

__all__ = ["plot_consensus_region", "plot_pattern_vs_coupling", "plot_admissible_coupling",
           "plot_coupling_vs_sampling"]


def _overlay_points(net, delta):
    from ..graph import spectral

    red = (spectral.eigenvalues(net, "reduced") if net.nonrepresentatives.size
           else np.zeros(0, complex))
    quo = spectral.eigenvalues(net, "quotient")
    return delta * np.asarray(red, complex), delta * np.asarray(quo, complex)


def plot_consensus_region(region, ax=None, *, net=None, delta=None, regrid=True,
                          color="tab:green", alpha=0.3, boundary=True, title=None,
                          legend_loc=None, figsize=None):
    r"""Draw a consensus region, its boundary and ``delta sigma`` overlays.

    The region ``{sigma : A - sigma BK Hurwitz}`` (Li et al. 2010; Schur in
    discrete time); with ``net`` and ``delta``, ``delta sigma(L-hat)``
    (crosses, group consensus iff all inside, Theorem 1) and ``delta
    sigma(L_G)`` (squares, the cluster-state modes).  Grid points undecided in
    double precision (``region.uncertain``) are grey crosses.

    Parameters
    ----------
    region : ConsensusRegion
        From :func:`gcons_control.protocol.region.consensus_region`.
    ax : matplotlib Axes, optional
    net : ClusteredNetwork, optional
    delta : float, optional
        Coupling strength of the overlays (with ``net``).
    regrid : bool
        Recompute the grid on a window holding every overlay point.
    color, alpha : matplotlib colour and float
        Fill of the region.
    boundary : bool
        Draw the curve where ``A - sigma BK`` has an eigenvalue on the
        stability boundary.
    title : str, optional
    legend_loc : str, int or bool, optional
        Default ``"best"``; False: no legend.
    figsize : (float, float), optional

    Returns
    -------
    ConsensusPlot
        ``artists``: ``"region"`` (contour set), ``"boundary"``,
        ``"reduced"``, ``"quotient"`` (Line2D or None).

    Raises
    ------
    ParameterError
        Only one of ``net`` and ``delta``, or ``delta`` not a positive number.

    See Also
    --------
    gcons_control.protocol.region.consensus_region, gcons_control.plotting.spectra.plot_spectrum

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import control, numpy as np
    >>> from gcons_control import paper_network, harmonic_oscillator
    >>> from gcons_control.protocol.region import consensus_region
    >>> A, B = harmonic_oscillator(); K = control.care(A, B, np.eye(2))[2]
    >>> out = consensus_region(A, B, K, n=41).plot(net=paper_network(), delta=2.5)
    >>> len(out.artists["reduced"].get_xdata())
    5
    >>> plt.close(out.figure)
    """
    loc = legend_loc_of(legend_loc, title, "best")
    if (net is None) != (delta is None):
        raise ParameterError("the overlays need both net and delta")
    delta = None if delta is None else check_delta(delta)
    fig, axs, a, lines = single_axes(ax, figsize, "plot_consensus_region")
    red = quo = None
    if net is not None:
        red, quo = _overlay_points(net, delta)
        pts = np.concatenate([red, quo])
        x0, x1, y0, y1 = region.extent
        if regrid and pts.size and (pts.real.min() < x0 or pts.real.max() > x1
                                    or pts.imag.min() < y0 or pts.imag.max() > y1):
            span = max(pts.real.max() - min(pts.real.min(), 0), 1e-12)
            hspan = max(np.abs(pts.imag).max(), 0.4 * span, y1)
            region = region.with_grid((min(x0, pts.real.min() - 0.15 * span),
                                       max(x1, pts.real.max() + 0.15 * span),
                                       -1.15 * hspan, 1.15 * hspan))
    x0, x1, y0, y1 = region.extent
    discrete = bool(getattr(region, "dt", 0))
    cs = a.contourf(region.re, region.im, region.mask.astype(float),
                    levels=[0.5, 1.5], colors=[color], alpha=alpha)
    if region.uncertain.any():               # undecided in double precision
        uy, ux = np.nonzero(region.uncertain)
        a.plot(region.re[ux], region.im[uy], "x", color="0.4", markersize=3, label="undecided")
    a.plot([], [], "s", color=color, alpha=alpha, markersize=10,
           label=(r"$\{\sigma: A-\sigma BK$ Schur$\}$" if discrete
                  else r"$\{\sigma: A-\sigma BK$ Hurwitz$\}$"))
    blabel = (r"$\det(e^{j\theta}I-A+\sigma BK)=0$" if discrete
              else r"$\det(j\omega I-A+\sigma BK)=0$")
    bline = None
    if boundary and region.boundary.size:
        b = region.boundary
        style = (dict(lw=1.0) if region.boundary_kind == "curve" else dict(markersize=1.5))
        (bline,) = a.plot(b.real, b.imag, "-" if region.boundary_kind == "curve" else ".",
                          color="0.2", label=blabel, **style)
        lines[0, 0].append(bline)
    a.axhline(0, color="0.6", lw=0.6)
    a.axvline(0, color="0.6", lw=0.6)
    rl = ql = None
    if red is not None:
        (ql,) = a.plot(quo.real, quo.imag, "s", markersize=6, markerfacecolor="none",
                       markeredgecolor="tab:red",
                       label=rf"$\delta\,\sigma(L_G)$, $\delta$={delta:.4g}")
        (rl,) = a.plot(red.real, red.imag, "x", markersize=8, color="tab:blue",
                       markeredgewidth=1.5,
                       label=rf"$\delta\,\sigma(\hat L)$, $\delta$={delta:.4g}")
        lines[0, 0] += [ql, rl]
    a.set_xlim(x0, x1)
    a.set_ylim(y0, y1)
    a.set_xlabel(r"Re $\sigma$")
    a.set_ylabel(r"Im $\sigma$")
    set_title(fig, axs, title, f"Consensus region (discrete time, dt = {region.dt})"
              if discrete else "Consensus region")
    leg = place_legend(a, loc, fontsize="small")
    return ConsensusPlot(lines, axs, fig, leg,
                         {"region": cs, "boundary": bline, "reduced": rl,
                          "quotient": ql})


def plot_pattern_vs_coupling(sweep, ax=None, *, logx=True, bounds=True, title=None,
                             legend_loc=None, figsize=None):
    r"""Number of asymptotic groups and decay rates against ``delta``.

    Top panel: the number of distinct asymptotic states (and Theorem 3's, dashed).
    Bottom panel: the slowest merge rate and the group-consensus rate (negative where
    group consensus fails).  Vertical lines: the paper's bounds (17) and (23).

    Parameters
    ----------
    sweep : PatternSweep
        From :func:`gcons_control.protocol.pattern.pattern_vs_coupling`.
    ax : sequence of two Axes, optional
        The top and bottom panels.
    logx, bounds : bool
        A logarithmic delta axis; draw the paper's bounds.
    title : str, optional
        Figure title (``suptitle``; the top panel keeps its own).
    legend_loc : str, int or bool, optional
        Default ``"best"`` in each panel; False: no legends.
    figsize : (float, float), optional

    Returns
    -------
    ConsensusPlot
        ``artists``: ``"n_groups"``, ``"merge_rate"``,
        ``"group_consensus_rate"`` (Line2D), ``"bounds"`` (list).

    Raises
    ------
    ParameterError
        ``ax`` does not hold two Axes.

    See Also
    --------
    gcons_control.protocol.pattern.pattern_vs_coupling, plot_admissible_coupling

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import control, numpy as np
    >>> from gcons_control import paper_network, harmonic_oscillator
    >>> from gcons_control.protocol.pattern import pattern_vs_coupling
    >>> A, B = harmonic_oscillator(); K = control.care(A, B, np.eye(2))[2]
    >>> sw = pattern_vs_coupling(A, B, K, paper_network(), np.geomspace(0.1, 10, 5))
    >>> out = sw.plot()
    >>> out.artists["n_groups"].get_ydata().tolist()
    [3, 3, 3, 3, 3]
    >>> plt.close(out.figure)
    """
    loc = legend_loc_of(legend_loc, title, "best")
    fig, axs = figure_and_axes(ax, 2, 1, figsize or (6.4, 5.6), "plot_pattern_vs_coupling",
                               sharex=True)
    lines = line_array(axs.shape)
    order = np.argsort(sweep.deltas, kind="stable")
    d = np.asarray(sweep.deltas)[order]
    top, bot = axs[0, 0], axs[1, 0]
    (ng,) = top.step(d, np.asarray(sweep.n_groups)[order], where="mid",
                     color="tab:blue", label="asymptotic groups")
    lines[0, 0].append(ng)
    if sweep.theorem3_n_groups is not None:
        lines[0, 0].append(top.axhline(sweep.theorem3_n_groups, color="0.4", ls="--",
                                       lw=0.8, label="Theorem 3's groups"))
    (mr,) = bot.plot(d, np.asarray(sweep.slowest_merge_rate)[order], "-",
                     color="tab:orange", label="slowest merge rate")
    (gr,) = bot.plot(d, np.asarray(sweep.group_consensus_rate)[order], "--",
                     color="tab:green", label="group-consensus rate")
    bot.axhline(0, color="0.6", lw=0.6)
    lines[1, 0] += [mr, gr]
    blines = []
    if bounds:
        for val, lab, ls in ((sweep.paper_group_bound, "bound (17)", ":"),
                             (sweep.paper_pattern_bound, "bound (23)", "-.")):
            if val and math.isfinite(val):
                for k, a in enumerate((top, bot)):
                    ln = a.axvline(val, color="0.3", ls=ls, lw=0.9,
                                   label=f"{lab}: {val:.4g}" if k == 0 else None)
                    lines[k, 0].append(ln)
                    blines.append(ln)
    if logx:
        bot.set_xscale("log")
    top.set_ylabel("distinct final states")
    if sweep.patterns:
        top.set_ylim(0.5, sweep.patterns[0].n_clusters + 0.5)
    top.yaxis.get_major_locator().set_params(integer=True)
    bot.set_ylabel("decay rate [1/s]")
    bot.set_xlabel(r"coupling strength $\delta$")
    set_title(fig, axs, title, "Asymptotic group pattern against coupling")
    leg = None
    if loc is not None:
        leg = np.empty(axs.shape, dtype=object)
        leg[0, 0] = place_legend(top, loc, fontsize="small")
        leg[1, 0] = place_legend(bot, loc, fontsize="small")
    return ConsensusPlot(lines, axs, fig, leg,
                         {"n_groups": ng, "merge_rate": mr,
                          "group_consensus_rate": gr, "bounds": blines})


def plot_admissible_coupling(result, ax=None, *, xlim=None, bounds=None, title=None,
                             legend_loc=None, figsize=None):
    r"""The exact admissible ``delta`` sets beside the paper's bounds.

    One band per set (group consensus, Theorem 3's pattern) on a log
    ``delta`` axis, and the paper's sufficient sets ``[bound, inf)`` (bounds
    (17), (23)) as thinner bands below them.  In discrete time the paper's
    bounds do not apply; pass ``bounds=coupling_bounds(A, B, net, dt=h)`` to
    draw the discrete sufficient intervals (Hengster-Movric et al. 2013).

    Parameters
    ----------
    result : AdmissibleCoupling
        From :func:`gcons_control.protocol.admissible.admissible_coupling`.
    ax : Axes, optional
    xlim : (float, float), optional
        Delta window (default: around every finite endpoint and bound).
    bounds : CouplingBounds, optional
        Discrete time: a :func:`~gcons_control.protocol.design.coupling_bounds`
        result with ``dt``.
    title, figsize : optional
        As in :func:`plot_consensus_region`.
    legend_loc : str, int or bool, optional
        Default ``"outside"`` (right of the axes); False: no legend.

    Returns
    -------
    ConsensusPlot
        ``artists``: ``"group"``, ``"pattern"``, ``"paper"`` (lists of patches).

    Raises
    ------
    ParameterError
        ``ax`` is not one Axes; ``bounds`` without discrete intervals.

    See Also
    --------
    gcons_control.protocol.admissible.admissible_coupling, plot_pattern_vs_coupling

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import control, numpy as np
    >>> from gcons_control import paper_network, harmonic_oscillator
    >>> from gcons_control.protocol.admissible import admissible_coupling
    >>> A, B = harmonic_oscillator(); K = control.care(A, B, np.eye(2))[2]
    >>> out = admissible_coupling(A, B, K, paper_network()).plot()
    >>> len(out.artists["group"])
    1
    >>> plt.close(out.figure)
    """
    loc = legend_loc_of(legend_loc, title, "outside")
    suff = {}
    if bounds is not None:
        if getattr(bounds, "group_interval", None) is None:
            raise ParameterError("bounds must be a coupling_bounds(..., dt=) result "
                                 "(discrete intervals); the continuous bounds are "
                                 "drawn from the result itself")
        suff = {"group": bounds.group_interval, "pattern": bounds.pattern_interval}
    fig, axs, a, lines = single_axes(ax, figsize or (8.0, 2.6), "plot_admissible_coupling")
    sets = (("group", result.group, "tab:blue"), ("pattern", result.pattern,
                                                  "tab:orange"))
    discrete = bool(getattr(result, "dt", 0))
    pts = [e for _, s, _ in sets for iv in s.intervals for e in iv
           if 0 < e < math.inf]
    pts += [s.paper_bound for _, s, _ in sets if 0 < s.paper_bound < math.inf]
    pts += [e for iv in suff.values() for t in iv.intervals for e in t
            if 0 < e < math.inf]
    if xlim is None:
        lo, hi = (min(pts), max(pts)) if pts else (1.0, 1.0)
        xlim = (lo / 30, hi * 30)
    x0, x1 = xlim
    art = {"group": [], "pattern": [], "paper": []}
    for k, (name, s, col) in enumerate(sets):
        iv = suff.get(name)
        bands = [(lo, hi, 0.35, 0.8, None, f"exact {name} set: {s.set}" if j == 0 else None)
                 for j, (lo, hi) in enumerate(s.intervals)]
        if 0 < s.paper_bound < math.inf:
            bands.append((s.paper_bound, math.inf, 0.1, 0.4, "//",
                          f"paper: delta >= {s.paper_bound:.4g}"))
        bands += [(lo, hi, 0.1, 0.4, "//", f"disc bound (Hengster-Movric et al.): {iv}")
                  for lo, hi in (iv.intervals if iv is not None else ())]
        for lo, hi, height, alpha, hatch, label in bands:
            p = a.barh(1 - k - (0.3 if hatch else 0), min(hi, x1) - max(lo, x0),
                       left=max(lo, x0), height=height, color=col, alpha=alpha,
                       hatch=hatch, label=label)
            art[name if hatch is None else "paper"].append(p)
    a.set_xscale("log")
    a.set_xlim(x0, x1)
    a.set_yticks([1, 0], ["group\nconsensus", "Theorem 3\npattern"])
    a.set_ylim(-0.6, 1.5)
    a.set_xlabel(r"coupling strength $\delta$")
    set_title(fig, axs, title, f"Admissible coupling strengths, discrete time (dt = "
              f"{result.dt})" if discrete else "Admissible coupling strengths: exact vs paper")
    leg = place_legend(a, loc, fontsize="x-small")
    return ConsensusPlot(lines, axs, fig, leg, art)


def _sampling_arrays(h, upper, pattern_upper, bound):
    """The arrays of :func:`plot_coupling_vs_sampling`, checked."""
    from ..exceptions import DimensionError

    try:
        hs = np.asarray(h, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("h must be a 1-D array of sampling periods") from None
    if hs.ndim != 1 or hs.size < 2:
        raise DimensionError(f"h must be 1-D with at least 2 periods, got shape {hs.shape}")
    if not (np.all(np.isfinite(hs)) and np.all(hs > 0) and np.all(np.diff(hs) > 0)):
        raise ParameterError("h must hold finite, positive, strictly increasing "
                             "sampling periods")

    def column(x, name):
        try:
            arr = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"{name} must be an array of coupling strengths") from None
        if arr.shape != hs.shape:
            raise DimensionError(f"{name} must have the shape of h {hs.shape}, got "
                                 f"{arr.shape}")
        if np.any(arr[~np.isnan(arr)] < 0):
            raise ParameterError(f"{name} must be >= 0 (nan: an empty set)")
        return arr

    up = column(upper, "upper")
    pat = None if pattern_upper is None else column(pattern_upper, "pattern_upper")
    band = None
    if bound is not None:
        try:
            lo, hi = bound
        except (TypeError, ValueError):
            raise ParameterError("bound must be a pair (lower ends, upper ends)") from None
        band = (column(lo, "bound[0]"), column(hi, "bound[1]"))
    return hs, up, pat, band


def plot_coupling_vs_sampling(h, upper, ax=None, *, pattern_upper=None, bound=None,
                              deltas=None, crossings=None, title=None, legend_loc=None,
                              figsize=None):
    r"""The admissible coupling strengths against the sampling period.

    The ``delta > 0`` with ``A_h - delta lambda B_h K_h`` Schur for every ``lambda`` in
    ``sigma(L-hat)`` (Theorem 1, discrete time) form a bounded set; on log axes its upper
    end against ``h`` (shaded below), optionally the pattern set's, a sufficient band,
    couplings as lines and marked points, all precomputed (e.g. by
    :func:`~gcons_control.protocol.admissible.admissible_coupling` on a grid of ``h``).

    Parameters
    ----------
    h : array_like, shape (m,)
        Sampling periods (s), positive and strictly increasing, ``m >= 2``.
    upper : array_like, shape (m,)
        Upper end of the group-consensus set at each ``h`` (``inf``:
        unbounded, not drawn; ``nan``: empty).
    ax : matplotlib Axes, optional
    pattern_upper : array_like, shape (m,), optional
        Upper end of the pattern set (dashed).
    bound : (array_like, array_like), optional
        Lower and upper ends of a sufficient interval at each ``h``.
    deltas : dict of str to float, optional
        Couplings drawn as horizontal lines, ``{label: delta}``.
    crossings : dict of str to (float, float), optional
        Points ``{label: (h, delta)}`` marked and annotated.
    title, legend_loc, figsize : optional
        As in :func:`plot_consensus_region` (default title: a description of the set).

    Returns
    -------
    ConsensusPlot
        ``artists``: ``"upper"``, ``"pattern"`` (Line2D or None),
        ``"admissible"`` (the shaded set), ``"bound"`` (the band or None),
        ``"deltas"`` and ``"crossings"`` (dicts by label).

    Raises
    ------
    DimensionError
        ``h`` not 1-D with at least two periods, or another array of a different shape.
    ParameterError
        Non-positive or non-increasing ``h``, negative couplings, a malformed
        ``bound``, ``deltas`` or ``crossings``, ``ax`` not one Axes.

    See Also
    --------
    plot_admissible_coupling, gcons_control.protocol.admissible.admissible_coupling

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> h = np.geomspace(0.01, 1, 5)
    >>> out = plot_coupling_vs_sampling(h, 0.7 / h, bound=(0.3 + 0 * h, 0.8 + 0 * h),
    ...                                 deltas={"delta = 2.5": 2.5},
    ...                                 crossings={"delta = 2.5": (0.28, 2.5)})
    >>> sorted(out.artists)
    ['admissible', 'bound', 'crossings', 'deltas', 'pattern', 'upper']
    >>> plt.close(out.figure)
    """
    loc = legend_loc_of(legend_loc, title, "best")
    hs, up, pat, band = _sampling_arrays(h, upper, pattern_upper, bound)
    deltas = dict(deltas or {})
    for k, v in deltas.items():
        check_positive(v, f"deltas[{k!r}]")
    pts = {}
    for k, v in dict(crossings or {}).items():
        try:
            hk, dk = v
        except (TypeError, ValueError):
            raise ParameterError(f"crossings[{k!r}] must be a pair (h, delta)") from None
        pts[k] = (check_positive(hk, f"crossings[{k!r}] h"),
                  check_positive(dk, f"crossings[{k!r}] delta"))
    fig, axs, a, lines = single_axes(ax, figsize or (8.0, 5.0), "plot_coupling_vs_sampling")
    fin = np.isfinite(up) & (up > 0)
    vals = [up[fin]] + ([pat[np.isfinite(pat) & (pat > 0)]] if pat is not None else [])
    if band is not None:
        vals += [b[np.isfinite(b) & (b > 0)] for b in band]
    vals += [np.array(list(deltas.values()) + [d for _, d in pts.values()])]
    allv = np.concatenate([np.ravel(v) for v in vals]) if vals else np.zeros(0)
    allv = allv[allv > 0]
    ylo, yhi = ((allv.min() / 3, allv.max() * 3) if allv.size else (0.1, 10.0))
    art = {"upper": None, "pattern": None, "admissible": None, "bound": None,
           "deltas": {}, "crossings": {}}
    art["admissible"] = a.fill_between(
        hs, ylo, np.where(fin, up, np.nan), color="tab:blue", alpha=0.15, linewidth=0,
        label="admissible: group consensus (Schur)")
    (ln,) = a.plot(hs, np.where(fin, up, np.nan), color="tab:blue", linewidth=1.8,
                   label="upper end of the exact set (group consensus)")
    art["upper"] = ln
    lines[0, 0].append(ln)
    if pat is not None:
        (ln,) = a.plot(hs, np.where(np.isfinite(pat) & (pat > 0), pat, np.nan),
                       color="tab:orange", linewidth=1.2, linestyle="--",
                       label="upper end of the exact set (Theorem 3 pattern)")
        art["pattern"] = ln
        lines[0, 0].append(ln)
    if band is not None:
        lo, hi = band
        art["bound"] = a.fill_between(hs, lo, hi, facecolor="none", edgecolor="tab:green",
                                      hatch="///", linewidth=0.8,
                                      label="sufficient interval (discrete bound)")
    styles = ("-.", ":", (0, (5, 2)), (0, (3, 1, 1, 1)))
    for i, (k, v) in enumerate(deltas.items()):
        ln = a.axhline(v, color="0.2", linestyle=styles[i % len(styles)], linewidth=1.2,
                       label=k)
        art["deltas"][k] = ln
        lines[0, 0].append(ln)
    for k, (hk, dk) in pts.items():
        (ln,) = a.plot([hk], [dk], "o", color="tab:red", markersize=6, zorder=5,
                       label="_crossing")
        ann = a.annotate(f"{k}: h = {hk:.4g} s", (hk, dk), xytext=(10, 12),
                         textcoords="offset points", fontsize="small", color="tab:red",
                         arrowprops={"arrowstyle": "-", "color": "tab:red",
                                     "linewidth": 0.8})
        art["crossings"][k] = (ln, ann)
        lines[0, 0].append(ln)
    a.set_xscale("log")
    a.set_yscale("log")
    a.set_xlim(hs[0], hs[-1])
    a.set_ylim(ylo, yhi)
    a.set_xlabel("Sampling period h [s]")
    a.set_ylabel(r"Coupling strength $\delta$")
    set_title(fig, axs, title, r"Admissible $\delta$ for sampled agents: $A_h - \delta"
              r"\lambda B_h K_h$ Schur", fontsize="medium")
    a.grid(True, which="both", alpha=0.25)
    leg = place_legend(a, loc, fontsize="small")
    return ConsensusPlot(lines, axs, fig, leg, art)
