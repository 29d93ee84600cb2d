"""A user's clustered network in files: read it, write it back out.

Graph files are edge-list CSV, GraphML or JSON node-link; clusters files are
CSV ``node,cluster`` or JSON.  Weights are never invented (unit weights only
with ``weight=None`` or a CSV edge list without a weight column); an edge, a
node or a key given twice is an error, never "the last one wins".  Every
malformed file raises :class:`~gcons_control.exceptions.FileFormatError`
naming the file, the line when it is known (always for CSV and GraphML) or
the JSON path, and what is wrong (``exc.path``, ``exc.line``).  Writing is
atomic.

A row ``source,target,weight`` (or a GraphML / node-link edge) is the edge
*source -> target*: ``adjacency[target, source] = w`` (eq. (2)).  Node names
are kept as in the file and ``net.nodes`` is their order of first appearance
(CSV) or listing (GraphML, JSON); names in a clusters file match graph nodes
exactly, else by their string form.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs".
"""

import contextlib
import csv
import errno
import json
import math
import os
import re
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._clusters import is_cluster_mapping, parse_clusters
from ._validation import check_choice
from .exceptions import ClusteringError, FileFormatError, ParameterError, ParameterTypeError
from .graph.network import ClusteredNetwork

__all__ = ["CLUSTER_FORMATS", "DEFAULT_CLUSTER_ATTRIBUTE", "GRAPH_FORMATS",
           "MAX_INT_DIGITS", "MAX_JSON_DEPTH", "read_clusters", "read_network",
           "write_network"]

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


def _error(path, line, what):
    """FileFormatError ``"<path>, line <n>: <what>"`` (``line``: a number, None or a finder)."""
    if callable(line):
        line = line()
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
        return check_choice(fmt, "format", tuple(table))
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


#: A number as CSV and GraphML write it (no ``0_5``, ``0x1p3`` or full-width
#: digits, all of which :func:`float` accepts).
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
_NONFINITE = re.compile(r"[+-]?(?:inf|infinity|nan)\Z", re.IGNORECASE)
#: The longest integer a JSON or GraphML file may hold (Python's own default
#: limit of int/str conversion).
MAX_INT_DIGITS = 4300
#: The deepest nesting of a JSON file that is read (node-link files need 4).
MAX_JSON_DEPTH = 100


def _shown(text, limit=40):
    s = str(text)
    return repr(s if len(s) <= limit else s[:limit] + "...")


def _parse_weight(value):
    """float of a weight (a number or its text), or ParameterError."""
    if isinstance(value, bool):
        raise ParameterError(f"weight {value!r} is a boolean, not a number")
    if isinstance(value, (int, float)):
        try:
            w = float(value)
        except OverflowError:
            raise ParameterError(f"weight {_shown(value)} overflows a 64-bit float "
                                 "(largest 1.8e308)") from None
    else:
        s = str(value).strip()
        if not _NUMBER.match(s):
            if _NONFINITE.match(s):
                raise ParameterError(f"weight {s!r} is not finite")
            raise ParameterError(f"weight {_shown(s)} is not a number")
        w = float(s)
        if not math.isfinite(w):
            raise ParameterError(f"weight {_shown(s)} overflows a 64-bit float "
                                 "(largest 1.8e308)")
    if not math.isfinite(w):
        raise ParameterError(f"weight {value!r} is not finite")
    if w < 0:
        raise ParameterError(
            f"weight {value!r} is negative (the paper's graphs are nonnegative)")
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
    node_line: object = lambda v: None               # node -> line or None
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
        first_line, first_what = seen[key]
        where = (f" (first on line {first_line})" if first_line is not None else
                 f" (first as {first_what})" if first_what else "")
        raise _error(g.path, line,
                     f"{prefix}duplicate edge {u!r} -> {v!r}{where}; give "
                     "each edge once with its total weight")
    seen[key] = (line, describe)
    g.src.append(key[0])
    g.dst.append(key[1])
    g.weights.append(w)


# ----------------------------------------------------------------------
# CSV edge list
def _header_columns(fields, names, expected, path, lineno):
    """Positions of the columns ``names`` in a header row (FileFormatError if one is missing)."""
    low = [f.lower() for f in fields]
    repeated = next((f for i, f in enumerate(fields) if f.lower() in low[:i]), None)
    if repeated is not None:
        raise _error(path, lineno, f"header {','.join(fields)!r} names the column "
                                   f"{repeated!r} twice; name each column once")
    missing = [c for c in names if c not in low]
    if missing:
        raise _error(path, lineno,
                     f"header {','.join(fields)!r} has no column "
                     f"{missing[0]!r} (expected {expected})")
    return tuple(low.index(c) for c in names)


def _split_rows(text, path):
    """Yield (line, stripped fields) of each data row; comma, tab or whitespace as the first row."""
    lines = text.split("\n")
    first = next((ln for ln in lines if ln.strip() and not ln.lstrip().startswith("#")),
                 None)
    if first is None:
        return
    if "," not in first and "\t" not in first:
        for lineno, ln in enumerate(lines, 1):
            s = ln.strip()
            if s and not s.startswith("#"):
                yield lineno, s.split()
        return
    numbers = []

    def content():
        for lineno, ln in enumerate(lines, 1):
            ln = ln.removesuffix("\r")
            s = ln.strip()
            if s and not s.startswith("#"):
                numbers.append(lineno)
                yield ln

    reader = csv.reader(content(), delimiter="," if "," in first else "\t", strict=True)
    done = 0
    try:
        for row in reader:
            lineno = numbers[done]
            if reader.line_num != done + 1:
                raise _error(path, lineno, "a quoted field runs past the end of its "
                                           "line (a name cannot hold a line break)")
            done = reader.line_num
            yield lineno, [f.strip() for f in row]
    except csv.Error as exc:
        line = numbers[done] if done < len(numbers) else None
        raise _error(path, line, f"malformed CSV: {exc}") from None


_NO_WEIGHT_FIX = ("give every edge its weight, or pass weight=None for unit weights "
                  "(the weights in the file are then ignored)")


def _csv_weight_column(fields, weight, path, lineno):
    """Position of the weight column in a header row, or None (no weights)."""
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
    """Which rows of a CSV edge list carry a weight: all (as the header or first row says) or none."""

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


def _csv_table(path, names, counts, what, on_header=None, hint=""):
    """Yield ``(k, line, fields, named, header?)`` per data row of a CSV table of ``names``;
    a first row naming any is a header (to ``on_header``), else ``len(fields)`` in ``counts``."""
    expected = ",".join(names) + ("[,weight]" if 3 in counts else "")
    cols = header = None
    n_rows = 0
    for k, (lineno, fields) in enumerate(_split_rows(_read_text(path), path)):
        if k == 0 and any(f.lower() in names for f in fields):
            cols = _header_columns(fields, names, expected, path, lineno)
            header = (fields, lineno)
            if on_header is not None:
                on_header(fields, lineno)
            continue
        if cols is None:
            if len(fields) not in counts:
                raise _error(path, lineno, f"expected {' or '.join(map(str, counts))} "
                                           f"fields ({expected}), found {len(fields)}"
                                           + (hint if k == 0 else ""))
            named = fields[:len(names)]
        else:
            if len(fields) != len(header[0]):
                raise _error(path, lineno,
                             f"{len(fields)} field(s), but the header (line {header[1]}) "
                             f"names {len(header[0])} columns ({','.join(header[0])}); "
                             "give every row one field per column")
            named = [fields[c] for c in cols]
        n_rows += 1
        yield k, lineno, fields, named, cols is not None
    if n_rows == 0:
        raise _error(path, None, f"no {what} found (the file is empty or has only "
                                 "a header/comments)")


_HEADER_HINT = " (a header row must name the columns source,target[,weight])"


def _read_csv_graph(path, weight, self_loops):
    g = _Graph(path=str(path), nodes=[], kind="csv")
    index, seen = {}, {}
    weights = _CSVWeights(weight)

    def on_header(fields, lineno):
        weights.column = _csv_weight_column(fields, weight, path, lineno)

    for k, lineno, fields, (u, v), header in _csv_table(
            path, ("source", "target"), (2, 3), "edges", on_header, _HEADER_HINT):
        if not u or not v:
            raise _error(path, lineno, f"empty {'source' if not u else 'target'} node name")
        wtext = weights.text(fields, lineno, path, header)
        try:
            w = 1.0 if wtext == "" else _parse_weight(wtext)
        except ValueError as exc:
            hint = _HEADER_HINT if k == 0 and not header and "not a number" in str(exc) else ""
            raise _error(path, lineno, f"{exc}{hint}") from None
        _add_edge(g, seen, index, u, v, w, lineno, self_loops, None)
    return g


# GraphML is read with expat in one pass: every element knows its line.
_GRAPHML_NS = "http://graphml.graphdrawing.org/xmlns"
_GRAPHML_TYPES = ("boolean", "int", "long", "float", "double", "string")
_INTEGER = re.compile(r"[+-]?[0-9]+\Z")


@dataclass
class _Key:
    domain: str
    name: str
    type: str
    line: int
    default: object = None
    has_default: bool = False


def _graphml_value(text, key, path, line):
    """The value of a <data>/<default> text of ``key``'s attr.type."""
    s = text.strip()
    what = f"value {_shown(s)} of key {key.name!r} (attr.type {key.type!r})"
    if key.type == "string":
        return text
    if key.type == "boolean":
        low = s.lower()
        if low in ("true", "1"):
            return True
        if low in ("false", "0"):
            return False
        raise _error(path, line, f"{what} is not a boolean (true/false)")
    if key.type in ("int", "long"):
        if not _INTEGER.match(s):
            raise _error(path, line, f"{what} is not an integer")
        if len(s.lstrip("+-")) > MAX_INT_DIGITS:
            raise _error(path, line, f"{what} has more than {MAX_INT_DIGITS} digits")
        return int(s)
    if _NONFINITE.match(s):
        return float(s.lower().replace("infinity", "inf"))
    if not _NUMBER.match(s):
        raise _error(path, line, f"{what} is not a number")
    return float(s)


_WRITE_DIRECTED = ('group consensus needs a digraph: write it with edgedefault="directed" '
                   "(networkx: G.to_directed()) so that each undirected edge becomes two "
                   "directed edges")

#: The parent each GraphML element must have (``<graph>`` and ``<data>`` are
#: checked by their handlers, with their own messages).
_GRAPHML_PARENT = {"key": "graphml", "default": "key", "node": "graph", "edge": "graph"}


class _GraphMLParser:
    """The one <graph> of a GraphML file: keys, nodes and edges with lines."""

    def __init__(self, path):
        self.path = path
        self.keys = {}                 # id -> _Key
        self.key_names = {}            # (domain, name) -> id
        self.graph_line = None
        self.directed = None
        self.nodes = {}                # id -> (line, attrs)
        self.edges = []                # (source, target, line, attrs)
        self.stack = []                # open GraphML elements (local names)
        self.skip = 0                  # depth inside a foreign element
        self.data = None               # (key, attrs dict, line, [text]) of an open <data>
        self.default = None            # (key, line, [text]) of an open <default>
        self.owner = None              # attrs dict of the open node/edge/graph

    def fail(self, line, what):
        raise _error(self.path, line, what)

    def start(self, name, attrs, line):
        uri, _, local = name.rpartition("}")
        if self.skip or (uri and uri != _GRAPHML_NS):
            self.skip += 1
            return
        parent = self.stack[-1] if self.stack else None
        self.stack.append(local)
        if parent is None:
            if local != "graphml":
                self.fail(line, f"the root element is <{local}>, not <graphml>")
            return
        if parent in ("data", "default", "desc"):
            self.fail(line, f"<{local}> inside <{parent}>")
        if local in _GRAPHML_PARENT and parent != _GRAPHML_PARENT[local]:
            self.fail(line, f"<{local}> outside <{_GRAPHML_PARENT[local]}>")
        if local in ("key", "node") and "id" not in attrs:
            self.fail(line, f"<{local}> without an id")
        getattr(self, "_" + local, self._other)(attrs, line, parent)

    def _other(self, attrs, line, parent):
        if self.stack[-1] in ("hyperedge", "port", "endpoint"):
            self.fail(line, f"<{self.stack[-1]}> (hyperedges and ports) is not "
                            "supported: a network is nodes and directed edges")
        if self.stack[-1] not in ("desc", "locator"):
            self.fail(line, f"unknown GraphML element <{self.stack[-1]}>")

    def _key(self, attrs, line, parent):
        kid = attrs["id"]
        if kid in self.keys:
            self.fail(line, f"key id {kid!r} is declared twice (first on line "
                            f"{self.keys[kid].line})")
        domain = attrs.get("for", "all")
        name = attrs.get("attr.name", kid)
        typ = attrs.get("attr.type", "string")
        if typ not in _GRAPHML_TYPES:
            self.fail(line, f"key {kid!r} has attr.type {typ!r}; GraphML types are "
                            f"{', '.join(_GRAPHML_TYPES)}")
        for d in ((domain,) if domain != "all" else ("node", "edge", "graph")):
            other = next((self.key_names[c] for c in ((d, name), ("all", name))
                          if c in self.key_names), None)
            if other is not None:
                self.fail(line, f"two keys name the {d} attribute {name!r} ({other!r} "
                                f"on line {self.keys[other].line} and {kid!r})")
        self.key_names[(domain, name)] = kid
        self.keys[kid] = _Key(domain, name, typ, line)

    def _default(self, attrs, line, parent):
        key = self.keys[next(reversed(self.keys))]         # the enclosing <key>
        if key.has_default:
            self.fail(line, f"key {key.name!r} has two <default> values; give it once")
        self.default = (key, line, [])

    def _graph(self, attrs, line, parent):
        if parent != "graphml":
            self.fail(line, f"<graph> inside <{parent}>: a file holds one graph, "
                            "directly in <graphml> (nested graphs are not supported)")
        if self.graph_line is not None:
            self.fail(line, f"a second <graph> (the first is on line {self.graph_line}); "
                            "a file holds one network: write each graph to its own file")
        self.graph_line = line
        edgedefault = attrs.get("edgedefault")
        if edgedefault not in ("directed", "undirected"):
            self.fail(line, f'<graph> has edgedefault={edgedefault!r}; GraphML needs '
                            '"directed" or "undirected"')
        self.directed = edgedefault == "directed"
        self.owner = {}

    def _node(self, attrs, line, parent):
        v = attrs["id"]
        if v in self.nodes:
            self.fail(line, f"node {v!r} is listed twice (first on line "
                            f"{self.nodes[v][0]}); list each node once")
        self.owner = {}
        self.nodes[v] = (line, self.owner)

    def _edge(self, attrs, line, parent):
        u, v = attrs.get("source"), attrs.get("target")
        if u is None or v is None:
            self.fail(line, "<edge> without a source and a target")
        directed = attrs.get("directed")
        if directed not in (None, "true", "false"):
            self.fail(line, f"<edge> has directed={directed!r} (true or false)")
        if directed == "false" and self.directed:
            self.fail(line, f"edge {u!r} -> {v!r} is undirected; {_WRITE_DIRECTED}")
        self.owner = {}
        self.edges.append((u, v, line, self.owner))

    def _data(self, attrs, line, parent):
        if parent not in ("node", "edge", "graph"):
            self.fail(line, f"<data> inside <{parent}>")
        kid = attrs.get("key")
        key = self.keys.get(kid)
        if key is None:
            self.fail(line, f"<data key={kid!r}> refers to no declared <key>")
        if key.domain not in ("all", parent):
            self.fail(line, f"key {kid!r} is declared for={key.domain!r}, used in <{parent}>")
        if key.name in self.owner:
            self.fail(line, f"the {parent} has two values of {key.name!r}; give each "
                            "attribute once")
        self.data = (key, self.owner, line, [])

    def text(self, s):
        if self.skip:
            return
        if self.data is not None:
            self.data[3].append(s)
        elif self.default is not None:
            self.default[2].append(s)

    def end(self, name):
        if self.skip:
            self.skip -= 1
            return
        local = self.stack.pop()
        if local == "data":
            key, owner, line, parts = self.data
            owner[key.name] = _graphml_value("".join(parts), key, self.path, line)
            self.data = None
        elif local == "default":
            key, line, parts = self.default
            key.default, key.has_default = (
                _graphml_value("".join(parts), key, self.path, line), True)
            self.default = None
        elif local in ("node", "edge"):
            self.owner = {}

    def parse(self, raw):
        from xml.parsers import expat

        p = expat.ParserCreate(namespace_separator="}")
        p.StartElementHandler = lambda n, a: self.start(n, a, p.CurrentLineNumber)
        p.EndElementHandler = self.end
        p.CharacterDataHandler = self.text

        def no_dtd(*_):
            self.fail(p.CurrentLineNumber, "a document type declaration (<!DOCTYPE>) "
                                           "has no place in GraphML")

        p.StartDoctypeDeclHandler = no_dtd
        p.EntityDeclHandler = no_dtd
        try:
            p.Parse(raw, True)
        except expat.ExpatError as exc:
            raise _error(self.path, exc.lineno,
                         f"invalid XML: {expat.errors.messages[exc.code]}") from None
        except LookupError as exc:           # <?xml encoding="..."?> unknown to Python
            raise _error(self.path, 1, f"invalid XML: {exc}") from None
        if self.graph_line is None:
            self.fail(None, "no <graph> element")
        # <default> values of the keys apply wherever the attribute is absent
        owners = {"node": [a for _, a in self.nodes.values()], "edge": [e[3] for e in self.edges]}
        owners["all"] = owners["node"] + owners["edge"]
        for key in (k for k in self.keys.values() if k.has_default):
            for attrs in owners.get(key.domain, ()):
                attrs.setdefault(key.name, key.default)
        return self


def _missing_weight(u, v, weight, names):
    """What is wrong when the edge u -> v has no attribute ``weight``."""
    names = sorted(names)
    found = (f"the edges' attributes are {', '.join(map(repr, names))}" if names
             else "the file's edges carry no attributes")
    return (f"edge {u!r} -> {v!r} has no weight attribute {weight!r} ({found}); name "
            "the attribute holding the weights with weight=, or pass weight=None for "
            "unit weights")


def _edges_into(g, edges, weight, self_loops, nodes_known, where):
    """Add the ``(u, v, line, attrs, describe)`` edges of a GraphML/JSON file."""
    index, seen = {v: i for i, v in enumerate(g.nodes)}, {}
    for u, v, line, attrs, describe in edges:
        what = describe or f"edge {u!r} -> {v!r}"
        for end, name in (("source", u), ("target", v)):
            if name not in nodes_known:
                raise _error(g.path, line, f"{what}: {end} {name!r}, which is not "
                                           f"listed in {where}")
        if weight is None:
            w = 1.0
        elif weight not in attrs:
            names = {k for *_, a, _ in edges for k in a}
            raise _error(g.path, line, _missing_weight(u, v, weight, names))
        else:
            value = attrs[weight]
            try:
                if g.kind == "json" and isinstance(value, str):
                    raise ParameterError(f"weight {_shown(value)} is a JSON string, "
                                         "not a number")
                w = _parse_weight(value)
            except ValueError as exc:
                raise _error(g.path, line, f"{what}: {exc}") from None
        _add_edge(g, seen, index, u, v, w, line, self_loops, describe)


def _read_graphml_graph(path, weight, self_loops):
    with open(path, "rb") as fh:
        raw = fh.read()
    p = _GraphMLParser(str(path)).parse(raw)
    if not p.directed:
        raise _error(path, p.graph_line, 'the GraphML graph is undirected '
                                         f'(edgedefault="undirected"); {_WRITE_DIRECTED}')
    g = _Graph(path=str(path), nodes=list(p.nodes), kind="graphml")
    if not g.nodes:
        raise _error(path, p.graph_line, "the graph has no nodes")
    g.node_attrs = {v: attrs for v, (_, attrs) in p.nodes.items()}
    g.node_line = lambda v: p.nodes[v][0] if v in p.nodes else None
    _edges_into(g, [(u, v, line, attrs, None) for u, v, line, attrs in p.edges],
                weight, self_loops, p.nodes, "GraphML <node> elements")
    return g


class _JSONRefusal(Exception):
    """Raised in :func:`json.loads` hooks; :func:`_load_json` adds the line."""

    def __init__(self, what, key=None, digits=None):
        super().__init__(what)
        self.what, self.key, self.digits = what, key, digits


def _json_object(pairs):
    d = dict(pairs)
    if len(d) != len(pairs):
        seen = set()
        dup = next(k for k, _ in pairs if k in seen or seen.add(k))
        raise _JSONRefusal(f"the key {dup!r} appears twice in one JSON object; a "
                           "key is given once", key=dup)
    return d


def _json_int(s):
    if len(s) > MAX_INT_DIGITS + (s[0] == "-"):
        raise _JSONRefusal(f"an integer of {len(s.lstrip('-'))} digits (the limit is "
                           f"{MAX_INT_DIGITS})", digits=s)
    return int(s)


def _json_constant(s):
    raise _JSONRefusal(f"{s} is not a JSON value (JSON numbers are finite)", key=s)


#: The strings (a key when ``:`` follows), brackets and other scalars of JSON text.
_JSON_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"(\s*:)?|[\[\]{}]|[^\s,:\[\]{}"]+')
_LONG_INT = re.compile(r"-?[0-9]{%d,}\Z" % (MAX_INT_DIGITS + 1))


def _json_locate(text, *, key=None, depth=None, digits=False):
    """Line of the first repeated ``key``, bracket deeper than ``depth`` or over-long integer."""
    stack = []
    for m in _JSON_TOKEN.finditer(text):
        tok = m.group(0)
        if tok in "[{":
            stack.append(set() if tok == "{" else None)
            if depth is not None and len(stack) > depth:
                return _line_of(text, m.start())
        elif tok in "]}":
            if stack:
                stack.pop()
        elif tok[0] != '"':
            if digits and _LONG_INT.match(tok):
                return _line_of(text, m.start())
        elif m.group(1) and key is not None and stack and stack[-1] is not None:
            try:
                name = json.loads(tok[:tok.rindex('"') + 1])
            except ValueError:
                continue
            if name == key and name in stack[-1]:
                return _line_of(text, m.start())
            stack[-1].add(name)
    return None


def _load_json(path):
    """(parsed JSON, text) of ``path``; no repeated keys, NaN, over-long integers, deep nesting."""
    text = _read_text(path)
    try:
        data = json.loads(text, object_pairs_hook=_json_object, parse_int=_json_int,
                          parse_constant=_json_constant)
    except json.JSONDecodeError as exc:
        raise _error(path, exc.lineno, f"invalid JSON: {exc.msg} (column "
                                       f"{exc.colno})") from None
    except _JSONRefusal as exc:
        if exc.digits is not None:
            line = _json_locate(text, digits=True)
        elif exc.key in ("NaN", "Infinity", "-Infinity"):
            line = _find_line(text, re.escape(exc.key))
        else:
            line = _json_locate(text, key=exc.key)
        raise _error(path, line, exc.what) from None
    except RecursionError:
        data = None
    if data is None or _too_deep(data):
        line = _json_locate(text, depth=MAX_JSON_DEPTH)
        raise _error(path, line, f"JSON nested more than {MAX_JSON_DEPTH} levels deep")
    return data, text


def _too_deep(data):
    """Whether ``data`` nests more than MAX_JSON_DEPTH lists/objects."""
    level = [data]
    for _ in range(MAX_JSON_DEPTH):
        level = [x for v in level if isinstance(v, (list, dict))
                 for x in (v.values() if isinstance(v, dict) else v)]
        if not level:
            return False
    return any(isinstance(v, (list, dict)) for v in level)


def _find_line(text, pattern):
    m = re.search(pattern, text)
    return None if m is None else _line_of(text, m.start())


def _is_name(x):
    """Whether ``x`` is a node or cluster name a file can hold (str or int)."""
    return isinstance(x, (str, int)) and not isinstance(x, bool)


#: Keys of a node-link edge object that are not attributes.
_LINK_KEYS = ("source", "target", "key")


def _read_json_graph(path, weight, self_loops):
    data, text = _load_json(path)
    if not isinstance(data, dict):
        raise _error(path, 1, f"expected a JSON object in node-link form "
                              f"({{\"directed\": true, \"nodes\": [...], \"edges\": "
                              f"[...]}}), found a JSON {type(data).__name__}")
    if "nodes" not in data:
        raise _error(path, None, 'node-link JSON has no "nodes" list')
    keys = [k for k in ("edges", "links") if k in data]
    if not keys:
        raise _error(path, None, 'node-link JSON has no "edges" (or "links") list')
    if len(keys) == 2:
        raise _error(path, None, 'node-link JSON has both "edges" and "links"; give '
                                 "the edges once")
    edges_key = keys[0]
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
    if weight in _LINK_KEYS:
        raise ParameterError(f"weight={weight!r} names the key of an edge's {weight} in "
                             "node-link JSON, not an attribute")
    nodes, links = data["nodes"], data[edges_key]
    if not isinstance(nodes, list) or not isinstance(links, list):
        raise _error(path, None, f'"nodes" and "{edges_key}" must be JSON lists')
    g = _Graph(path=str(path), nodes=[], kind="json")
    first = {}
    for i, nd in enumerate(nodes):
        if not isinstance(nd, dict) or "id" not in nd:
            raise _error(path, None, f'nodes[{i}] is not an object with an "id"')
        v = nd["id"]
        if not _is_name(v):
            raise _error(path, None, f"nodes[{i}].id is {json.dumps(v)[:40]}; node ids "
                                     "must be strings or integers")
        if v in first:
            raise _error(path, None, f"nodes[{i}] repeats the id {v!r} of "
                                     f"nodes[{first[v]}]; list each node once")
        first[v] = i
        g.nodes.append(v)
        g.node_attrs[v] = {k: x for k, x in nd.items() if k != "id"}
    if not g.nodes:
        raise _error(path, None, "the graph has no nodes")
    edges = []
    for i, e in enumerate(links):
        where = f"{edges_key}[{i}]"
        if not isinstance(e, dict) or "source" not in e or "target" not in e:
            raise _error(path, None, f'{where} is not an object with "source" and '
                                     '"target"')
        for end in ("source", "target"):
            if not _is_name(e[end]):
                raise _error(path, None, f"{where}.{end} is {json.dumps(e[end])[:40]}; "
                                         "a node id is a string or an integer")
        attrs = {k: x for k, x in e.items() if k not in _LINK_KEYS}
        edges.append((e["source"], e["target"], None, attrs,
                      f"{where} ({e['source']!r} -> {e['target']!r})"))
    _edges_into(g, edges, weight, self_loops, first, 'the "nodes" list')
    return g


@dataclass
class _Clusters:
    """``{label: [(name, ref), ...]}``; ``ref``: the line (CSV) or the entry ``locate`` finds."""

    path: str
    groups: dict
    locate: object = None

    def line(self, ref):
        """The line of an entry, or a function finding it."""
        return ref if self.locate is None else (lambda: self.locate(ref))

    def as_dict(self):
        return {c: [n for n, _ in members] for c, members in self.groups.items()}


def _read_csv_clusters(path):
    groups, where = {}, {}
    for _, lineno, _, (node, label), _ in _csv_table(path, ("node", "cluster"), (2,),
                                                      "clusters"):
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
    return _Clusters(str(path), groups)


def _json_entry_line(text, k, kind):
    """Line of the k-th object key (``kind="key"``) or list member (``"member"``) of JSON text."""
    depth, n = 0, -1
    for m in _JSON_TOKEN.finditer(text):
        tok = m.group(0)
        if tok in "[{":
            depth += 1
        elif tok in "]}":
            depth -= 1
        elif (m.group(1) is not None) == (kind == "key") and (kind == "key" or depth == 2):
            n += 1
            if n == k:
                return _line_of(text, m.start())
    return None


def _read_json_clusters(path):
    data, text = _load_json(path)
    groups, where = {}, {}

    def place(k, kind):
        return lambda: _json_entry_line(text, k, kind)

    # an entry keeps its number k; its line is looked up only for an error
    kind = "key" if isinstance(data, dict) and not all(
        isinstance(x, list) for x in data.values()) else "member"

    def add(label, node, k):
        if node in where:
            raise _error(path, place(k, kind),
                         f"node {node!r} is assigned to two clusters "
                         f"({where[node]!r} and {label!r}); every node belongs to "
                         "one cluster")
        where[node] = label
        groups.setdefault(label, []).append((node, k))

    k = 0
    if isinstance(data, (list, dict)) and not data:
        raise _error(path, 1, "the list of clusters is empty" if isinstance(data, list)
                     else "the clusters object is empty")
    listed = isinstance(data, list)
    if listed or (isinstance(data, dict) and all(isinstance(x, list) for x in data.values())):
        # [[nodes], ...] or {cluster: [nodes]}
        for c, (label, members) in enumerate(enumerate(data) if listed else data.items()):
            name = f"clusters[{c}]" if listed else f"cluster {label!r}"
            if not isinstance(members, list):
                raise _error(path, None,
                             f"clusters[{c}] is {json.dumps(members)[:40]}, not a list of "
                             "nodes (expected [[node, ...], ...] or {node: cluster})")
            if not members:
                raise _error(path, None if listed else place(c, "key"), f"{name} is empty")
            for v in members:
                if not _is_name(v):
                    raise _error(path, place(k, "member"),
                                 f"{name} has node {json.dumps(v)[:40]}; node names "
                                 "must be strings or integers")
                add(label, v, k)
                k += 1
    elif isinstance(data, dict) and all(_is_name(x) for x in data.values()):
        for k, (node, label) in enumerate(data.items()):             # {node: cluster}
            add(label, node, k)
    elif isinstance(data, dict):
        c, bad = next((c, b) for c, b in enumerate(data) if not _is_name(data[b]))
        raise _error(path, place(c, "key"),
                     f"entry {bad!r}: {json.dumps(data[bad])[:40]} is neither a "
                     "cluster label (string/integer) nor a list of nodes; "
                     "expected {node: cluster}, {cluster: [nodes]} or [[nodes], ...]")
    else:
        raise _error(path, 1, f"expected a JSON object {{node: cluster}} or a list "
                              f"of node lists, found a JSON {type(data).__name__}")
    return _Clusters(str(path), groups, lambda k: _json_entry_line(text, k, kind))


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
        ``{cluster label: [node name, ...]}`` in file order (the first node
        of each cluster is its representative); a JSON list of lists gets the
        labels ``0, 1, ...``; CSV names and labels are strings.

    Raises
    ------
    FileFormatError
        A malformed file; the message names the file and the line.
    OSError
        The file cannot be read.

    See Also
    --------
    read_network, write_network

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp()
    >>> p = os.path.join(d, "clusters.csv")
    >>> _ = open(p, "w").write("node,cluster\\na,C1\\nb,C1\\nc,C2\\nd,C2\\n")
    >>> read_clusters(p)
    {'C1': ['a', 'b'], 'C2': ['c', 'd']}
    """
    return _read_clusters_file(path, format).as_dict()


class _NodeIndex:
    """Look up a name among the graph's nodes: exactly, else by str()."""

    def __init__(self, nodes):
        self.nodes = nodes
        self.exact = dict(zip(nodes, nodes))      # node names are distinct
        self.by_str = None                        # built at the first inexact name

    def find(self, name):
        try:
            if name in self.exact:
                return self.exact[name]
        except TypeError:
            return None
        if self.by_str is None:
            count = Counter(map(str, self.nodes))
            self.by_str = {str(v): v for v in self.nodes if count[str(v)] == 1}
        return self.by_str.get(str(name))


def _partition_from_file(cl, g):
    """A clusters file's clusters as lists of graph nodes, checked by ``parse_clusters``."""
    idx = _NodeIndex(g.nodes)
    position = {v: i for i, v in enumerate(g.nodes)}
    parts, entries = [], []
    for label, members in cl.groups.items():
        part = []
        for name, line in members:
            v = idx.find(name)
            if v is None:
                raise _error(cl.path, cl.line(line),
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
    """FileFormatError for refused clusters; ``entries``: (position, file name, node, line)."""
    count = np.bincount([e[0] for e in entries], minlength=len(g.nodes))
    seen = set()
    for i, name, v, line in entries:
        if count[i] > 1 and i in seen:
            return _error(cl.path, cl.line(line), f"node {name!r} matches graph node {v!r}, which "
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

    def node(name, what):
        v = idx.find(name)
        if v is None:
            raise ClusteringError(
                f"{what} names node {name!r}, which is not a node of {g.path}")
        return v

    if is_cluster_mapping(mapping):            # {cluster: [nodes]}
        return {label: [node(name, f"clusters[{label!r}]") for name in members]
                for label, members in mapping.items()}
    labels = {node(name, "clusters mapping"): label for name, label in mapping.items()}
    missing = [v for v in g.nodes if v not in labels]
    if missing:
        raise ClusteringError(
            f"clusters mapping has no label for {len(missing)} node(s) of {g.path}: "
            f"{_fmt_names(missing)}")
    return [labels[v] for v in g.nodes]


def _labels_from_attribute(attr, g):
    missing = [v for v in g.nodes if attr not in g.node_attrs.get(v, {})]
    if missing:
        raise _error(g.path, g.node_line(missing[0]),
                     f"{len(missing)} node(s) lack the cluster attribute {attr!r}: "
                     f"{_fmt_names(missing)}")
    labels = [g.node_attrs[v][attr] for v in g.nodes]
    for v, lab in zip(g.nodes, labels):
        try:
            hash(lab)
        except TypeError:
            raise _error(g.path, g.node_line(v),
                         f"node {v!r} has an unhashable cluster attribute "
                         f"{attr!r} = {lab!r}") from None
    return labels


def _has_attribute(g, attr):
    return any(attr in d for d in g.node_attrs.values())


def _resolve_clusters(clusters, g):
    """(clusters for the constructor, cluster names of a file or None)."""
    if isinstance(clusters, os.PathLike) or (isinstance(clusters, str)
                                             and os.path.isfile(clusters)):
        cl = _read_clusters_file(os.fspath(clusters))
        return _partition_from_file(cl, g), tuple(cl.groups)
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


def read_network(graph_path, clusters=None, *, weight="weight", format=None,
                 **net_kwargs):
    """Read a clustered network from a graph file and a clustering.

    Parameters
    ----------
    graph_path : str or os.PathLike
        The graph file:

        * **CSV edge list** (``.csv``, ``.tsv``, ``.txt``, ``.edges``,
          ``.edgelist``): rows ``source,target[,weight]``, delimited by a comma, a tab
          or whitespace; an optional header names the columns ``source``, ``target`` and
          the weight column (others ignored); blank lines and lines starting with ``#``
          are skipped.  With a weight column every row needs its weight; without one
          every edge weighs 1.
        * **GraphML** (``.graphml``, ``.xml``): one directed ``<graph>``;
          ``<key>`` types and ``<default>`` values are applied.
        * **JSON node-link** (``.json``), as :func:`networkx.node_link_data`
          writes it (``"edges"`` or ``"links"``), with ``"directed": true``.
    clusters : None, str, os.PathLike, mapping or sequence
        A clusters file (:func:`read_clusters`; its order, representatives and labels as
        ``net.cluster_names``), the name of a node attribute of a GraphML/JSON graph,
        None (the attribute ``"cluster"``), or the clusters themselves as
        :class:`~gcons_control.ClusteredNetwork` takes them.
    weight : str or None
        The edge attribute or CSV column of the weights (default ``"weight"``); every
        GraphML/JSON edge must carry it.  None: unit weights.
    format : {"csv", "graphml", "json"}, optional
        Default: from the suffix of ``graph_path``.
    **net_kwargs
        ``eep_tol`` (also ``tol``), ``self_loops`` (``"raise"`` or
        ``"ignore"``) and ``allow_trivial``, as in ``ClusteredNetwork``.

    Returns
    -------
    ClusteredNetwork
        Sparse, with ``net.nodes`` the node names of the file.

    Raises
    ------
    FileFormatError
        A malformed graph or clusters file (a bad weight, a repeated edge, an unknown
        node, ...); the message names the file, the line (or JSON path) and the problem.
    ParameterTypeError
        ``weight`` not a string, an unknown keyword, or ``tol`` given with ``eep_tol``.
    ParameterError
        ``weight`` naming an edge's ``source``/``target``/``key`` in JSON, or
        a graph ``ClusteredNetwork`` refuses.
    ClusteringError
        A clustering ``ClusteredNetwork`` refuses.
    OSError
        A file cannot be read.

    See Also
    --------
    write_network, read_clusters, gcons_control.ClusteredNetwork.from_edges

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
    (('a', 'b', 'c', 'd'), (('a', 'b'), ('c', 'd')), ('A', 'B'))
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
    self_loops = check_choice(net_kwargs.get("self_loops", "raise"), "self_loops",
                              ("raise", "ignore"))
    fmt = _detect_format(path, GRAPH_FORMATS, "graph", format)
    reader = {"csv": _read_csv_graph, "graphml": _read_graphml_graph,
              "json": _read_json_graph}[fmt]
    g = reader(path, weight, self_loops)
    spec, names = _resolve_clusters(clusters, g)
    if names is not None:
        net_kwargs = dict(net_kwargs, cluster_names=names)
    return ClusteredNetwork.from_edges(
        np.asarray(g.src, dtype=np.intp), np.asarray(g.dst, dtype=np.intp),
        np.asarray(g.weights, dtype=float), spec, n_agents=len(g.nodes),
        nodes=list(g.nodes), **net_kwargs)


#: Characters a name cannot hold in a CSV field (stripped, split at line
#: breaks) and in XML (no control characters; tab and newline become spaces).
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


def _csv_writer(header, rows):
    def write(fh):
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)
    return write


def _edges_by_source(net):
    """(source, target, weight) positions of ``adjacency[target, source]``, sorted by source."""
    W = net.csr.adjacency.tocoo()
    order = np.lexsort((W.row, W.col))
    return zip(W.col[order].tolist(), W.row[order].tolist(), W.data[order].tolist())


def _json_writer(data):
    def write(fh):
        for chunk in json.JSONEncoder(indent=1, ensure_ascii=False).iterencode(data):
            fh.write(chunk)
        fh.write("\n")
    return write


def _graph_writer(net, fmt, weight, nodes, cnames):
    """A function writing the graph file to an open text file."""
    if fmt == "csv":
        return _csv_writer(["source", "target", weight],
                           ([nodes[k], nodes[l], repr(w)] for k, l, w in _edges_by_source(net)))
    import networkx as nx

    G = net.to_networkx()
    if weight != "weight":
        for *_, d in G.edges(data=True):
            d[weight] = d.pop("weight")
    if fmt == "json":
        return _json_writer(nx.node_link_data(G, edges="edges"))
    if len({type(c) for c in cnames}) > 1:
        raise ParameterError(
            "GraphML types an attribute once: the cluster names mix strings and "
            f"integers ({_fmt_names(cnames)}); use one type, or a JSON file")

    def write(fh):
        fh.write("<?xml version='1.0' encoding='utf-8'?>\n")
        for line in nx.generate_graphml(G):
            fh.write(line + "\n")
    return write


def _clusters_writer(net, fmt, nodes, cnames):
    members = [(nodes[k], cnames[i]) for i, c in enumerate(net.cluster_positions) for k in c]
    if fmt == "csv":
        return _csv_writer(["node", "cluster"], members)
    return _json_writer({str(v): c for v, c in members})   # {node: cluster}, in order


def _open_temp(path):
    """The text file a writer fills (a temporary file next to its target)."""
    return open(path, "w", encoding="utf-8", newline="")


def _file_mode(path):
    """Permissions for a file replacing ``path``: the old file's, else 0666 less the umask."""
    try:
        return os.stat(path).st_mode & 0o7777
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


def _write_files(jobs):
    """Write each ``(path, write)`` to a temporary file beside it, then rename all in order
    (a failure before the renames leaves the old files and no temporary file)."""
    import tempfile

    temps = []
    try:
        for path, write in jobs:
            folder, name = os.path.split(os.path.abspath(path))
            fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=".tmp")
            os.close(fd)
            temps.append(tmp)
            with _open_temp(tmp) as fh:
                write(fh)
                fh.flush()
                os.fsync(fh.fileno())
            os.chmod(tmp, _file_mode(path))
        for (path, _), tmp in zip(jobs, list(temps)):
            os.replace(tmp, path)
            temps.remove(tmp)
    finally:
        for tmp in temps:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def _same_file(a, b):
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


#: Names a weight attribute cannot have in each graph format.
_RESERVED_WEIGHT_NAMES = {"csv": ("source", "target"), "json": _LINK_KEYS,
                          "graphml": ()}


def write_network(net, graph_path, clusters_path=None, *, format=None, weight="weight"):
    """Write a clustered network to files that :func:`read_network` reads back.

    ``read_network(graph_path, clusters_path, weight=weight)`` returns the same weights
    bit for bit, the same clusters, representatives and names (as text for CSV and
    GraphML node ids).  A failed or interrupted write leaves the old files intact.

    Parameters
    ----------
    net : ClusteredNetwork
        Node and cluster names must be strings or integers with distinct text forms.
    graph_path : str or os.PathLike
        The graph file, in the format of its suffix or of ``format``: CSV (a header
        ``source,target,<weight>``, one row per edge sorted by source then target; needs
        ``clusters_path`` and no isolated node), GraphML or JSON node-link (from
        :meth:`ClusteredNetwork.to_networkx`, with the node attribute ``"cluster"``).
    clusters_path : str or os.PathLike, optional
        Also write a clusters file (CSV ``node,cluster`` or JSON ``{node:
        cluster}``), in cluster order, representatives first.
    format : {"csv", "graphml", "json"}, optional
        Format of the graph file (default: from the suffix).
    weight : str
        Name of the weight column or edge attribute.

    Returns
    -------
    None

    Raises
    ------
    ParameterTypeError
        ``net`` is not a ClusteredNetwork, ``weight`` not a string.
    ParameterError
        An unknown format or suffix; a CSV graph without ``clusters_path`` or with an
        isolated node; a name that the file cannot hold exactly; ``weight`` naming an
        edge's ends; ``graph_path`` and ``clusters_path`` the same file.
    OSError
        A file cannot be written (the old files are then left as they were).

    See Also
    --------
    read_network, read_clusters, gcons_control.ClusteredNetwork.to_networkx

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 2], [0, .5, 2, 0]])
    >>> net = ClusteredNetwork(W, [["b", "a"], ["c", "d"]], nodes=list("abcd"), convention="in")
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
    >>> back.clusters, bool((back.adjacency.toarray() == W).all())
    ((('b', 'a'), ('c', 'd')), True)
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
    if cpath is not None and _same_file(path, cpath):
        raise ParameterError(f"graph_path and clusters_path are the same file "
                             f"({path!r}): the clusters would overwrite the graph")
    if (weight.lower() if fmt == "csv" else weight) in _RESERVED_WEIGHT_NAMES[fmt]:
        raise ParameterError(f"weight={weight!r} would name the {fmt.upper()} key of "
                             "the edges' source or target, not an attribute: choose "
                             "another name")
    if fmt == "csv":
        if cpath is None:
            raise ParameterError(
                "a CSV edge list has no place for the clusters: pass clusters_path= "
                "a clusters file (.csv or .json), or write GraphML or JSON")
        why = _name_problem(weight, "csv")
        if why is not None:
            raise ParameterError(f"weight={weight!r} cannot name a CSV column: {why}")
        degree = np.diff(net.csr.adjacency.indptr) + np.bincount(
            net.csr.adjacency.indices, minlength=net.n_agents)
        if (degree == 0).any():
            lonely = [net.nodes[k] for k in np.flatnonzero(degree == 0)]
            raise ParameterError(
                f"node(s) {_fmt_names(lonely)} have no edge, so a CSV edge list cannot "
                "hold them: write GraphML or JSON")
    nodes = _check_names(net.nodes, "node", {fmt, cfmt} - {None})
    cnames = _check_names(net.cluster_names, "cluster", {fmt, cfmt} - {None})
    jobs = [(path, _graph_writer(net, fmt, weight, nodes, cnames))]
    if cpath is not None:      # the clusters are in place before the graph is
        jobs.insert(0, (cpath, _clusters_writer(net, cfmt, nodes, cnames)))
    _write_files(jobs)
