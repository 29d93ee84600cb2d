"""The package's import surface: eager graph layer, lazy control layer."""

import importlib
import subprocess
import sys

import pytest

import gcons_control as gc


@pytest.mark.parametrize("module", sorted(gc._LAZY_NAMES))
def test_lazy_names_are_the_public_names_of_their_module(module):
    mod = importlib.import_module(f"gcons_control.{module}")
    public = {n for n in mod.__all__ if not n.isupper()}      # constants stay in the module
    assert set(gc._LAZY_NAMES[module]) == public
    for name in public:
        assert getattr(gc, name) is getattr(mod, name)


def test_sweep_is_the_function():
    import gcons_control.sweeps as mod

    assert gc.sweep is mod.sweep and callable(gc.sweep)


def test_all_names_resolve():
    for name in gc.__all__:
        assert getattr(gc, name) is not None, name
    assert set(gc._LAZY) <= set(dir(gc))


def test_unknown_attribute_raises_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        gc.nope


@pytest.mark.parametrize("stmt", [
    "import gcons_control",
    "import gcons_control.network, gcons_control.topology, gcons_control.spectral",
    "import gcons_control.analysis, gcons_control.refinement, gcons_control.generators",
    "from gcons_control import ClusteredNetwork, analyze, paper_network; analyze(paper_network())",
])
def test_graph_layer_imports_neither_control_nor_matplotlib(stmt):
    code = (f"{stmt}\nimport sys\n"
            "bad = [m for m in ('control', 'matplotlib') if m in sys.modules]\n"
            "assert not bad, bad\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_control_layer_loads_on_first_use():
    code = ("import sys, gcons_control as gc\n"
            "assert 'control' not in sys.modules\n"
            "gc.consensus_gain\n"
            "assert 'control' in sys.modules\n")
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
        "tol<0": lambda: gc.ClusteredNetwork(np.array(net.adjacency), net.clusters, tol=-1),
        "Q not PSD": lambda: gc.consensus_gain(A, B, Q=-np.eye(2)),
        "timepts decreasing": lambda: gc.simulate(A, B, K, net, 1.0, x0, [1.0, 0.0]),
        "consensus tol<0": lambda: gc.consensus_groups(x0, net, tol=-1),
        "net not a network": lambda: gc.coupling_bounds(np.eye(3)),
        "outputs unknown": lambda: gc.simulate_large(A, B, K, net, 1.0, x0, [0, 1], outputs="nope"),
        "grid not iterable": lambda: gc.sweep(len, 5, executor="serial"),
    }


@pytest.mark.parametrize("case", sorted(_bad_calls()))
def test_bad_arguments_raise_the_packages_own_errors(case):
    with pytest.raises(gc.GconsError) as info:
        _bad_calls()[case]()
    assert isinstance(info.value, (ValueError, TypeError))
