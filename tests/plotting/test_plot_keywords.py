"""One keyword scheme for every plotting function, read back from the figure:
``title=``, ``legend_loc=``, ``label=`` (cluster names), ``line_kw=`` and
``cluster_kw={"cmap": ...}``."""

import numpy as np
import pytest
from matplotlib.colors import to_rgba

import gcons_control as gc
from gcons_control import plotting as P
from gcons_control.exceptions import ParameterError, ParameterTypeError
from tests.plotting.plot_helpers import K_OSC

NAMES = ["a", "b", "c", "d", "e"]


@pytest.fixture(scope="module")
def makers(net, response):
    """Every plot_* function, called on a small input of its kind."""
    A, B = gc.harmonic_oscillator()
    h = np.geomspace(0.01, 1, 4)
    groups = gc.consensus_groups(response, net)
    return {
        "plot_network": lambda **kw: P.plot_network(net, **kw),
        "plot_quotient": lambda **kw: P.plot_quotient(net, **kw),
        "plot_trajectories": lambda **kw: P.plot_trajectories(response, net=net, **kw),
        "plot_cluster_separation": lambda **kw: P.plot_cluster_separation(
            response, net=net, **kw),
        "plot_consensus_groups": lambda **kw: P.plot_consensus_groups(groups, net=net, **kw),
        "plot_spectrum": lambda **kw: P.plot_spectrum(net, delta=2.5, A=A, B=B, K=K_OSC,
                                                      **kw),
        "plot_modal_poles": lambda **kw: P.plot_modal_poles(
            gc.modal_stability(A, B, K_OSC, net, 2.5), **kw),
        "plot_port_root_locus": lambda **kw: P.plot_port_root_locus(
            gc.port_root_locus(A, B, [[-0.5, 1.0]], net=net, delta=0.5), **kw),
        "plot_consensus_region": lambda **kw: P.plot_consensus_region(
            gc.consensus_region(A, B, K_OSC, n=21), **kw),
        "plot_pattern_vs_coupling": lambda **kw: P.plot_pattern_vs_coupling(
            gc.pattern_vs_coupling(A, B, K_OSC, net, [0.5, 2.5]), **kw),
        "plot_admissible_coupling": lambda **kw: P.plot_admissible_coupling(
            gc.admissible_coupling(A, B, K_OSC, net), **kw),
        "plot_coupling_vs_sampling": lambda **kw: P.plot_coupling_vs_sampling(
            h, 0.7 / h, **kw),
    }


def test_every_plotting_function_is_covered(makers):
    assert set(makers) == {n for n in P.__all__ if n.startswith("plot_")}


def _legends(out):
    return [a.get_legend() for a in out.axes.flat if a.get_legend() is not None]


@pytest.mark.parametrize("name", sorted(n for n in P.__all__ if n.startswith("plot_")))
def test_title_and_legend_loc(makers, name):
    make = makers[name]
    out = make(title="my title")
    if out.axes.size == 1 and name != "plot_trajectories":
        assert out.axes[0, 0].get_title() == "my title"
    else:
        assert out.figure._suptitle.get_text() == "my title"
    none = make(legend_loc=False)
    assert none.legend is None and _legends(none) == []
    placed = make(legend_loc="lower right")
    assert _legends(placed) and all(leg._loc == 4 for leg in _legends(placed))
    with pytest.raises(ParameterTypeError, match="title"):
        make(title=3)
    with pytest.raises((ParameterTypeError, TypeError)):
        make(legend=False)
    outside = make(legend_loc="outside")          # anchored right of its axes
    for leg in _legends(outside):
        assert leg._loc == 2 and leg.get_bbox_to_anchor().x0 > leg.axes.bbox.x1
    import matplotlib.pyplot as plt
    before = len(plt.get_fignums())
    for bad in ("nowhere", 11, (0.1,)):
        with pytest.raises((ParameterError, ParameterTypeError), match="legend_loc"):
            make(legend_loc=bad)
    assert len(plt.get_fignums()) == before       # refused before any figure


def test_graph_legends_only_when_asked(makers):
    for name in ("plot_network", "plot_quotient"):
        assert makers[name]().legend is None
        shown = makers[name](legend_loc=True)
        assert shown.legend._loc == 1                       # "upper right"


@pytest.mark.parametrize("name", ["plot_network", "plot_trajectories",
                                  "plot_cluster_separation", "plot_consensus_groups"])
def test_label_names_the_clusters_in_the_legend(makers, name):
    out = makers[name](label=NAMES, legend_loc="best")
    texts = [t.get_text() for t in out.legend.get_texts()]
    if name == "plot_consensus_groups":       # one entry per group: "{a,b}: error ..."
        assert all(t.startswith("{") and set(t[1:t.index("}")].split(",")) <= set(NAMES)
                   for t in texts)
        assert sorted(n for t in texts for n in t[1:t.index("}")].split(",")) == NAMES
    else:
        assert texts == NAMES
    with pytest.raises(ParameterError, match="one entry per cluster"):
        makers[name](label=NAMES[:2])


def test_line_kw_of_the_separation_lines(makers, net):
    out = makers["plot_cluster_separation"](line_kw={"linewidth": 2.0, "alpha": 0.5},
                                            spread=True)
    sep, spread = out.artists["separation"], out.artists["spread"]
    # earlier clusters wider (merging clusters stay visible): 2 (1 + 1.5 (N-1-i)/(N-1))
    N = net.n_clusters
    np.testing.assert_allclose([ln.get_linewidth() for ln in sep],
                               [2.0 * (1 + 1.5 * (N - 1 - i) / (N - 1)) for i in range(N)])
    assert {ln.get_alpha() for ln in sep} == {0.5}
    np.testing.assert_allclose([ln.get_linewidth() for ln in spread], 1.6)
    with pytest.raises(ParameterError, match=r"line_kw.*'colour'"):
        makers["plot_cluster_separation"](line_kw={"colour": "red"})


def test_cluster_kw_cmap_colours_the_clusters(makers, net):
    colors = [to_rgba(c) for c in ("k", "r", "g", "b", "m")]
    sep = makers["plot_cluster_separation"](cluster_kw={"cmap": ["k", "r", "g", "b", "m"]})
    assert [to_rgba(ln.get_color()) for ln in sep.artists["separation"]] == colors
    out = makers["plot_consensus_groups"](cluster_kw={"cmap": ["k", "r", "g", "b", "m"]})
    faces = out.artists["states"].get_facecolors()
    for g in out.artists["groups"]:            # a group in its first cluster's colour
        for i in g:
            np.testing.assert_allclose(faces[i], colors[min(g)])
    with pytest.raises(ParameterError, match=r"cluster_kw.*'max_drawn'"):
        makers["plot_consensus_groups"](cluster_kw={"max_drawn": 3})


def test_a_figure_title_keeps_the_panel_titles(makers):
    out = makers["plot_spectrum"](title="my title")
    assert out.figure._suptitle.get_text() == "my title"
    assert out.axes[0, 0].get_title() == "Laplacian spectra"
    assert out.axes[0, 1].get_title().startswith("poles of")
    out = makers["plot_pattern_vs_coupling"](title="my title")
    assert out.axes[0, 0].get_title() == "Asymptotic group pattern against coupling"
    above = makers["plot_trajectories"](legend_loc=True)
    assert above.legend is not None and above.legend.get_frame_on() is False
