"""Tests of gcons_control.plotting.timeresp: trajectories (lines and
envelopes), cluster separation, consensus groups.

Expected values come from the response's own arrays read with plain numpy
(cluster means and distances by explicit loops), from analytic signals
(the envelope of ``a exp(-c t) sin(w t)`` is ``a exp(-c t)``) and from the
eigenvalues of ``A - delta lambda BK`` (decay rates).
"""

import math

import control
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgba

from gcons_control import ClusteredNetwork, consensus_groups, harmonic_oscillator
from gcons_control.exceptions import DimensionError
from gcons_control.plotting import (
    cluster_colors,
    cluster_labels,
    plot_cluster_separation,
    plot_consensus_groups,
    plot_trajectories,
)
from tests.plotting.plot_helpers import (
    DELTA_GROUP,
    DELTA_PATTERN,
    K_OSC,
    StandInResponse,
    closed_loop_response,
    closed_loop_states,
    stand_in,
)


class TestPlotTrajectories:
    def test_lines_hold_the_response(self, net, response):
        out = plot_trajectories(response, net=net)
        X = response.states
        assert out.axes.shape == (2, 1) and out.lines.shape == (2, 1)
        for j in range(2):
            lines = out.lines[j, 0]
            assert len(lines) == net.n_agents
            assert out.axes[j, 0].get_lines() == lines
            for l, ln in enumerate(lines):
                np.testing.assert_array_equal(ln.get_xdata(), response.time)
                np.testing.assert_array_equal(ln.get_ydata(), X[l * 2 + j])

    def test_colours_per_cluster(self, net, response):
        out = plot_trajectories(response, net=net)
        colors = cluster_colors(net.n_clusters)
        for lines in out.lines.flat:
            for l, ln in enumerate(lines):
                assert to_rgba(ln.get_color()) == tuple(colors[net.labels[l]])
        first = {to_rgba(out.lines[0, 0][c[0]].get_color()) for c in net.cluster_positions}
        assert len(first) == net.n_clusters

    def test_one_legend_entry_per_cluster(self, net, response):
        out = plot_trajectories(response, net=net, one_based=True)
        texts = [t.get_text() for t in out.legend.get_texts()]
        assert texts == cluster_labels(net, one_based=True) == ["C1", "C2", "C3", "C4", "C5"]
        colors = cluster_colors(net.n_clusters)
        handles = out.legend.legend_handles
        for h, c in zip(handles, colors):
            assert to_rgba(h.get_color()) == tuple(c)
        assert out.axes[1, 0].get_legend() is None
        assert plot_trajectories(response, net=net, legend_loc=False).legend is None
        inside = plot_trajectories(response, net=net, legend_loc="upper right")
        assert len(inside.legend.get_texts()) == 5
        assert inside.legend is inside.axes[0, 0].get_legend()
        # python-control's label=: one name per cluster
        named = plot_trajectories(response, net=net, label=list("abcde"))
        assert [t.get_text() for t in named.legend.get_texts()] == list("abcde")
        with pytest.raises(ValueError, match="label must have one entry per cluster"):
            plot_trajectories(response, net=net, label=["a", "b"])

    def test_components_window_and_given_axes(self, net, response):
        t = response.time
        out = plot_trajectories(response, net=net, components=[1], time_window=(10, 20))
        assert out.axes.shape == (1, 1)
        mask = (t >= 10) & (t <= 20)
        for l, ln in enumerate(out.lines[0, 0]):
            np.testing.assert_array_equal(ln.get_xdata(), t[mask])
            np.testing.assert_array_equal(ln.get_ydata(), response.states[2 * l + 1, mask])
        fig, axs = plt.subplots(1, 2)
        out = plot_trajectories(response, net=net, ax=axs)
        assert out.figure is fig and out.axes.shape == (2, 1)
        assert len(axs[1].get_lines()) == 10
        _, ax1 = plt.subplots()
        out = plot_trajectories(response, net=net, ax=ax1, components=0)
        assert len(ax1.get_lines()) == 10
        with pytest.raises(ValueError, match="needs 2 axes"):
            plot_trajectories(response, net=net, ax=ax1)
        with pytest.raises(ValueError, match="components"):
            plot_trajectories(response, net=net, components=[2])
        with pytest.raises(ValueError, match="time_window"):
            plot_trajectories(response, net=net, time_window=(40, None))

    def test_axis_labels(self, net, response):
        out = plot_trajectories(response, net=net, one_based=True)
        assert [a.get_ylabel() for a in out.axes[:, 0]] == ["$x_{1l}(t)$", "$x_{2l}(t)$"]
        assert out.axes[1, 0].get_xlabel() == "Time [s]"       # as python-control

    def test_line_and_cluster_dicts(self, net, response):
        out = plot_trajectories(response, net=net, line_kw={"lw": 2.5, "linestyle": "--"},
                                cluster_kw={"cmap": "tab10"})
        assert {ln.get_linewidth() for ln in out.lines[0, 0]} == {2.5}
        assert {ln.get_linestyle() for ln in out.lines[0, 0]} == {"--"}
        colors = cluster_colors(net.n_clusters, "tab10")
        owner = np.asarray(net.labels)
        for ln, i in zip(out.lines[0, 0], owner):
            assert to_rgba(ln.get_color()) == tuple(colors[i])
        assert {ln.get_linewidth() for ln in plot_trajectories(response, net=net)
                .lines[0, 0]} == {1.0}
        with pytest.raises(ValueError, match=r"line_kw has unknown key\(s\) \['colour'\]"):
            plot_trajectories(response, net=net, line_kw={"colour": "k"})
        with pytest.raises(ValueError, match=r"cluster_kw has unknown key\(s\) \['names'\]"):
            plot_trajectories(response, net=net, cluster_kw={"names": True})
        with pytest.raises(TypeError, match="line_kw must be a dict"):
            plot_trajectories(response, net=net, line_kw=2.0)
        with pytest.raises(ValueError, match="max_drawn"):
            plot_trajectories(response, net=net, cluster_kw={"max_drawn": 0})

    def test_other_inputs(self, net, response):
        out = plot_trajectories((response.time, response.states), net=net)
        np.testing.assert_array_equal(out.lines[1, 0][3].get_ydata(), response.states[7])
        unnamed = closed_loop_response(net, DELTA_PATTERN, state_names=False, n_t=51)
        with pytest.raises(DimensionError, match="x_<node>"):     # labels x[i] say nothing
            plot_trajectories(unnamed, net=net)
        pair = (unnamed.time, unnamed.states)                    # a pair: stacked states
        assert len(plot_trajectories(pair, net=net).lines[0, 0]) == 10

    def test_bad_shapes(self, net, response):
        with pytest.raises(DimensionError, match="multiple of the 10 agents"):
            plot_trajectories((response.time, response.states[:15]), net=net)
        with pytest.raises(DimensionError, match="one column per time"):
            plot_trajectories((response.time[:-1], response.states), net=net)
        with pytest.raises(TypeError, match="TimeResponseData"):
            plot_trajectories(response.states, net=net)
        with pytest.raises(ValueError, match="needs net="):
            plot_trajectories(response)                 # a plain response has no net

    def test_signal_labels_are_read(self, net):
        """A python-control response is read by its state labels x_<node>[j]
        (in any order); signals named otherwise say nothing, an error."""
        names = [f"x_{l}[{j}]" for j in range(2) for l in net.nodes]  # component-major
        X0 = np.arange(20.0)
        sys_ = control.ss(-np.eye(20), np.zeros((20, 1)), np.eye(20), 0, states=names)
        r = control.initial_response(sys_, np.linspace(0, 1, 5), X0)
        out = plot_trajectories(r, net=net, components=[1])
        np.testing.assert_allclose([ln.get_ydata()[0] for ln in out.lines[0, 0]],
                                   X0[10:])                  # x_l[1] is row 10 + l
        other = control.ss(-np.eye(20), np.zeros((20, 1)), np.eye(20), 0,
                           states=[f"q{j}_{l}" for j in range(2) for l in range(10)])
        r2 = control.initial_response(other, np.linspace(0, 1, 5), X0)
        with pytest.raises(DimensionError, match="x_<node>"):
            plot_trajectories(r2, net=net)



# ---------------------------------------------------------------------------
# envelopes of long horizons
# ---------------------------------------------------------------------------

def _two_cluster_net():
    W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    return ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")


def _decaying_sines(t, amps, rate, omega, phases):
    """One state per agent: a_l exp(-rate t) sin(omega t + phi_l)."""
    return np.array([a * np.exp(-rate * t) * np.sin(omega * t + p)
                     for a, p in zip(amps, phases)])


class TestEnvelopes:
    OMEGA = 2 * np.pi / 5.0          # period 5 s

    def _response(self, t_end, rate=0.01, n_per_s=20):
        t = np.linspace(0.0, t_end, int(t_end * n_per_s) + 1)
        amps, phases = (1.0, 0.9, 3.0, 2.5), (0.0, 0.05, 0.0, -0.05)
        return t, _decaying_sines(t, amps, rate, self.OMEGA, phases), amps

    def test_auto_draws_lines_on_a_few_periods_and_envelopes_on_many(self):
        net = _two_cluster_net()
        short = plot_trajectories(self._response(40.0)[:2], net=net)      # 8 periods
        assert not short.artists["envelope"] and len(short.lines[0, 0]) == 4
        long = plot_trajectories(self._response(300.0)[:2], net=net)      # 60 periods
        assert long.artists["envelope"]
        assert len(long.lines[0, 0]) == 2 * net.n_clusters           # upper, lower each
        assert len(long.artists["bands"][0]) == net.n_clusters
        forced = plot_trajectories(self._response(40.0)[:2], net=net, envelope=True)
        assert forced.artists["envelope"]
        never = plot_trajectories(self._response(300.0)[:2], net=net, envelope=False)
        assert len(never.lines[0, 0]) == 4

    def test_window_is_the_oscillation_period(self):
        out = plot_trajectories(self._response(300.0)[:2], net=_two_cluster_net())
        assert out.artists["envelope_window"] == pytest.approx(5.0, abs=0.05)

    def test_envelope_follows_the_analytic_amplitude(self):
        rate = 0.01
        t, x, amps = self._response(300.0, rate=rate)
        net = _two_cluster_net()
        out = plot_trajectories((t, x), net=net, envelope=True)
        interior = (t > 10) & (t < 290)
        for i, members in enumerate(net.cluster_positions):
            upper, lower = out.lines[0, 0][2 * i], out.lines[0, 0][2 * i + 1]
            np.testing.assert_array_equal(upper.get_xdata(), t)
            a = max(amps[l] for l in members) * np.exp(-rate * t)
            # within 3 %: the phases differ slightly and the window averages
            np.testing.assert_allclose(upper.get_ydata()[interior], a[interior], rtol=0.03)
            np.testing.assert_allclose(lower.get_ydata()[interior], -a[interior], rtol=0.03)
            assert to_rgba(upper.get_color()) == tuple(cluster_colors(2)[i])

    def test_no_oscillation_keeps_lines_and_a_forced_window(self):
        t = np.linspace(0, 300, 3001)
        x = np.array([np.exp(-0.01 * t) * c for c in (1.0, 1.1, 2.0, 2.2)])
        net = _two_cluster_net()
        assert not plot_trajectories((t, x), net=net).artists["envelope"]
        out = plot_trajectories((t, x), net=net, envelope=True)
        assert out.artists["envelope_window"] == pytest.approx(3.0)     # span / 100
        out = plot_trajectories((t, x), net=net, envelope=10.0)
        assert out.artists["envelope"] and out.artists["envelope_window"] == 10.0
        # the band of a non-oscillating cluster holds its agents' lines
        # (up to the averaging over one window of a slow exponential)
        upper, lower = out.lines[0, 0][2].get_ydata(), out.lines[0, 0][3].get_ydata()
        inner = slice(100, -100)
        assert np.all(upper[inner] >= 0.999 * x[3][inner])
        assert np.all(lower[inner] <= 1.001 * x[2][inner])

    def test_bad_envelope_arguments(self):
        data = self._response(40.0)[:2]
        with pytest.raises(ValueError, match="envelope must be"):
            plot_trajectories(data, net=_two_cluster_net(), envelope="yes")
        for bad in (-1.0, 0, np.inf, np.nan):
            with pytest.raises(ValueError, match="positive window length"):
                plot_trajectories(data, net=_two_cluster_net(), envelope=bad)

    def test_paper_long_horizon_is_drawn_as_envelopes(self, net):
        r = closed_loop_response(net, DELTA_GROUP, t_end=300.0, n_t=6001)
        out = plot_trajectories(r, net=net, one_based=True)
        assert out.artists["envelope"]
        # harmonic oscillators: consensus motion exp(At) has period 2 pi
        assert out.artists["envelope_window"] == pytest.approx(2 * np.pi, abs=0.1)
        handles = out.legend.legend_handles
        assert [t.get_text() for t in out.legend.get_texts()] == ["C1", "C2", "C3", "C4", "C5"]
        for h, c in zip(handles, cluster_colors(5)):
            np.testing.assert_allclose(h.get_facecolor()[:3], c[:3])


# ---------------------------------------------------------------------------
# cluster separation
# ---------------------------------------------------------------------------

def _brute_separation(X, clusters):
    """min_k ||mean_i - mean_k|| and max_l ||x_l - mean_i|| by explicit loops;
    X is (L, n, T)."""
    means = [X[list(c)].mean(axis=0) for c in clusters]
    sep, spread = [], []
    for i, c in enumerate(clusters):
        d = [np.linalg.norm(means[i] - means[k], axis=0)
             for k in range(len(clusters)) if k != i]
        sep.append(np.min(d, axis=0))
        spread.append(np.max([np.linalg.norm(X[l] - means[i], axis=0) for l in c], axis=0))
    return sep, spread


class TestClusterSeparation:
    def test_lines_are_the_distances(self, net, response):
        out = plot_cluster_separation(response, net=net, one_based=True)
        X = np.asarray(response.states).reshape(net.n_agents, 2, -1)
        sep, spread = _brute_separation(X, net.cluster_positions)
        assert out.axes[0, 0].get_yscale() == "log"
        assert out.axes[0, 0].get_xlabel() == "Time [s]"
        for i in range(net.n_clusters):
            np.testing.assert_allclose(out.artists["separation"][i].get_ydata(), sep[i],
                                       rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(out.artists["spread"][i].get_ydata(), spread[i],
                                       rtol=1e-12, atol=1e-15)
            np.testing.assert_array_equal(out.artists["separation"][i].get_xdata(),
                                          response.time)
        texts = [t.get_text() for t in out.legend.get_texts()]
        assert texts == cluster_labels(net, one_based=True)
        assert plot_cluster_separation(response, net=net, spread=False).artists["spread"] == []

    def test_merging_clusters_decay_at_the_inter_cluster_rate(self, net):
        """At delta = 0.4587 C1, C2, C4 merge at the rate of the slowest
        quotient modes, -max Re eig(A - delta 0.2 BK) (lambda = 0.2 in
        sigma(L_G)); C3 and C5 stay apart."""
        A, B = harmonic_oscillator()
        rate = -max(np.linalg.eigvals(A - DELTA_GROUP * 0.2 * B @ K_OSC).real)
        t = np.linspace(0, 300, 3001)
        x0 = np.random.default_rng(0).normal(size=20)
        X = closed_loop_states(net, DELTA_GROUP, x0, t)
        out = plot_cluster_separation((t, X), net=net, rates={"inter-cluster": rate})
        late = (t >= 150) & (t <= 300)
        # lambda = 0.2 is a triple eigenvalue of L_G: the distances decay like
        # t^m exp(-rate t) with m <= 2; fit log y = a + m log t - c t
        fit = np.column_stack([np.ones(late.sum()), np.log(t[late]), -t[late]])
        for i in (0, 1, 3):
            y = out.artists["separation"][i].get_ydata()
            _, m, c = np.linalg.lstsq(fit, np.log(y[late]), rcond=None)[0]
            assert c == pytest.approx(rate, rel=0.03)
            assert -0.5 < m < 2.5
        for i in (2, 4):
            y = out.artists["separation"][i].get_ydata()
            assert y[late].min() > 0.1 * y.max()
        (ref,) = out.artists["rates"]
        np.testing.assert_allclose(ref.get_ydata()[-1] / ref.get_ydata()[0],
                                   math.exp(-rate * 300), rtol=1e-9)

    def test_coinciding_curves_all_show(self, net, response):
        """Merging clusters draw equal curves: each keeps a marker of its own,
        at points no other curve marks, and earlier curves are wider."""
        out = plot_cluster_separation(response, net=net)
        lines = out.artists["separation"]
        T = response.time.size
        marked = [set(range(ln.get_markevery()[0], T, ln.get_markevery()[1]))
                  for ln in lines]
        for i in range(len(lines)):
            for j in range(i):
                assert not marked[i] & marked[j]
        assert len({ln.get_marker() for ln in lines}) == len(lines)
        widths = [ln.get_linewidth() for ln in lines]
        assert widths == sorted(widths, reverse=True) and widths[0] > widths[-1]

    def test_time_window_and_errors(self, net, response):
        out = plot_cluster_separation(response, net=net, time_window=(10, 20))
        t = response.time
        np.testing.assert_array_equal(out.artists["separation"][0].get_xdata(),
                                      t[(t >= 10) & (t <= 20)])
        one = ClusteredNetwork(np.array([[0, 1.0], [1, 0]]), [[0, 1]], allow_trivial=True)
        with pytest.raises(ValueError, match="at least two clusters"):
            plot_cluster_separation((np.arange(3.0), np.zeros((2, 3))), net=one)
        with pytest.raises(TypeError, match="rates"):          # a str is not a number
            plot_cluster_separation(response, net=net, rates={"x": "fast"})
        with pytest.raises(ValueError, match="rates"):
            plot_cluster_separation(response, net=net, rates={"x": np.inf})
        with pytest.raises(DimensionError, match="multiple of the 10 agents"):
            plot_cluster_separation((response.time, response.states[:3]), net=net)


# ---------------------------------------------------------------------------
# consensus groups
# ---------------------------------------------------------------------------

class TestConsensusGroups:
    def _states(self):
        """Agents of the paper's 5 clusters at t = T: C1, C2, C4 at (1, 0),
        C3 at (0, 2), C5 at (-1, -1); C3's agents 0.2 apart."""
        X = np.zeros((10, 2))
        X[[0, 1, 2, 3, 6, 7]] = (1.0, 0.0)
        X[4], X[5] = (0.0, 1.9), (0.0, 2.1)
        X[[8, 9]] = (-1.0, -1.0)
        return X

    def test_points_errors_and_colours(self, net):
        X = self._states()
        cg = consensus_groups(X, net)
        assert cg.groups == ((0, 1, 3), (2,), (4,))
        out = plot_consensus_groups(cg, net=net, one_based=True)
        means = np.array([X[list(c)].mean(axis=0) for c in net.cluster_positions])
        np.testing.assert_allclose(out.artists["states"].get_offsets(), means)
        radii = [c.get_radius() for c in out.artists["errors"]]
        np.testing.assert_allclose(radii, [0.0, 0.0, 0.1, 0.0, 0.0], atol=1e-12)
        for circ, m in zip(out.artists["errors"], means):
            np.testing.assert_allclose(circ.center, m)
        face = out.artists["states"].get_facecolors()
        colors = cluster_colors(5)
        for i, g in ((0, 0), (1, 0), (3, 0), (2, 2), (4, 4)):     # group colour
            np.testing.assert_allclose(face[i], colors[g])
        assert [t.get_text() for t in out.artists["group_labels"]] == \
            ["C1, C2, C4", "C3", "C5"]
        texts = [t.get_text() for t in out.legend.get_texts()]
        assert texts[0].startswith("{C1,C2,C4}") and "0.1" in texts[1]
        # C3's agents are 0.1 apart: the title says so first, as str(cg) does
        assert out.axes[0, 0].get_title() == ("NO group consensus: intra-cluster consensus "
                                              "does NOT hold\nthe cluster means form 3 "
                                              "group(s)")

    def test_components_names_and_one_state(self, net):
        X3 = np.column_stack([self._states(), np.arange(10.0)])
        cg = consensus_groups(X3, net)
        out = plot_consensus_groups(cg, components=(2, 0), label=list("abcde"))
        means = np.array([X3[list(c)].mean(axis=0) for c in net.cluster_positions])
        np.testing.assert_allclose(out.artists["states"].get_offsets(), means[:, [2, 0]])
        assert out.artists["group_labels"][0].get_text().startswith("a")
        x1 = self._states()[:, :1]
        out = plot_consensus_groups(consensus_groups(x1, net), net=net)
        np.testing.assert_allclose(out.artists["states"].get_offsets()[:, 1],
                                   [x1[list(c), 0].mean() for c in net.cluster_positions])
        assert [t.get_text() for t in out.axes[0, 0].get_xticklabels()] == \
            cluster_labels(net)

    def test_title_of_a_diverging_run(self, net):
        """Sampled agents at h = 0.5 s and delta = 2.5 (outside the admissible
        set): the title leads with the verdict and the growth, the ratio of
        the norms of dense matrix powers of the closed loop."""
        from gcons_control import closed_loop, consensus_gain, random_initial_state, simulate
        from gcons_control.exceptions import DivergenceWarning

        A, B = harmonic_oscillator()
        ag = control.c2d(control.ss(A, B, np.eye(2), 0), 0.5)
        Kd = consensus_gain(ag)[0]
        x0 = random_initial_state(net, 2, seed=0)
        with pytest.warns(DivergenceWarning):
            resp = simulate(ag, None, Kd, net, 2.5, np.arange(0, 201) * 0.5, x0)
        M = np.asarray(closed_loop(ag, None, Kd, net, 2.5).A)
        growth = (np.linalg.norm(np.linalg.matrix_power(M, 200) @ x0.ravel())
                  / np.linalg.norm(x0))
        title = plot_consensus_groups(consensus_groups(resp), net=net).axes[0, 0].get_title()
        assert title.startswith("NO group consensus at t = 100 s")
        assert f"state norm x {growth:.3g}" in title
        assert "consensus group(s)" not in title

    def test_time_in_title_from_a_response(self, net, response):
        cg = consensus_groups(response, net)
        out = plot_consensus_groups(cg, net=net)
        assert f"t = {response.time[-1]:.4g} s" in out.axes[0, 0].get_title()

    def test_errors(self, net):
        cg = consensus_groups(self._states(), net)
        with pytest.raises(TypeError, match="ConsensusGroups"):
            plot_consensus_groups(np.zeros((5, 2)))
        with pytest.raises(ValueError, match="components"):
            plot_consensus_groups(cg, components=(0, 0))
        with pytest.raises(ValueError, match="components"):
            plot_consensus_groups(cg, components=(0, 5))
        with pytest.raises(ValueError, match="one entry per cluster"):
            plot_consensus_groups(cg, label=["a"])


# ---------------------------------------------------------------------------
# every outputs= selection of simulate (a ConsensusResponse stand-in)
# ---------------------------------------------------------------------------

def _fill_ys(band, x):
    """y values of a fill_between band's outline at abscissa x."""
    v = np.concatenate([p.vertices for p in band.get_paths()])
    return np.sort(v[np.isclose(v[:, 0], x), 1])


class TestEveryOutputsKind:
    def _states(self, response, net):
        t = np.asarray(response.time)
        return t, np.asarray(response.states).reshape(net.n_agents, 2, t.size)

    def test_net_from_the_response_and_plot_delegates(self, net, response):
        r = stand_in(response, net, "states")
        out = r.plot(one_based=True)
        assert out.artists["kind"] == "states" and out.axes.shape == (2, 1)
        _, X = self._states(response, net)
        np.testing.assert_array_equal(out.lines[1, 0][7].get_ydata(), X[7, 1])
        assert [t.get_text() for t in out.legend.get_texts()] == \
            ["C1", "C2", "C3", "C4", "C5"]

    def test_cluster_means_one_line_per_cluster(self, net, response):
        t, X = self._states(response, net)
        out = plot_trajectories(stand_in(response, net, "cluster_means"), one_based=True)
        assert out.artists["kind"] == "cluster_means" and out.axes.shape == (2, 1)
        colors = cluster_colors(5)
        for j in range(2):
            assert len(out.lines[j, 0]) == 5
            for i, c in enumerate(net.cluster_positions):
                ln = out.lines[j, 0][i]
                np.testing.assert_allclose(ln.get_ydata(), X[list(c), j].mean(axis=0),
                                           rtol=1e-13, atol=1e-15)
                assert to_rgba(ln.get_color()) == tuple(colors[i])
        assert [t.get_text() for t in out.legend.get_texts()] == \
            ["C1", "C2", "C3", "C4", "C5"]
        assert out.axes[1, 0].get_xlabel() == "Time [s]"

    def test_cluster_stats_means_with_spread_bands(self, net, response):
        t, X = self._states(response, net)
        out = plot_trajectories(stand_in(response, net, "cluster_stats"))
        assert out.artists["kind"] == "cluster_stats" and not out.artists["envelope"]
        for j in range(2):
            assert len(out.lines[j, 0]) == 5 and len(out.artists["bands"][j]) == 5
            for i, c in enumerate(net.cluster_positions):
                m = X[list(c), j].mean(axis=0)
                s = np.abs(X[list(c), j] - m).max(axis=0)
                np.testing.assert_allclose(out.lines[j, 0][i].get_ydata(), m, atol=1e-13)
                for k in (0, 100, 600):
                    ys = _fill_ys(out.artists["bands"][j][i], t[k])
                    np.testing.assert_allclose([ys.min(), ys.max()],
                                               [m[k] - s[k], m[k] + s[k]], atol=1e-12)

    def test_cluster_spread_on_a_log_scale(self, net, response):
        t, X = self._states(response, net)
        out = plot_trajectories(stand_in(response, net, "cluster_spread"))
        assert out.axes[0, 0].get_yscale() == "log"
        for i, c in enumerate(net.cluster_positions):
            s = np.abs(X[list(c), 0] - X[list(c), 0].mean(axis=0)).max(axis=0)
            np.testing.assert_allclose(out.lines[0, 0][i].get_ydata(),
                                       np.where(s > 0, s, np.nan), rtol=1e-12)
        for env in (True, 5.0):
            with pytest.raises(ValueError, match=f"envelope={env!r} does not apply"):
                plot_trajectories(stand_in(response, net, "cluster_spread"), envelope=env)

    def test_chosen_agents_coloured_by_cluster(self, net, response):
        t, X = self._states(response, net)
        agents = [9, 0, 4]
        out = plot_trajectories(stand_in(response, net, "agents", agents=agents),
                                one_based=True)
        colors = cluster_colors(5)
        for k, l in enumerate(agents):
            ln = out.lines[0, 0][k]
            np.testing.assert_array_equal(ln.get_ydata(), X[l, 0])
            assert to_rgba(ln.get_color()) == tuple(colors[net.labels[l]])
        assert out.artists["clusters"] == [0, 2, 4]
        assert [t.get_text() for t in out.legend.get_texts()] == ["C1", "C3", "C5"]

    def test_rows_must_match_the_kind(self, net, response):
        r = stand_in(response, net, "cluster_means")
        r.outputs_kind = "cluster_stats"                  # claims twice the rows
        with pytest.raises(DimensionError, match="has 20 rows, got 10"):
            plot_trajectories(r)
        r.outputs_kind = "everything"
        with pytest.raises(ValueError, match="outputs_kind must be one of"):
            plot_trajectories(r)

    def test_long_horizon_of_means_and_stats_as_envelopes(self, net):
        r = closed_loop_response(net, DELTA_GROUP, t_end=300.0, n_t=3001)
        t, X = self._states(r, net)
        for kind in ("cluster_means", "cluster_stats"):
            out = plot_trajectories(stand_in(r, net, kind))
            assert out.artists["envelope"], kind
            assert len(out.lines[0, 0]) == 2 * 5 and len(out.artists["bands"][0]) == 5
        # the stats envelope holds mean +- spread of every cluster
        out = plot_trajectories(stand_in(r, net, "cluster_stats"))
        inner = slice(100, -100)
        for i, c in enumerate(net.cluster_positions):
            m = X[list(c), 0].mean(axis=0)
            s = np.abs(X[list(c), 0] - m).max(axis=0)
            upper, lower = out.lines[0, 0][2 * i].get_ydata(), out.lines[0, 0][2 * i + 1].get_ydata()
            # the running average smooths the running max by < 10 % of the amplitude
            amp = np.abs(X[:, 0]).max()
            assert np.all(upper[inner] >= (m + s)[inner] - 0.1 * amp)
            assert np.all(lower[inner] <= (m - s)[inner] + 0.1 * amp)

    def test_discrete_response_is_drawn_in_steps(self, net, response):
        r = stand_in(response, net, "cluster_stats", dt=0.05)
        out = plot_trajectories(r)
        assert all(ln.get_drawstyle() == "steps-post" for ln in out.lines[0, 0])
        out = plot_trajectories(r, line_kw={"drawstyle": "default"})
        assert out.lines[0, 0][0].get_drawstyle() == "default"
        assert plot_trajectories(stand_in(response, net, "states")).lines[0, 0][0] \
            .get_drawstyle() == "default"

    def test_many_clusters_one_figure_with_a_colour_bar(self):
        """A reduced run of 2000 agents in 100 clusters: one panel per state
        component (not 400 stacked axes), a colour bar naming the clusters."""
        from gcons_control.graph.generators import random_equitable_network

        big = random_equitable_network(100, 20, seed=3)
        t = np.linspace(0.0, 10.0, 101)
        mean = np.sin(np.outer(np.arange(100), np.ones(2))[..., None] * 0.05 + t)
        spread = np.exp(-t)[None, None, :] * np.ones((100, 2, 1))
        r = StandInResponse(t, np.concatenate([mean, spread]).reshape(-1, t.size),
                            net=big, kind="cluster_stats", n=2)
        sampled = plot_trajectories(r)          # by default an evenly spaced sample of 20
        assert len(sampled.lines[0, 0]) == 20 and sampled.artists["clusters"][-1] == 99
        assert "20 of 100 clusters" in sampled.legend.get_title().get_text()
        out = plot_trajectories(r, cluster_kw={"max_drawn": None})
        assert out.axes.shape == (2, 1) and len(out.figure.axes) == 3   # + colour bar
        assert out.legend is None and out.artists["colorbar"] is not None
        ticks = [tk.get_text() for tk in out.artists["colorbar"].ax.get_yticklabels()]
        assert ticks[0] == "C0" and ticks[-1] == "C99" and len(ticks) <= 10
        assert len(out.lines[0, 0]) == 100 and len(out.artists["bands"][0]) == 100


class TestReducedSeparation:
    def test_from_means_and_stats(self, net, response):
        X = np.asarray(response.states).reshape(10, 2, -1)
        sep, spread = _brute_separation(X, net.cluster_positions)
        means = plot_cluster_separation(stand_in(response, net, "cluster_means"))
        assert means.artists["spread"] == []              # the response has none
        stats = plot_cluster_separation(stand_in(response, net, "cluster_stats"))
        for i, c in enumerate(net.cluster_positions):
            for out in (means, stats):
                np.testing.assert_allclose(out.artists["separation"][i].get_ydata(),
                                           sep[i], rtol=1e-12, atol=1e-15)
            m = X[list(c)].mean(axis=0)                                  # (n, T)
            s = np.abs(X[list(c)] - m).max(axis=0)                      # per component
            np.testing.assert_allclose(stats.artists["spread"][i].get_ydata(),
                                       np.sqrt((s ** 2).sum(axis=0)), rtol=1e-12, atol=1e-15)
            # the per-component max bounds the distance of every agent
            assert np.all(stats.artists["spread"][i].get_ydata() >= spread[i] - 1e-12)

    def test_says_what_is_missing(self, net, response):
        with pytest.raises(ValueError, match="needs the cluster means.*'cluster_spread'"
                                             ".*outputs='cluster_stats'"):
            plot_cluster_separation(stand_in(response, net, "cluster_spread"))
        with pytest.raises(ValueError, match="needs the cluster means.*'agents'"):
            plot_cluster_separation(stand_in(response, net, "agents", agents=[0, 1]))
        with pytest.raises(ValueError, match="spread=True needs the intra-cluster spreads"):
            plot_cluster_separation(stand_in(response, net, "cluster_means"), spread=True)


def test_consensus_groups_without_errors(net):
    """Groups from a cluster-means response: no errors; no circles, and the
    figure says so."""
    from gcons_control.protocol.groups import ConsensusGroups

    S = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 2.0], [1.0, 0.0], [-1.0, -1.0]])
    for errors in (None, np.full(5, np.nan)):
        cg = ConsensusGroups(groups=((0, 1, 3), (2,), (4,)), labels=np.array([0, 0, 1, 0, 2]),
                             cluster_states=S, intra_cluster_errors=errors,
                             intra_cluster_consensus=False, scale=2.0, group_tol=1e-3,
                             time=40.0)
        out = plot_consensus_groups(cg, net=net, one_based=True)
        assert out.artists["errors"] == [None] * 5
        np.testing.assert_allclose(out.artists["states"].get_offsets(), S)
        assert "errors not in the response" in out.axes[0, 0].get_title()
        assert all("error not in the response" in t.get_text()
                   for t in out.legend.get_texts())
    one = ConsensusGroups(groups=((0,), (1,)), labels=np.array([0, 1]),
                          cluster_states=np.array([[0.0], [1.0]]), intra_cluster_errors=None,
                          intra_cluster_consensus=False, scale=1.0, group_tol=1e-3)
    assert plot_consensus_groups(one).artists["errors"] is not None
