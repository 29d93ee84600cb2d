"""Tests of gcons_control.plotting.spectra: plot_spectrum, plot_modal_poles.

Marker positions are the eigenvalues; the pole panel is compared with the
dense eigenvalues of eq. (4)'s numpy.kron matrix.
"""

import matplotlib.pyplot as plt
import numpy as np
import pytest

from gcons_control import ClusteredNetwork, harmonic_oscillator, paper_network
from gcons_control.exceptions import DimensionError
from gcons_control.graph import spectral
from gcons_control.plotting import plot_modal_poles, plot_spectrum
from tests.plotting.plot_helpers import (
    DELTA_GROUP,
    DELTA_PATTERN,
    K_OSC,
    assert_same_multiset,
)


class TestPlotSpectrum:
    def test_markers_are_the_eigenvalues(self, net):
        out = plot_spectrum(net)
        assert out.axes.shape == (1, 1)
        for key in ("laplacian", "quotient", "reduced"):
            ln = out.artists[key]
            ev = spectral.eigenvalues(net, key)
            np.testing.assert_allclose(ln.get_xdata(), ev.real)
            np.testing.assert_allclose(ln.get_ydata(), ev.imag)
            assert ln.get_linestyle() == "None"
        markers = {out.artists[k].get_marker() for k in ("laplacian", "quotient", "reduced")}
        assert len(markers) == 3
        # Lemma 2: sigma(L) = sigma(L_G) U sigma(L-hat)
        union = np.r_[spectral.eigenvalues(net, "quotient"), spectral.eigenvalues(net, "reduced")]
        assert_same_multiset(union, spectral.eigenvalues(net), atol=1e-9)

    def test_vertical_lines(self, net):
        out = plot_spectrum(net, delta=DELTA_GROUP)
        mu = out.artists["min_re_reduced"]
        lu = out.artists["lambda_underline"]
        hd = out.artists["half_inverse_delta"]
        np.testing.assert_allclose(mu.get_xdata(), [1.0901] * 2, atol=1e-4)
        np.testing.assert_allclose(lu.get_xdata(), [0.2] * 2, atol=1e-12)
        np.testing.assert_allclose(hd.get_xdata(), [1 / (2 * DELTA_GROUP)] * 2)
        texts = [t.get_text() for t in out.legend.get_texts()]
        assert any("Re" in s and "1.09" in s for s in texts)
        assert any("lambda" in s and "0.2" in s for s in texts)
        assert any("delta" in s for s in texts)
        assert "half_inverse_delta" not in plot_spectrum(net).artists

    def test_pole_panel_is_the_closed_loop_spectrum(self, net):
        A, B = harmonic_oscillator()
        out = plot_spectrum(net, delta=DELTA_PATTERN, A=A, B=B, K=K_OSC)
        assert out.axes.shape == (1, 2) and out.legend.shape == (1, 2)
        poles = np.concatenate([np.asarray(ln.get_xdata()) + 1j * np.asarray(ln.get_ydata())
                                for ln in out.artists["poles"]])
        Acl = (np.kron(np.eye(10), A)
               - DELTA_PATTERN * np.kron(np.asarray(net.laplacian), B @ K_OSC))
        # repeated (defective) closed-loop eigenvalues are only accurate to
        # ~sqrt(eps) * scale in the 20 x 20 matrix: match with a tolerance
        assert_same_multiset(poles, np.linalg.eigvals(Acl), atol=1e-5)
        # the group-consensus modes (L-hat) are Hurwitz at this delta
        assert np.max(out.artists["poles"][0].get_xdata()) < 0

    def test_precomputed_poles(self, net):
        out = plot_spectrum(net, poles={"mine": [-1 + 1j, -2]})
        (ln,) = out.artists["poles"]
        assert ln.get_label() == "mine"
        np.testing.assert_allclose(ln.get_xdata(), [-1, -2])
        np.testing.assert_allclose(ln.get_ydata(), [1, 0])
        fig, axs = plt.subplots(1, 2)
        out = plot_spectrum(net, ax=axs, poles=[-1.0, -3.0])
        assert out.figure is fig
        assert len(axs[1].get_lines()) >= 1

    def test_argument_errors(self, net):
        A, B = harmonic_oscillator()
        with pytest.raises(ValueError, match="missing: K"):
            plot_spectrum(net, delta=1.0, A=A, B=B)
        with pytest.raises(ValueError, match="delta"):
            plot_spectrum(net, A=A, B=B, K=K_OSC)
        with pytest.raises(DimensionError, match="Incompatible dimensions of K matrix"):
            plot_spectrum(net, delta=1.0, A=A, B=B, K=[[1.0, 2.0, 3.0]])
        with pytest.raises(ValueError, match="delta .* must be finite and > 0"):
            plot_spectrum(net, delta=-1.0)
        _, ax = plt.subplots()
        with pytest.raises(ValueError, match="needs 2 axes"):
            plot_spectrum(net, ax=ax, delta=1.0, A=A, B=B, K=K_OSC)

    def test_not_equitable_network(self):
        W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [1, 0, 0, 1], [0, 0, 1, 0]], float)
        net = ClusteredNetwork(W, [[0, 1], [2, 3]])
        assert not net.is_equitable()
        out = plot_spectrum(net)
        assert set(out.artists) == {"laplacian", "lambda_underline"}



def test_modal_stability_plot_draws_every_pole():
    from gcons_control import consensus_gain, modal_stability

    A, B = harmonic_oscillator()
    K, _, _ = consensus_gain(A, B)
    ms = modal_stability(A, B, K, paper_network(), 0.4587)
    out = ms.plot()
    try:
        drawn = np.concatenate([ln.get_xdata() + 1j * ln.get_ydata()
                                for ln in out.artists["modes"]])
        expected = np.concatenate([np.asarray(p).ravel() for p in ms.poles])
        np.testing.assert_allclose(np.sort_complex(drawn), np.sort_complex(expected))
        assert out.artists["abscissa"].get_xdata()[0] == pytest.approx(ms.abscissa)
        labels = [t.get_text() for t in out.legend.get_texts()]
        assert len(labels) == ms.n_modes + 1                   # modes + abscissa
        assert "stable" in out.axes[0, 0].get_title()
    finally:
        plt.close(out.figure)
    out = plot_modal_poles(ms, max_modes=2)                    # the rest grouped
    try:
        assert len(out.artists["modes"]) == 2
        assert sum(len(ln.get_xdata()) for ln in out.artists["modes"]) == expected.size
    finally:
        plt.close(out.figure)
    with pytest.raises(TypeError, match="ModalStability"):
        plot_modal_poles(np.zeros(3))
