"""Tests of what every figure shares: ConsensusPlot, colours, names, axes handling."""

import control
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgba

from gcons_control import ClusteredNetwork, harmonic_oscillator
from gcons_control.plotting import (
    ConsensusPlot,
    cluster_colors,
    cluster_labels,
    plot_network,
    plot_quotient,
    plot_spectrum,
    plot_trajectories,
)
from tests.plotting.plot_helpers import K_OSC


class TestHelpers:
    def test_cluster_colors_shape_distinct_deterministic(self):
        for n in (1, 2, 5, 10, 11, 20, 37):
            c = cluster_colors(n)
            assert c.shape == (n, 4)
            assert len({tuple(row) for row in np.round(c, 6)}) == n
            np.testing.assert_array_equal(c, cluster_colors(n))

    def test_cluster_colors_prefix_stable(self):
        # the first clusters keep their colour when clusters are added
        np.testing.assert_array_equal(cluster_colors(3), cluster_colors(7)[:3])

    def test_cluster_colors_cmap_forms(self):
        np.testing.assert_array_equal(cluster_colors(2, ["k", "r"]),
                                      [to_rgba("k"), to_rgba("r")])
        assert cluster_colors(4, "viridis").shape == (4, 4)
        assert cluster_colors(0).shape == (0, 4)
        with pytest.raises(ValueError, match="2 colour"):
            cluster_colors(3, ["k", "r"])
        with pytest.raises(ValueError, match="10 colours"):
            cluster_colors(11, "tab10")           # qualitative: never interpolated
        with pytest.raises(ValueError, match="n_clusters"):
            cluster_colors(-1)
        with pytest.raises(TypeError, match="n_clusters"):       # the package's integer rule
            cluster_colors(2.5)

    def test_cluster_labels(self, net):
        # the paper's network names its clusters C1..C5; an unnamed one is numbered
        assert cluster_labels(net) == ["C1", "C2", "C3", "C4", "C5"]
        assert cluster_labels(net, one_based=True) == ["C1", "C2", "C3", "C4", "C5"]
        plain = net.with_clusters(net.clusters)
        assert cluster_labels(plain) == ["C0", "C1", "C2", "C3", "C4"]
        assert cluster_labels(plain, one_based=True) == ["C1", "C2", "C3", "C4", "C5"]
        W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
        named = ClusteredNetwork(W, ["left", "left", "right", "right"], convention="in")
        assert cluster_labels(named, one_based=True) == ["left", "right"]
        assert cluster_labels(net, label=list("abcde")) == list("abcde")
        assert cluster_labels(named, label=("a", 2)) == ["a", "2"]
        with pytest.raises(ValueError, match="one entry per cluster"):
            cluster_labels(net, label="abcde")      # a string is one name, as python-control's
        with pytest.raises(ValueError, match="one entry per cluster"):
            cluster_labels(net, label=["a"])

    def test_consensus_plot_is_a_control_plot(self, net):
        out = plot_network(net)
        assert isinstance(out, ConsensusPlot) and isinstance(out, control.ControlPlot)
        assert "nodes" in repr(out) and "1 axes" in repr(out)


def test_public_surface():
    """One module per kind of figure; the package re-exports each function
    and the old "paper"/"beyond" modules are gone."""
    import importlib

    import gcons_control.plotting as P

    modules = {"graphs": {"network_layout", "plot_network", "plot_quotient"},
               "timeresp": {"plot_trajectories", "plot_cluster_separation",
                            "plot_consensus_groups"},
               "spectra": {"plot_spectrum", "plot_modal_poles", "plot_port_root_locus"},
               "coupling": {"plot_consensus_region", "plot_pattern_vs_coupling",
                            "plot_admissible_coupling", "plot_coupling_vs_sampling"}}
    for mod, names in modules.items():
        m = importlib.import_module(f"gcons_control.plotting.{mod}")
        assert set(m.__all__) == names, mod
        for name in names:
            assert getattr(P, name) is getattr(m, name)
    assert set(P.__all__) == set().union(*modules.values()) | {
        "ConsensusPlot", "cluster_colors", "cluster_labels"}
    for gone in ("core", "plotting_beyond"):
        with pytest.raises(ImportError):
            importlib.import_module(f"gcons_control.plotting.{gone}")


def test_bad_axes_are_refused(net, response):
    fig, axs = plt.subplots(1, 3)
    with pytest.raises(ValueError, match="needs 1 axes, but ax holds 3"):
        plot_network(net, ax=axs)
    with pytest.raises(TypeError, match="Axes only"):
        plot_trajectories(response, net=net, ax=[axs[0], "not an axes"])
    with pytest.raises(ValueError, match="1-D/2-D"):
        plot_network(net, ax=np.array(axs).reshape(1, 1, 3))


@pytest.mark.parametrize("clusters", [[[0, 1, 2, 3]], [[0], [1], [2], [3]]],
                         ids=["one-cluster", "singletons"])
def test_trivial_clusterings_draw(clusters):
    W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    net = ClusteredNetwork(W, clusters, allow_trivial=True, convention="in")
    assert len(plot_network(net).artists["clusters"]) == net.n_clusters
    assert len(plot_quotient(net).artists["nodes"].get_offsets()) == net.n_clusters
    assert "laplacian" in plot_spectrum(net).artists


def test_never_calls_show(monkeypatch, net, response):
    def boom(*args, **kwargs):
        raise AssertionError("plt.show() called")

    monkeypatch.setattr(plt, "show", boom)
    A, B = harmonic_oscillator()
    plot_network(net)
    plot_quotient(net)
    plot_trajectories(response, net=net)
    plot_spectrum(net, delta=1.0, A=A, B=B, K=K_OSC)


def test_one_plotting_signature():
    """Every plot_* takes what it draws first, then ``ax=None``, then
    keywords only (plot_coupling_vs_sampling draws two arrays, h and upper)."""
    import inspect

    import gcons_control.plotting as P

    kinds = inspect.Parameter
    for name in P.__all__:
        if not name.startswith("plot_"):
            continue
        params = list(inspect.signature(getattr(P, name)).parameters.values())
        data = 2 if name == "plot_coupling_vs_sampling" else 1
        assert all(p.kind is kinds.POSITIONAL_OR_KEYWORD and p.default is kinds.empty
                   for p in params[:data]), name
        ax = params[data]
        assert (ax.name, ax.default, ax.kind) == ("ax", None, kinds.POSITIONAL_OR_KEYWORD), name
        assert all(p.kind in (kinds.KEYWORD_ONLY, kinds.VAR_KEYWORD)
                   for p in params[data + 1:]), name
        assert len(params) <= 22, name
        # one name per job: title=, legend_loc= everywhere; style in *_kw dicts
        names = {p.name for p in params}
        assert {"title", "legend_loc", "figsize"} <= names, name
        assert not names & {"legend", "labels", "cmap", "linewidth", "xlabel"}, name
    assert len(inspect.signature(P.plot_network).parameters) <= 14
    assert len(inspect.signature(P.plot_quotient).parameters) <= 13
