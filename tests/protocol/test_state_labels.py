"""The agents' states of a python-control response are found by their labels."""

import warnings

import control as ct
import numpy as np
import pytest

import gcons_control as gc
from gcons_control.exceptions import DimensionError


@pytest.fixture(scope="module")
def team():
    A, B = gc.harmonic_oscillator()
    K = gc.consensus_gain(A, B)[0]
    net = gc.paper_network()
    return A, B, K, net


def _with_filters(A, B, K, net):
    """The team and ten first-order filters, one on each agent's first state."""
    team = gc.closed_loop(A, B, K, net, 2.5, name="team")
    filt = [ct.ss(-1.0, 1.0, 1.0, 0, name=f"f{a}") for a in net.nodes]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")            # python-control: unused signals
        return ct.interconnect(
            [team] + filt, inplist=[], outlist=[f"f{a}.y[0]" for a in net.nodes],
            connections=[[f"f{a}.u[0]", f"team.x_{a}[0]"] for a in net.nodes])


def test_interconnect_of_team_and_filters(team):
    A, B, K, net = team
    ic = _with_filters(A, B, K, net)
    assert ic.nstates == 30
    x0 = np.r_[gc.random_initial_state(net, 2, seed=3), np.zeros(10)]
    t = np.linspace(0, 60, 601)
    resp = ct.initial_response(ic, t, x0)
    cg = gc.consensus_groups(resp, net)
    # the paper (Section IV-B, delta = 2.5): C1, C2, C4 merge; C3 and C5 alone
    assert cg.groups == ((0, 1, 3), (2,), (4,))
    # independent: the team's own states from a dense expm of the closed loop
    from scipy.linalg import expm
    team_ss = gc.closed_loop(A, B, K, net, 2.5)
    x_end = expm(team_ss.A * t[-1]) @ x0[:20]
    ref = gc.consensus_groups(x_end.reshape(10, 2), net)
    assert cg.groups == ref.groups
    np.testing.assert_allclose(cg.cluster_states, ref.cluster_states, rtol=1e-4,
                               atol=1e-6 * np.abs(ref.cluster_states).max())


def test_flat_vector_of_another_size_is_refused(team):
    *_, net = team
    with pytest.raises(DimensionError, match="does not say which are the agents"):
        gc.consensus_groups(np.zeros(30), net)
    with pytest.raises(DimensionError, match="reshape"):
        gc.consensus_groups(np.zeros(20), net)
    assert gc.consensus_groups(np.ones(10), net).n_groups == 1     # one state per agent


def test_unlabelled_response_is_refused(team):
    A, B, K, net = team
    plain = ct.ss(gc.closed_loop(A, B, K, net, 2.5).A, np.zeros((20, 1)), np.eye(20), 0)
    resp = ct.initial_response(plain, np.linspace(0, 1, 5), np.ones(20))
    with pytest.raises(DimensionError, match="x_<node>"):
        gc.consensus_groups(resp, net)


def test_incomplete_or_two_teams_are_refused(team):
    A, B, K, net = team
    t1 = gc.closed_loop(A, B, K, net, 2.5)
    from scipy.linalg import block_diag
    labels = [f"{p}_{x}" for p in ("one", "two") for x in t1.state_labels]
    both = ct.ss(block_diag(t1.A, t1.A), np.zeros((40, 1)), np.eye(40), 0, states=labels)
    resp = ct.initial_response(both, np.linspace(0, 1, 3), np.ones(40))
    with pytest.raises(DimensionError, match="subsystems"):
        gc.consensus_groups(resp, net)
    half = ct.ss(-np.eye(3), np.zeros((3, 1)), np.eye(3), 0,
                 states=["x_1[0]", "x_1[1]", "x_2[0]"])
    r = ct.initial_response(half, np.linspace(0, 1, 3), np.ones(3))
    with pytest.raises(DimensionError, match="incomplete"):
        gc.consensus_groups(r, net)


def test_plot_reads_the_labels(team):
    import matplotlib
    matplotlib.use("Agg")
    A, B, K, net = team
    ic = _with_filters(A, B, K, net)
    resp = ct.initial_response(ic, np.linspace(0, 5, 51),
                               np.r_[gc.random_initial_state(net, 2, seed=1), np.zeros(10)])
    from gcons_control.plotting.timeresp import _read_curves
    curves = _read_curves(resp, net, None, "plot")
    assert curves.states.shape == (10, 2, 51)
    np.testing.assert_array_equal(curves.states[:, :, -1],
                                  resp.x[:20, -1].reshape(10, 2))


def test_plot_takes_python_controls_title_and_label(team):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    A, B, K, net = team
    resp = gc.simulate(A, B, K, net, 2.5, np.linspace(0, 5, 51),
                       gc.random_initial_state(net, 2, seed=0), outputs="cluster_means")
    names = ["a", "b", "c", "d", "e"]
    out = resp.plot(title="my run", label=names)
    assert out.figure._suptitle.get_text() == "my run"
    assert [t.get_text() for t in out.legend.get_texts()] == names
    plt.close(out.figure)
    with pytest.raises(TypeError, match="labels"):       # python-control's label= only
        resp.plot(label=names, labels=names)
    with pytest.raises(gc.ParameterTypeError, match="title"):
        resp.plot(title=3)
    plt.close("all")


def test_many_clusters_are_sampled_with_a_note():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from gcons_control.graph.generators import random_equitable_network

    A, B = gc.harmonic_oscillator()
    K = gc.consensus_gain(A, B)[0]
    net = random_equitable_network(60, 2, seed=0)
    x0 = np.random.default_rng(0).uniform(-1, 1, 2 * net.n_agents)
    r = gc.simulate(A, B, K, net, 2.0, np.linspace(0, 2, 21), x0, outputs="cluster_means",
                    progress=False)
    out = r.plot()
    shown = out.artists["clusters"]
    assert len(shown) == 20 and shown[0] == 0 and shown[-1] == 59
    assert len(out.lines[0, 0]) == 20                       # one line per drawn cluster
    assert "20 of 60 clusters" in out.legend.get_title().get_text()
    plt.close(out.figure)
    full = r.plot(cluster_kw={"max_drawn": None})
    assert len(full.artists["clusters"]) == 60
    plt.close("all")
