"""Bad input to the graph layer's free functions: a typed error naming the
argument, before any work (a non-network, unhashable node names, a
generator's impossible options)."""

import inspect

import numpy as np
import pytest

import gcons_control as gc
from gcons_control.graph import equitable, final_states, quotient, spectral, topology

W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])


def _network_first_functions():
    seen = {}
    for mod in (gc, spectral, final_states, equitable, quotient, topology):
        for name in getattr(mod, "__all__", []):
            f = getattr(mod, name)
            if inspect.isfunction(f):
                params = list(inspect.signature(f).parameters.values())
                required = [p for p in params[1:] if p.default is p.empty
                            and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
                if params and params[0].name == "net" and not required:
                    seen[f"{f.__module__}.{f.__name__}"] = f
    return sorted(seen.items())


FUNCS = _network_first_functions()


def test_enough_functions_found():
    assert len(FUNCS) >= 20


@pytest.mark.parametrize("name,f", FUNCS, ids=[n for n, _ in FUNCS])
def test_a_matrix_is_not_a_network(name, f):
    with pytest.raises(gc.ParameterTypeError, match="ClusteredNetwork"):
        f(W)


def test_unhashable_node_names():
    with pytest.raises(gc.ClusteringError, match="nodes must be hashable"):
        gc.ClusteredNetwork(W, [[0, 1], [2, 3]], nodes=[[0], [1], [2], [3]],
                            convention="in")


def test_generator_suggests_only_its_own_keywords():
    with pytest.raises(gc.ParameterError) as exc:
        gc.random_equitable_network(2, 2, n_roots=2)
    assert "weakly_connected" not in str(exc.value)
    with pytest.raises(TypeError):           # the keyword really is not there
        gc.random_equitable_network(2, 2, n_roots=1, weakly_connected=False)
    with pytest.raises(gc.ParameterError, match="weakly_connected=False"):
        gc.random_quotient(2, n_roots=2)
