"""The package's layers import downwards only; the import surface."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import gcons_control as gc

PKG = Path(gc.__file__).parent

#: What each layer may import (subpackages of gcons_control and third-party
#: top-level packages); everything imports downwards only.
LAYERS = {
    "graph": ({"graph"}, {"numpy", "scipy", "networkx"}),
    "protocol": ({"graph", "protocol"}, {"numpy", "scipy", "networkx", "control"}),
    "plotting": ({"graph", "protocol", "plotting"},
                 {"numpy", "scipy", "networkx", "control", "matplotlib"}),
    "paper": ({"graph", "protocol", "plotting", "paper"},
              {"numpy", "scipy", "networkx", "control", "matplotlib"}),
}
#: The shared private modules every layer may import (numpy and scipy only).
SHARED = {"_tolerances", "_stability", "_grouping", "_clusters", "_components", "_routes",
          "_riccati", "_memo", "_results", "_validation", "exceptions", "_progress"}


def _imports(path):
    """(subpackage or shared module, third-party package) names imported by a file."""
    tree = ast.parse(path.read_text())
    own, third = set(), set()
    parts = path.relative_to(PKG).with_suffix("").parts
    # the one upward edge: a result's .plot() delegates to gcons_control.plotting
    # by an import at call time (nothing is imported when the module loads)
    delegations = set()
    for fn in ast.walk(tree):
        if isinstance(fn, ast.FunctionDef) and fn.name == "plot":
            for node in ast.walk(fn):
                if isinstance(node, ast.ImportFrom) and node.module and \
                        node.module.split(".")[0] == "plotting" and node.level == 2:
                    delegations.add(id(node))
    for node in ast.walk(tree):
        if id(node) in delegations:
            continue
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = list(parts[:-node.level]) if node.level <= len(parts) else []
                mod = base + (node.module.split(".") if node.module else [])
                if not mod:
                    own.update(a.name for a in node.names)
                else:
                    own.add(mod[0])
            elif node.module:
                top = node.module.split(".")[0]
                (own.add(node.module.split(".")[1]) if top == "gcons_control"
                 else third.add(top))
        elif isinstance(node, ast.Import):
            for a in node.names:
                top = a.name.split(".")[0]
                (own.add(a.name.split(".")[1]) if top == "gcons_control"
                 and "." in a.name else third.add(top))
    return own, third


@pytest.mark.parametrize("layer", sorted(LAYERS))
def test_layers_import_downwards_only(layer):
    allowed_own, allowed_third = LAYERS[layer]
    stdlib = set(sys.stdlib_module_names)
    for path in sorted((PKG / layer).glob("*.py")):
        own, third = _imports(path)
        bad_own = own - allowed_own - SHARED
        bad_third = third - allowed_third - stdlib
        assert not bad_own, f"{path.name} imports {sorted(bad_own)}"
        assert not bad_third, f"{path.name} imports {sorted(bad_third)}"


def test_shared_helpers_import_numpy_and_scipy_only():
    stdlib = set(sys.stdlib_module_names)
    for name in sorted(SHARED):
        path = PKG / f"{name}.py"
        if not path.exists():
            continue
        own, third = _imports(path)
        assert own <= SHARED, (name, own)
        allowed = {"numpy", "scipy"} | ({"tqdm"} if name == "_progress" else set())
        assert third - stdlib <= allowed, (name, third)


def test_every_public_name_resolves_and_comes_from_its_layer():
    for name in gc.__all__:
        obj = getattr(gc, name)
        assert obj is not None, name
        mod = getattr(obj, "__module__", "") or ""
        if callable(obj) and mod.startswith("gcons_control"):
            assert mod.split(".")[1] in {"graph", "protocol", "paper", "sweeps",
                                         "exceptions", "io", "_progress"}, (name, mod)


def _private(name):
    return name.startswith("_") and not name.startswith("__")


@pytest.mark.parametrize("path", sorted(PKG.rglob("*.py")), ids=lambda p: str(p.relative_to(PKG)))
def test_no_module_reaches_into_another_modules_private_names(path):
    """Private *modules* (the shared helpers of ``SHARED``, a layer's
    private modules) are the shared helpers and may be imported; a
    private *name* of another module may not (``from .modal import _x``,
    ``spectral._x``), nor another object's private state (``net._W``)."""
    tree = ast.parse(path.read_text())
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            bad += [f"from {'.' * node.level}{mod} import {a.name}" for a in node.names
                    if _private(a.name) and not (node.level and not mod)]
            # "from .. import _routes" imports a private module: allowed
            bad = [b for b in bad if not any(b.endswith(f"import {m}") for m in
                                             SHARED | {"_signals", "_spectra", "_figure",
                                                       "_integrators", "_invariant", "_msolve"})]
        elif isinstance(node, ast.Attribute) and _private(node.attr) \
                and isinstance(node.value, ast.Name) and node.value.id not in ("self", "cls"):
            bad.append(f"line {node.lineno}: {node.value.id}.{node.attr}")
    assert not bad, bad


def _module_edges():
    """Module -> imported package modules (every import statement, at module
    level or in a function, except a result's ``.plot()`` delegation)."""
    names = {".".join(p.relative_to(PKG.parent).with_suffix("").parts): p
             for p in PKG.rglob("*.py")}
    names = {(k[:-len(".__init__")] if k.endswith(".__init__") else k): p
             for k, p in names.items()}
    edges = {}
    for mod, path in names.items():
        tree = ast.parse(path.read_text())
        skip = {id(n) for fn in ast.walk(tree) if isinstance(fn, ast.FunctionDef)
                and fn.name == "plot" for n in ast.walk(fn)}
        package = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
        out = set()
        for node in ast.walk(tree):
            if id(node) in skip or not isinstance(node, (ast.Import, ast.ImportFrom)):
                continue
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                base = package.split(".")
                base = base[:len(base) - node.level + 1] if node.level else []
                base = ".".join(base + ([node.module] if node.module else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in names else base
                           for a in node.names]
            out |= {t for t in targets if t in names and t != mod}
        edges[mod] = out
    return edges


def test_no_import_cycle_between_modules():
    """Modules import each other one way only (package ``__init__`` files,
    which import everything, aside)."""
    edges = _module_edges()
    inits = {m for m in edges if (PKG.parent / m.replace(".", "/") / "__init__.py").exists()}
    graph = {m: e - inits for m, e in edges.items() if m not in inits}
    state, cycles = {}, []

    def visit(m, stack):
        state[m] = "open"
        for n in sorted(graph[m]):
            if state.get(n) == "open":
                cycles.append(stack[stack.index(n):] + [n])
            elif n not in state:
                visit(n, stack + [n])
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert not cycles, cycles


def test_unknown_attribute_raises_attribute_error():
    with pytest.raises(AttributeError, match="nope"):
        gc.nope


@pytest.mark.parametrize("stmt", [
    "import gcons_control.graph",
    "from gcons_control.graph import ClusteredNetwork, analyze; import numpy as np; "
    "analyze(ClusteredNetwork(np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], "
    "[0, .5, 1, 0]]), [[0, 1], [2, 3]]))",
])
def test_graph_layer_imports_neither_control_nor_matplotlib(stmt):
    # importing gcons_control.graph runs gcons_control/__init__.py, which
    # imports everything; the graph layer's own code is checked above, and
    # here its modules are loaded without the package __init__
    code = ("import importlib.util, sys, types, pathlib\n"
            f"root = pathlib.Path({str(PKG)!r})\n"
            "pkg = types.ModuleType('gcons_control'); pkg.__path__ = [str(root)]\n"
            "sys.modules['gcons_control'] = pkg\n"
            f"{stmt}\n"
            "bad = [m for m in ('control', 'matplotlib') if m in sys.modules]\n"
            "assert not bad, bad\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def _bad_calls():
    import numpy as np

    net = gc.paper_network()
    A, B = gc.harmonic_oscillator()
    K = np.array([[0.41421356, 1.35219345]])
    x0 = np.zeros((10, 2))
    return {
        "delta=0": lambda: gc.closed_loop(A, B, K, net, 0.0),
        "delta=nan": lambda: gc.modal_stability(A, B, K, net, float("nan")),
        "delta str": lambda: gc.error_system(A, B, K, net, "1"),
        "tol<0": lambda: gc.ClusteredNetwork(np.array(net.adjacency), net.cluster_positions, eep_tol=-1),
        "Q not PSD": lambda: gc.consensus_gain(A, B, Q=-np.eye(2)),
        "Q only semidefinite": lambda: gc.consensus_gain(A, B, Q=np.diag([1.0, 0.0])),
        "weight_tol<0": lambda: gc.consensus_gain(A, B, weight_tol=-1.0),
        "simulate method unknown": lambda: gc.simulate(A, B, K, net, 1.0, [0, 1], x0,
                                                       method="rk45"),
        "rtol<0": lambda: gc.simulate(A, B, K, net, 1.0, [0, 1], x0, rtol=-1.0),
        "modal method unknown": lambda: gc.modal_stability(A, B, K, net, 1.0,
                                                           method="arpack"),
        "eig_tol nan": lambda: gc.asymptotic_pattern(A, B, K, net, 1.0,
                                                         eig_tol=float("nan")),
        "timepts decreasing": lambda: gc.simulate(A, B, K, net, 1.0, [1.0, 0.0], x0),
        "consensus group_tol<0": lambda: gc.consensus_groups(x0, net, group_tol=-1),
        "net not a network": lambda: gc.coupling_bounds(np.eye(3)),
        "outputs unknown": lambda: gc.simulate(A, B, K, net, 1.0, [0, 1], x0, outputs="nope"),
        "grid not iterable": lambda: gc.sweep(len, 5, executor="serial"),
    }


@pytest.mark.parametrize("case", sorted(_bad_calls()))
def test_bad_arguments_raise_the_packages_own_errors(case):
    with pytest.raises(gc.GconsError) as info:
        _bad_calls()[case]()
    assert isinstance(info.value, (ValueError, TypeError))


def _public_functions():
    import gcons_control.plotting as gp
    seen = {}
    for mod in (gc, gp):
        for name in mod.__all__:
            obj = getattr(mod, name)
            if callable(obj) and not isinstance(obj, type) and hasattr(obj, "__code__"):
                seen[name] = obj
    return sorted(seen.items())


@pytest.mark.parametrize("name,fn", _public_functions(), ids=lambda x: x if isinstance(x, str) else "")
def test_public_functions_have_numpydoc_sections(name, fn):
    """A full numpydoc docstring on every public function."""
    import inspect
    doc = inspect.getdoc(fn) or ""
    need = ["Returns", "Examples", "See Also"]
    if inspect.signature(fn).parameters:
        need.append("Parameters")
    missing = [s for s in need if f"{s}\n{'-' * len(s)}" not in doc]
    assert not missing, f"{name}: no {missing} section"


# ---------------------------------------------------------------------------
# the test suite's own rules
# ---------------------------------------------------------------------------
TESTS = Path(__file__).resolve().parent
CLOCKS = {"time", "perf_counter", "monotonic", "process_time", "time_ns", "perf_counter_ns",
          "monotonic_ns"}


def _test_sources():
    return sorted(p for p in TESTS.rglob("*.py") if "baseline" not in p.parts)


@pytest.mark.parametrize("path", _test_sources(), ids=lambda p: str(p.relative_to(TESTS)))
def test_tests_import_references_not_conftest(path):
    """Shared references are a module (tests/references.py); conftest.py
    files hold fixtures and are never imported."""
    for node in ast.walk(ast.parse(path.read_text())):
        names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                 [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
        assert not any(n.split(".")[-1] == "conftest" for n in names), \
            f"{path.name}:{node.lineno} imports conftest"


@pytest.mark.parametrize("path", _test_sources(), ids=lambda p: str(p.relative_to(TESTS)))
def test_no_wall_clock_limit_in_tests(path):
    """A test fails only for a wrong answer: no subprocess or wait timeout,
    no hypothesis deadline, no clock read (speed lives in benchmarks/)."""
    for node in ast.walk(ast.parse(path.read_text())):
        where = f"{path.name}:{getattr(node, 'lineno', '?')}"
        if isinstance(node, ast.Call):
            for kw in node.keywords:
                assert kw.arg != "timeout", f"{where}: timeout="
                assert kw.arg != "deadline" or (isinstance(kw.value, ast.Constant)
                                                and kw.value.value is None), f"{where}: deadline"
        if isinstance(node, ast.Attribute) and node.attr in CLOCKS:
            assert not (isinstance(node.value, ast.Name) and node.value.id == "time"), \
                f"{where}: time.{node.attr}"
        if isinstance(node, ast.ImportFrom) and node.module == "time":
            assert not {a.name for a in node.names} & CLOCKS, f"{where}: from time import"


def test_version_is_the_changelogs_newest_entry():
    """``__version__`` is written once; the newest CHANGELOG heading names its release."""
    import re
    text = (Path(__file__).resolve().parents[1] / "CHANGELOG.md").read_text()
    newest = re.search(r"^## (\d+\.\d+\.\d+)(?: \((unreleased)\))?", text, re.M)
    assert newest is not None
    release, unreleased = newest.group(1), newest.group(2)
    expected = release + (".dev0" if unreleased else "")
    assert gc.__version__ == expected


def test_warnings_point_at_the_callers_line():
    """A warning decided deep in the package (simulate's divergence check runs
    under the progress wrapper) is reported at the user's line."""
    import inspect
    import warnings

    import numpy as np

    net = gc.paper_network()
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        line = inspect.currentframe().f_lineno + 1
        gc.simulate([[1.0]], [[1.0]], [[1.0]], net, 0.01, np.linspace(0, 1, 5), np.ones(10))
    div = [x for x in w if issubclass(x.category, gc.exceptions.DivergenceWarning)]
    assert div and all((x.filename, x.lineno) == (__file__, line) for x in div)
