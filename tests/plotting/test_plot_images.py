"""Image regression of gcons_control.plotting.

One figure per kind of plot compared with a committed PNG in
``tests/plotting/baseline/`` by
:func:`matplotlib.testing.compare.compare_images`, at an RMS tolerance
tight enough to see one line of twenty move by 0.5 % of its amplitude.

Text is rasterised by FreeType, which matplotlib's wheels bundle, so a
figure is reproducible only with the matplotlib that rendered its baseline.
The ``test`` extra of ``pyproject.toml`` therefore pins matplotlib exactly
(:data:`PINNED`, FreeType :data:`PINNED_FREETYPE` inside its wheel), and CI
(``pip install -e ".[test,dask,progress]"``) renders with it: these tests
*run* everywhere the test extra is installed, and never skip.
:func:`test_renderer_is_the_pinned_one` says so first when another
matplotlib is installed (every image test then fails too, naming both
versions).

Within one matplotlib/FreeType pair the rendering is deterministic: fixed
style (``"default"`` after an rcParams reset), DejaVu Sans via
``matplotlib.testing.set_font_settings_for_testing``, fixed figure size and
dpi, ``svg.hashsalt`` set, no random data (fixed seeds).

Regenerating the baselines (after an intended change of a figure, or a
deliberate bump of the pin; look at the new PNGs before committing them)::

    python -m tests.plotting.test_plot_images --regenerate
    # or
    GCONS_REGENERATE_BASELINES=1 python -m pytest tests/plotting/test_plot_images.py

Each baseline records, in a PNG text chunk ``gcons-render``, the matplotlib
and FreeType versions that rendered it.
"""

import contextlib
import os
import re
import sys
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib import ft2font
from matplotlib.testing import (
    set_font_settings_for_testing,
    set_reproducibility_for_testing,
)
from matplotlib.testing.compare import compare_images

sys.path.insert(0, str(Path(__file__).parent))

from gcons_control import consensus_groups, harmonic_oscillator, paper_network
from gcons_control.plotting import (
    plot_cluster_separation,
    plot_consensus_groups,
    plot_network,
    plot_quotient,
    plot_spectrum,
    plot_trajectories,
)
from tests.plotting.plot_helpers import (
    DELTA_GROUP,
    DELTA_PATTERN,
    K_OSC,
    closed_loop_response,
    stand_in,
)

BASELINE_DIR = Path(__file__).parent / "baseline"
PYPROJECT = Path(__file__).resolve().parents[2] / "pyproject.toml"
REGENERATE = os.environ.get("GCONS_REGENERATE_BASELINES", "") not in ("", "0")

#: The matplotlib of the ``test`` extra and the FreeType in its wheels.
PINNED = "3.11.2"
PINNED_FREETYPE = "2.14.3"

# RMS tolerance of compare_images (pixel values 0-255, RMS over all pixels
# and channels).  With the pinned matplotlib re-rendering is bit-exact:
# RMS 0, and numerical noise of 1e-9 in the data moves no pixel.
# Single-element changes measured on these figures score 0.6 (one node
# colour shifted slightly), 0.7 (one y-label digit), 1.3 (the min Re
# lambda(L-hat) line recoloured blue -> cyan), 2.0 (one of 20 trajectory
# lines moved by 0.5 % of its amplitude;
# test_image_comparison_detects_a_moved_line pins this), 2.1 (one pole
# moved by 0.3), 2.3 (one edge label changed), 5.6 (one arrow removed).
# The usual tol=2 would let half of those through; 0.3 stays below all of
# them and leaves room for antialiasing differences between CPU
# architectures (matplotlib's own suite allows up to a few tenths there).
IMAGE_TOL = 0.3
DPI = 80
RENDER_KEY = "gcons-render"


@contextlib.contextmanager
def fixed_style():
    """rcParams reset to matplotlib's defaults + deterministic text."""
    with matplotlib.style.context("default", after_reset=True):
        set_font_settings_for_testing()
        set_reproducibility_for_testing()
        matplotlib.rcParams.update({
            "font.family": "DejaVu Sans",
            "mathtext.fontset": "dejavusans",
            "figure.dpi": DPI,
            "savefig.dpi": DPI,
            "axes.unicode_minus": True,
        })
        yield


def render_id():
    return (f"matplotlib={matplotlib.__version__}; "
            f"freetype={ft2font.__freetype_version__}")


# ---------------------------------------------------------------------------
# the figures
# ---------------------------------------------------------------------------

def figure_network():
    return plot_network(paper_network(), one_based=True, figsize=(4.0, 4.0)).figure


def figure_quotient():
    return plot_quotient(paper_network(), one_based=True, figsize=(3.6, 3.6)).figure


def figure_trajectories():
    net = paper_network()
    return plot_trajectories(closed_loop_response(net, DELTA_PATTERN), net=net,
                             one_based=True, figsize=(6.0, 4.2)).figure


def figure_trajectories_long():
    """300 s at the group bound: drawn as per-cluster envelopes."""
    net = paper_network()
    return plot_trajectories(closed_loop_response(net, DELTA_GROUP, t_end=300.0, n_t=3001),
                             net=net, one_based=True, figsize=(7.0, 4.2)).figure


def figure_cluster_stats():
    """A reduced response (simulate's outputs="cluster_stats"): cluster
    means with mean +- spread bands, from an independent response."""
    net = paper_network()
    r = closed_loop_response(net, DELTA_PATTERN, t_end=30.0, n_t=601)
    return plot_trajectories(stand_in(r, net, "cluster_stats"), one_based=True,
                             figsize=(6.0, 4.2)).figure


def figure_separation():
    net = paper_network()
    A, B = harmonic_oscillator()
    rate = -max(np.linalg.eigvals(A - DELTA_GROUP * 0.2 * B @ K_OSC).real)
    return plot_cluster_separation(
        closed_loop_response(net, DELTA_GROUP, t_end=300.0, n_t=3001), net=net,
        one_based=True, rates={"inter-cluster modes": rate}, figsize=(6.4, 3.6)).figure


def figure_consensus_groups():
    net = paper_network()
    cg = consensus_groups(closed_loop_response(net, DELTA_PATTERN, t_end=40.0, n_t=401), net)
    return plot_consensus_groups(cg, net=net, one_based=True, figsize=(4.4, 4.0)).figure


def figure_spectrum():
    A, B = harmonic_oscillator()
    return plot_spectrum(paper_network(), delta=DELTA_PATTERN, A=A, B=B, K=K_OSC,
                         figsize=(8.0, 3.4)).figure


FIGURES = {
    "network": figure_network,
    "quotient": figure_quotient,
    "trajectories": figure_trajectories,
    "trajectories_long": figure_trajectories_long,
    "cluster_stats": figure_cluster_stats,
    "separation": figure_separation,
    "consensus_groups": figure_consensus_groups,
    "spectrum": figure_spectrum,
}


def save_figure(fig, path):
    fig.savefig(path, dpi=DPI, metadata={RENDER_KEY: render_id()})
    plt.close(fig)


def render(name, path):
    with fixed_style():
        save_figure(FIGURES[name](), path)


def regenerate_baselines():
    BASELINE_DIR.mkdir(exist_ok=True)
    for name in FIGURES:
        render(name, BASELINE_DIR / f"{name}.png")
        print(f"wrote {BASELINE_DIR / f'{name}.png'} ({render_id()})")


def baseline(name):
    """Path of the baseline and the versions that rendered it."""
    from PIL import Image

    path = BASELINE_DIR / f"{name}.png"
    if not path.exists():
        pytest.fail(f"missing baseline {path}; create it with "
                    f"`python -m tests.plotting.test_plot_images --regenerate`")
    with Image.open(path) as im:
        return path, im.text.get(RENDER_KEY)


def _pinned_in_pyproject():
    text = PYPROJECT.read_text()
    extra = re.search(r"^test\s*=\s*\[(.*?)\]", text, re.M | re.S).group(1)
    return re.search(r'"matplotlib==([^"]+)"', extra).group(1)


# ---------------------------------------------------------------------------
# tests
# ---------------------------------------------------------------------------

def test_renderer_is_the_pinned_one():
    """The test extra pins matplotlib (and with it FreeType), the baselines
    were rendered with it, and it is the one running."""
    assert _pinned_in_pyproject() == PINNED
    for name in FIGURES:
        _, recorded = baseline(name)
        assert recorded == f"matplotlib={PINNED}; freetype={PINNED_FREETYPE}", name
    assert render_id() == f"matplotlib={PINNED}; freetype={PINNED_FREETYPE}", (
        f"running {render_id()}; the image baselines need the test extra's "
        f"matplotlib=={PINNED}: pip install -e '.[test]'")


@pytest.mark.parametrize("name", list(FIGURES))
def test_image_regression(name, tmp_path):
    if REGENERATE:
        BASELINE_DIR.mkdir(exist_ok=True)
        render(name, BASELINE_DIR / f"{name}.png")
        pytest.skip(f"regenerated baseline/{name}.png")
    expected, recorded = baseline(name)
    actual = tmp_path / f"{name}.png"
    render(name, actual)
    result = compare_images(str(expected), str(actual), tol=IMAGE_TOL)
    assert result is None, (f"{result}\nbaseline rendered with {recorded}, running "
                            f"{render_id()}")


def test_image_comparison_detects_a_moved_line(tmp_path):
    """The tolerance is tight enough to see one of 20 lines move by 0.5 %."""
    if REGENERATE:
        pytest.skip("regenerating")
    expected, _ = baseline("trajectories")
    with fixed_style():
        fig = figure_trajectories()
        ln = fig.axes[0].get_lines()[4]
        y = np.asarray(ln.get_ydata())
        ln.set_ydata(y + 0.005 * np.ptp(y))
        save_figure(fig, tmp_path / "moved.png")
    result = compare_images(str(expected), str(tmp_path / "moved.png"), tol=IMAGE_TOL)
    assert result is not None and "RMS" in result
    rms = float(re.search(r"RMS Value: ([0-9.]+)", result).group(1))
    assert rms > 3 * IMAGE_TOL


if __name__ == "__main__":
    if "--regenerate" in sys.argv[1:]:
        regenerate_baselines()
    else:
        print(__doc__)
        sys.exit(2)
