"""What every figure of gcons_control shares (private module).

:class:`ConsensusPlot` (the return value), :func:`cluster_colors` and
:func:`cluster_labels` (a cluster keeps its colour and name across figures),
figure and axes handling, legends, titles and :func:`split_kw`, the one check
of a style dict (``node_kw=``, ``line_kw=``, ...).
"""

from collections.abc import Mapping

import matplotlib as mpl
import matplotlib.colors as mcolors
import matplotlib.legend  # noqa: F401  (mpl.legend.Legend.codes)
from matplotlib.artist import ArtistInspector
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.patches import Patch

from control import ControlPlot

from .._validation import check_int
from ..exceptions import ParameterError, ParameterTypeError

__all__ = ["ConsensusPlot", "cluster_colors", "cluster_labels", "TIME_LABEL",
           "MAX_LEGEND_CLUSTERS"]

#: Label of every time axis (python-control writes "Time [s]").
TIME_LABEL = "Time [s]"

#: Above this many clusters a figure names them with a colour bar of the
#: cluster index instead of a legend entry each.
MAX_LEGEND_CLUSTERS = 20


class ConsensusPlot(ControlPlot):
    """What a gcons_control plotting function drew.

    A :class:`control.ControlPlot` (``lines``, ``axes``, ``figure``,
    ``legend``, ``set_plot_title``) plus a mapping naming the artists.

    Parameters
    ----------
    lines : ndarray of object
        Same shape as ``axes``; entry ``[i, j]`` lists the artists drawn in
        ``axes[i, j]``.
    axes : ndarray of matplotlib.axes.Axes
        2-D array of the axes drawn in.
    figure : matplotlib.figure.Figure
    legend : matplotlib.legend.Legend, ndarray or None
        The legend, an array shaped like ``axes`` (several), or None.
    artists : dict
        Artists by role, documented by each plotting function.

    See Also
    --------
    control.ControlPlot

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from gcons_control import paper_network
    >>> from gcons_control.plotting import ConsensusPlot, plot_network
    >>> out = plot_network(paper_network())
    >>> isinstance(out, ConsensusPlot), out.axes.shape
    (True, (1, 1))
    >>> plt.close(out.figure)
    """

    def __init__(self, lines, axes, figure, legend=None, artists=None):
        super().__init__(lines, axes, figure, legend)
        self.artists = dict(artists or {})

    def __repr__(self):
        keys = ", ".join(self.artists)
        return f"<ConsensusPlot: {self.axes.size} axes, artists: {keys or 'none'}>"


def cluster_colors(n_clusters, cmap=None):
    """One RGBA colour per cluster, the same in every figure.

    Parameters
    ----------
    n_clusters : int
        Number of clusters N (``net.n_clusters``).
    cmap : str, matplotlib.colors.Colormap or sequence of colours, optional
        Default ``"tab10"`` for N <= 10, ``"tab20"`` for N <= 20, else N
        evenly spaced samples of ``"turbo"``.  A qualitative colormap (a
        ListedColormap of at most 20 colours) gives its first N colours; any
        other colormap N evenly spaced samples; a sequence of colours is used
        as given.

    Returns
    -------
    (N, 4) ndarray of float
        Row i is cluster i's colour.

    Raises
    ------
    ParameterTypeError
        ``n_clusters`` not an integer.
    ParameterError
        ``n_clusters < 0``, or fewer colours than clusters in a qualitative
        ``cmap`` or colour sequence.

    See Also
    --------
    cluster_labels

    Examples
    --------
    >>> from gcons_control.plotting import cluster_colors
    >>> cluster_colors(5).shape
    (5, 4)
    >>> cluster_colors(2, ["k", "r"]).tolist()
    [[0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0]]
    """
    n = check_int(n_clusters, "n_clusters", minimum=0)
    if cmap is None:
        cmap = "tab10" if n <= 10 else "tab20" if n <= 20 else "turbo"
    if isinstance(cmap, str):
        cmap = mpl.colormaps[cmap]
    if isinstance(cmap, mcolors.ListedColormap) and cmap.N <= 20:
        # a qualitative palette: its colours in order, never interpolated
        if cmap.N < n:
            raise ParameterError(
                f"cmap {cmap.name!r} has {cmap.N} colours, but there are {n} clusters")
        return np.asarray(cmap(np.arange(n)), dtype=float).reshape(n, 4)
    if isinstance(cmap, mcolors.Colormap):
        x = np.linspace(0.0, 1.0, n) if n > 1 else np.full(n, 0.5)
        return np.asarray(cmap(x), dtype=float).reshape(n, 4)
    colors = mcolors.to_rgba_array(cmap)
    if len(colors) < n:
        raise ParameterError(
            f"cmap gives {len(colors)} colour(s), but there are {n} clusters")
    return np.asarray(colors[:n], dtype=float)




def cluster_labels(net, *, one_based=False, label=None):
    """Display names of the clusters, used in every legend and graph label.

    Parameters
    ----------
    net : ClusteredNetwork
    one_based : bool
        With the default cluster names ``0, ..., N-1`` the names are ``"C0",
        "C1", ...``, or the paper's ``"C1", "C2", ...``; other cluster
        names are shown as ``str(name)`` either way.
    label : str or sequence of str, optional
        Explicit names, one per cluster (a string names the one cluster).

    Returns
    -------
    list of str

    Raises
    ------
    ParameterError
        ``label`` without one entry per cluster.

    See Also
    --------
    cluster_colors

    Examples
    --------
    >>> from gcons_control import paper_network
    >>> from gcons_control.plotting import cluster_labels
    >>> cluster_labels(paper_network(), one_based=True)
    ['C1', 'C2', 'C3', 'C4', 'C5']
    """
    return names_or_label(net.n_clusters, tuple(net.cluster_names), one_based, label)


def names_or_label(N, cluster_names, one_based, label):
    """The names of N clusters: ``label`` checked, else ``cluster_names``
    (default names for ``0..N-1`` or None)."""
    if label is not None:
        names = [label] if isinstance(label, str) else [str(s) for s in label]
        if len(names) != N:
            raise ParameterError(
                f"label must have one entry per cluster ({N}), got {len(names)}")
        return names
    if cluster_names is None or cluster_names == tuple(range(N)):
        return [f"C{i + (1 if one_based else 0)}" for i in range(N)]
    return [str(s) for s in cluster_names]


#: Every ``legend_loc`` string: matplotlib's locations and ``"outside"`` (right of the axes).
LEGEND_LOCATIONS = frozenset(mpl.legend.Legend.codes) | {"outside"}


def legend_loc_of(legend_loc, title, default, shown=True):
    """Where a legend goes, or None for none: ``legend_loc`` False -> None,
    None -> ``default`` (None unless ``shown``), True -> ``default``; ``title``
    checked."""
    if title is not None and not isinstance(title, str):
        raise ParameterTypeError(f"title must be a string, got {type(title).__name__}")
    if legend_loc is False:
        return None
    if legend_loc is None:
        return default if shown else None
    if legend_loc is True:
        return default
    if isinstance(legend_loc, str):
        if legend_loc not in LEGEND_LOCATIONS:
            raise ParameterError(
                f"legend_loc must be one of {sorted(LEGEND_LOCATIONS)}, an int 0..10, an "
                f"(x, y) pair, True or False, got {legend_loc!r}")
    elif isinstance(legend_loc, (int, np.integer)):
        if not 0 <= legend_loc <= 10:
            raise ParameterError(f"legend_loc must be a location code 0..10, got {legend_loc}")
    elif not (isinstance(legend_loc, tuple) and len(legend_loc) == 2     # (x, y) in the axes
              and all(isinstance(v, (int, float, np.number)) and np.isfinite(v)
                      for v in legend_loc)):
        raise ParameterTypeError(
            "legend_loc must be a matplotlib location, an (x, y) pair, True or False, "
            f"got {legend_loc!r}")
    return legend_loc


def place_legend(ax, loc, *args, **kw):
    """``ax.legend`` at ``loc`` (``"outside"``: right of the axes), or None for
    ``loc`` None."""
    if loc is None:
        return None
    if loc == "outside":
        return ax.legend(*args, loc="upper left", bbox_to_anchor=(1.01, 1.0), **kw)
    return ax.legend(*args, loc=loc, **kw)


def set_title(fig, axs, title, default=None, **kw):
    """``title`` replacing the ``default`` title of a one-axes figure, else as
    the figure's suptitle (the first axes keeping ``default``)."""
    if axs.size == 1 and title is not None:
        axs.flat[0].set_title(title, **kw)
        return
    if default is not None:
        axs.flat[0].set_title(default, **kw)
    if title is not None:
        fig.suptitle(title)


def artist_keys(cls):
    """The keywords an artist of class ``cls`` takes (setters and aliases)."""
    ins = ArtistInspector(cls)
    return set(ins.get_setters()) | {a for al in ins.aliasd.values() for a in al}


def split_kw(kw, name, own, allowed):
    """``kw`` split into this package's keys ``own`` (defaults filled in) and,
    under ``"artist"``, the matplotlib keywords (those in ``allowed``)."""
    if kw is None:
        kw = {}
    if not isinstance(kw, Mapping):
        raise ParameterTypeError(f"{name} must be a dict of keywords, got {type(kw).__name__}")
    kw = dict(kw)
    if "lw" in kw and "linewidth" in own:
        kw["linewidth"] = kw.pop("lw")
    bad = sorted(str(k) for k in kw if k not in own and k not in allowed)
    if bad:
        raise ParameterError(
            f"{name} has unknown key(s) {bad}: it takes {sorted(own)} and the "
            "keywords of the matplotlib artist it styles")
    out = {k: kw.pop(k, v) for k, v in own.items()}
    out["artist"] = kw
    return out


def text_color(rgba):
    """Black or white, whichever reads better on ``rgba``."""
    r, g, b = rgba[:3]
    return "white" if 0.299 * r + 0.587 * g + 0.114 * b < 0.5 else "black"


def line_array(shape):
    """An object array of empty lists (the ``lines`` of a ConsensusPlot)."""
    arr = np.empty(shape, dtype=object)
    for idx in np.ndindex(shape):
        arr[idx] = []
    return arr


def axes_array(ax, n, what):
    """``ax`` (an Axes or array-like of Axes) as a 2-D array of n axes (a 1-D
    sequence becomes a column)."""
    from matplotlib.axes import Axes

    if isinstance(ax, Axes):
        arr = np.empty((1, 1), dtype=object)
        arr[0, 0] = ax
    else:
        arr = np.asarray(ax, dtype=object)
        if arr.ndim == 1:
            arr = arr.reshape(-1, 1)
        elif arr.ndim != 2:
            raise ParameterError(f"ax must be an Axes or a 1-D/2-D array of Axes, "
                                 f"got an array of shape {arr.shape}")
    if arr.size != n:
        raise ParameterError(f"{what} needs {n} axes, but ax holds {arr.size}")
    if not all(isinstance(a, Axes) for a in arr.flat):
        raise ParameterTypeError("ax must hold matplotlib Axes only")
    return arr


def figure_and_axes(ax, nrows, ncols, figsize, what, **kw):
    """(figure, 2-D axes array): new panels when ``ax`` is None, else ``ax``
    checked to hold ``nrows * ncols`` axes."""
    if ax is None:
        import matplotlib.pyplot as plt

        return plt.subplots(nrows, ncols, squeeze=False, figsize=figsize,
                            layout="constrained", **kw)
    axs = axes_array(ax, nrows * ncols, what)
    if nrows == 1 and axs.shape != (1, ncols):
        axs = axs.reshape(1, ncols)
    return axs.flat[0].figure, axs


def single_axes(ax, figsize, what):
    """``(figure, axes array, its one Axes, lines)`` of a one-panel plot."""
    fig, axs = figure_and_axes(ax, 1, 1, figsize, what)
    return fig, axs, axs[0, 0], line_array(axs.shape)


def cluster_legend(ax, colors, names, loc, **kw):
    """A legend with one coloured patch per cluster."""
    handles = [Patch(facecolor=c, edgecolor="0.1", label=n) for c, n in zip(colors, names)]
    return place_legend(ax, loc, handles=handles, fontsize="small", **kw)


def cluster_key(fig, axs, ax, colors, names, handles, clusters, legend_loc):
    """``(legend, colorbar)`` naming the drawn ``clusters``: a legend above ``ax``
    (inside at ``legend_loc``), or above :data:`MAX_LEGEND_CLUSTERS` a colour bar."""
    if len(clusters) <= MAX_LEGEND_CLUSTERS:
        hs, ns = [handles[i] for i in clusters], [names[i] for i in clusters]
        if legend_loc is not None:
            return place_legend(ax, legend_loc, hs, ns, fontsize="small"), None
        return ax.legend(hs, ns, loc="lower center", bbox_to_anchor=(0.5, 1.0),
                         ncol=min(len(ns), 6), frameon=False, fontsize="small",
                         borderaxespad=0.2), None
    N = len(colors)
    norm = mcolors.BoundaryNorm(np.arange(N + 1) - 0.5, N)
    bar = fig.colorbar(ScalarMappable(norm, mcolors.ListedColormap(colors)),
                       ax=list(np.ravel(axs)), label="cluster", fraction=0.04, pad=0.02)
    ticks = np.unique(np.linspace(0, N - 1, min(N, 10)).round().astype(int))
    bar.set_ticks(ticks, labels=[names[i] for i in ticks])
    return None, bar


def symmetric_imaginary_axis(ax, z):
    """y-limits symmetric about the real axis, at least 0.3 times the span of
    the real parts."""
    z = np.asarray(z, dtype=complex)
    if z.size == 0:
        return
    span = float(np.ptp(z.real)) or float(np.abs(z.real).max()) or 1.0
    ymax = max(1.15 * float(np.abs(z.imag).max()), 0.3 * span)
    ax.set_ylim(-ymax, ymax)
