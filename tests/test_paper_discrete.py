"""The paper's example sampled: ``paper_comparison(dt=h)``,
``write_paper_figures`` of a sampled comparison and
``plot_coupling_vs_sampling``.

Expected values are independent of the package: the reference numbers of
the brief (brute force over delta on the reconstructed network, verified
independently), and recomputations here with scipy only -- ZOH sampling by
``scipy.linalg.expm`` of the augmented matrix, the gain from
``scipy.linalg.solve_discrete_are``, spectral radii of ``I (x) A_h - delta
L-hat (x) B_h K`` with ``L-hat`` from the paper's formulas
(``tests.references.ref_reduced_laplacian``), trajectories by matrix powers of
``I (x) A_h - delta L (x) B_h K``.
"""

import json
import math

import matplotlib
import numpy as np
import pytest
import scipy.linalg as sla

from gcons_control.exceptions import DimensionError, ParameterError
from gcons_control.paper import SAMPLING_PERIODS, paper_comparison, write_paper_figures
from tests.references import paper_adjacency, ref_laplacian, ref_reduced_laplacian

matplotlib.use("Agg")

A_OSC = np.array([[0.0, 1.0], [-1.0, 0.0]])          # eq. (33)
B_OSC = np.array([[0.0], [1.0]])
CLUSTERS = [[0, 1], [2, 3], [4, 5], [6, 7], [8, 9]]

# reference numbers (independently verified; see the module docstring)
UPPER = {0.05: 14.39226, 0.1: 7.387540, 0.5: 1.828722}
CROSSING_2_5 = 0.33460                 # delta = 2.5 works iff h < 0.33460
RADIUS_2_5_AT_0_5 = 1.724
BOUND = (0.2687, 0.8091)               # Hengster-Movric et al. (2013), r = 1/sqrt(2)
GROUPS_2_5 = [[0, 1, 3], [2], [4]]     # Fig. 3: {C1,C2,C4} {C3} {C5}
GROUPS_0_4587 = [[0], [1], [2], [3], [4]]


def zoh(h):
    """ZOH sampling from the matrix exponential of [[A, B], [0, 0]] h."""
    M = np.zeros((3, 3))
    M[:2, :2], M[:2, 2:] = A_OSC, B_OSC
    E = sla.expm(M * h)
    return E[:2, :2], E[:2, 2:]


def dare_gain(h):
    Ad, Bd = zoh(h)
    P = sla.solve_discrete_are(Ad, Bd, np.eye(2), np.eye(1))
    K = np.linalg.solve(np.eye(1) + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
    return Ad, Bd, K, P


def error_radius(h, delta):
    """Spectral radius of I (x) A_h - delta L-hat (x) B_h K (error system (9))."""
    Ad, Bd, K, _ = dare_gain(h)
    Lh = ref_reduced_laplacian(paper_adjacency(), CLUSTERS)
    m = Lh.shape[0]
    M = np.kron(np.eye(m), Ad) - delta * np.kron(Lh, Bd @ K)
    return max(abs(np.linalg.eigvals(M)))


def brute_upper(h):
    """Sup of {delta : error_radius < 1} by a scan and bisection."""
    ds = np.geomspace(1e-3, 1e3, 300)
    ok = [error_radius(h, d) < 1 for d in ds]
    i = ok.index(False)
    assert all(ok[:i])
    lo, hi = ds[i - 1], ds[i]
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if error_radius(h, mid) < 1 else (lo, mid)
    return lo


@pytest.fixture(scope="module")
def cmp005():
    return paper_comparison(dt=0.05)


@pytest.fixture(scope="module")
def cmp05():
    return paper_comparison(dt=0.5)


@pytest.fixture(scope="module")
def cmp01():
    return paper_comparison(dt=0.1)


# ---------------------------------------------------------------------------
# the numbers
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("h", [0.05, 0.1, 0.5])
def test_sampled_sets_are_the_reference_intervals(h, cmp005, cmp05, cmp01):
    d = {0.05: cmp005, 0.1: cmp01, 0.5: cmp05}[h].discrete
    for key in ("group_set", "pattern_set"):
        (lo, hi), = d[key]["intervals"]
        assert lo == 0.0
        assert hi == pytest.approx(UPPER[h], abs=2e-6)
    assert d["group_upper"] == pytest.approx(brute_upper(h), rel=1e-7)


@pytest.mark.parametrize("h", [0.1, 0.5])
def test_sampled_gain_is_the_dare_gain(h, cmp05, cmp01):
    d = {0.1: cmp01, 0.5: cmp05}[h].discrete
    Ad, Bd, K, _ = dare_gain(h)
    assert np.allclose(d["K"], K.ravel(), rtol=1e-9, atol=1e-12)
    assert np.allclose(d["A"], Ad, atol=1e-12) and np.allclose(d["B"], Bd, atol=1e-12)


def test_paper_deltas_at_h_0_5(cmp05):
    by = {round(r["delta"], 4): r for r in cmp05.discrete["deltas"]}
    r25, r04 = by[2.5], by[0.4587]
    assert not r25["group_consensus"] and not r25["in_group_set"]
    assert r25["spectral_radius"] == pytest.approx(RADIUS_2_5_AT_0_5, abs=5e-4)
    assert r25["spectral_radius"] == pytest.approx(error_radius(0.5, 2.5), rel=1e-9)
    assert r04["group_consensus"] and r04["in_group_set"]
    assert r04["spectral_radius"] == pytest.approx(error_radius(0.5, r04["delta"]),
                                                   rel=1e-9)
    assert not r25["intra_cluster_consensus"]          # the sampled run diverges
    assert r04["groups"] == GROUPS_0_4587


def test_paper_deltas_at_h_0_1(cmp01):
    by = {round(r["delta"], 4): r for r in cmp01.discrete["deltas"]}
    for delta, groups in ((2.5, GROUPS_2_5), (0.4587, GROUPS_0_4587)):
        r = by[delta]
        assert r["group_consensus"] and r["pattern"] and r["in_group_set"]
        assert r["spectral_radius"] == pytest.approx(error_radius(0.1, r["delta"]),
                                                     rel=1e-9)
        assert r["spectral_radius"] < 1
        assert r["groups"] == groups
        assert r["time"] == pytest.approx(40.0)


def test_crossing_of_delta_2_5(cmp05):
    hc = cmp05.discrete["crossings"]["2.5"]
    assert hc == pytest.approx(CROSSING_2_5, abs=5e-5)
    assert error_radius(hc * (1 - 1e-4), 2.5) < 1 < error_radius(hc * (1 + 1e-4), 2.5)
    # 0.4587 stays admissible on the whole sweep 0.01 .. 1 s
    assert cmp05.discrete["crossings"]["0.4587"] is None
    assert error_radius(1.0, 0.4587) < 1


def test_discrete_bound(cmp05, cmp01, cmp005):
    """|1 - delta lambda| < r = 1/sqrt(sigma_max(A'PB (B'PB + R)^-1 B'PA)) for
    every lambda in sigma(L-hat) (Q = I), recomputed from its formula."""
    Lh = ref_reduced_laplacian(paper_adjacency(), CLUSTERS)
    lam = np.linalg.eigvals(Lh).real                  # real spectrum here
    for h, c in ((0.5, cmp05), (0.1, cmp01), (0.05, cmp005)):
        Ad, Bd, K, P = dare_gain(h)
        G = Ad.T @ P @ Bd @ np.linalg.inv(Bd.T @ P @ Bd + np.eye(1)) @ Bd.T @ P @ Ad
        r = 1 / math.sqrt(max(np.linalg.eigvalsh(G)))
        lo = max((1 - r) / lam)
        hi = min((1 + r) / lam)
        got = c.discrete["bound"]
        assert got == pytest.approx([lo, hi], rel=1e-6)
        assert got == pytest.approx(BOUND, abs=1e-4)
        assert c.discrete["bound_radius"] == pytest.approx(r, rel=1e-9)
        # sufficient: every delta in the band is in the exact set
        (glo, ghi), = c.discrete["group_set"]["intervals"]
        assert glo <= got[0] and got[1] <= ghi
        # over the nonzero eigenvalues of L (0.2 among them) the disc gives nothing
        lap = np.sort(np.linalg.eigvals(ref_laplacian(paper_adjacency())).real)[2:]
        assert max((1 - r) / lap) >= min((1 + r) / lap)
        assert c.discrete["bound_pattern_set"]["intervals"] == []


def test_sweep_matches_brute_force(cmp05):
    sw = cmp05.discrete["sweep"]
    assert sw["h"] == pytest.approx(list(SAMPLING_PERIODS))
    up = np.array(sw["group_upper"])
    assert np.all(np.diff(up) < 0)                    # shrinks as h grows
    for i in (0, 20, 40):
        assert up[i] == pytest.approx(brute_upper(sw["h"][i]), rel=1e-6)
    assert sw["pattern_upper"] == pytest.approx(sw["group_upper"], rel=1e-9)


def test_sampled_trajectory_is_the_matrix_power(cmp01):
    """The sampled Fig. 3 run equals (I (x) A_h - delta L (x) B_h K)^k x0."""
    Ad, Bd, K, _ = dare_gain(0.1)
    Lap = ref_laplacian(paper_adjacency())
    M = np.kron(np.eye(10), Ad) - 2.5 * np.kron(Lap, Bd @ K)
    resp = cmp01.data["sampled"]["r_pattern"]
    x0 = np.asarray(cmp01.data["x0"], dtype=float).ravel()
    assert resp.dt == 0.1 and resp.time.size == 401
    for k in (1, 37, 400):
        xk = np.linalg.matrix_power(M, k) @ x0
        assert np.allclose(resp.states[:, k], xk, rtol=1e-9, atol=1e-10 * abs(xk).max())


def test_published_rows_unchanged_and_text(cmp05):
    assert cmp05.all_match
    assert cmp05.dt == 0.5
    text = str(cmp05)
    assert "Sampled agents, h = 0.5 s" in text
    assert "(0, 1.828722)" in text
    assert "delta = 2.5 leaves the group-consensus set at h = 0.3346 s" in text
    assert "NO group consensus: spectral radius of the error modes 1.7244 >= 1" in text


def test_to_dict_is_strict_json(cmp05):
    d = json.loads(json.dumps(cmp05.to_dict(), allow_nan=False))
    assert d["dt"] == 0.5
    assert d["discrete"]["group_upper"] == pytest.approx(UPPER[0.5], abs=2e-6)
    assert "discrete" not in paper_comparison().to_dict()


def test_continuous_by_default_and_dt_zero():
    c = paper_comparison(dt=0)
    assert c.discrete is None and c.dt == 0 and "sampled" not in c.data


@pytest.mark.parametrize("dt, error", [(True, TypeError), (-0.1, ParameterError),
                                       (math.nan, ParameterError), (math.inf, ParameterError),
                                       ("0.1", TypeError), (41.0, ParameterError)])
def test_bad_dt(dt, error):
    """A wrong type is a TypeError, a wrong value (or dt above the horizon) a ValueError."""
    with pytest.raises(error, match="dt"):
        paper_comparison(dt=dt)


def test_sweep_extends_to_cover_h():
    c = paper_comparison(dt=2.0)
    h = c.discrete["sweep"]["h"]
    assert h[0] == pytest.approx(0.01) and h[-1] == pytest.approx(2.0)


# ---------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------

@pytest.mark.slow
def test_sampled_figures_written(cmp01, tmp_path):
    import matplotlib.image as mpimg

    written = write_paper_figures(cmp01, tmp_path)
    names = [p.rsplit("/", 1)[-1] for p, _ in written]
    assert names[-3:] == ["sampled_coupling.png", "fig3_sampled.png", "fig4_sampled.png"]
    for name in names[-3:]:
        img = mpimg.imread(tmp_path / name)
        assert img.shape[0] > 400 and img.shape[1] > 600
        assert img[..., :3].std() > 0.05                # not a blank canvas


def test_sampling_figure_content(cmp01):
    from gcons_control.paper.reproduction import _sampling_figure

    fig = _sampling_figure(cmp01)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "Sampling period h [s]"
    assert ax.get_ylabel().startswith("Coupling strength")
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(lb.startswith("delta = 2.5") for lb in labels)
    assert any(lb.startswith("delta = 0.4587") for lb in labels)
    assert any("discrete bound" in lb for lb in labels)
    assert any("0.3346" in t.get_text() for t in ax.texts)


# ---------------------------------------------------------------------------
# plot_coupling_vs_sampling on hand-made data
# ---------------------------------------------------------------------------

def test_plot_coupling_vs_sampling_hand_made():
    import matplotlib.pyplot as plt

    from gcons_control.plotting import plot_coupling_vs_sampling

    h = np.geomspace(0.01, 1.0, 6)
    up = 0.8 / h
    out = plot_coupling_vs_sampling(h, up, pattern_upper=up / 2, bound=(0 * h + 0.3,
                                    0 * h + 0.7), deltas={"d = 2": 2.0, "d = 0.5": 0.5},
                                    crossings={"d = 2": (0.4, 2.0)})
    ax = out.axes[0, 0]
    x, y = out.artists["upper"].get_data()
    assert np.allclose(x, h) and np.allclose(y, up)
    assert np.allclose(out.artists["pattern"].get_data()[1], up / 2)
    assert out.artists["deltas"]["d = 2"].get_ydata()[0] == 2.0
    assert ax.get_xlim() == pytest.approx((0.01, 1.0))
    lo, hi = ax.get_ylim()
    assert lo < 0.3 and hi > 80                      # every value visible
    assert "h = 0.4 s" in out.artists["crossings"]["d = 2"][1].get_text()
    assert ax.get_legend() is not None
    plt.close(out.figure)
    # inf (unbounded) and nan (empty) are not drawn
    out = plot_coupling_vs_sampling(h, [np.inf, 5, 4, 3, np.nan, 1], legend_loc=False)
    y = out.artists["upper"].get_data()[1]
    assert np.isnan(y[0]) and np.isnan(y[4]) and y[1] == 5
    assert out.legend is None and out.artists["bound"] is None
    plt.close(out.figure)


def test_plot_coupling_vs_sampling_existing_axes():
    import matplotlib.pyplot as plt

    from gcons_control.plotting import plot_coupling_vs_sampling

    fig, ax = plt.subplots()
    out = plot_coupling_vs_sampling([0.1, 0.2], [3.0, 2.0], ax=ax)
    assert out.figure is fig and out.axes[0, 0] is ax
    plt.close(fig)


@pytest.mark.parametrize("kwargs, exc", [
    (dict(h=[0.1], upper=[1.0]), DimensionError),
    (dict(h=[[0.1, 0.2]], upper=[1.0, 2.0]), DimensionError),
    (dict(h=[0.2, 0.1], upper=[1.0, 2.0]), ParameterError),
    (dict(h=[0.0, 0.1], upper=[1.0, 2.0]), ParameterError),
    (dict(h=[0.1, 0.2], upper=[1.0]), DimensionError),
    (dict(h=[0.1, 0.2], upper=[1.0, -2.0]), ParameterError),
    (dict(h=[0.1, 0.2], upper=[1.0, 2.0], bound=[1.0, 2.0]), DimensionError),
    (dict(h=[0.1, 0.2], upper=[1.0, 2.0], bound=3), ParameterError),
    (dict(h=[0.1, 0.2], upper=[1.0, 2.0], deltas={"x": -1}), ParameterError),
    (dict(h=[0.1, 0.2], upper=[1.0, 2.0], crossings={"x": 1.0}), ParameterError),
])
def test_plot_coupling_vs_sampling_bad_input(kwargs, exc):
    from gcons_control.plotting import plot_coupling_vs_sampling

    with pytest.raises(exc):
        plot_coupling_vs_sampling(**kwargs)
