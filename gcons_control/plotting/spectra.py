"""Spectra and modes: the eigenvalues of L, L_G, L-hat and the closed-loop poles.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under
Nonnegative Directed Graphs", Lemma 2, eqs. (17), (23), Theorems 1 and 3.
"""

from collections.abc import Mapping
from functools import lru_cache

import numpy as np

from ..exceptions import ParameterError, ParameterTypeError
from .._validation import check_delta, check_int, check_system
from ._figure import (ConsensusPlot, axes_array, figure_and_axes, legend_loc_of, line_array,
                      place_legend, set_title, single_axes, symmetric_imaginary_axis)

__all__ = ["plot_spectrum", "plot_modal_poles", "plot_port_root_locus"]

#: Marker style of each spectrum (independent of the active property cycle).
_SPECTRUM_STYLE = {
    "laplacian": dict(marker="o", markersize=11, markerfacecolor="none",
                      markeredgecolor="0.15", markeredgewidth=1.1),
    "quotient": dict(marker="s", markersize=5, markerfacecolor="tab:red",
                     markeredgecolor="tab:red"),
    "reduced": dict(marker="x", markersize=7, markeredgecolor="tab:blue",
                    markeredgewidth=1.5),
}
_POLE_STYLE = (
    dict(marker="x", markersize=7, markeredgecolor="tab:blue", markeredgewidth=1.5),
    dict(marker="s", markersize=6, markerfacecolor="none",
         markeredgecolor="tab:red", markeredgewidth=1.1),
    dict(marker="^", markersize=6, markerfacecolor="none",
         markeredgecolor="tab:green", markeredgewidth=1.1),
    dict(marker="D", markersize=5, markerfacecolor="none",
         markeredgecolor="tab:purple", markeredgewidth=1.1),
)


@lru_cache(maxsize=None)
def _mathtext_ok(s):
    """Whether this matplotlib's mathtext renders ``s``."""
    from matplotlib.mathtext import MathTextParser

    try:
        MathTextParser("path").parse(s)
    except Exception:
        return False
    return True


def _pole_sets(poles):
    """Precomputed poles as a list of (label, complex array)."""
    if isinstance(poles, Mapping):
        return [(str(k), np.asarray(v, dtype=complex).ravel()) for k, v in poles.items()]
    if hasattr(poles, "all_poles"):
        return [(f"{getattr(poles, 'modes', 'all')} modes",
                 np.asarray(poles.all_poles(), dtype=complex).ravel())]
    if isinstance(poles, (list, tuple)) and poles and all(hasattr(p, "all_poles") for p in poles):
        return [s for p in poles for s in _pole_sets(p)]
    return [("poles", np.asarray(poles, dtype=complex).ravel())]


def _pole_markers(ax, sets, lines):
    """One marker set (a Line2D, also appended to ``lines``) per ``(label, poles)``."""
    out = [ax.plot(p.real, p.imag, linestyle="none", label=label,
                   **_POLE_STYLE[k % len(_POLE_STYLE)])[0] for k, (label, p) in enumerate(sets)]
    lines += out
    return out


def _mode_poles(A, B, K, delta, eigenvalues):
    """Concatenated ``eig(A - delta * lam * B K)`` over ``eigenvalues``."""
    BK = B @ K
    out = [np.linalg.eigvals(A - delta * lam * BK) for lam in eigenvalues]
    return np.concatenate(out) if out else np.zeros(0, complex)


def plot_spectrum(net, ax=None, *, delta=None, A=None, B=None, K=None, agent=None,
                  poles=None, title=None, legend_loc=None, figsize=None):
    r"""Eigenvalues of L, L_G and L-hat, and (optionally) the closed-loop poles.

    Left: ``sigma(L)`` (circles), ``sigma(L_G)`` (squares), ``sigma(L-hat)`` (crosses;
    Lemma 2), lines at ``min Re lambda(L-hat)`` (17), ``lambda_underline`` (23) and
    ``1 / (2 delta)``.  Right, with ``A, B, K, delta`` (or ``poles``): the poles of
    ``A - delta lambda B K`` over ``sigma(L-hat)`` and ``sigma(L_G)``, the spectrum of (4).

    Parameters
    ----------
    net : ClusteredNetwork
        Without Assumption 1 only ``sigma(L)`` and ``lambda_underline``.
    ax : Axes or sequence of Axes, optional
        One axes, or two with the pole panel; new panels when None.
    delta : float, optional
        Coupling strength.
    A, B, K : array_like, optional
        Agent dynamics (n x n, n x m) and gain (m x n).
    agent : control.StateSpace, control.TransferFunction or AgentPort, optional
        Instead of ``A, B, K``: an agent with its network port
        (:func:`gcons_control.agent_port`).
    poles : array_like, mapping or ModalStability, optional
        Precomputed poles for the right panel: an array, ``{legend label:
        poles}``, or objects with ``all_poles()``; overrides ``A, B, K``.
    title : str, optional
        Figure title (axes title of a single panel).
    legend_loc : str, int or bool, optional
        Default ``"best"``; False: no legends.
    figsize : (float, float), optional

    Returns
    -------
    ConsensusPlot
        ``artists``: ``"laplacian"``, ``"quotient"``, ``"reduced"`` (markers: xdata real
        parts, ydata imaginary parts), ``"min_re_reduced"``, ``"lambda_underline"``,
        ``"half_inverse_delta"`` (vertical lines) and ``"poles"`` (list of Line2D).

    Raises
    ------
    ParameterError
        Some but not all of ``A``, ``B``, ``K``, ``delta``; wrong number of axes.
    DimensionError
        ``A``, ``B``, ``K`` of inconsistent shapes.
    DenseTooLargeError
        The network is too large for dense eigenvalues.

    See Also
    --------
    plot_modal_poles, gcons_control.graph.spectral.lambda_underline

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import numpy as np
    >>> from gcons_control import paper_network, harmonic_oscillator
    >>> from gcons_control.plotting import plot_spectrum
    >>> A, B = harmonic_oscillator(); K = np.array([[0.41421356, 1.35219345]])
    >>> out = plot_spectrum(paper_network(), delta=2.5, A=A, B=B, K=K)
    >>> round(out.artists["lambda_underline"].get_xdata()[0], 4)
    0.2
    >>> sum(len(p.get_xdata()) for p in out.artists["poles"])     # 2 x 10
    20
    >>> plt.close(out.figure)
    """
    from ..graph import spectral

    if agent is not None:
        from ..protocol.agent import agent_port

        if any(v is not None for v in (A, B, K)):
            raise ParameterError("pass either agent or A, B, K, not both")
        port = agent_port(agent)
        A, B, K = port.A, port.B_w, port.C_z
    abk = [v is not None for v in (A, B, K)]
    if poles is None and any(abk):
        if not all(abk) or delta is None:
            missing = [n for n, v in zip(("A", "B", "K", "delta"), (A, B, K, delta)) if v is None]
            raise ParameterError(f"the pole panel needs A, B, K and delta; missing: "
                             f"{', '.join(missing)}")
        A, B, K = check_system(A, B, K)
    if delta is not None:
        delta = check_delta(delta)
    loc = legend_loc_of(legend_loc, title, "best")
    pole_panel = poles is not None or all(abk)
    npanel = 2 if pole_panel else 1
    if ax is not None:
        axs = axes_array(ax, npanel, "plot_spectrum" + (" with poles" if pole_panel else ""))

    # --- everything computed before anything is drawn
    equitable = net.is_equitable()
    sets = [("laplacian", r"$\sigma(L)$", spectral.eigenvalues(net))]
    if equitable:
        sets += [("quotient", r"$\sigma(L_G)$", spectral.eigenvalues(net, "quotient")),
                 ("reduced", r"$\sigma(\hat{L})$", spectral.eigenvalues(net, "reduced"))]
    spectra = {key: ev for key, _, ev in sets}
    lam_label = (r"$\underline{\lambda}$" if _mathtext_ok(r"$\underline{\lambda}$")
                 else r"$\lambda_{\min}$")
    vlines = []
    if equitable:
        mu = float(spectral.min_re_reduced_eigenvalue(net))
        if np.isfinite(mu):
            vlines.append(("min_re_reduced", mu,
                           rf"$\min\,\mathrm{{Re}}\,\lambda(\hat{{L}}) = {mu:.4g}$",
                           dict(linestyle="--", color="tab:blue")))
    lu = float(spectral.lambda_underline(net))
    if np.isfinite(lu):
        vlines.append(("lambda_underline", lu, f"{lam_label[:-1]} = {lu:.4g}$",
                       dict(linestyle=":", color="tab:red")))
    if delta is not None:
        vlines.append(("half_inverse_delta", 1 / (2 * delta),
                       rf"$1/(2\delta) = {1 / (2 * delta):.4g}$",
                       dict(linestyle="-.", color="0.45")))
    labels = {key: r"$\lambda \in " + label[1:] for key, label, _ in sets}
    psets = (_pole_sets(poles) if poles is not None else
             [(labels[k], _mode_poles(A, B, K, delta, spectra[k]))
              for k in (("reduced", "quotient") if equitable else ("laplacian",))]
             if pole_panel else [])

    # --- drawing
    fig, axs = figure_and_axes(ax, 1, npanel, figsize or (4.6 * npanel, 3.8),
                               "plot_spectrum")
    lines = line_array(axs.shape)
    artists = {}
    a0 = axs[0, 0]
    for key, label, ev in sets:
        (ln,) = a0.plot(ev.real, ev.imag, linestyle="none", label=label,
                        **_SPECTRUM_STYLE[key])
        lines[0, 0].append(ln)
        artists[key] = ln
    for key, x, label, style in vlines:
        ln = a0.axvline(x, linewidth=1.0, label=label,
                        zorder=0.9 if key == "half_inverse_delta" else 1, **style)
        lines[0, 0].append(ln)
        artists[key] = ln
    for a in axs.flat:
        a.axhline(0.0, color="0.75", linewidth=0.6, zorder=0)
        a.axvline(0.0, color="0.75", linewidth=0.6, zorder=0)
    symmetric_imaginary_axis(a0, np.concatenate([ev for _, _, ev in sets]))
    a0.set_xlabel(r"$\mathrm{Re}\,\lambda$")
    a0.set_ylabel(r"$\mathrm{Im}\,\lambda$")
    set_title(fig, axs, title, "Laplacian spectra")
    legs = np.full(axs.shape, None, dtype=object)
    if loc is not None:
        legs[0, 0] = place_legend(a0, loc, fontsize="x-small")
    if pole_panel:
        a1 = axs[0, 1]
        artists["poles"] = _pole_markers(a1, psets, lines[0, 1])
        symmetric_imaginary_axis(a1, np.concatenate([p for _, p in psets]))
        a1.set_xlabel(r"$\mathrm{Re}\,s$")
        a1.set_ylabel(r"$\mathrm{Im}\,s$")
        a1.set_title(r"poles of $A - \delta\lambda BK$"
                     + ("" if delta is None else rf", $\delta = {delta:.4g}$"))
        if loc is not None:
            legs[0, 1] = place_legend(a1, loc, fontsize="x-small")
    leg = (legs if npanel > 1 else legs[0, 0]) if loc is not None else None
    return ConsensusPlot(lines, axs, fig, leg, artists=artists)


def plot_modal_poles(result, ax=None, *, max_modes=8, title=None, legend_loc=None,
                     figsize=None):
    r"""Poles of ``A - delta lambda BK`` per mode, from :func:`modal_stability`.

    One marker set per mode (the ``max_modes - 1`` least stable on their
    own, the rest together) and a vertical line at the spectral abscissa.

    Parameters
    ----------
    result : ModalStability
        From :func:`gcons_control.protocol.modal.modal_stability`.
    ax : Axes, optional
    max_modes : int
        Modes drawn with a legend entry of their own.
    title, legend_loc, figsize
        As in :func:`plot_spectrum` (default title: the verdict).

    Returns
    -------
    ConsensusPlot
        ``artists["modes"]`` (one Line2D per marker set) and ``artists["abscissa"]``.

    Raises
    ------
    ParameterTypeError
        ``result`` is not a ModalStability, ``max_modes`` not an integer.
    ParameterError
        ``max_modes < 1``.

    See Also
    --------
    plot_spectrum, gcons_control.protocol.modal.modal_stability

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from gcons_control import paper_network, harmonic_oscillator, consensus_gain
    >>> from gcons_control import modal_stability
    >>> A, B = harmonic_oscillator(); K, _, _ = consensus_gain(A, B)
    >>> out = modal_stability(A, B, K, paper_network(), 0.4587).plot()
    >>> sum(len(ln.get_xdata()) for ln in out.artists["modes"])     # 5 modes x 2
    10
    >>> plt.close(out.figure)
    """
    if not hasattr(result, "poles") or not hasattr(result, "abscissas"):
        raise ParameterTypeError("result must be a ModalStability (from modal_stability), got "
                        f"{type(result).__name__}")
    max_modes = check_int(max_modes, "max_modes", minimum=1)
    loc = legend_loc_of(legend_loc, title, "best")
    order = np.argsort(-np.asarray(result.abscissas, dtype=float), kind="stable").tolist()
    k = len(order) if len(order) <= max_modes else max_modes - 1    # modes on their own
    poles = [np.asarray(result.poles[i], dtype=complex).ravel() for i in order]
    pair = np.asarray(result.conjugate_pair)
    sets = []
    for i, p in zip(order[:k], poles):
        lam = complex(result.eigenvalues[i])
        sets.append((f"λ = {lam.real:.4g} ± {abs(lam.imag):.4g}j" if pair[i]
                     else f"λ = {lam.real:.4g}", p))
    if k < len(order):
        sets.append((f"{len(order) - k} more modes", np.concatenate(poles[k:])))
    fig, axs, a, lines = single_axes(ax, figsize or (4.8, 3.8), "plot_modal_poles")
    modes = _pole_markers(a, sets, lines[0, 0])
    a.axhline(0.0, color="0.75", linewidth=0.6, zorder=0)
    a.axvline(0.0, color="0.45", linewidth=0.8, zorder=0)
    artists = {"modes": modes}
    if np.isfinite(result.abscissa):
        ln = a.axvline(result.abscissa, linestyle="--", color="0.3", linewidth=1.0,
                       label=f"abscissa {result.abscissa:.4g}")
        lines[0, 0].append(ln)
        artists["abscissa"] = ln
    allp = np.concatenate([p for _, p in sets]) if sets else np.zeros(0, complex)
    symmetric_imaginary_axis(a, allp)
    a.set_xlabel(r"$\mathrm{Re}\,s$")
    a.set_ylabel(r"$\mathrm{Im}\,s$")
    verdict = "stable" if result.is_stable else "NOT stable"
    set_title(fig, axs, title, f"{result.modes} modes, delta = {result.delta:.4g}: {verdict}")
    leg = place_legend(a, loc, fontsize="x-small") if loc is not None and sets else None
    return ConsensusPlot(lines, axs, fig, leg, artists)


def plot_port_root_locus(result, ax=None, *, title=None, legend_loc=None, figsize=None):
    r"""Root locus of the port loop with the network's real modes on it.

    The branches of `control.root_locus_map` (solid where ``A - k B_w C_z``
    is stable, grey otherwise), the stability boundary and, when
    ``result.delta`` is set, the poles at the gains ``delta lambda`` of the
    real eigenvalues ``lambda`` of L-hat (Theorem 1).

    Parameters
    ----------
    result : PortRootLocus
        From :func:`gcons_control.port_root_locus`.
    ax : Axes, optional
    title, legend_loc, figsize
        As in :func:`plot_spectrum` (default title: the real modes' set).

    Returns
    -------
    ConsensusPlot
        ``artists["stable"]``, ``artists["unstable"]`` (Line2D lists),
        ``artists["modes"]`` (one Line2D per marked mode) and ``artists["boundary"]``.

    Raises
    ------
    ParameterTypeError
        ``result`` is not a PortRootLocus.

    See Also
    --------
    gcons_control.port_root_locus, control.root_locus_plot, plot_modal_poles

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> import gcons_control as gc
    >>> A, B = gc.harmonic_oscillator()
    >>> rl = gc.port_root_locus(A, B, [[-0.5, 1.0]], net=gc.paper_network(), delta=0.5)
    >>> out = rl.plot()
    >>> len(out.artists["modes"]) == rl.eigenvalues.size
    True
    >>> plt.close(out.figure)
    """
    if not hasattr(result, "locus") or not hasattr(result, "stable_gains"):
        raise ParameterTypeError("result must be a PortRootLocus (from port_root_locus), "
                                 f"got {type(result).__name__}")
    loc = legend_loc_of(legend_loc, title, "best")
    gains = np.asarray(result.locus.gains, dtype=float)
    loci = np.asarray(result.locus.loci, dtype=complex)          # (gains, branches)
    inside = result.stable_gains.contains(gains)
    fig, axs, a, lines = single_axes(ax, figsize or (4.8, 3.8), "plot_port_root_locus")
    stable, unstable = [], []
    for b in range(loci.shape[1] if loci.ndim == 2 else 0):
        z = loci[:, b]
        for mask, store, style in ((inside, stable, {"color": "C0", "linewidth": 1.4}),
                                   (~inside, unstable, {"color": "0.6", "linewidth": 0.9,
                                                        "linestyle": ":"})):
            zz = np.where(mask, z, np.nan)
            (ln,) = a.plot(zz.real, zz.imag, **style,
                           label=(("stable gains" if store is stable else "unstable gains")
                                  if b == 0 else None))
            store.append(ln)
            lines[0, 0].append(ln)
    if result.discrete:
        th = np.linspace(0.0, 2 * np.pi, 361)
        (bd,) = a.plot(np.cos(th), np.sin(th), color="0.45", linewidth=0.8, zorder=0)
    else:
        bd = a.axvline(0.0, color="0.45", linewidth=0.8, zorder=0)
    a.axhline(0.0, color="0.75", linewidth=0.6, zorder=0)
    modes = _pole_markers(a, [(rf"$\delta\lambda$, $\lambda$ = {lam:.4g}",
                               np.asarray(p, dtype=complex))
                              for lam, p in zip(result.eigenvalues, result.marked_poles)],
                          lines[0, 0])
    a.set_xlabel("Re")
    a.set_ylabel("Im")
    set_title(fig, axs, title, f"real modes: delta in {result.real_set}"
              if result.eigenvalues.size else None, fontsize="small")
    leg = place_legend(a, loc, fontsize="x-small") if loc is not None else None
    return ConsensusPlot(lines, axs, fig, leg,
                         artists={"stable": stable, "unstable": unstable, "modes": modes,
                                  "boundary": bd})
