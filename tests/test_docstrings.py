"""Every documented parameter exists, and every parameter is documented.

The Parameters section of each public function, class and method (numpydoc)
is read and compared with ``inspect.signature``: a name documented but not
accepted is a keyword a user would try and get a bare ``TypeError`` for.
"""

import inspect
import os
import re

import numpy as np
import pytest

import gcons_control as gc
import gcons_control.io as gio
import gcons_control.plotting as gp

_SECTION = re.compile(r"^Parameters\n-+\n(.*?)(?=^\w[\w ]*\n-+\n|\Z)", re.S | re.M)


def _documented(doc):
    """``(names, text)`` of a Parameters section, or None without one."""
    m = _SECTION.search(doc)
    if m is None:
        return None
    names = []
    for line in m.group(1).splitlines():
        if line and not line[0].isspace():
            names += [p.strip().lstrip("*") for p in line.split(" : ")[0].split(",")
                      if p.strip()]
    return names, m.group(1)


def _public():
    seen = {}
    for mod in (gc, gp, gio):
        for name in mod.__all__:
            obj = getattr(mod, name)
            if isinstance(obj, type):
                seen[name] = obj
                for attr, f in vars(obj).items():
                    if not attr.startswith("_") and (inspect.isfunction(f)
                                                     or isinstance(f, classmethod)):
                        seen[f"{name}.{attr}"] = getattr(obj, attr)
            elif inspect.isfunction(obj):
                seen[name] = obj
    out = []
    for name, obj in sorted(seen.items()):
        try:
            sig = inspect.signature(obj)
        except (TypeError, ValueError):
            continue
        doc = _documented(inspect.getdoc(obj) or "")
        if doc is not None:
            out.append((name, sig, doc))
    return out


_CASES = _public()


def test_the_walk_finds_the_documented_api():
    names = {c[0] for c in _CASES}
    assert {"read_network", "simulate", "ClusteredNetwork", "plot_network"} <= names
    assert len(_CASES) > 40


@pytest.mark.parametrize("name,sig,doc", _CASES, ids=[c[0] for c in _CASES])
def test_parameters_section_matches_the_signature(name, sig, doc):
    documented, text = doc
    params = {n: p for n, p in sig.parameters.items() if n not in ("self", "cls")}
    variadic = any(p.kind == p.VAR_POSITIONAL for p in params.values())
    # positional calling forms (``*args`` read as ``A, B, K, net, ...``) are
    # documented by their parts; otherwise every documented name is accepted
    unknown = [] if variadic else [d for d in documented if d not in params]
    assert not unknown, f"{name}: documented but not accepted: {unknown}"
    named = [n for n, p in params.items()
             if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]
    silent = [n for n in named
              if n not in documented and not re.search(rf"``{n}\b", text)]
    assert not silent, f"{name}: accepted but not documented: {silent}"


def test_read_network_takes_every_keyword_its_docstring_names(tmp_path):
    g = os.path.join(tmp_path, "g.csv")
    with open(g, "w") as fh:
        fh.write("a,b,1\nb,a,1\na,c,0.5\nb,d,0.5\nc,d,1\nd,c,1\nc,c,3\n")
    clusters = {"X": ["a", "b"], "Y": ["c", "d"]}
    net = gc.read_network(g, clusters, tol=1e-6, self_loops="ignore")
    assert net.eep_tol == 1e-6 and net.clusters == (("a", "b"), ("c", "d"))
    net = gc.read_network(g, clusters, eep_tol=1e-3, self_loops="ignore",
                          allow_trivial=False)
    assert net.eep_tol == 1e-3
    # the self-loop c -> c was dropped: c's in-weights are 0.5 (from a) and 1 (d)
    np.testing.assert_array_equal(net.adjacency.toarray()[2], [0.5, 0, 0, 1])
    with pytest.raises(gc.ParameterTypeError, match="eep_tol or tol"):
        gc.read_network(g, clusters, tol=1e-6, eep_tol=1e-6, self_loops="ignore")
    with pytest.raises(gc.ParameterTypeError, match="nodes_from"):
        gc.read_network(g, clusters, nodes_from=1, self_loops="ignore")
