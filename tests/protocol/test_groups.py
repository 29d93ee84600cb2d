"""Tests of gcons_control.protocol.groups: consensus_groups (Figs. 3-4)."""

import json

import numpy as np
import pytest

from gcons_control import plotting
from gcons_control.exceptions import DimensionError, ParameterError
from gcons_control.graph.network import ClusteredNetwork
from gcons_control.paper.example import paper_network
from gcons_control.protocol.design import consensus_gain, coupling_bounds
from gcons_control.protocol.groups import ConsensusGroups, consensus_groups
from gcons_control.protocol.modal import modal_stability
from gcons_control.protocol.simulation import random_initial_state, simulate

OSC_A = np.array([[0.0, 1.0], [-1.0, 0.0]])
OSC_B = np.array([[0.0], [1.0]])
OSC_K = consensus_gain(OSC_A, OSC_B)[0]

PAPER_GROUPS_PATTERN = ((0, 1, 3), (2,), (4,))   # Fig. 3: C1, C2, C4 merge


def test_paper_groups_at_pattern_bound():
    """Fig. 3: at delta = 2.5 three groups; C1, C2, C4 merge and C5 lies
    between C1 and C3 (here exactly halfway: node 9 hears C2 and C3 alike)."""
    net = paper_network()
    assert net.final_state_groups() == PAPER_GROUPS_PATTERN
    x0 = random_initial_state(net, 2, seed=11)
    resp = simulate(OSC_A, OSC_B, OSC_K, net, 2.5, np.linspace(0, 60, 601), x0)
    cg = consensus_groups(resp, net)
    assert isinstance(cg, ConsensusGroups)
    assert cg.groups == PAPER_GROUPS_PATTERN and cg.n_groups == 3
    assert cg.intra_cluster_consensus
    assert cg.time == pytest.approx(60.0)
    c = cg.cluster_states
    np.testing.assert_allclose(c[4], 0.5 * (c[0] + c[2]),
                               atol=1e-5 * np.abs(c).max())


def test_paper_groups_at_group_bound_finite_time():
    """Fig. 4: at delta = 0.4587 the clusters reach intra-cluster consensus
    and, over the horizon shown, five distinct states.  (For the oscillator
    all nonzero eigenvalues of L are real and every mode A - d*lambda*BK is
    Hurwitz, so the three-group pattern still emerges, slowly: the five
    states of Fig. 4 are a transient decaying like exp(-0.062 t).)"""
    net = paper_network()
    delta = coupling_bounds(net).group
    x0 = random_initial_state(net, 2, seed=11)
    resp = simulate(OSC_A, OSC_B, OSC_K, net, delta, np.linspace(0, 40, 401),
                    x0)
    cg = consensus_groups(resp, net)
    assert cg.intra_cluster_consensus
    assert cg.groups == ((0,), (1,), (2,), (3,), (4,))
    slow = modal_stability(OSC_A, OSC_B, OSC_K, net, delta, modes="quotient")
    assert slow.is_stable and slow.abscissa == pytest.approx(-0.062, abs=1e-3)


def test_consensus_groups_on_arrays():
    net = paper_network()
    X = np.array([[1.0, 0.0]] * 4 + [[0.0, 2.0]] * 2 + [[1.0, 0.0]] * 2
                 + [[0.5, 1.0]] * 2)
    cg = consensus_groups(X, net)
    assert cg.groups == ((0, 1, 3), (2,), (4,))
    np.testing.assert_array_equal(cg.labels, [0, 0, 1, 0, 2])
    assert cg.time is None
    with pytest.raises(DimensionError, match="flat vector"):   # 20 = 2 per agent?
        consensus_groups(X.ravel(), net)
    # scale invariance
    assert consensus_groups(1e8 * X, net).groups == cg.groups
    assert consensus_groups(1e-8 * X, net).groups == cg.groups
    # intra-cluster disagreement is reported
    Y = X.copy()
    Y[1] += [0.1, 0.0]
    cy = consensus_groups(Y, net)
    assert not cy.intra_cluster_consensus
    assert cy.intra_cluster_errors[0] == pytest.approx(0.05)
    # everything at the origin: one group
    assert consensus_groups(np.zeros((10, 2)), net).groups == ((0, 1, 2, 3, 4),)
    # tolerance: a 1e-4 relative offset merges at the default, not at 1e-6
    Z = X.copy()
    Z[4:6] = [1.0, 2e-4]
    assert consensus_groups(Z, net).groups == ((0, 1, 2, 3), (4,))
    assert consensus_groups(Z, net, group_tol=1e-6).groups == ((0, 1, 3), (2,), (4,))
    assert consensus_groups(Z, net, scale=1e-3).n_groups == 3


def test_consensus_groups_single_linkage_chain():
    # clusters 0-1 and 1-2 within tol, 0-2 not: one group (documented)
    W = np.zeros((6, 6))
    W[1, 0] = W[3, 2] = W[5, 4] = 1.0
    net = ClusteredNetwork(W, [(0, 1), (2, 3), (4, 5)])
    X = np.array([[1.0], [1.0], [1.0008], [1.0008], [1.0016], [1.0016]])
    assert consensus_groups(X, net).groups == ((0, 1, 2),)


def test_consensus_groups_bad_shape():
    net = paper_network()
    with pytest.raises(DimensionError, match="states\\[:, -1\\]"):
        consensus_groups(np.zeros((20, 7)), net)
    with pytest.raises(DimensionError):
        consensus_groups(np.zeros(7), net)


def test_consensus_groups_str_dict_matches():
    net = paper_network()
    X = np.array([[1.0, 0.0]] * 4 + [[0.0, 2.0]] * 2 + [[1.0, 0.0]] * 2
                 + [[0.5, 1.0]] * 2)
    cg = consensus_groups(X, net)
    s = str(cg)
    assert "3 consensus group(s)" in s and "0, 1, 3" in s
    assert "intra-cluster consensus holds" in s
    d = json.loads(json.dumps(cg.to_dict()))
    assert d["groups"] == [[0, 1, 3], [2], [4]]
    assert d["group_names"] == [["C1", "C2", "C4"], ["C3"], ["C5"]]   # the paper's names
    assert d["intra_cluster_consensus"] is True and d["source"] == "array"
    assert cg.matches([(3, 1, 0), (4,), (2,)])
    assert not cg.matches(((0, 1, 2, 3, 4),))
    assert cg.matches(consensus_groups(2 * X, net))


def test_group_tol_keyword_and_validation():
    net = paper_network()
    with pytest.raises(ParameterError, match="group_tol"):
        consensus_groups(np.zeros((10, 2)), net, group_tol=-1.0)
    with pytest.raises(TypeError, match="tol"):
        consensus_groups(np.zeros((10, 2)), net, tol=1e-3)
    cg = consensus_groups(np.ones((10, 2)), net, group_tol=1e-5)
    assert cg.group_tol == 1e-5 and cg.to_dict()["group_tol"] == 1e-5


def _paper_run(outputs, *, delta=2.5, T=60.0, spread="max"):
    net = paper_network()
    x0 = random_initial_state(net, 2, seed=11)
    return net, simulate(OSC_A, OSC_B, OSC_K, net, delta, np.linspace(0, T, 601), x0,
                         outputs=outputs, spread=spread)


@pytest.mark.parametrize("spread", ["max", "rms"])
def test_every_outputs_kind_that_tells_the_groups(spread):
    """States, cluster statistics, cluster means and agents covering every
    cluster give Fig. 3's groups; what they cannot tell is said."""
    net, full = _paper_run("states")
    ref = consensus_groups(full)                       # net from the response
    assert ref.groups == PAPER_GROUPS_PATTERN and ref.source == "states"
    X = np.asarray(full.states)[:, -1].reshape(10, 2)
    _, stats = _paper_run("cluster_stats", spread=spread)
    cg = consensus_groups(stats, net)
    assert cg.groups == PAPER_GROUPS_PATTERN and cg.intra_cluster_consensus
    assert cg.source == "cluster_stats" and cg.note == ""
    np.testing.assert_allclose(cg.cluster_states, ref.cluster_states, atol=1e-9)
    # errors from the spreads: an upper bound (max) or the rms distance
    dev = [np.linalg.norm(X[list(c)] - X[list(c)].mean(axis=0), axis=1)
           for c in net.cluster_positions]
    expect = [d.max() for d in dev] if spread == "max" else \
        [np.sqrt(np.mean(d ** 2)) for d in dev]
    if spread == "max":
        assert np.all(cg.intra_cluster_errors >= np.array(expect) * (1 - 1e-9))
        assert np.all(cg.intra_cluster_errors <= np.sqrt(2) * np.array(expect) + 1e-12)
    else:
        np.testing.assert_allclose(cg.intra_cluster_errors, expect, rtol=1e-6, atol=1e-14)
    _, means = _paper_run("cluster_means")
    cm = consensus_groups(means, net)
    assert cm.groups == PAPER_GROUPS_PATTERN
    assert cm.intra_cluster_consensus is None and "unknown" in cm.note
    assert np.all(np.isnan(cm.intra_cluster_errors))
    assert "intra-cluster consensus unknown" in str(cm)
    d = json.loads(json.dumps(cm.to_dict()))
    assert d["intra_cluster_consensus"] is None and d["intra_cluster_errors"][0] is None
    _, ag = _paper_run([10, 1, 3, 5, 7])            # agents by name: one of every cluster
    ca = consensus_groups(ag, net)
    assert ca.groups == PAPER_GROUPS_PATTERN and ca.intra_cluster_consensus
    assert "5 simulated agents" in ca.note
    np.testing.assert_allclose(ca.cluster_states, X[[0, 2, 4, 6, 9]], atol=1e-12)


def test_outputs_kinds_that_cannot_tell_the_groups():
    net, spread = _paper_run("cluster_spread", T=1.0)
    with pytest.raises(ParameterError, match="cluster_spread.*cluster_stats"):
        consensus_groups(spread, net)
    _, ag = _paper_run([1, 2, 3, 4, 5], T=1.0)      # clusters C4, C5 unrepresented
    with pytest.raises(ParameterError, match=r"cluster\(s\) \['C4', 'C5'\] \(index \[3, 4\]\)"):
        consensus_groups(ag, net)
    with pytest.raises(TypeError, match="net"):
        consensus_groups(np.zeros((10, 2)))
    other = ClusteredNetwork(paper_network().adjacency, [(0, 1), (2, 3), (4, 5), (6, 7, 8, 9)],
                             eep_tol=1.0)
    _, full = _paper_run("states", T=1.0)
    with pytest.raises(ParameterError, match="another network"):
        consensus_groups(full, other)


def test_reports_name_clusters_by_the_users_names():
    W = paper_network().adjacency
    names = ["alpha", "beta", "gamma", "delta", "eps"]
    net = ClusteredNetwork(W, [names[l // 2] for l in range(10)], convention="in")
    assert net.cluster_names == ("alpha", "beta", "gamma", "delta", "eps")
    x0 = random_initial_state(net, 2, seed=11)
    resp = simulate(OSC_A, OSC_B, OSC_K, net, 2.5, np.linspace(0, 60, 601), x0,
                    outputs="cluster_stats")
    cg = consensus_groups(resp)
    # C1, C2, C4 merge: alpha, beta, delta (indices 0, 1, 3 by first appearance)
    assert cg.groups == ((0, 1, 3), (2,), (4,))
    assert cg.group_names == (("alpha", "beta", "delta"), ("gamma",), ("eps",))
    s = str(cg)
    assert "alpha, beta, delta  (index 0, 1, 3)" in s and "gamma  (index 2)" in s
    d = json.loads(json.dumps(cg.to_dict()))
    assert d["group_names"] == [["alpha", "beta", "delta"], ["gamma"], ["eps"]]
    assert d["cluster_names"] == ["alpha", "beta", "gamma", "delta", "eps"]


def test_response_with_states_as_outputs_only():
    """A python-control response of the closed loop without its state array
    is read through its outputs (they are the states x_<node>[j]), and a
    python-control response of another output is refused."""
    import control

    net = paper_network()
    x0 = random_initial_state(net, 2, seed=1)
    r = simulate(OSC_A, OSC_B, OSC_K, net, 2.5, np.linspace(0, 1, 5), x0)
    y_only = control.TimeResponseData(r.time, r.outputs, None, None, issiso=False,
                                      output_labels=r.output_labels)
    assert consensus_groups(y_only, net).groups == consensus_groups(r, net).groups
    means = control.TimeResponseData(r.time, r.outputs[:10], None, None, issiso=False,
                                     output_labels=[f"m{i}" for i in range(10)])
    with pytest.raises(DimensionError, match="x_<node>"):
        consensus_groups(means, net)


def test_plot_delegates_to_plotting(monkeypatch):
    calls = []

    def fake(groups, ax=None, **kwargs):
        calls.append((groups, ax, kwargs))
        return "drawn"

    monkeypatch.setattr(plotting, "plot_consensus_groups", fake, raising=False)
    cg = consensus_groups(np.ones((10, 2)), paper_network())
    assert cg.plot(ax="AX", color="k") == "drawn"
    assert calls == [(cg, "AX", {"color": "k"})]
