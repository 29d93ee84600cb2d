"""File readers at 10^5 entries: gcons_control.io against a plain parse.

Cases (each the median of ``--repeat`` interleaved runs, on files written
once into a temporary folder):

* GraphML with one self-loop per node (``read_network(...,
  self_loops="ignore")``, the case that was quadratic) against
  ``xml.etree.ElementTree.parse`` of the same file plus a walk over its
  elements;
* a JSON clusters file ``{node: cluster}`` with non-ASCII names
  (``read_clusters``, the other quadratic case) against ``json.load``;
* a CSV edge list (``read_network``) against ``csv.reader`` over the file;
* a JSON node-link graph (``read_network``) against ``json.load``.

Targets: each reader within 25x its plain parse (the readers check every
field, name, number and repeat in Python, and the CSV case also reads the
clusters file and builds the network; the plain parses, in C, check
nothing), and cost linear in the input: the reader's ratio to its plain
parse at 10^5 entries at most 2.5x the ratio at a tenth of the size (a
quadratic reader gives 10x; the ratio cancels what the size does to the
machine -- caches, allocation -- which here alone makes ``json.load``
several times slower per entry at 10^5 than at 10^4).

Usage: ``python benchmarks/bench_io.py [--quick|--full]`` (``--quick``:
2 * 10^4 entries).
"""

import csv
import json
import os
import sys
import tempfile
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import _bench  # noqa: E402
from gcons_control.io import read_clusters, read_network  # noqa: E402

RATIO_TARGET = 25.0
LINEAR_TARGET = 2.5


def names(n):
    return [f"n\u00e9{i}\u4e2d" for i in range(n)]


def write_files(folder, n):
    v = names(n)
    half = n // 2
    label = ["\u03b1" if i < half else "\u03b2" for i in range(n)]
    paths = {}
    # GraphML: a self-loop on every node, two rings (one per cluster), A -> B
    p = os.path.join(folder, f"loops{n}.graphml")
    with open(p, "w", encoding="utf-8") as fh:
        fh.write('<?xml version="1.0" encoding="UTF-8"?>\n'
                 '<graphml xmlns="http://graphml.graphdrawing.org/xmlns">\n'
                 '<key id="w" for="edge" attr.name="weight" attr.type="double"/>\n'
                 '<key id="c" for="node" attr.name="cluster" attr.type="string"/>\n'
                 '<graph edgedefault="directed">\n')
        for i in range(n):
            fh.write(f'<node id="{v[i]}"><data key="c">{label[i]}</data></node>\n')
        for i in range(n):
            fh.write(f'<edge source="{v[i]}" target="{v[i]}"><data key="w">1</data></edge>\n')
            j = (i + 1) % half + (half if i >= half else 0)
            fh.write(f'<edge source="{v[i]}" target="{v[j]}"><data key="w">1.5</data></edge>\n')
        fh.write("</graph>\n</graphml>\n")
    paths["graphml"] = p
    # JSON clusters {node: cluster}
    p = os.path.join(folder, f"clusters{n}.json")
    with open(p, "w", encoding="utf-8") as fh:
        json.dump(dict(zip(v, label)), fh, indent=1, ensure_ascii=False)
    paths["clusters"] = p
    # CSV edge list and JSON node-link: the two rings
    edges = [(v[i], v[(i + 1) % half + (half if i >= half else 0)], 1.5) for i in range(n)]
    p = os.path.join(folder, f"edges{n}.csv")
    with open(p, "w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["source", "target", "weight"])
        w.writerows(edges)
    paths["csv"] = p
    p = os.path.join(folder, f"graph{n}.json")
    with open(p, "w", encoding="utf-8") as fh:
        json.dump({"directed": True, "multigraph": False, "graph": {},
                   "nodes": [{"id": a, "cluster": c} for a, c in zip(v, label)],
                   "edges": [{"source": a, "target": b, "weight": x} for a, b, x in edges]},
                  fh, ensure_ascii=False)
    paths["json"] = p
    return paths


def plain_xml(path):
    return sum(1 for _ in ET.parse(path).getroot().iter())


def plain_json(path):
    with open(path, encoding="utf-8") as fh:
        return len(json.load(fh))


def plain_csv(path):
    with open(path, encoding="utf-8", newline="") as fh:
        return sum(1 for _ in csv.reader(fh))


def cases(paths):
    return {
        "graphml": ("GraphML, a self-loop per node", "ElementTree.parse + walk",
                    lambda: read_network(paths["graphml"], self_loops="ignore").n_edges,
                    lambda: plain_xml(paths["graphml"])),
        "clusters": ("JSON clusters, non-ASCII names", "json.load",
                     lambda: len(read_clusters(paths["clusters"])),
                     lambda: plain_json(paths["clusters"])),
        "csv": ("CSV edge list", "csv.reader",
                lambda: read_network(paths["csv"], paths["clusters"]).n_edges,
                lambda: plain_csv(paths["csv"])),
        "json": ("JSON node-link graph", "json.load",
                 lambda: read_network(paths["json"]).n_edges,
                 lambda: plain_json(paths["json"])),
    }


def measure(n, repeat, folder):
    paths = write_files(folder, n)
    out = {}
    for key, (what, plain_name, ours, plain) in cases(paths).items():
        res = _bench.interleaved_medians({"ours": ours, "plain": plain}, repeat)
        out[key] = (what, plain_name, res["ours"][0], res["plain"][0], res["ours"][2])
    return out


def main():
    args = _bench.parse_args(__doc__.splitlines()[0])
    n = 20_000 if args.quick else 100_000
    mode = "quick" if args.quick else "full" if args.full else "default"
    print(f"# bench_io: file readers ({mode} mode; {_bench.machine_note()})\n")
    with tempfile.TemporaryDirectory() as folder:
        big = measure(n, args.repeat, folder)
        small = measure(n // 10, args.repeat, folder)
    rows, targets = [], []
    for key, (what, plain_name, t_ours, t_plain, result) in big.items():
        ratio = t_ours / t_plain
        growth = ratio / (small[key][2] / small[key][3])
        rows.append([f"{what}, {n:.0e} entries", _bench.fmt_s(t_ours),
                     f"{plain_name}: {_bench.fmt_s(t_plain)}", f"{ratio:.1f}",
                     f"{growth:.2f}", result])
        targets.append((f"{what}: reader <= {RATIO_TARGET:g}x {plain_name}",
                        ratio <= RATIO_TARGET, f"{ratio:.1f}x", "speed"))
        targets.append((f"{what}: ratio at {n:.0e} <= {LINEAR_TARGET:g}x "
                        f"the ratio at {n // 10:.0e}", growth <= LINEAR_TARGET,
                        f"{growth:.2f}x", "speed"))
    # an accuracy target: every reader read what the file holds
    counts = {key: big[key][4] for key in big}
    targets.append(("the readers return every entry",
                    counts == {"graphml": n, "clusters": 2, "csv": n, "json": n},
                    str(counts)))
    print(_bench.table(["case", "gcons_control.io", "plain parse", "ratio",
                        "ratio growth (x10 size)", "entries read"], rows))
    return _bench.report(targets, quick=args.quick)


if __name__ == "__main__":
    sys.exit(main())
