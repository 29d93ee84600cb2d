"""A user's clustered network in files: read it, write it back out.

* :func:`read_network` -- a graph file (edge-list CSV, GraphML or JSON
  node-link) plus a clustering (a clusters file, a node attribute of the
  graph file, or Python data) -> :class:`~gcons_control.ClusteredNetwork`.
* :func:`read_clusters` -- a clusters file (CSV ``node,cluster`` or JSON)
  -> ``{cluster: [node, ...]}``.
* :func:`write_network` -- a network -> the same files, which
  :func:`read_network` reads back with the same weights (bit for bit),
  clusters, representatives and names (see its Notes).

Weights are never invented: every GraphML/JSON edge must carry the weight
attribute and every row of a weighted CSV edge list its weight, or it is an
error naming the edge or line; unit weights only with ``weight=None`` (or
a CSV edge list without any weight column).

Every malformed file raises :class:`~gcons_control.exceptions.FileFormatError`
whose message names the file, the line when it is known (always for CSV, for
JSON syntax errors, and for GraphML elements located in the text) and what
is wrong; ``exc.path`` and ``exc.line`` hold the same information.

Edge direction
--------------
A row ``source,target,weight`` (or a GraphML / node-link edge ``source ->
target``) is the edge *source -> target*: agent ``target`` listens to agent
``source`` with weight ``w`` (``adjacency[target, source] = w``, eq. (2)).

Node names
----------
Node names are kept as they are in the file: strings for CSV and GraphML,
strings or integers for JSON node-link. The node order of the network
(``net.nodes``) is the order of first appearance in the file (CSV), or the
order in which the nodes are listed (GraphML, JSON). Names in a clusters
file are matched to graph nodes exactly, or else by their string form (so
``"3"`` in a CSV clusters file matches the integer node ``3`` of a JSON
graph).

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs".
"""

import csv
import errno
import html
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._clusters import parse_clusters
from .exceptions import ClusteringError, FileFormatError, ParameterError, ParameterTypeError
from .graph.network import ClusteredNetwork

__all__ = [
    "read_network",
    "write_network",
    "read_clusters",
    "GRAPH_FORMATS",
    "CLUSTER_FORMATS",
    "DEFAULT_CLUSTER_ATTRIBUTE",
]

#: Graph file formats and the suffixes that select them when ``format=None``.
GRAPH_FORMATS = {
    "csv": (".csv", ".tsv", ".txt", ".edges", ".edgelist"),
    "graphml": (".graphml", ".xml"),
    "json": (".json",),
}

#: Clusters file formats and their suffixes.
CLUSTER_FORMATS = {
    "csv": (".csv", ".tsv", ".txt"),
    "json": (".json",),
}

#: Node attribute used for the clusters when ``clusters=None``.
DEFAULT_CLUSTER_ATTRIBUTE = "cluster"

_MAX_SHOWN = 5


# ----------------------------------------------------------------------
# small helpers
def _error(path, line, what):
    """A FileFormatError whose message is ``"<path>, line <n>: <what>"``."""
    where = f"{path}" if line is None else f"{path}, line {line}"
    return FileFormatError(f"{where}: {what}", path=str(path), line=line)


def _read_text(path):
    """The file's text (UTF-8, BOM dropped); OSError propagates."""
    try:
        with open(path, encoding="utf-8-sig", newline="") as fh:
            return fh.read()
    except UnicodeDecodeError as exc:
        # line of the first undecodable byte
        with open(path, "rb") as fh:
            raw = fh.read()
        line = raw.count(b"\n", 0, exc.start) + 1
        raise _error(path, line, f"not UTF-8 text ({exc.reason} at byte "
                                 f"{exc.start})") from None


def _line_of(text, pos):
    return text.count("\n", 0, pos) + 1


def _fmt_names(names):
    names = list(names)
    shown = ", ".join(repr(v) for v in names[:_MAX_SHOWN])
    more = f" and {len(names) - _MAX_SHOWN} more" if len(names) > _MAX_SHOWN else ""
    return shown + more


def _detect_format(path, table, what, fmt):
    if fmt is not None:
        if fmt not in table:
            raise ParameterError(
                f"format must be one of {sorted(table)} or None, got {fmt!r}")
        return fmt
    suffix = Path(path).suffix.lower()
    for name, suffixes in table.items():
        if suffix in suffixes:
            return name
    known = ", ".join(f"{s} ({name})" for name, ss in table.items() for s in ss)
    fix = (f"pass format={sorted(table)}" if what == "graph" else
           "rename the file with one of these suffixes")
    raise _error(path, None,
                 f"cannot tell the {what} format from the suffix "
                 f"{suffix or '(none)'!r}; known suffixes: {known}; {fix}")


def _parse_weight(text):
    """float of a weight field, or raise ValueError with the reason."""
    if isinstance(text, bool):
        raise ParameterError(f"weight {text!r} is a boolean, not a number")
    if isinstance(text, (int, float)):
        w = float(text)
    else:
        s = str(text).strip()
        try:
            w = float(s)
        except ValueError:
            raise ParameterError(f"weight {s!r} is not a number") from None
    if not math.isfinite(w):
        raise ParameterError(f"weight {text!r} is not finite")
    if w < 0:
        raise ParameterError(
            f"weight {text!r} is negative (the paper's graphs are nonnegative)")
    return w


@dataclass
class _Graph:
    """What a graph reader found, before the clustering is applied."""

    path: str
    nodes: list
    src: list = field(default_factory=list)
    dst: list = field(default_factory=list)
    weights: list = field(default_factory=list)
    node_attrs: dict = field(default_factory=dict)   # node -> dict
    node_line: object = None                         # node -> line or None
    kind: str = "csv"


def _add_edge(g, seen, index, u, v, w, line, self_loops, describe):
    """Append the edge u -> v (names) with validation shared by all readers."""
    prefix = f"{describe}: " if describe else ""
    if u == v:
        if self_loops == "ignore":
            return
        raise _error(g.path, line,
                     f"{prefix}self-loop {u!r} -> {u!r}; a self-loop "
                     "multiplies x_l - x_l = 0 in eq. (2) and has no effect; "
                     "remove it or pass self_loops='ignore'")
    for name in (u, v):
        if name not in index:
            index[name] = len(g.nodes)
            g.nodes.append(name)
    key = (index[u], index[v])
    if key in seen:
        first = seen[key]
        where = f" (first on line {first})" if first is not None else ""
        raise _error(g.path, line,
                     f"{prefix}duplicate edge {u!r} -> {v!r}{where}; give "
                     "each edge once with its total weight")
    seen[key] = line
    g.src.append(key[0])
    g.dst.append(key[1])
    g.weights.append(w)


# ----------------------------------------------------------------------
# CSV edge list
def _header_columns(fields, names, expected, path, lineno):
    """Positions of the required columns ``names`` in a header row, or a
    FileFormatError naming the first missing one."""
    low = [f.lower() for f in fields]
    missing = [c for c in names if c not in low]
    if missing:
        raise _error(path, lineno,
                     f"header {','.join(fields)!r} has no column "
                     f"{missing[0]!r} (expected {expected})")
    return tuple(low.index(c) for c in names)


def _split_rows(text, path):
    """Yield (line_number, fields) for every non-blank, non-comment row.

    The delimiter is taken from the first content line: a comma, else a tab,
    else runs of whitespace. Comma/tab files are read with :mod:`csv`
    (quoted fields allowed).
    """
    lines = text.splitlines()
    first = next((ln for ln in lines if ln.strip() and not ln.lstrip().startswith("#")),
                 None)
    if first is None:
        return
    if "," in first or "\t" in first:
        delim = "," if "," in first else "\t"
        reader = csv.reader(text.splitlines(keepends=True), delimiter=delim, strict=True)
        start = 1
        try:
            for row in reader:
                lineno = start
                start = reader.line_num + 1
                if not row or all(not f.strip() for f in row):
                    continue
                if row[0].lstrip().startswith("#"):
                    continue
                yield lineno, [f.strip() for f in row]
        except csv.Error as exc:
            raise _error(path, reader.line_num, f"malformed CSV: {exc}") from None
    else:
        for lineno, ln in enumerate(lines, 1):
            s = ln.strip()
            if not s or s.startswith("#"):
                continue
            yield lineno, s.split()


_NO_WEIGHT_FIX = ("give every edge its weight, or pass weight=None for unit weights "
                  "(the weights in the file are then ignored)")


def _csv_weight_column(fields, weight, path, lineno):
    """Position of the weight column in a header row, or None for a file
    without one (a header naming only ``source`` and ``target``)."""
    if weight is None:
        return None
    low = [f.lower() for f in fields]
    if weight.lower() in low:
        return low.index(weight.lower())
    extra = [f for f in fields if f and f.lower() not in ("source", "target")]
    if extra:
        raise _error(path, lineno,
                     f"header has no column {weight!r} (columns: {', '.join(fields)}); "
                     "name the weight column with weight=, or pass weight=None for "
                     "unit weights")
    return None


class _CSVWeights:
    """Which rows of a CSV edge list carry a weight, and where.

    A file either has a weight column -- a header naming it, or (without a
    header) a third field on its first edge row -- and then every row needs
    its weight, or it has none and every edge weighs 1.  ``weight=None``
    ignores any weights.
    """

    def __init__(self, weight):
        self.weight = weight
        self.column = None          # header mode: index of the weight column
        self.first = None           # headerless: (line, has a weight) of the first row

    def text(self, fields, lineno, path, header):
        """The weight field of a row ('' for a unit weight)."""
        if self.weight is None:
            return ""
        if header:
            if self.column is None:
                return ""
            w = fields[self.column] if self.column < len(fields) else ""
            if not w:
                raise _error(path, lineno, f"no weight in column {self.weight!r}; "
                                           + _NO_WEIGHT_FIX)
            return w
        has = len(fields) == 3
        if self.first is None:
            self.first = (lineno, has)
        first_line, weighted = self.first
        if has and not fields[2]:
            raise _error(path, lineno, "empty weight; " + _NO_WEIGHT_FIX)
        if weighted and not has:
            raise _error(path, lineno, f"no weight (the first edge, line {first_line}, "
                                       "has one); " + _NO_WEIGHT_FIX)
        if has and not weighted:
            raise _error(path, lineno,
                         f"this row has a weight but the first edge (line {first_line}) "
                         "has none: either every row has a weight or none has; "
                         + _NO_WEIGHT_FIX)
        return fields[2] if has else ""


def _read_csv_graph(path, weight, self_loops):
    text = _read_text(path)
    g = _Graph(path=str(path), nodes=[], kind="csv")
    rows = _split_rows(text, path)
    index, seen = {}, {}
    cols = None          # header mode: (i_source, i_target)
    weights = _CSVWeights(weight)
    n_rows = 0
    for k, (lineno, fields) in enumerate(rows):
        low = [f.lower() for f in fields]
        if k == 0 and ("source" in low or "target" in low):
            cols = _header_columns(fields, ("source", "target"),
                                   "source,target[,weight]", path, lineno)
            weights.column = _csv_weight_column(fields, weight, path, lineno)
            continue
        if cols is None:
            if len(fields) < 2 or len(fields) > 3:
                hint = (" (a header row must name the columns source,target[,weight])"
                        if k == 0 else "")
                raise _error(path, lineno,
                             f"expected 2 or 3 fields (source,target[,weight]), found "
                             f"{len(fields)}{hint}")
            u, v = fields[0], fields[1]
        else:
            if len(fields) < max(cols) + 1:
                raise _error(path, lineno,
                             f"expected at least {max(cols) + 1} fields "
                             f"(source and target), found {len(fields)}")
            u, v = fields[cols[0]], fields[cols[1]]
        if not u or not v:
            which = "source" if not u else "target"
            raise _error(path, lineno, f"empty {which} node name")
        wtext = weights.text(fields, lineno, path, cols is not None)
        try:
            w = 1.0 if wtext == "" else _parse_weight(wtext)
        except ValueError as exc:
            hint = (" (a header row must name the columns source,target[,weight])"
                    if k == 0 and cols is None and "not a number" in str(exc) else "")
            raise _error(path, lineno, f"{exc}{hint}") from None
        _add_edge(g, seen, index, u, v, w, lineno, self_loops, None)
        n_rows += 1
    if n_rows == 0:
        raise _error(path, None, "no edges found (the file is empty or has only "
                                 "a header/comments)")
    return g


# ----------------------------------------------------------------------
# GraphML
_EDGE_TAG = re.compile(r"<(?:\w+:)?edge\b[^>]*>", re.S)
_NODE_TAG = re.compile(r"<(?:\w+:)?node\b[^>]*>", re.S)
_GRAPH_TAG = re.compile(r"<(?:\w+:)?graph\b[^>]*>", re.S)
_ATTR = re.compile(r"""\b(\w+)\s*=\s*(?:"([^"]*)"|'([^']*)')""")


def _tag_attrs(tag):
    return {m.group(1): html.unescape(m.group(2) if m.group(2) is not None else m.group(3))
            for m in _ATTR.finditer(tag)}


class _GraphMLLines:
    """Best-effort line numbers of GraphML elements, from the raw text."""

    def __init__(self, path):
        self.path = path
        self._text = None

    @property
    def text(self):
        if self._text is None:
            try:
                self._text = _read_text(self.path)
            except (OSError, FileFormatError):
                self._text = ""
        return self._text

    def graph(self):
        m = _GRAPH_TAG.search(self.text)
        return None if m is None else _line_of(self.text, m.start())

    def edges(self, u, v):
        """Lines of every <edge> element u -> v."""
        out = []
        for m in _EDGE_TAG.finditer(self.text):
            a = _tag_attrs(m.group(0))
            if a.get("source") == str(u) and a.get("target") == str(v):
                out.append(_line_of(self.text, m.start()))
        return out

    def value(self, exc):
        """Line of the <data> element whose text a conversion error quotes."""
        m = re.search(r"could not convert string to \w+: '(.*)'$", str(exc))
        if m is None:
            m = re.search(r"invalid literal for int\(\) with base 10: '(.*)'$", str(exc))
        if m is None:
            return None
        return _find_line(self.text, r">\s*" + re.escape(html.escape(m.group(1), quote=False))
                          + r"\s*</(?:\w+:)?data>")

    def node(self, v):
        for m in _NODE_TAG.finditer(self.text):
            if _tag_attrs(m.group(0)).get("id") == str(v):
                return _line_of(self.text, m.start())
        return None


def _read_graphml_graph(path, weight, self_loops):
    import xml.etree.ElementTree as ET

    import networkx as nx

    lines = _GraphMLLines(path)
    if not os.path.exists(path):
        raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), str(path))
    try:
        G = nx.read_graphml(path)
    except ET.ParseError as exc:
        line = exc.position[0] if getattr(exc, "position", None) else None
        raise _error(path, line, f"invalid XML: {exc}") from None
    except (nx.NetworkXError, ValueError, KeyError, TypeError) as exc:
        raise _error(path, lines.value(exc), f"invalid GraphML: {exc}") from None
    if not G.is_directed():
        raise _error(path, lines.graph(),
                     'the GraphML graph is undirected (edgedefault="undirected"); '
                     'group consensus needs a digraph: write it with '
                     'edgedefault="directed" (networkx: G.to_directed()) so that '
                     "each undirected edge becomes two directed edges")
    return _graph_from_nx(G, path, weight, self_loops, "graphml", lines)


# ----------------------------------------------------------------------
# JSON node-link
def _load_json(path):
    text = _read_text(path)
    try:
        return json.loads(text), text
    except json.JSONDecodeError as exc:
        raise _error(path, exc.lineno, f"invalid JSON: {exc.msg} (column "
                                       f"{exc.colno})") from None


def _find_line(text, pattern):
    m = re.search(pattern, text)
    return None if m is None else _line_of(text, m.start())


def _read_json_graph(path, weight, self_loops):
    import networkx as nx

    data, text = _load_json(path)
    if not isinstance(data, dict):
        raise _error(path, 1, f"expected a JSON object in node-link form "
                              f"({{\"directed\": true, \"nodes\": [...], \"edges\": "
                              f"[...]}}), found a JSON {type(data).__name__}")
    if "nodes" not in data:
        raise _error(path, None, 'node-link JSON has no "nodes" list')
    edges_key = "edges" if "edges" in data else "links" if "links" in data else None
    if edges_key is None:
        raise _error(path, None, 'node-link JSON has no "edges" (or "links") list')
    if "directed" not in data:
        raise _error(path, None,
                     'node-link JSON does not say "directed": true; group consensus '
                     "needs a digraph (write it from a networkx.DiGraph)")
    if data["directed"] is not True:
        raise _error(path, _find_line(text, r'"directed"\s*:'),
                     f'the node-link graph is undirected ("directed": '
                     f"{json.dumps(data['directed'])}); group consensus needs a "
                     "digraph: convert it with G.to_directed() so that each "
                     "undirected edge becomes two directed edges")
    nodes, links = data["nodes"], data[edges_key]
    if not isinstance(nodes, list) or not isinstance(links, list):
        raise _error(path, None, f'"nodes" and "{edges_key}" must be JSON lists')
    ids = set()
    for i, nd in enumerate(nodes):
        if not isinstance(nd, dict) or "id" not in nd:
            raise _error(path, None, f'nodes[{i}] is not an object with an "id"')
        if not isinstance(nd["id"], (str, int)) or isinstance(nd["id"], bool):
            raise _error(path, None, f'nodes[{i}] has id {nd["id"]!r}; node ids must '
                                     "be strings or integers")
        ids.add(nd["id"])
    for i, e in enumerate(links):
        if not isinstance(e, dict) or "source" not in e or "target" not in e:
            raise _error(path, None, f'{edges_key}[{i}] is not an object with '
                                     '"source" and "target"')
        for end in ("source", "target"):
            if e[end] not in ids:
                raise _error(path, None, f"{edges_key}[{i}] has {end} {e[end]!r}, "
                                         'which is not listed in "nodes"')
    try:
        G = nx.node_link_graph(data, edges=edges_key)
    except (nx.NetworkXError, ValueError, KeyError, TypeError) as exc:
        raise _error(path, None, f"invalid node-link JSON: {exc}") from None
    return _graph_from_nx(G, path, weight, self_loops, "json", None)


def _missing_weight(G, u, v, weight):
    """What is wrong when the edge u -> v has no attribute ``weight``."""
    names = sorted({str(k) for *_, d in G.edges(data=True) for k in d})
    found = (f"the edges' attributes are {', '.join(map(repr, names))}" if names
             else "the file's edges carry no attributes")
    return (f"edge {u!r} -> {v!r} has no weight attribute {weight!r} ({found}); name "
            "the attribute holding the weights with weight=, or pass weight=None for "
            "unit weights")


def _graph_from_nx(G, path, weight, self_loops, kind, lines):
    g = _Graph(path=str(path), nodes=[], kind=kind)
    if G.is_multigraph():
        for u, v in G.edges():
            if G.number_of_edges(u, v) > 1:
                ln = lines.edges(u, v) if lines is not None else []
                raise _error(path, ln[1] if len(ln) > 1 else None,
                             f"parallel edges {u!r} -> {v!r}; eq. (2) has one "
                             "weight per ordered pair: give each edge once with "
                             "its total weight")
    index, seen = {}, {}
    for v in G.nodes:
        index[v] = len(g.nodes)
        g.nodes.append(v)
        g.node_attrs[v] = dict(G.nodes[v])
    if not g.nodes:
        raise _error(path, lines.graph() if lines is not None else None,
                     "the graph has no nodes")
    def line_of(u, v):      # looked up only for an error (a scan of the text)
        found = lines.edges(u, v) if lines is not None else []
        return found[0] if found else None

    for u, v, d in G.edges(data=True):
        if weight is None:
            w = 1.0
        elif weight not in d:
            raise _error(path, line_of(u, v), _missing_weight(G, u, v, weight))
        else:
            try:
                w = _parse_weight(d[weight])
            except ValueError as exc:
                raise _error(path, line_of(u, v), f"edge {u!r} -> {v!r}: {exc}") from None
        _add_edge(g, seen, index, u, v, w, line_of(u, v) if u == v else None,
                  self_loops, f"edge {u!r} -> {v!r}")
    if lines is not None:
        g.node_line = lines.node
    return g


# ----------------------------------------------------------------------
# clusters files
@dataclass
class _Clusters:
    """Clusters read from a file: ``{label: [(name, line), ...]}`` in order."""

    path: str
    groups: dict
    text: str = ""

    def as_dict(self):
        return {c: [n for n, _ in members] for c, members in self.groups.items()}


def _read_csv_clusters(path):
    text = _read_text(path)
    groups, where = {}, {}
    cols = None
    n_rows = 0
    for k, (lineno, fields) in enumerate(_split_rows(text, path)):
        low = [f.lower() for f in fields]
        if k == 0 and ("node" in low or "cluster" in low):
            cols = _header_columns(fields, ("node", "cluster"), "node,cluster",
                                   path, lineno)
            continue
        if cols is None:
            if len(fields) != 2:
                raise _error(path, lineno,
                             f"expected 2 fields (node,cluster), found {len(fields)}")
            node, label = fields
        else:
            if len(fields) <= max(cols):
                raise _error(path, lineno,
                             f"expected at least {max(cols) + 1} fields (node and "
                             f"cluster), found {len(fields)}")
            node, label = fields[cols[0]], fields[cols[1]]
        if not node:
            raise _error(path, lineno, "empty node name")
        if not label:
            raise _error(path, lineno, f"node {node!r} has an empty cluster label")
        if node in where:
            raise _error(path, lineno,
                         f"node {node!r} is assigned twice (first on line "
                         f"{where[node]}); every node belongs to one cluster")
        where[node] = lineno
        groups.setdefault(label, []).append((node, lineno))
        n_rows += 1
    if n_rows == 0:
        raise _error(path, None, "no clusters found (the file is empty or has only "
                                 "a header/comments)")
    return _Clusters(str(path), groups, text)


def _is_name(x):
    return isinstance(x, (str, int)) and not isinstance(x, bool)


class _JSONCursor:
    """Line numbers of successive string tokens of a JSON text.

    The entries of a clusters file are visited in text order, so each
    token is searched from just after the previous one found; an integer
    name (ambiguous in the text) gets no line.
    """

    def __init__(self, text):
        self.text = text
        self.pos = 0

    def line(self, name, key=False):
        if not isinstance(name, str):
            return None
        pattern = re.escape(json.dumps(name)) + (r"\s*:" if key else r"(?!\s*:)")
        m = re.compile(pattern).search(self.text, self.pos)
        if m is None:
            return None
        self.pos = m.end()
        return _line_of(self.text, m.start())


def _read_json_clusters(path):
    data, text = _load_json(path)
    groups = {}
    where = {}
    cur = _JSONCursor(text)

    def add(label, node, line):
        if node in where:
            raise _error(path, line,
                         f"node {node!r} is assigned to two clusters "
                         f"({where[node]!r} and {label!r}); every node belongs to "
                         "one cluster")
        where[node] = label
        groups.setdefault(label, []).append((node, line))

    if isinstance(data, list):
        if not data:
            raise _error(path, 1, "the list of clusters is empty")
        for c, members in enumerate(data):
            if not isinstance(members, list):
                raise _error(path, None,
                             f"clusters[{c}] is {json.dumps(members)}, not a list of "
                             "nodes (expected [[node, ...], ...] or {node: cluster})")
            if not members:
                raise _error(path, None, f"clusters[{c}] is empty")
            for v in members:
                if not _is_name(v):
                    raise _error(path, None, f"clusters[{c}] has node {v!r}; node "
                                             "names must be strings or integers")
                add(c, v, cur.line(v))
    elif isinstance(data, dict):
        if not data:
            raise _error(path, 1, "the clusters object is empty")
        values = list(data.values())
        if all(isinstance(x, list) for x in values):        # {cluster: [nodes]}
            for label, members in data.items():
                key_line = cur.line(label, key=True)
                if not members:
                    raise _error(path, key_line, f"cluster {label!r} is empty")
                for v in members:
                    if not _is_name(v):
                        raise _error(path, key_line,
                                     f"cluster {label!r} has node {v!r}; node names "
                                     "must be strings or integers")
                    add(label, v, cur.line(v))
        elif all(_is_name(x) for x in values):                # {node: cluster}
            for node, label in data.items():
                add(label, node, cur.line(node, key=True))
        else:
            bad = next(k for k, x in data.items() if not _is_name(x))
            raise _error(path, _JSONCursor(text).line(bad, key=True),
                         f"entry {bad!r}: {json.dumps(data[bad])} is neither a "
                         "cluster label (string/integer) nor a list of nodes; "
                         "expected {node: cluster}, {cluster: [nodes]} or "
                         "[[nodes], ...]")
    else:
        raise _error(path, 1, f"expected a JSON object {{node: cluster}} or a list "
                              f"of node lists, found a JSON {type(data).__name__}")
    return _Clusters(str(path), groups, text)


def _read_clusters_file(path, fmt=None):
    fmt = _detect_format(path, CLUSTER_FORMATS, "clusters", fmt)
    return _read_csv_clusters(path) if fmt == "csv" else _read_json_clusters(path)


def read_clusters(path, *, format=None):
    """Read a clusters file.

    Parameters
    ----------
    path : str or os.PathLike
        A CSV file of rows ``node,cluster`` (header optional; blank lines and
        ``#`` comments skipped) or a JSON file holding ``{node: cluster}``,
        ``{cluster: [node, ...]}`` or ``[[node, ...], ...]``.
    format : {"csv", "json"}, optional
        Default: from the suffix (``.csv``/``.tsv``/``.txt``, ``.json``).

    Returns
    -------
    dict
        ``{cluster label: [node name, ...]}``, clusters in order of first
        appearance in the file, nodes in file order (the first node of each
        cluster becomes its representative). A JSON list of lists gets the
        labels ``0, 1, ...``. CSV names and labels are strings.

    Raises
    ------
    FileFormatError
        Malformed file (missing column, wrong number of fields, a node in
        two clusters, empty cluster, invalid JSON); the message names the
        file and the line.
    OSError
        The file cannot be read.

    See Also
    --------
    read_network, write_network

    Notes
    -----
    In the paper: Section II (the clusters G_1, ..., G_N).

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp()
    >>> p = os.path.join(d, "clusters.csv")
    >>> _ = open(p, "w").write("node,cluster\\na,C1\\nb,C1\\nc,C2\\nd,C2\\n")
    >>> read_clusters(p)
    {'C1': ['a', 'b'], 'C2': ['c', 'd']}
    >>> _ = open(p, "w").write("a,C1\\nb\\n")
    >>> read_clusters(p)
    Traceback (most recent call last):
    ...
    gcons_control.exceptions.FileFormatError: ...clusters.csv, line 2: expected 2 fields (node,cluster), found 1
    """
    return _read_clusters_file(path, format).as_dict()


# ----------------------------------------------------------------------
# matching clusters to graph nodes
class _NodeIndex:
    """Look up a name among the graph's nodes: exactly, else by str()."""

    def __init__(self, nodes):
        self.exact = {}
        for v in nodes:
            self.exact.setdefault(v, v)
        by_str = {}
        for v in nodes:
            by_str.setdefault(str(v), []).append(v)
        self.by_str = {s: vs[0] for s, vs in by_str.items() if len(vs) == 1}

    def find(self, name):
        try:
            if name in self.exact:
                return self.exact[name]
        except TypeError:
            return None
        return self.by_str.get(str(name))


def _partition_from_file(cl, g):
    """The clusters of a clusters file as lists of graph node names.

    Names are matched to graph nodes here (exactly, else by ``str``);
    whether the result partitions the graph's nodes is decided by
    :func:`gcons_control._clusters.parse_clusters`, the package's one parser,
    and a refusal is reported in the file's terms (line, names).
    """
    idx = _NodeIndex(g.nodes)
    position = {v: i for i, v in enumerate(g.nodes)}
    parts, entries = [], []
    for label, members in cl.groups.items():
        part = []
        for name, line in members:
            v = idx.find(name)
            if v is None:
                raise _error(cl.path, line,
                             f"unknown node {name!r} in cluster {label!r}: it is not "
                             f"a node of the graph file {g.path}")
            part.append(v)
            entries.append((position[v], name, v, line))
        parts.append(part)
    try:
        parse_clusters([[position[v] for v in part] for part in parts], len(g.nodes),
                       name=f"the clusters of {cl.path}")
    except ClusteringError as exc:
        raise _file_partition_error(cl, g, entries, exc) from None
    return parts


def _file_partition_error(cl, g, entries, exc):
    """The FileFormatError for clusters that ``parse_clusters`` refused:
    ``entries`` are ``(node position, name in the file, graph node, line)``
    in file order."""
    count = np.bincount([e[0] for e in entries], minlength=len(g.nodes))
    seen = set()
    for i, name, v, line in entries:
        if count[i] > 1 and i in seen:
            return _error(cl.path, line, f"node {name!r} matches graph node {v!r}, which "
                                         "is already assigned to a cluster")
        seen.add(i)
    missing = [g.nodes[i] for i in np.flatnonzero(count == 0)]
    if missing:
        return _error(cl.path, None,
                      f"no cluster for {len(missing)} node(s) of {g.path}: "
                      f"{_fmt_names(missing)}; every agent must belong to a cluster")
    return _error(cl.path, None, str(exc))


def _partition_from_mapping(mapping, g):
    idx = _NodeIndex(g.nodes)
    labels = {}
    for name, label in mapping.items():
        v = idx.find(name)
        if v is None:
            raise ClusteringError(
                f"clusters mapping names node {name!r}, which is not a node of {g.path}")
        labels[v] = label
    missing = [v for v in g.nodes if v not in labels]
    if missing:
        raise ClusteringError(
            f"clusters mapping has no label for {len(missing)} node(s) of {g.path}: "
            f"{_fmt_names(missing)}")
    return [labels[v] for v in g.nodes]


def _labels_from_attribute(attr, g):
    missing = [v for v in g.nodes if attr not in g.node_attrs.get(v, {})]
    if missing:
        line = g.node_line(missing[0]) if g.node_line is not None else None
        raise _error(g.path, line,
                     f"{len(missing)} node(s) lack the cluster attribute {attr!r}: "
                     f"{_fmt_names(missing)}")
    labels = [g.node_attrs[v][attr] for v in g.nodes]
    for v, lab in zip(g.nodes, labels):
        try:
            hash(lab)
        except TypeError:
            raise _error(g.path, g.node_line(v) if g.node_line is not None else None,
                         f"node {v!r} has an unhashable cluster attribute "
                         f"{attr!r} = {lab!r}") from None
    return labels


def _has_attribute(g, attr):
    return any(attr in d for d in g.node_attrs.values())


def _file_clusters(path, g):
    """(clusters as lists of graph nodes, the file's labels) of a clusters
    file: the file's order, and its labels as the cluster names."""
    cl = _read_clusters_file(path)
    return _partition_from_file(cl, g), tuple(cl.groups)


def _resolve_clusters(clusters, g):
    """(clusters for the constructor, cluster names or None): names come
    from a clusters file, else the constructor names the clusters."""
    if isinstance(clusters, os.PathLike) or (isinstance(clusters, str)
                                             and os.path.isfile(clusters)):
        return _file_clusters(os.fspath(clusters), g)
    return _cluster_spec(clusters, g), None


def _cluster_spec(clusters, g):
    if clusters is None:
        if _has_attribute(g, DEFAULT_CLUSTER_ATTRIBUTE):
            return _labels_from_attribute(DEFAULT_CLUSTER_ATTRIBUTE, g)
        raise ClusteringError(
            f"no clusters given for {g.path}, and it has no "
            f"{DEFAULT_CLUSTER_ATTRIBUTE!r} node attribute: pass clusters= (a "
            "clusters file, CSV node,cluster or JSON, or the name of a node "
            "attribute of the graph file; in Python also the clusters themselves)")
    if isinstance(clusters, str):
        if _has_attribute(g, clusters):
            return _labels_from_attribute(clusters, g)
        looks_like_path = (os.sep in clusters or "/" in clusters
                           or Path(clusters).suffix.lower() in (".csv", ".json",
                                                                 ".tsv", ".txt"))
        if looks_like_path:
            raise FileNotFoundError(errno.ENOENT, "clusters file not found", clusters)
        attrs = sorted({a for d in g.node_attrs.values() for a in d})
        raise ClusteringError(
            f"clusters={clusters!r} is neither an existing file nor a node "
            f"attribute of {g.path} (node attributes found: "
            f"{attrs if attrs else 'none'})")
    if isinstance(clusters, Mapping):
        return _partition_from_mapping(clusters, g)
    return clusters   # sequence of node-name lists or labels: the constructor checks


# ----------------------------------------------------------------------
class _FileClusteredNetwork(ClusteredNetwork):
    """A ClusteredNetwork whose clusters keep the labels of a clusters file.

    A clusters file gives the clusters in its order, each with its first
    listed node as representative: the constructor's partition form, which
    numbers the clusters ``0..N-1``.  This subclass only adds the file's
    labels as :attr:`cluster_names` (everything else is the base class);
    :meth:`with_clusters` returns a network named by its new clusters.
    """

    def __init__(self, adjacency, clusters, *, cluster_names=None, **kwargs):
        super().__init__(adjacency, clusters, **kwargs)
        if cluster_names is not None and len(cluster_names) != self.n_clusters:
            raise ClusteringError(f"cluster_names must name the {self.n_clusters} "
                                  f"clusters, got {len(cluster_names)} names")
        self._file_cluster_names = None if cluster_names is None else tuple(cluster_names)

    @property
    def cluster_names(self):
        """The labels of the clusters file, in the file's order."""
        names = self._file_cluster_names
        return super().cluster_names if names is None else names


# ----------------------------------------------------------------------
def read_network(graph_path, clusters=None, *, weight="weight", format=None,
                 **net_kwargs):
    """Read a clustered network from a graph file and a clustering.

    Parameters
    ----------
    graph_path : str or os.PathLike
        The graph file:

        * **CSV edge list** (``.csv``, ``.tsv``, ``.txt``, ``.edges``,
          ``.edgelist``): one edge ``source,target[,weight]`` per row; the
          delimiter is a comma, a tab or whitespace (read from the first
          row); an optional header row naming the columns ``source``,
          ``target`` and the weight column (``weight`` by default; other
          columns are ignored); blank lines and ``#`` comments are
          skipped.  A file with a weight column (in the header, or a third
          field on the first edge row) needs a weight on every row: a row
          without one is an error naming its line.  A file without any
          weight column (every row ``source,target``, or a header naming
          only those two) is an unweighted edge list: every edge weighs 1.
        * **GraphML** (``.graphml``, ``.xml``) read by
          :func:`networkx.read_graphml`; it must be directed.
        * **JSON node-link** (``.json``), as written by
          :func:`networkx.node_link_data` (``"edges"`` or the older
          ``"links"`` key); it must say ``"directed": true``.
    clusters : None, str, os.PathLike, mapping or sequence
        * a path to a clusters file (see :func:`read_clusters`): clusters
          keep the file's order, the first listed node of each is its
          representative, and ``net.cluster_names`` are the file's labels
          (strings for CSV; strings or integers for JSON; ``0..N-1`` for a
          JSON list of lists);
        * the name of a node attribute of a GraphML/JSON graph (the labels
          are numbered as :class:`~gcons_control.ClusteredNetwork` numbers
          labels, and kept in ``net.cluster_names``);
        * None: the node attribute ``"cluster"`` if the graph has one;
        * a ``{node: label}`` mapping, a sequence of node-name sequences or
          one label per node (in ``net.nodes`` order), as in
          :meth:`ClusteredNetwork.from_networkx`.
    weight : str or None
        The edge attribute (GraphML/JSON) or CSV header column holding the
        weights (default ``"weight"``).  Every GraphML/JSON edge must carry
        it: an edge without it is an error naming the edge (and its line
        in GraphML) and the attributes the edges do have.  None: unit
        weights, whatever the file holds -- the only way to ask for them,
        besides a CSV edge list without a weight column.
    format : {"csv", "graphml", "json"}, optional
        Default: from the suffix of ``graph_path``.
    **net_kwargs
        ``eep_tol`` (also spelled ``tol``), ``self_loops`` (``"raise"``: a
        self-loop in the file is an error naming its line; ``"ignore"``:
        dropped), ``allow_trivial``, as in
        :class:`~gcons_control.ClusteredNetwork`.

    Returns
    -------
    ClusteredNetwork
        Sparse, with ``net.nodes`` the node names of the file.

    Raises
    ------
    FileFormatError
        A malformed graph or clusters file: a non-numeric, negative or
        infinite weight, a missing weight (a CSV row of a weighted edge
        list, a GraphML/JSON edge without the ``weight`` attribute), a
        missing column, a wrong number of fields, a
        duplicate edge or self-loop, an undirected GraphML/JSON graph,
        invalid XML/JSON, an unknown node in the clusters file, a node
        without a cluster. The message names the file, the line (always
        for CSV; when it can be located for GraphML/JSON) and the problem.
    ClusteringError, AdjacencyError
        The clustering or graph is invalid for other reasons (e.g. a
        trivial clustering), as raised by ``ClusteredNetwork``.
    OSError
        A file cannot be read (e.g. FileNotFoundError).

    See Also
    --------
    write_network, read_clusters, gcons_control.ClusteredNetwork.from_edges

    Notes
    -----
    In the paper: eq. (2) (edge direction), Assumption 1.

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> g = os.path.join(d, "edges.csv")
    >>> _ = open(g, "w").write(
    ...     "source,target,weight\\n"
    ...     "a,b,1\\nb,a,1\\n"              # cluster {a, b}
    ...     "c,d,2\\nd,c,2\\n"              # cluster {c, d}
    ...     "a,c,0.5\\nb,d,0.5\\n")         # each of c, d hears 0.5 from {a, b}
    >>> c = os.path.join(d, "clusters.csv")
    >>> _ = open(c, "w").write("a,A\\nb,A\\nc,B\\nd,B\\n")
    >>> net = read_network(g, c)
    >>> net.nodes, net.clusters, net.cluster_names
    (('a', 'b', 'c', 'd'), ((0, 1), (2, 3)), ('A', 'B'))
    >>> net.is_equitable(), float(net.adjacency[2, 0])   # edge a -> c
    (True, 0.5)
    >>> _ = open(g, "a").write("d,a,lots\\n")
    >>> read_network(g, c)
    Traceback (most recent call last):
    ...
    gcons_control.exceptions.FileFormatError: ...edges.csv, line 8: weight 'lots' is not a number
    """
    path = os.fspath(graph_path)
    if weight is not None and not isinstance(weight, str):
        raise ParameterTypeError(f"weight must be a string or None, got {weight!r}")
    if "tol" in net_kwargs:
        if "eep_tol" in net_kwargs:
            raise ParameterTypeError("pass eep_tol or tol (the same tolerance), not both")
        net_kwargs["eep_tol"] = net_kwargs.pop("tol")
    unknown = sorted(set(net_kwargs) - {"eep_tol", "self_loops", "allow_trivial"})
    if unknown:
        raise ParameterTypeError(
            f"read_network got unexpected keyword(s) {unknown}; it takes weight, format, "
            "eep_tol (or tol), self_loops and allow_trivial")
    self_loops = net_kwargs.get("self_loops", "raise")
    if self_loops not in ("raise", "ignore"):
        raise ParameterError(f"self_loops must be 'raise' or 'ignore', got {self_loops!r}")
    fmt = _detect_format(path, GRAPH_FORMATS, "graph", format)
    reader = {"csv": _read_csv_graph, "graphml": _read_graphml_graph,
              "json": _read_json_graph}[fmt]
    g = reader(path, weight, self_loops)
    spec, names = _resolve_clusters(clusters, g)
    kind = ClusteredNetwork
    if names is not None and names != tuple(range(len(names))):
        kind, net_kwargs = _FileClusteredNetwork, dict(net_kwargs, cluster_names=names)
    return kind.from_edges(
        np.asarray(g.src, dtype=np.intp), np.asarray(g.dst, dtype=np.intp),
        np.asarray(g.weights, dtype=float), spec, n_agents=len(g.nodes),
        nodes=list(g.nodes), **net_kwargs)


# ----------------------------------------------------------------------
# writing
#: Characters a name cannot hold in each kind of file (besides surrogates,
#: which no UTF-8 file can hold): a CSV reader strips fields, splits lines
#: and skips "#" comments; XML has no control characters and turns
#: tab/newline in attribute values into spaces.
_LINE_BREAKS = frozenset("\n\r\v\f\x1c\x1d\x1e\x85\u2028\u2029")
_XML_BAD = frozenset(chr(c) for c in range(0x20)) | {"\ufffe", "\uffff"}


def _name_problem(name, fmt):
    """Why ``name`` cannot be written to a ``fmt`` file, or None."""
    s = str(name)
    if any("\ud800" <= ch <= "\udfff" for ch in s):
        return "it holds a lone surrogate (not encodable as UTF-8)"
    if fmt == "csv":
        if not s or s != s.strip():
            return "a CSV field cannot be empty or start or end with whitespace"
        if s.startswith("#"):
            return "a CSV field starting with '#' is read as a comment"
        if _LINE_BREAKS.intersection(s):
            return "a CSV field cannot hold a line break"
    elif fmt == "graphml" and _XML_BAD.intersection(s):
        return "GraphML (XML) cannot hold control characters, tabs or line breaks"
    return None


def _check_names(names, what, formats):
    """Node or cluster names that every file of ``formats`` holds exactly."""
    out = []
    for v in names:
        if isinstance(v, np.integer):
            v = int(v)
        if not _is_name(v):
            raise ParameterError(
                f"{what} name {v!r} cannot be written: names must be strings or "
                "integers (relabel the network)")
        for fmt in formats:
            why = _name_problem(v, fmt)
            if why is not None:
                raise ParameterError(f"{what} name {v!r} cannot be written to a "
                                     f"{fmt.upper()} file: {why}")
        out.append(v)
    text = {}
    for v in out:
        if str(v) in text:
            raise ParameterError(
                f"{what} names {text[str(v)]!r} and {v!r} are the same text; a file "
                "could not tell them apart (relabel the network)")
        text[str(v)] = v
    return out


def _write_csv(path, header, rows):
    with open(path, "w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)


def _edges_by_source(net):
    """(source, target, weight) position triples, sorted by source then
    target (``adjacency[target, source] = weight``)."""
    W = net.csr.adjacency.tocoo()
    order = np.lexsort((W.row, W.col))
    return zip(W.col[order].tolist(), W.row[order].tolist(), W.data[order].tolist())


def _write_graph(net, path, fmt, weight, nodes, cnames):
    if fmt == "csv":
        _write_csv(path, ["source", "target", weight],
                   ([nodes[k], nodes[l], repr(w)] for k, l, w in _edges_by_source(net)))
        return
    import networkx as nx

    G = net.to_networkx()
    if weight != "weight":
        for *_, d in G.edges(data=True):
            d[weight] = d.pop("weight")
    if fmt == "graphml":
        if len({type(c) for c in cnames}) > 1:
            raise ParameterError(
                "GraphML types an attribute once: the cluster names mix strings and "
                f"integers ({_fmt_names(cnames)}); use one type, or a JSON file")
        nx.write_graphml(G, path)
    else:
        with open(path, "w", encoding="utf-8") as fh:
            json.dump(nx.node_link_data(G, edges="edges"), fh, indent=1,
                      ensure_ascii=False)
            fh.write("\n")


def _write_clusters(net, path, fmt, nodes, cnames):
    members = [(nodes[k], cnames[i]) for i, c in enumerate(net.clusters) for k in c]
    if fmt == "csv":
        _write_csv(path, ["node", "cluster"], members)
    else:                            # {node: cluster}, cluster by cluster
        with open(path, "w", encoding="utf-8") as fh:
            json.dump({str(v): c for v, c in members}, fh, indent=1, ensure_ascii=False)
            fh.write("\n")


def write_network(net, graph_path, clusters_path=None, *, format=None, weight="weight"):
    """Write a clustered network to files that :func:`read_network` reads back.

    Parameters
    ----------
    net : ClusteredNetwork
        Node names (``net.nodes``) and cluster names (``net.cluster_names``)
        must be strings or integers, with distinct text forms.
    graph_path : str or os.PathLike
        The graph file, in the format of its suffix (as for
        :func:`read_network`) or of ``format``:

        * **CSV**: a header ``source,target,<weight>`` and one row per edge
          ``k -> l`` (``adjacency[l, k]``), sorted by source then target
          node position; weights as Python's shortest exact ``repr``.
          Needs ``clusters_path`` (an edge list has no place for clusters)
          and every node on an edge (an isolated node has no row).
        * **GraphML** (:func:`networkx.write_graphml`) and **JSON
          node-link** (:func:`networkx.node_link_data`, key ``"edges"``),
          from :meth:`ClusteredNetwork.to_networkx`: nodes in position
          order with the node attribute ``"cluster"`` (the cluster name),
          edges with the attribute ``weight``.
    clusters_path : str or os.PathLike, optional
        Also write a clusters file (format from its suffix: CSV rows
        ``node,cluster`` with a header, or a JSON object ``{node:
        cluster}``), the clusters in order and each cluster's nodes in
        order (its representative first).
    format : {"csv", "graphml", "json"}, optional
        Format of the graph file (default: from the suffix).
    weight : str
        Name of the weight column (CSV) or edge attribute; read the files
        back with the same ``weight``.

    Returns
    -------
    None

    Raises
    ------
    ParameterTypeError
        ``net`` is not a ClusteredNetwork, ``weight`` not a string.
    ParameterError
        An unknown format or suffix; a CSV graph without ``clusters_path``
        or with an isolated node; a name that the file cannot hold exactly
        (not a string or integer; two names with the same text; in CSV an
        empty name, leading or trailing whitespace, a leading ``#``, a line
        break; in GraphML a control character; cluster names mixing
        strings and integers in GraphML); ``weight`` naming a CSV column
        ``source`` or ``target``.
    OSError
        A file cannot be written.

    Notes
    -----
    Round trip: ``read_network(graph_path, clusters_path, weight=weight)``
    returns the same weights bit for bit, the same clusters in the same
    order with the same representatives, and the same node and cluster
    names -- as text (``str``) for CSV files and GraphML node ids, exactly
    (strings and integers) for JSON files.  The node order (``net.nodes``)
    is kept by GraphML and JSON; a CSV edge list orders the nodes by first
    appearance.  Without ``clusters_path``, ``read_network(graph_path)``
    reads the ``"cluster"`` attribute, which numbers the clusters in
    sorted name order with the lowest node as representative
    (:class:`ClusteredNetwork`'s label form): the same network when it was
    built from labels.

    See Also
    --------
    read_network, read_clusters, gcons_control.ClusteredNetwork.to_networkx

    In the paper: eq. (2) (edge direction).

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 2], [0, .5, 2, 0]])
    >>> net = ClusteredNetwork(W, [["b", "a"], ["c", "d"]], nodes=list("abcd"))
    >>> d = tempfile.mkdtemp()
    >>> write_network(net, os.path.join(d, "net.csv"), os.path.join(d, "clusters.csv"))
    >>> print(open(os.path.join(d, "net.csv")).read().strip())
    source,target,weight
    a,b,1.0
    a,c,0.5
    b,a,1.0
    b,d,0.5
    c,d,2.0
    d,c,2.0
    >>> back = read_network(os.path.join(d, "net.csv"), os.path.join(d, "clusters.csv"))
    >>> [[back.nodes[k] for k in c] for c in back.clusters]
    [['b', 'a'], ['c', 'd']]
    >>> write_network(net, os.path.join(d, "net.json"), os.path.join(d, "clusters.json"))
    >>> back = read_network(os.path.join(d, "net.json"), os.path.join(d, "clusters.json"))
    >>> back.nodes == net.nodes, back.clusters == net.clusters
    (True, True)
    >>> bool((back.adjacency.toarray() == W).all())
    True
    """
    if not isinstance(net, ClusteredNetwork):
        raise ParameterTypeError(f"net must be a ClusteredNetwork, got {type(net).__name__}")
    if not isinstance(weight, str) or not weight:
        raise ParameterTypeError(f"weight must be a non-empty string, got {weight!r}")
    path = os.fspath(graph_path)
    fmt = _detect_format(path, GRAPH_FORMATS, "graph", format)
    cpath = cfmt = None
    if clusters_path is not None:
        cpath = os.fspath(clusters_path)
        cfmt = _detect_format(cpath, CLUSTER_FORMATS, "clusters", None)
    if fmt == "csv":
        if cpath is None:
            raise ParameterError(
                "a CSV edge list has no place for the clusters: pass clusters_path= "
                "a clusters file (.csv or .json), or write GraphML or JSON")
        if weight.lower() in ("source", "target"):
            raise ParameterError(f"weight={weight!r} would name the CSV column of the "
                                 "edges' source or target")
        degree = np.diff(net.csr.adjacency.indptr) + np.bincount(
            net.csr.adjacency.indices, minlength=net.n_agents)
        if (degree == 0).any():
            lonely = [net.nodes[k] for k in np.flatnonzero(degree == 0)]
            raise ParameterError(
                f"node(s) {_fmt_names(lonely)} have no edge, so a CSV edge list cannot "
                "hold them: write GraphML or JSON")
    nodes = _check_names(net.nodes, "node", {fmt, cfmt} - {None})
    cnames = _check_names(net.cluster_names, "cluster", {fmt, cfmt} - {None})
    _write_graph(net, path, fmt, weight, nodes, cnames)
    if cpath is not None:
        _write_clusters(net, cpath, cfmt, nodes, cnames)
