"""Fuzz: random and mutated graph files of each format through the reader and
the CLI.

For every file an independent minimal parser, written here from the formats'
rules (RFC 4180-style CSV rows with a header or 2-3 fields, JSON node-link,
GraphML read with ElementTree), either builds the network -- node order and
weights -- or refuses the file.  The package must then return the same
network, or raise a typed error (``GconsError``); ``gcons-control analyze``
must exit 0 or 1 for a file the parser accepts and 2 for one it refuses --
never another status, never a traceback.  Seeded; a bounded number of small
files (a few hundred bytes each).
"""

import csv
import json
import math
import random
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import scipy.sparse as sp

from gcons_control.cli import main
from gcons_control.exceptions import GconsError
from gcons_control.io import read_network

N_FILES = 150            # per format
CLI_EVERY = 3            # every third file also through the CLI

NUM = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
NONFINITE = re.compile(r"[+-]?(?:inf|infinity|nan)\Z", re.IGNORECASE)
NAMES = ["a", "b", "c", "d", "e", "b c", "#x", "x,y", 'q"', "\u00e9", "1", "s "]
WEIGHTS = ["1", "0.5", "2e-3", "0", "-0", "1e308", "7", ".25", "3."]


class Bad(Exception):
    """The minimal parser refuses the file."""


def number(text):
    s = text.strip()
    if not NUM.match(s):
        raise Bad
    w = float(s)
    if not math.isfinite(w) or w < 0:
        raise Bad
    return w


class Edges:
    """Edges in file order, the rules every format shares: no self-loop, no
    repeated edge, finite in-degrees."""

    def __init__(self, nodes=None):
        self.nodes = list(nodes or [])
        self.w = {}

    def add(self, u, v, w):
        if u == v or (u, v) in self.w:
            raise Bad
        for x in (u, v):
            if x not in self.nodes:
                self.nodes.append(x)
        self.w[(u, v)] = w

    def result(self):
        if not self.nodes:
            raise Bad
        indeg = {}
        for (_, v), w in self.w.items():
            indeg[v] = indeg.get(v, 0.0) + w
        if any(not math.isfinite(x) for x in indeg.values()):
            raise Bad
        return tuple(self.nodes), {k: w for k, w in self.w.items() if w != 0}


def decode(raw):
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise Bad from None
    return text[1:] if text.startswith("\ufeff") else text


# ---------------------------------------------------------------------------
# the minimal parsers
# ---------------------------------------------------------------------------

def csv_rows(text):
    lines = text.split("\n")
    content = [ln for ln in lines if ln.strip() and not ln.lstrip().startswith("#")]
    if not content:
        return []
    if "," not in content[0] and "\t" not in content[0]:
        return [ln.strip().split() for ln in content]
    delim = "," if "," in content[0] else "\t"
    rows = []
    for ln in content:
        ln = ln[:-1] if ln.endswith("\r") else ln
        try:
            parsed = list(csv.reader([ln], delimiter=delim, strict=True))
        except csv.Error:
            raise Bad from None
        if len(parsed) != 1:
            raise Bad
        rows.append([f.strip() for f in parsed[0]])
    return rows


def parse_csv(raw):
    rows = csv_rows(decode(raw))
    if not rows:
        raise Bad
    g = Edges()
    low = [f.lower() for f in rows[0]]
    if "source" in low or "target" in low:
        header, body = rows[0], rows[1:]
        if len(set(low)) != len(low) or "source" not in low or "target" not in low:
            raise Bad
        wcol = low.index("weight") if "weight" in low else None
        if wcol is None and any(f and f.lower() not in ("source", "target") for f in header):
            raise Bad
        for r in body:
            if len(r) != len(header):
                raise Bad
            u, v = r[low.index("source")], r[low.index("target")]
            if not u or not v or (wcol is not None and r[wcol] == ""):
                raise Bad
            g.add(u, v, 1.0 if wcol is None else number(r[wcol]))
    else:
        weighted = None
        for r in rows:
            if len(r) not in (2, 3) or not r[0] or not r[1]:
                raise Bad
            has = len(r) == 3
            weighted = has if weighted is None else weighted
            if has != weighted or (has and r[2] == ""):
                raise Bad
            g.add(r[0], r[1], number(r[2]) if has else 1.0)
    if not g.w:
        raise Bad
    return g.result()


def no_repeats(pairs):
    d = dict(pairs)
    if len(d) != len(pairs):
        raise Bad
    return d


def depth(x):
    level, d = [x], 0
    while level:
        level = [c for v in level if isinstance(v, (list, dict))
                 for c in (v.values() if isinstance(v, dict) else v)]
        if any(isinstance(v, (list, dict)) for v in level):
            d += 1
    return d


def is_id(x):
    return isinstance(x, (str, int)) and not isinstance(x, bool)


def parse_json(raw):
    text = decode(raw)

    def refuse(_):
        raise Bad

    def integer(s):
        if len(s.lstrip("-")) > 4300:
            raise Bad
        return int(s)
    try:
        data = json.loads(text, object_pairs_hook=no_repeats, parse_constant=refuse,
                          parse_int=integer)
    except (ValueError, RecursionError):
        raise Bad from None
    if depth(data) >= 100 or not isinstance(data, dict) or "nodes" not in data:
        raise Bad
    keys = [k for k in ("edges", "links") if k in data]
    if len(keys) != 1 or data.get("directed", None) is not True:
        raise Bad
    nodes, edges = data["nodes"], data[keys[0]]
    if not isinstance(nodes, list) or not isinstance(edges, list):
        raise Bad
    ids = []
    for nd in nodes:
        if not isinstance(nd, dict) or "id" not in nd or not is_id(nd["id"]) \
                or nd["id"] in ids:
            raise Bad
        ids.append(nd["id"])
    g = Edges(ids)
    if not ids:
        raise Bad
    for e in edges:
        if not isinstance(e, dict) or "source" not in e or "target" not in e:
            raise Bad
        u, v = e["source"], e["target"]
        if not is_id(u) or not is_id(v) or u not in ids or v not in ids or "weight" not in e:
            raise Bad
        w = e["weight"]
        if isinstance(w, bool) or not isinstance(w, (int, float)):
            raise Bad
        try:
            w = float(w)
        except OverflowError:
            raise Bad from None
        if not math.isfinite(w) or w < 0:
            raise Bad
        g.add(u, v, w)
    return g.result()


NS = "{http://graphml.graphdrawing.org/xmlns}"
TYPES = ("boolean", "int", "long", "float", "double", "string")


def typed(text, typ):
    s = text.strip()
    if typ == "string":
        return text
    if typ == "boolean":
        if s.lower() not in ("true", "false", "1", "0"):
            raise Bad
        return s.lower() in ("true", "1")
    if typ in ("int", "long"):
        if not re.fullmatch(r"[+-]?[0-9]+", s) or len(s.lstrip("+-")) > 4300:
            raise Bad
        return int(s)
    if NONFINITE.match(s):
        return math.inf
    if not NUM.match(s):
        raise Bad
    return float(s)


def parse_graphml(raw):
    if b"<!DOCTYPE" in raw or b"<!ENTITY" in raw:
        raise Bad
    try:
        root = ET.fromstring(raw)
    except (ET.ParseError, LookupError):     # LookupError: an unknown encoding
        raise Bad from None
    if root.tag not in (NS + "graphml", "graphml"):
        raise Bad
    keys, names = {}, set()
    graphs, nodes, edges = [], {}, []

    def local(el):
        if el.tag.startswith("{") and not el.tag.startswith(NS):
            return None                    # another namespace: skipped
        tag = el.tag[len(NS):] if el.tag.startswith(NS) else el.tag
        if tag == "desc" and any(local(x) is not None for x in el):
            raise Bad                      # a <desc> holds text only
        return tag

    def data_of(el, where):
        out = {}
        for ch in el:
            tag = local(ch)
            if tag is None or tag in ("desc", "locator"):
                continue
            if tag != "data":
                raise Bad
            key = keys.get(ch.get("key"))
            if key is None or key[0] not in ("all", where) or key[1] in out:
                raise Bad
            if any(local(x) is not None for x in ch):
                raise Bad
            out[key[1]] = typed("".join(ch.itertext()), key[2])
        return out

    for el in root:
        tag = local(el)
        if tag is None or tag in ("desc", "locator"):
            continue
        if tag == "key":
            kid, dom = el.get("id"), el.get("for", "all")
            name, typ = el.get("attr.name", kid), el.get("attr.type", "string")
            if kid is None or kid in keys or typ not in TYPES:
                raise Bad
            for d in ((dom,) if dom != "all" else ("node", "edge", "graph")):
                if (d, name) in names or ("all", name) in names:
                    raise Bad
            names.add((dom, name))
            default = None
            for ch in el:
                t = local(ch)
                if t is None or t in ("desc", "locator"):
                    continue
                if t != "default" or default is not None:
                    raise Bad
                if any(local(x) is not None for x in ch):
                    raise Bad
                default = ("".join(ch.itertext()),)
            keys[kid] = (dom, name, typ,
                         None if default is None else typed(default[0], typ),
                         default is not None)
        elif tag == "graph":
            if graphs or el.get("edgedefault") not in ("directed", "undirected"):
                raise Bad
            graphs.append(el.get("edgedefault") == "directed")
            for ch in el:
                t = local(ch)
                if t is None or t in ("desc", "locator"):
                    continue
                if t == "node":
                    v = ch.get("id")
                    if v is None or v in nodes:
                        raise Bad
                    nodes[v] = data_of(ch, "node")
                elif t == "edge":
                    u, v, dr = ch.get("source"), ch.get("target"), ch.get("directed")
                    if u is None or v is None or dr not in (None, "true", "false"):
                        raise Bad
                    if dr == "false" and graphs[0]:
                        raise Bad
                    edges.append((u, v, data_of(ch, "edge")))
                elif t == "data":
                    raise Bad                 # the generator writes no graph data
                else:
                    raise Bad
        else:
            raise Bad
    if not graphs or not graphs[0] or not nodes:
        raise Bad
    for dom, name, _, default, has in keys.values():
        if has:
            for target, where in ((nodes.values(), "node"), ((e[2] for e in edges), "edge")):
                if dom in ("all", where):
                    for attrs in target:
                        attrs.setdefault(name, default)
    g = Edges(list(nodes))
    for u, v, attrs in edges:
        if u not in nodes or v not in nodes or "weight" not in attrs:
            raise Bad
        w = attrs["weight"]
        if isinstance(w, bool):
            raise Bad
        w = number(w) if isinstance(w, str) else w
        try:
            w = float(w)
        except OverflowError:
            raise Bad from None
        if not math.isfinite(w) or w < 0:
            raise Bad
        g.add(u, v, w)
    return g.result()


# ---------------------------------------------------------------------------
# random files and their mutations
# ---------------------------------------------------------------------------

def random_network(rng):
    n = rng.randint(2, 5)
    nodes = rng.sample(NAMES, n)
    edges = [(u, v, rng.choice(WEIGHTS)) for u in nodes for v in nodes
             if u != v and rng.random() < 0.5]
    if not edges:
        edges = [(nodes[0], nodes[1], "1")]
    return nodes, edges


def make_csv(rng):
    nodes, edges = random_network(rng)
    rows = [list(e) for e in edges]
    if rng.random() < 0.5:
        rows.insert(0, ["source", "target", "weight"])
    out = []
    w = csv.writer(_Sink(out), lineterminator=rng.choice(["\n", "\r\n"]))
    for r in rows:
        w.writerow(r)
        if rng.random() < 0.1:
            out.append("# a comment\n")
    return "".join(out)


class _Sink:
    def __init__(self, out):
        self.out = out

    def write(self, s):
        self.out.append(s)


def make_json(rng):
    nodes, edges = random_network(rng)
    d = {"directed": True, "multigraph": False, "graph": {},
         "nodes": [{"id": v, "cluster": "A"} for v in nodes],
         "edges": [{"source": u, "target": v, "weight": json.loads(w) if NUM.match(w)
                    and not w.endswith(".") and not w.startswith(".") else float(w)}
                   for u, v, w in edges]}
    return json.dumps(d, indent=rng.choice([None, 1]), ensure_ascii=rng.random() < 0.5)


def xml_attr(s):
    return s.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")


def make_graphml(rng):
    nodes, edges = random_network(rng)
    typ = rng.choice(["double", "float", "string", "long"])
    if typ == "long":
        edges = [(u, v, rng.choice(["1", "2", "0", "12"])) for u, v, _ in edges]
    default = f"<default>{rng.choice(WEIGHTS)}</default>" if rng.random() < 0.3 else ""
    text = ['<?xml version="1.0" encoding="UTF-8"?>',
            '<graphml xmlns="http://graphml.graphdrawing.org/xmlns">',
            f'<key id="d1" for="edge" attr.name="weight" attr.type="{typ}">{default}</key>',
            '<key id="d0" for="node" attr.name="cluster" attr.type="string"/>',
            '<graph edgedefault="directed">']
    text += [f'<node id="{xml_attr(v)}"><data key="d0">A</data></node>' for v in nodes]
    for u, v, w in edges:
        data = "" if default and rng.random() < 0.5 else f'<data key="d1">{w}</data>'
        text.append(f'<edge source="{xml_attr(u)}" target="{xml_attr(v)}">{data}</edge>')
    text += ["</graph>", "</graphml>"]
    return "\n".join(text) + "\n"


ALPHABET = list(',;"\'#\n\r\t _.-+e0123456789abAZ<>/=&:[]{}\u00e9\ufeff') + [
    "source", "target", "weight", "nan", "inf", "1e400", "0_5", "\\u00", "true", "null"]


def mutate(text, rng):
    if rng.random() < 0.3:
        return text                               # the valid file itself
    for _ in range(rng.randint(1, 3)):
        kind = rng.random()
        lines = text.split("\n")
        if kind < 0.2 and len(lines) > 1:          # repeat, drop or swap lines
            i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
            op = rng.choice(["dup", "drop", "swap"])
            if op == "dup":
                lines.insert(j, lines[i])
            elif op == "drop":
                del lines[i]
            else:
                lines[i], lines[j] = lines[j], lines[i]
            text = "\n".join(lines)
        elif text:
            i = rng.randrange(len(text) + 1)
            op = rng.random()
            if op < 0.4:
                text = text[:i] + rng.choice(ALPHABET) + text[i:]
            elif op < 0.7:
                text = text[:i] + text[i + rng.randint(1, 3):]
            else:
                text = text[:i] + rng.choice(ALPHABET) + text[i + 1:]
    return text


FORMATS = {"csv": (make_csv, parse_csv), "json": (make_json, parse_json),
           "graphml": (make_graphml, parse_graphml)}


def weights_by_name(net):
    W = net.adjacency
    W = W.toarray() if sp.issparse(W) else np.asarray(W)
    return {(net.nodes[k], net.nodes[l]): float(W[l, k]) for l, k in zip(*np.nonzero(W))}


@pytest.mark.parametrize("fmt", sorted(FORMATS))
def test_fuzz_reader_and_cli(tmp_path, capsys, fmt):
    make, parse = FORMATS[fmt]
    rng = random.Random(20 + len(fmt))
    accepted = refused = 0
    for k in range(N_FILES):
        raw = mutate(make(rng), rng).encode("utf-8", "surrogatepass")
        if rng.random() < 0.05:                  # a byte that is not UTF-8
            i = rng.randrange(len(raw) + 1)
            raw = raw[:i] + b"\xff" + raw[i:]
        path = tmp_path / f"f{k}.{fmt}"
        path.write_bytes(raw)
        try:
            expected = parse(raw)
        except Bad:
            expected = None
        n = len(expected[0]) if expected else 1
        try:
            net = read_network(path, [0] * n, allow_trivial=True)
        except GconsError as exc:
            assert expected is None, (raw, expected, exc)
            refused += 1
        else:
            assert expected is not None, (raw, net.nodes)
            assert net.nodes == expected[0], raw
            assert weights_by_name(net) == expected[1], raw
            accepted += 1
        if k % CLI_EVERY == 0:
            clusters = tmp_path / f"c{k}.json"
            clusters.write_text(json.dumps({"A": list(expected[0]) if expected else ["?"]}),
                                encoding="utf-8")
            rc = main(["analyze", str(path), "--clusters", str(clusters),
                       "--allow-trivial"])
            err = capsys.readouterr().err
            assert "Traceback" not in err
            assert rc in ((0, 1) if expected is not None else (2,)), (raw, rc, err)
    # the fuzz exercises both outcomes
    assert accepted >= N_FILES // 5 and refused >= N_FILES // 5, (accepted, refused)
