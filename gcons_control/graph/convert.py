"""Networks from and to networkx graphs and edge lists (the bodies of the ``ClusteredNetwork`` constructors).

The networkx edge ``(k, l)`` and the edge ``sources[e] = k, targets[e] = l``
are the edge k -> l, weight ``adjacency[l, k]`` (networkx's
``to_numpy_array`` puts it at ``[k, l]``, the transpose).
"""

from collections.abc import Mapping
import numbers

import numpy as np
import scipy.sparse as sp

from .._clusters import is_cluster_mapping, is_partition_form
from .._validation import check_choice
from ..exceptions import ParameterError, ClusteringError, DimensionError, ParameterTypeError

__all__ = []


def _check_digraph(G):
    import networkx as nx

    if not isinstance(G, nx.Graph):
        raise ParameterTypeError(f"G must be a networkx.DiGraph, got {type(G).__name__}")
    if G.is_multigraph():
        raise ParameterTypeError(
            "G is a multigraph; parallel edges have no meaning in eq. (2): "
            "combine them into one weighted edge (e.g. nx.DiGraph with summed weights)")
    if not G.is_directed():
        raise ParameterTypeError(
            "G is undirected; convert it with G.to_directed() so that every "
            "edge becomes two directed edges")
    if G.number_of_nodes() == 0:
        raise ParameterTypeError("G has no nodes")


def _edge_weights(G, weight):
    """Weights of ``G.edges`` in edge order; every edge must carry ``weight``."""
    if weight is None:
        return np.ones(G.number_of_edges())
    out = []
    for u, v, d in G.edges(data=True):
        if weight not in d:
            raise ParameterError(
                f"G: edge {u!r} -> {v!r} has no {weight!r} attribute; give every "
                f"edge a weight, or pass weight=None for unit weights")
        w = d[weight]
        if (not isinstance(w, (numbers.Real, np.number))
                or isinstance(w, (complex, np.complexfloating))):
            raise ParameterError(
                f"G: edge {u!r} -> {v!r} has {weight}={w!r}; edge weights must be "
                f"real numbers")
        out.append(float(w))
    return np.asarray(out, dtype=float)


def _networkx_clusters(G, nodes, clusters):
    """One label per node from an attribute name or a mapping; else unchanged."""
    if isinstance(clusters, str):
        missing = [v for v in nodes if clusters not in G.nodes[v]]
        if missing:
            raise ClusteringError(
                f"clusters names the node attribute {clusters!r}, but "
                f"{len(missing)} node(s) lack it, e.g. {missing[:5]!r}")
        return [G.nodes[v][clusters] for v in nodes]
    if isinstance(clusters, Mapping):
        if is_cluster_mapping(clusters):     # {cluster: [nodes]}: the parser reads it
            return clusters
        missing = [v for v in nodes if v not in clusters]
        if missing:
            raise ClusteringError(
                f"clusters mapping has no label for {len(missing)} node(s), "
                f"e.g. {missing[:5]!r}")
        return [clusters[v] for v in nodes]
    return clusters


def oriented(W, dense, convention):
    """``(W, dense)`` in the package's convention (row l = in-weights): transposed for ``"out"``."""
    if convention is None or check_choice(convention, "convention", ("in", "out")) == "in":
        return W, dense
    dense = None if dense is None else np.ascontiguousarray(dense.T)
    if dense is not None:
        dense.setflags(write=False)
    return sp.csr_array(W.T), dense


def network_from_networkx(cls, G, clusters, weight="weight", **kwargs):
    """``cls`` built from the networkx digraph ``G`` (see ``from_networkx``)."""
    _check_digraph(G)
    nodes = list(G.nodes)
    index = {v: i for i, v in enumerate(nodes)}
    w = _edge_weights(G, weight)
    src = np.fromiter((index[u] for u, _ in G.edges), dtype=np.intp, count=w.size)
    dst = np.fromiter((index[v] for _, v in G.edges), dtype=np.intp, count=w.size)
    W = sp.csr_array((w, (dst, src)), shape=(len(nodes), len(nodes)))
    return cls(W, _networkx_clusters(G, nodes, clusters), nodes=nodes, **kwargs)


def network_to_networkx(net):
    """``net`` as a networkx DiGraph (see ``ClusteredNetwork.to_networkx``)."""
    import networkx as nx

    W = net.csr.adjacency
    names = net.cluster_names
    nodes = net.nodes
    G = nx.DiGraph()
    G.add_nodes_from((v, {"cluster": names[c]}) for v, c in zip(nodes, net.labels.tolist()))
    rows = np.repeat(np.arange(W.shape[0]), np.diff(W.indptr))
    G.add_weighted_edges_from(
        (nodes[k], nodes[l], w) for k, l, w in zip(W.indices.tolist(), rows.tolist(),
                                                    W.data.tolist()))
    return G


def _as_index_array(x, name):
    arr = np.asarray(x)
    if arr.ndim != 1:
        raise DimensionError(f"{name} must be 1-D, got shape {arr.shape}")
    if arr.size and arr.dtype.kind not in "iu":
        if arr.dtype.kind == "f" and np.all(np.mod(arr, 1) == 0):
            arr = arr.astype(np.intp)
        else:
            raise ParameterError(
                f"{name} must hold integer node indices, got dtype {arr.dtype}")
    return arr.astype(np.intp, copy=False)


def _default_n_agents(src, dst, clusters):
    if isinstance(clusters, Mapping) and is_cluster_mapping(clusters):
        clusters = list(clusters.values())
    if isinstance(clusters, (Mapping, str, bytes)) or not is_partition_form(clusters):
        return len(clusters)
    # a partition of range(L) names every node, isolated ones too
    top = max(src.max(initial=-1), dst.max(initial=-1))
    for c in clusters:
        c = np.asarray(list(c))
        if c.size and c.dtype.kind in "iuf":
            top = max(top, c.max())
    return int(top) + 1


def network_from_edges(cls, sources, targets, weights, clusters, *, n_agents=None,
                       **kwargs):
    """``cls`` built from edge arrays (see ``ClusteredNetwork.from_edges``)."""
    if clusters is None:
        raise ClusteringError("clusters is required")
    src = _as_index_array(sources, "sources")
    dst = _as_index_array(targets, "targets")
    if src.shape != dst.shape:
        raise DimensionError(
            f"sources and targets must have the same length, got {src.size} and {dst.size}")
    if weights is None:
        w = np.ones(src.size)
    else:
        w = np.asarray(weights)
        if w.dtype.kind not in "biuf":
            raise ParameterError(f"weights must be real numbers, got dtype {w.dtype}")
        w = w.astype(float)
        if w.ndim != 1 or w.size != src.size:
            raise DimensionError(
                f"weights must be 1-D of length {src.size}, got shape {w.shape}")
    if not isinstance(clusters, (np.ndarray, Mapping, str, bytes)):
        clusters = list(clusters)
    n_agents = int(_default_n_agents(src, dst, clusters) if n_agents is None else n_agents)
    for name, arr in (("sources", src), ("targets", dst)):
        if arr.size and (arr.min() < 0 or arr.max() >= n_agents):
            raise ParameterError(
                f"{name} must lie in range(n_agents={n_agents}), found "
                f"{int(arr.min())}..{int(arr.max())}")
    W = sp.coo_array((w, (dst, src)), shape=(n_agents, n_agents)).tocsr()
    return cls(W, clusters, **kwargs)
