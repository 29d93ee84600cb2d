"""Graphs: the clustered digraph and its quotient (Figs. 1-2 of the paper).

* :func:`plot_network` -- the clustered digraph (Fig. 1(a), Fig. 2 left),
* :func:`plot_quotient` -- its quotient graph with the weights
  ``alpha_ij`` (Definition 2, eq. (6); Fig. 1(b), Fig. 2 right),
* :func:`network_layout` -- deterministic node positions that keep every
  cluster together.

``ClusteredNetwork.plot()`` delegates to :func:`plot_network`.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under
Nonnegative Directed Graphs", Definition 2, Figs. 1-2.
"""

from collections.abc import Mapping
import itertools

import matplotlib.colors as mcolors
from matplotlib.collections import PathCollection
from matplotlib.font_manager import FontProperties
import numpy as np
import scipy.sparse as sp
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch, Polygon

from .._validation import check_choice, check_int
from ..exceptions import DimensionError, ParameterError, ParameterTypeError
from ._figure import (ConsensusPlot, artist_keys, cluster_colors, cluster_labels,
                      cluster_legend, figure_and_axes, legend_loc_of, line_array, set_title,
                      split_kw, text_color)

__all__ = ["network_layout", "plot_network", "plot_quotient"]


def _node_label_texts(net, node_labels, one_based):
    """Label text of every node (list of str) or None."""
    if node_labels is False or node_labels is None:
        return None
    L = net.n_agents
    if node_labels is True:
        nodes = tuple(net.nodes)
        if nodes == tuple(range(L)):
            off = 1 if one_based else 0
            return [str(i + off) for i in range(L)]
        return [str(v) for v in nodes]
    if isinstance(node_labels, Mapping):
        return [str(node_labels.get(v, "")) for v in net.nodes]
    texts = [str(s) for s in node_labels]
    if len(texts) != L:
        raise ParameterError(
            f"node_labels must be True, False, a mapping or one label per "
            f"agent ({L}), got {len(texts)} labels")
    return texts


def _as_positions(pos, keys, what="agent"):
    """``pos`` (an array or a mapping key -> (x, y)) as a (len(keys), 2) array."""
    L = len(keys)
    if isinstance(pos, Mapping):
        missing = [v for v in keys if v not in pos]
        if missing:
            raise ParameterError(
                f"pos has no position for {len(missing)} {what}(s), e.g. {missing[:5]!r}")
        pos = [pos[v] for v in keys]
    P = np.array(pos, dtype=float)
    if P.shape != (L, 2):
        raise DimensionError(
            f"pos must have shape ({L}, 2) (one (x, y) per {what}), got {P.shape}")
    if not np.isfinite(P).all():
        raise ParameterError("pos must be finite")
    return P


#: Weight of the springs tying the members of a cluster (layout="spring").
_SPRING_TIE = 0.5

#: Largest number of clusters whose ring order is optimised exhaustively.
_RING_SEARCH_MAX = 8


def _ring_order(net):
    """Clusters around the ring, cluster 0 first, joined ones close (N <= 8; else in order)."""
    N = net.n_clusters
    if N <= 3 or N > _RING_SEARCH_MAX:
        return list(range(N))
    labels = np.asarray(net.labels)
    pairs = {tuple(sorted((int(labels[s]), int(labels[t]))))
             for s, t, _ in _edge_triples(net.adjacency) if labels[s] != labels[t]}
    if not pairs:
        return list(range(N))
    a, b = np.array(sorted(pairs)).T
    perms = np.array([(0, *p) for p in itertools.permutations(range(1, N))])
    slot = np.empty_like(perms)
    slot[np.arange(len(perms))[:, None], perms] = np.arange(N)
    d = np.abs(slot[:, a] - slot[:, b])
    cost = np.minimum(d, N - d).sum(axis=1)
    return perms[int(np.argmin(cost))].tolist()


def _cluster_ring(net, spacing=1.0, pad=0.35, gap=1.0):
    """The ``"clusters"`` layout of :func:`network_layout`."""
    order = _ring_order(net)
    sizes = np.asarray([len(net.cluster_positions[c]) for c in order])
    N = sizes.size
    radii = np.where(sizes > 1, spacing / (2 * np.sin(np.pi / np.maximum(sizes, 2))), 0.0)
    if N == 1:
        R = 0.0
    else:
        i, j = np.triu_indices(N, 1)
        d = np.minimum(j - i, N - (j - i))
        need = radii[i] + radii[j] + 2 * pad + gap
        R = float(np.max(need / (2 * np.sin(np.pi * d / N))))
    theta = np.pi / 2 - 2 * np.pi * np.arange(N) / max(N, 1)
    centres = R * np.column_stack([np.cos(theta), np.sin(theta)])
    P = np.zeros((net.n_agents, 2))
    for c, cluster in enumerate(order):
        members = net.cluster_positions[cluster]
        m = len(members)
        phi = theta[c] + np.pi + 2 * np.pi * np.arange(m) / m
        P[list(members)] = centres[c] + radii[c] * np.column_stack([np.cos(phi), np.sin(phi)])
    return P


def _edge_triples(M):
    """(source, target, weight) of every nonzero ``M[target, source]``, sorted."""
    coo = sp.coo_array(M) if sp.issparse(M) else sp.coo_array(np.asarray(M))
    coo.sum_duplicates()
    keep = coo.data != 0
    src, dst, w = coo.col[keep], coo.row[keep], coo.data[keep]
    order = np.lexsort((dst, src))
    return [(int(s), int(t), float(x)) for s, t, x in zip(src[order], dst[order], w[order])]


def network_layout(net, layout="clusters", *, seed=0):
    """Node positions for :func:`plot_network`, stable for a given network.

    Parameters
    ----------
    net : ClusteredNetwork
    layout : {"clusters", "spring"}
        ``"clusters"`` (default, deterministic): the cluster centres on a circle,
        clockwise from cluster 0 at the top, ordered (up to 8 clusters) to keep clusters
        joined by an edge close; each cluster's nodes on a small circle, its first node
        facing the middle. ``"spring"``: :func:`networkx.spring_layout` with ``seed``,
        every cluster's members tied by extra springs.
    seed : int
        Seed of the spring layout (ignored by ``"clusters"``).

    Returns
    -------
    (L, 2) ndarray
        Row l is the position of node ``l`` (node position order).

    Raises
    ------
    ParameterError
        Unknown ``layout``.

    See Also
    --------
    plot_network, plot_quotient

    Examples
    --------
    >>> from gcons_control import paper_network
    >>> from gcons_control.plotting import network_layout
    >>> P = network_layout(paper_network())
    >>> P.shape
    (10, 2)
    >>> bool((network_layout(paper_network()) == P).all())
    True
    """
    if check_choice(layout, "layout", ("clusters", "spring")) == "clusters":
        return _cluster_ring(net)
    import networkx as nx

    G = nx.Graph()
    G.add_nodes_from(range(net.n_agents))
    for s, t, _ in _edge_triples(net.adjacency):
        G.add_edge(s, t, weight=1.0)
    for members in net.cluster_positions:
        for a, b in itertools.combinations(members, 2):
            old = G.get_edge_data(a, b, {"weight": 0.0})["weight"]
            G.add_edge(a, b, weight=old + _SPRING_TIE)
    pos = nx.spring_layout(G, seed=seed, weight="weight")
    P = np.array([pos[i] for i in range(net.n_agents)], dtype=float)
    s = _typical_spacing(P)
    return (P - P.mean(axis=0)) / s if s > 0 else P


def _typical_spacing(P):
    """Median nearest-neighbour distance of the points (1.0 if undefined)."""
    if len(P) < 2:
        return 1.0
    D = np.sqrt(((P[:, None, :] - P[None, :, :]) ** 2).sum(axis=-1))
    np.fill_diagonal(D, np.inf)
    d = float(np.median(D.min(axis=1)))
    return d if np.isfinite(d) and d > 0 else 1.0


def _rounded_hull(points, pad, n_arc=32):
    """Vertices (counter-clockwise) of the hull of ``points`` grown by a disk of radius ``pad``."""
    from scipy.spatial import ConvexHull

    t = 2 * np.pi * np.arange(n_arc) / n_arc
    disk = pad * np.column_stack([np.cos(t), np.sin(t)])
    pts = (np.asarray(points)[:, None, :] + disk[None, :, :]).reshape(-1, 2)
    return pts[ConvexHull(pts).vertices]


def _edge_widths(weights, edge_width):
    w = np.asarray(weights, dtype=float)
    if np.ndim(edge_width) == 0:
        return np.full(w.shape, float(edge_width))
    lo, hi = (float(v) for v in edge_width)
    wmax = float(w.max()) if w.size else 1.0
    return lo + (hi - lo) * w / (wmax if wmax > 0 else 1.0)


def _edge_label(ax, a, b, rad, text, fontsize):
    """The weight ``text`` at the middle of the arc ``a -> b``, off a curved edge."""
    d = b - a
    perp = np.array([d[1], -d[0]])
    xy = (a + b) / 2 + 0.5 * rad * perp
    offset = (0.0, 0.0)
    norm = float(np.hypot(*perp))
    if rad and norm > 0:
        u = np.sign(rad) * perp / norm
        size = FontProperties(size=fontsize).get_size_in_points()
        extent = abs(u[0]) * 0.62 * size * len(text) + abs(u[1]) * size
        r = 0.5 * extent + 0.3 * size
        offset = (r * u[0], r * u[1])
    return ax.annotate(text, xy=tuple(xy), xytext=offset, textcoords="offset points",
                       fontsize=fontsize, ha="center", va="center", zorder=4,
                       bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none",
                                 alpha=0.85))


def _draw_digraph(ax, P, edges, *, node_colors, node_texts, node_kw, edge_kw, fontsize):
    """Draw nodes at P and the edges: (node collection, arrows, node texts, edge labels)."""
    scatter = {"c": node_colors, "edgecolors": "0.1", "linewidths": 1.0, "zorder": 3,
               **node_kw}
    nodes = ax.scatter(P[:, 0], P[:, 1], **scatter)
    radius_pt = np.sqrt(scatter["s"]) / 2
    pairs = {(s, t) for s, t, _ in edges}
    widths = _edge_widths([w for *_, w in edges], edge_kw["linewidth"])
    arrows, labels = [], []
    for (s, t, w), lw in zip(edges, widths):
        rad = edge_kw["rad"] if (t, s) in pairs else 0.0
        arrow = FancyArrowPatch(tuple(P[s]), tuple(P[t]), **{
            "arrowstyle": "-|>", "shrinkA": radius_pt + 1.0, "shrinkB": radius_pt + 1.5,
            "zorder": 2, "connectionstyle": f"arc3,rad={rad}", **edge_kw["artist"],
            "linewidth": lw})
        ax.add_patch(arrow)
        arrows.append(arrow)
        if edge_kw["labels"]:
            labels.append(_edge_label(ax, P[s], P[t], rad, edge_kw["fmt"].format(w),
                                      fontsize))
    texts = [ax.text(x, y, text, ha="center", va="center", fontsize=fontsize,
                     color=text_color(col), zorder=5)
             for (x, y), text, col in zip(P, node_texts or (), node_colors)]
    return nodes, arrows, texts, labels


#: Axes.scatter's own keywords besides the PathCollection properties.
_SCATTER_KEYS = {"s", "c", "marker", "cmap", "norm", "vmin", "vmax", "linewidths",
                 "edgecolors", "plotnonfinite", "colorizer"}


def _graph_styles(net, one_based, label, title, legend_loc, node_kw, node_own, edge_kw,
                  widths, edge_labels, cluster_kw, cluster_own, cluster_keys):
    """Checked styles, cluster colours and names, names written?, legend place of a graph."""
    node = split_kw(node_kw, "node_kw", node_own, _SCATTER_KEYS | artist_keys(PathCollection))
    edge = split_kw(edge_kw, "edge_kw", {"linewidth": widths, "rad": 0.2,
                                         "labels": edge_labels, "fmt": "{:.3g}"},
                    artist_keys(FancyArrowPatch))
    clus = split_kw(cluster_kw, "cluster_kw", {**cluster_own, "names": True, "cmap": None},
                    cluster_keys)
    if not isinstance(clus["names"], (bool, np.bool_)):
        raise ParameterTypeError(f"cluster_kw['names'] must be True or False, got "
                                 f"{clus['names']!r} (the names themselves are label=)")
    return (node, edge, clus, cluster_colors(net.n_clusters, clus["cmap"]),
            cluster_labels(net, one_based=one_based, label=label), bool(clus["names"]),
            legend_loc_of(legend_loc, title, "upper right", shown=False))


def _positions(net, pos, seed):
    """``pos`` (a layout name, an (L, 2) array or a node mapping) as (L, 2)."""
    if pos is None or isinstance(pos, str):
        return network_layout(net, "clusters" if pos is None else pos, seed=seed)
    return _as_positions(pos, net.nodes, "node")


def _points_per_unit(ax, box):
    """Points per data unit of an equal-aspect axes showing ``box``."""
    fig = ax.figure
    w_in, h_in = fig.get_size_inches()
    pos = ax.get_position()
    w_pt, h_pt = pos.width * w_in * 72.0, pos.height * h_in * 72.0
    span = np.maximum(np.asarray(box[2:]) - np.asarray(box[:2]), 1e-12)
    return float(min(w_pt / span[0], h_pt / span[1]))


def _finish_graph_axes(ax, boxes):
    """Equal aspect, no frame, limits covering every (xmin, ymin, xmax, ymax)."""
    b = np.asarray(boxes, dtype=float)
    lo, hi = b[:, :2].min(axis=0), b[:, 2:].max(axis=0)
    margin = 0.05 * max(float((hi - lo).max()), 1.0)
    ax.set_xlim(lo[0] - margin, hi[0] + margin)
    ax.set_ylim(lo[1] - margin, hi[1] + margin)
    ax.set_aspect("equal", adjustable="box")
    ax.set_axis_off()


#: Default size guard of :func:`plot_network`.
MAX_DRAWN_NODES = 2_000
MAX_DRAWN_EDGES = 20_000


def _check_drawable(net, max_size):
    try:
        max_nodes, max_edges = max_size
    except (TypeError, ValueError):
        raise ParameterError(
            f"max_size must be a pair (nodes, edges), got {max_size!r}") from None
    max_nodes = check_int(max_nodes, "max_size[0] (nodes)", minimum=1)
    max_edges = check_int(max_edges, "max_size[1] (edges)", minimum=1)
    if net.n_agents > max_nodes or net.n_edges > max_edges:
        raise ParameterError(
            f"the network has {net.n_agents} nodes and {net.n_edges} edges, above "
            f"max_size=({max_nodes}, {max_edges}): a drawing with one "
            "artist per node and edge would take very long and be unreadable; "
            "draw the quotient graph (plot_quotient), or pass a larger "
            "max_size=(nodes, edges) to draw it anyway")


def plot_network(net, ax=None, *, pos=None, seed=0, one_based=False, label=None,
                 title=None, legend_loc=None, figsize=None, node_kw=None, edge_kw=None,
                 cluster_kw=None, fontsize=8, max_size=(MAX_DRAWN_NODES, MAX_DRAWN_EDGES)):
    """Draw the clustered digraph (Fig. 1(a), Fig. 2 left of the paper).

    Nodes in their cluster's colour (:func:`cluster_colors`), each cluster outlined,
    every edge ``k -> l`` (``net.adjacency[l, k] > 0``, eq. (2)) an arrow from k to l
    whose width grows with its weight; reciprocal edges bend to opposite sides.

    Parameters
    ----------
    net : ClusteredNetwork
    ax : matplotlib.axes.Axes, optional
    pos : {"clusters", "spring"}, (L, 2) array_like or mapping node -> (x, y), optional
        Node positions, or the name of a :func:`network_layout` (default
        ``"clusters"``).
    seed : int
        Seed of the ``"spring"`` layout.
    one_based : bool
        Number nodes and clusters from 1, as the paper does.
    label : sequence of str, optional
        Cluster names, one per cluster (default :func:`cluster_labels`).
    title : str, optional
    legend_loc : str, int or bool, optional
        A legend with one entry per cluster at this location (True:
        ``"upper right"``); default None: no legend.
    figsize : (float, float), optional
    node_kw : dict, optional
        ``Axes.scatter`` keywords (default ``s=300``), and ``labels``: True
        (default, ``net.nodes``, or indices + 1 with ``one_based``), False,
        one label per node or a ``{node: label}`` mapping.
    edge_kw : dict, optional
        ``FancyArrowPatch`` keywords (default ``color="0.2"``,
        ``mutation_scale=11``), and ``linewidth``: a constant or ``(w_min,
        w_max)`` (default ``(0.6, 2.0)``, scaled by weight / max weight);
        ``rad``: the arc radius of reciprocal edges (0.2); ``labels``: write
        the weights (False), as ``fmt.format(w)`` (``"{:.3g}"``).
    cluster_kw : dict, optional
        Keywords of the outline patches, and ``shape``: ``"hull"``
        (default), ``"box"`` or None; ``names``: write the cluster names
        (True); ``cmap``: the cluster colours (:func:`cluster_colors`).
    fontsize : float
        Size of the node and edge labels (cluster names: one point more).
    max_size : (int, int)
        The largest network drawn, ``(nodes, edges)`` (default 2,000 and
        20,000); a larger one raises before any work.

    Returns
    -------
    ConsensusPlot
        ``artists``: ``"nodes"`` (PathCollection, offset l = node l), ``"edges"``
        (FancyArrowPatch list, in the order of ``"edge_list"``, the ``(source, target,
        weight)`` tuples), ``"clusters"`` (one patch per cluster), ``"node_labels"``,
        ``"edge_labels"``, ``"cluster_names"`` (Text lists) and ``"positions"`` (the (L,
        2) array used).

    Raises
    ------
    DimensionError
        ``pos`` of the wrong shape.
    ParameterError
        Unknown layout, ``shape`` or style key, a wrong number of labels, a
        network above ``max_size``.
    ParameterTypeError
        A style dict that is not a dict.

    See Also
    --------
    plot_quotient, network_layout, cluster_colors

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from gcons_control import paper_network
    >>> from gcons_control.plotting import plot_network
    >>> out = plot_network(paper_network(), one_based=True,
    ...                    edge_kw={"color": "tab:gray", "labels": True})
    >>> len(out.artists["nodes"].get_offsets()), len(out.artists["edges"])
    (10, 19)
    >>> [t.get_text() for t in out.artists["cluster_names"]]
    ['C1', 'C2', 'C3', 'C4', 'C5']
    >>> plt.close(out.figure)
    """
    _check_drawable(net, max_size)
    node, edge, clus, colors, names, write_names, loc = _graph_styles(
        net, one_based, label, title, legend_loc, node_kw, {"labels": True, "s": 300},
        edge_kw, (0.6, 2.0), False, cluster_kw, {"shape": "hull"},
        artist_keys(Polygon) | artist_keys(FancyBboxPatch))
    shape = clus["shape"]
    if shape not in ("hull", "box", None):
        raise ParameterError(
            f"cluster_kw['shape'] must be 'hull', 'box' or None, got {shape!r}")
    P = _positions(net, pos, seed)
    node_texts = _node_label_texts(net, node.pop("labels"), one_based)
    node_size = node["s"]
    fig, axs = figure_and_axes(ax, 1, 1, figsize or (4.5, 4.5), "plot_network")
    ax = axs[0, 0]
    edges = _edge_triples(net.adjacency)
    node_colors = colors[np.asarray(net.labels)]
    nodes, arrows, texts, elabels = _draw_digraph(
        ax, P, edges, node_colors=node_colors, node_texts=node_texts,
        node_kw={"s": node_size, **node.pop("artist")},
        edge_kw={**edge, "artist": {"color": "0.2", "mutation_scale": 11, **edge["artist"]}},
        fontsize=fontsize)

    s = _typical_spacing(P)
    # margin of the cluster outlines: 0.42 node spacings, but at least the
    # node radius (points) + 4 points, converted with the axes' current
    # scale (an estimate: the layout engine may still resize the axes)
    rough = np.r_[P.min(axis=0) - s, P.max(axis=0) + s]
    pad = max(0.42 * s, (np.sqrt(node_size) / 2 + 4.0) / _points_per_unit(ax, rough))
    patches, name_texts, boxes = [], [], [np.r_[P.min(axis=0) - pad, P.max(axis=0) + pad]]
    middle = P.mean(axis=0)
    for i, members in enumerate(net.cluster_positions):
        Q = P[list(members)]
        edge_color = mcolors.to_rgba(colors[i], 0.9)
        style = {"facecolor": mcolors.to_rgba(colors[i], 0.14), "edgecolor": edge_color,
                 "linewidth": 1.2, "zorder": 1, **clus["artist"]}
        if shape == "hull":
            patch = Polygon(_rounded_hull(Q, pad), closed=True, **style)
        elif shape == "box":
            lo, hi = Q.min(axis=0), Q.max(axis=0)
            patch = FancyBboxPatch(tuple(lo), *(hi - lo), boxstyle=f"round,pad={pad}", **style)
        if shape is not None:
            ax.add_patch(patch)
            patches.append(patch)
        if write_names:
            c = Q.mean(axis=0)
            u = c - middle
            nu = float(np.hypot(*u))
            u = u / nu if nu > 1e-9 * s else np.array([0.0, 1.0])
            reach = float(np.max((Q - c) @ u)) + pad + 0.12 * s
            xy = c + reach * u
            ha = "left" if u[0] > 0.35 else "right" if u[0] < -0.35 else "center"
            va = "bottom" if u[1] > 0.35 else "top" if u[1] < -0.35 else "center"
            name_texts.append(ax.text(xy[0], xy[1], names[i], ha=ha, va=va,
                                      fontsize=fontsize + 1, color=edge_color, zorder=5))
            boxes.append(np.r_[xy - 0.6 * s, xy + 0.6 * s])
    _finish_graph_axes(ax, boxes)
    set_title(fig, axs, title)
    leg = cluster_legend(ax, colors, names, loc) if loc is not None else None
    lines = line_array((1, 1))
    lines[0, 0] = [nodes, *arrows, *patches, *texts, *elabels, *name_texts]
    return ConsensusPlot(lines, axs, fig, leg, artists={
        "nodes": nodes, "edges": arrows, "edge_list": edges, "clusters": patches,
        "node_labels": texts, "edge_labels": elabels, "cluster_names": name_texts,
        "positions": P})


def plot_quotient(net, ax=None, *, pos=None, seed=0, one_based=False, label=None,
                  title=None, legend_loc=None, figsize=None, node_kw=None, edge_kw=None,
                  cluster_kw=None, fontsize=8):
    """Draw the quotient graph (Definition 2; Fig. 1(b), Fig. 2 right).

    Node i is cluster C_i in its :func:`cluster_colors` colour; the edge
    ``j -> i`` carries ``alpha_ij = net.quotient_adjacency[i, j]`` (eq. (6)).

    Parameters
    ----------
    net : ClusteredNetwork
        Must satisfy Assumption 1.
    ax : matplotlib.axes.Axes, optional
    pos : {"clusters", "spring"}, (N, 2) array_like or mapping cluster index -> (x, y), optional
        Default: the centre of each cluster in :func:`network_layout`, so the
        quotient graph matches the network drawn next to it.
    seed, one_based, label, title, legend_loc, figsize, fontsize
        As in :func:`plot_network`.
    node_kw : dict, optional
        ``Axes.scatter`` keywords (default ``s=650``).
    edge_kw : dict, optional
        As in :func:`plot_network`, with the defaults ``linewidth=(0.8,
        2.2)``, ``mutation_scale=12`` and ``labels=True``.
    cluster_kw : dict, optional
        ``names`` (write them on the nodes, True) and ``cmap``.

    Returns
    -------
    ConsensusPlot
        ``artists``: ``"nodes"`` (offset i = cluster i), ``"edges"``,
        ``"edge_list"`` (``(j, i, alpha_ij)``, same order), ``"edge_labels"``,
        ``"node_labels"`` and ``"positions"`` ((N, 2) array).

    Raises
    ------
    NotEquitableError
        The clustering violates Assumption 1.
    DimensionError, ParameterError, ParameterTypeError
        As in :func:`plot_network`.

    See Also
    --------
    plot_network, gcons_control.ClusteredNetwork.quotient_graph

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import gcons_control as gc
    >>> out = gc.plotting.plot_quotient(gc.paper_network(), one_based=True)
    >>> sorted({t.get_text() for t in out.artists["edge_labels"]})
    ['0.1', '0.2']
    >>> plt.close(out.figure)
    """
    node, edge, clus, colors, names, write_names, loc = _graph_styles(
        net, one_based, label, title, legend_loc, node_kw, {"s": 650}, edge_kw, (0.8, 2.2),
        True, cluster_kw, {}, set())
    alpha = net.quotient_adjacency          # NotEquitableError before any drawing
    if pos is None or isinstance(pos, str):
        P_nodes = _positions(net, pos, seed)
        P = np.array([P_nodes[list(c)].mean(axis=0) for c in net.cluster_positions])
    else:
        P = _as_positions(pos, range(net.n_clusters), "cluster")
    fig, axs = figure_and_axes(ax, 1, 1, figsize or (4.0, 4.0), "plot_quotient")
    ax = axs[0, 0]
    edges = _edge_triples(alpha)
    nodes, arrows, texts, elabels = _draw_digraph(
        ax, P, edges, node_colors=colors, node_texts=names if write_names else None,
        node_kw={"s": node["s"], **node["artist"]},
        edge_kw={**edge, "artist": {"color": "0.2", "mutation_scale": 12, **edge["artist"]}},
        fontsize=fontsize)
    s = _typical_spacing(P)
    _finish_graph_axes(ax, [np.r_[P.min(axis=0) - 0.35 * s, P.max(axis=0) + 0.35 * s]])
    set_title(fig, axs, title)
    leg = cluster_legend(ax, colors, names, loc) if loc is not None else None
    lines = line_array((1, 1))
    lines[0, 0] = [nodes, *arrows, *texts, *elabels]
    return ConsensusPlot(lines, axs, fig, leg, artists={
        "nodes": nodes, "edges": arrows, "edge_list": edges, "edge_labels": elabels,
        "node_labels": texts, "positions": P})
