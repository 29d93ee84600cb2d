"""Clusterings (private): :func:`parse_clusters`, the one parser of a clustering."""

from collections.abc import Mapping

import numpy as np

from ._components import stable_order
from .exceptions import ClusteringError

__all__ = []


def _is_scalar_label(x):
    try:
        iter(x)
    except TypeError:
        return True
    return isinstance(x, (str, bytes))


def is_partition_form(clusters):
    """True if ``clusters`` lists clusters (sequences of nodes), not labels."""
    if isinstance(clusters, np.ndarray):
        return clusters.ndim == 2 or (clusters.dtype == object and clusters.size > 0
                                      and not _is_scalar_label(clusters.flat[0]))
    return len(clusters) > 0 and all(not _is_scalar_label(c) for c in clusters)


def _as_array(x):
    try:
        return np.asarray(x)
    except ValueError:                  # ragged
        return np.asarray(x, dtype=object)


def _index_array(members, what):
    arr = _as_array(members)
    if arr.ndim != 1:
        raise ClusteringError(f"{what} must be a flat sequence of nodes, got "
                              f"{list(members)[:5]!r}")
    if arr.size and arr.dtype.kind not in "iu":
        if arr.dtype.kind == "f" and np.all(np.mod(arr, 1) == 0):
            arr = arr.astype(np.intp)
        elif arr.dtype.kind == "b" or arr.dtype == object and any(
                isinstance(x, (bool, np.bool_)) for x in arr.tolist()):
            raise ClusteringError(f"{what} must hold node indices, got booleans "
                                  f"{list(members)[:5]!r}")
        else:
            raise ClusteringError(
                f"{what} must hold integer node indices, got {list(members)[:5]!r}")
    return arr.astype(np.intp)


def parse_clusters(clusters, n, nodes=None, *, name="clusters", lazy=False):
    """``(labels, order, offsets, names)`` of a clustering of ``n`` nodes (eq. (5)).

    ``clusters``: a partition (sequences of node indices, or of names when
    ``nodes`` is given; also ``{cluster name: [nodes]}``) kept in its order, or
    one hashable label per node (also ``{node: label}``), clusters numbered by
    first appearance (integer labels exactly ``0..N-1`` keep their numbers).
    Cluster ``i`` is ``order[offsets[i]:offsets[i + 1]]``; ``names`` are the
    labels, the mapping's keys or ``0..N-1`` (a ``range`` with ``lazy``).
    Anything but a partition raises ClusteringError naming ``name``.
    """
    labels, order, offsets, names = _parse(clusters, n, nodes, name)
    if isinstance(names, range) and not lazy:
        names = tuple(names)
    return labels, order, offsets, names


def _parse(clusters, n, nodes, name):
    if clusters is None or isinstance(clusters, (str, bytes)):
        raise ClusteringError(
            f"{name} must be a sequence of clusters (each a sequence of nodes) "
            f"or one label per node, got {clusters!r}")
    if isinstance(clusters, Mapping):
        return _parse_mapping(clusters, n, nodes, name)
    if _is_scalar_label(clusters):
        raise ClusteringError(f"{name} must be a sequence, got {type(clusters).__name__}")
    if not isinstance(clusters, np.ndarray):
        clusters = list(clusters)
    if len(clusters) == 0:
        raise ClusteringError(f"{name} is empty; expected a partition of {n} nodes")
    if is_partition_form(clusters):
        return _parse_partition(clusters, n, nodes, name)
    if not isinstance(clusters, np.ndarray) and any(not _is_scalar_label(c)
                                                     for c in clusters):
        raise ClusteringError(f"{name} mixes labels and clusters; pass either one "
                              "label per node or a sequence of node sequences")
    return _parse_labels(clusters, n, name)


def is_cluster_mapping(clusters):
    """True for a ``{cluster: [nodes]}`` mapping, False for ``{node: label}``."""
    values = list(clusters.values())
    return bool(values) and all(not _is_scalar_label(v) for v in values)


def _parse_mapping(clusters, n, nodes, name):
    if not clusters:
        raise ClusteringError(f"{name} is empty; expected a partition of {n} nodes")
    values = list(clusters.values())
    scalar = [_is_scalar_label(v) for v in values]
    if not any(scalar):                       # {cluster: [nodes]}
        labels, order, offsets, _ = _parse_partition(values, n, nodes, name)
        return labels, order, offsets, tuple(clusters)
    if not all(scalar):
        raise ClusteringError(
            f"{name} mixes the two mapping forms; pass {{cluster: [nodes]}} (every "
            "value a list of nodes) or {node: label} (every value one label)")
    keys = tuple(range(n)) if nodes is None else tuple(nodes)
    missing = [v for v in keys if v not in clusters]
    if missing:
        raise ClusteringError(
            f"{name} mapping has no label for {len(missing)} node(s), e.g. "
            f"{missing[:5]!r}; a {{node: label}} mapping needs every node, a "
            "{cluster: [nodes]} mapping lists nodes (e.g. {'C1': [0, 1]})")
    keyset = set(keys)
    extra = [v for v in clusters if v not in keyset]
    if extra:
        raise ClusteringError(
            f"{name} mapping names node(s) not in the graph: {extra[:5]!r}")
    return _parse_labels([clusters[v] for v in keys], n, name)


def _shown_names(nodes):
    return ", ".join(map(repr, nodes[:4])) + (", ..." if len(nodes) > 4 else "")


def _parse_partition(clusters, n, nodes, name):
    index = None if nodes is None else {v: i for i, v in enumerate(nodes)}
    parts = []
    for c, members in enumerate(clusters):
        members = list(members)
        if not members:
            raise ClusteringError(f"{name}[{c}] is empty; clusters must be non-empty")
        if index is not None:
            unknown = [v for v in members if v not in index]
            if unknown:
                raise ClusteringError(
                    f"{name}[{c}] names node(s) not in the graph: {unknown[:5]!r}; the "
                    f"nodes have names ({_shown_names(nodes)}) and clusters list those "
                    "names, never positions (net.clusters gives them by name, "
                    "net.cluster_positions by position)")
            members = [index[v] for v in members]
        parts.append(_index_array(members, f"{name}[{c}]"))
    order = np.concatenate(parts)
    bad = (order < 0) | (order >= n)
    if bad.any():
        raise ClusteringError(
            f"{name} names node(s) {np.unique(order[bad])[:10].tolist()} that do not "
            f"exist (the network has nodes 0..{n - 1}: without nodes=, the nodes are "
            "named by their positions; pass nodes= to give them other names, or "
            "build a networkx graph with ClusteredNetwork.from_networkx, which keeps "
            "its node names and edge direction)")
    count = np.bincount(order, minlength=n)
    if (count > 1).any():
        dup = np.flatnonzero(count > 1)
        raise ClusteringError(
            f"{name} overlap: node(s) {dup[:10].tolist()} belong to more than one "
            "cluster (or are listed twice)")
    if (count == 0).any():
        miss = np.flatnonzero(count == 0)
        more = f" and {miss.size - 10} more" if miss.size > 10 else ""
        raise ClusteringError(
            f"{name} miss node(s) {miss[:10].tolist()}{more}; every agent must "
            "belong to exactly one cluster")
    sizes = np.array([p.size for p in parts])
    offsets = np.r_[0, np.cumsum(sizes)].astype(np.intp)
    labels = np.empty(n, dtype=np.intp)
    labels[order] = np.repeat(np.arange(len(parts)), sizes)
    return labels, order.astype(np.intp), offsets, range(len(parts))


def _parse_labels(clusters, n, name):
    if len(clusters) != n:
        raise ClusteringError(
            f"{name} as labels must have one label per agent ({n}), got "
            f"{len(clusters)}; to list clusters, pass a sequence of node sequences")
    arr = _as_array(clusters)
    fast = arr.ndim == 1 and (
        arr.dtype.kind in "iub"
        or (arr.dtype.kind in "US" and (isinstance(clusters, np.ndarray)
                                       or all(isinstance(c, str) for c in clusters))))
    # clusters are numbered by the first appearance of their label in node
    # order, except integer labels that are exactly 0..N-1: they are the numbers
    if fast and arr.dtype.kind in "iu" and n and arr.min() == 0 and arr.max() < n:
        # exactly 0..N-1 when every number up to the largest occurs: one count
        sizes = np.bincount(arr.astype(np.intp, copy=False))
        if sizes.all():
            labels = arr.astype(np.intp, copy=True)
            order = stable_order(labels)          # (nodes already cluster by cluster: one pass)
            offsets = np.r_[0, np.cumsum(sizes)].astype(np.intp)
            return labels, order, offsets, range(sizes.size)
    if fast:
        uniq, first, inv = np.unique(arr, return_index=True, return_inverse=True)
        by_first = np.argsort(first, kind="stable")
        rank = np.empty(uniq.size, dtype=np.intp)
        rank[by_first] = np.arange(uniq.size)
        labels = rank[inv.ravel()].astype(np.intp)
        names = tuple(uniq[by_first].tolist())
    else:
        items = clusters.tolist() if isinstance(clusters, np.ndarray) else list(clusters)
        mapping = {}
        try:
            labels = np.fromiter((mapping.setdefault(c, len(mapping)) for c in items),
                                 dtype=np.intp, count=n)
        except TypeError as exc:
            raise ClusteringError(f"{name} labels must be hashable: {exc}") from None
        names = tuple(mapping)
    order = stable_order(labels).astype(np.intp, copy=False)
    sizes = np.bincount(labels)
    offsets = np.r_[0, np.cumsum(sizes)].astype(np.intp)
    return labels, order, offsets, names
