"""The consensus region of the protocol (2), beyond the paper's bounds.

The region ``S = {sigma in C : A - sigma BK Hurwitz}`` (Schur in discrete
time) of Li et al.: group consensus holds at ``delta`` iff ``delta
sigma(L-hat)`` lies in ``S`` (the error system (9), Theorem 1).

References
----------
Z. Li, Z. Duan, G. Chen and L. Huang, "Consensus of multiagent systems and
synchronization of complex networks: a unified viewpoint", IEEE Trans.
Circuits Syst. I, 57(1):213-224, 2010.

Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs".
"""

import math
import numbers
import warnings
from dataclasses import dataclass

import numpy as np

import control

from .. import _stability, _tolerances
from .._results import Result, readonly
from .._validation import check_tol, is_discrete
from .agent import agent_arguments
from ..exceptions import ParameterError
from .modal import balanced_modes, mode_states

__all__ = ["ConsensusRegion", "consensus_region"]


@dataclass(frozen=True, eq=False, repr=False)
class ConsensusRegion(Result):
    """The consensus region ``S = {sigma in C : A - sigma BK Hurwitz}`` on a grid.

    Attributes
    ----------
    A, B, K : ndarray
        Read-only copies of the agent model and gain.
    re, im : ndarray
        Grid axes.
    mask, abscissa : ndarray, shape (len(im), len(re))
        ``re[j] + 1j im[i]`` certified in ``S``, and the spectral abscissa
        (radius) there: the verdict of :func:`gcons_control.modal_stability`
        on the mode ``A - sigma BK``.
    uncertain : ndarray of bool, shape (len(im), len(re))
        Points that double precision cannot decide: the mode has an
        eigenvalue within its own error bound of the boundary (as
        ``ModalStability.uncertain``).  Not part of ``mask``.
    boundary, boundary_omega : ndarray
        Points ``sigma`` where ``A - sigma BK`` has an eigenvalue on the
        imaginary axis (unit circle), a curve containing the boundary of ``S``,
        and their frequencies (angles).
    boundary_kind : str
        ``"curve"`` (``n_u = 1``, ordered) or ``"points"``.
    tol : float
        Factor of the eigenvalues' error bounds.
    dt : 0, True or float
        Sampling time; discrete time means the Schur region.
    """

    A: np.ndarray
    B: np.ndarray
    K: np.ndarray
    re: np.ndarray
    im: np.ndarray
    mask: np.ndarray
    uncertain: np.ndarray
    abscissa: np.ndarray
    boundary: np.ndarray
    boundary_omega: np.ndarray
    boundary_kind: str
    tol: float
    dt: object = 0

    _dict_omit = ("abscissa",)
    _dict_add = ("extent",)
    _repr_fields = ("extent", "boundary_kind", "dt")

    @property
    def extent(self):
        """``(re_min, re_max, im_min, im_max)`` of the grid."""
        return (float(self.re[0]), float(self.re[-1]), float(self.im[0]),
                float(self.im[-1]))

    def contains(self, sigma):
        """Certified membership of ``sigma`` (the verdict of ``mask``; an
        undecided point is not a member, with a ``PrecisionWarning``): a bool,
        or a boolean array."""
        s = np.asarray(sigma, dtype=complex)
        out, unc, _ = _region_mask(self.A, self.B, self.K, s.ravel(), self.tol,
                                   is_discrete(self.dt))
        _warn_uncertain("ConsensusRegion.contains", unc, self.dt)
        return bool(out[0]) if s.ndim == 0 else out.reshape(s.shape)

    def __contains__(self, sigma):
        return self.contains(complex(sigma))

    def with_grid(self, extent=None, n=None):
        """The same region on another grid (the boundary is kept)."""
        ext = self.extent if extent is None else extent
        n = (len(self.re), len(self.im)) if n is None else n
        re, im, mask, unc, absc = _grid(self.A, self.B, self.K, ext, n, self.tol,
                                        self.dt)
        _warn_uncertain("ConsensusRegion.with_grid", unc, self.dt)
        return ConsensusRegion(self.A, self.B, self.K, re, im, mask, unc, absc,
                               self.boundary, self.boundary_omega,
                               self.boundary_kind, self.tol, self.dt)

    def __str__(self):
        frac = float(self.mask.mean()) if self.mask.size else 0.0
        e = self.extent
        what = f"Schur, dt = {self.dt}" if is_discrete(self.dt) else "Hurwitz"
        return (f"Consensus region {{sigma : A - sigma*BK {what}}} on "
                f"[{e[0]:.3g}, {e[1]:.3g}] x [{e[2]:.3g}, {e[3]:.3g}]j "
                f"({len(self.re)} x {len(self.im)} grid): {100 * frac:.1f}% "
                f"of the grid inside, {int(np.count_nonzero(self.uncertain))} "
                f"point(s) undecided; boundary: {len(self.boundary)} "
                f"{self.boundary_kind} points")


    def plot(self, ax=None, *, net=None, delta=None, **kwargs):
        """Draw the region (and ``delta`` times the spectra of ``net``): :func:`~gcons_control.plotting.coupling.plot_consensus_region`."""
        from ..plotting.coupling import plot_consensus_region

        return plot_consensus_region(self, ax=ax, net=net, delta=delta, **kwargs)


def _region_scale(A, BK):
    """``2 ||A||_2 / ||BK||_2``, the default window's scale."""
    a, b = np.linalg.norm(A, 2), np.linalg.norm(BK, 2)
    return 2.0 * (a if a > 0 else 1.0) / (b if b > 0 else 1.0)


def _region_mask(A, B, K, sigmas, tol, discrete, chunk=20000):
    """``(stable, uncertain, abscissa)`` of ``A - sigma BK`` for a 1-D array of
    sigma: the three-valued verdict of modal_stability (``mode_states`` in the
    agent's balanced realization)."""
    balanced = balanced_modes(A, B, K, tol, discrete)
    state = np.zeros(sigmas.size, dtype=int)
    absc = np.zeros(sigmas.size)
    for k in range(0, sigmas.size, chunk):
        state[k:k + chunk], absc[k:k + chunk] = mode_states(
            balanced, 1.0, sigmas[k:k + chunk], tol, discrete)
    return state == _stability.STABLE, state == _stability.UNCERTAIN, absc


def _warn_uncertain(who, unc, dt):
    if np.any(unc):
        _stability.warn_undecided(who, f"{int(np.count_nonzero(unc))} point(s) sigma",
                                  "they are left out of the region (see .uncertain)",
                                  discrete=is_discrete(dt))


def _axis(a, b, n):
    """``np.linspace(a, b, n)`` with the point that is 0 in exact arithmetic
    exactly 0 (linspace leaves it at a rounding error of ``max(|a|, |b|)``,
    where the mode ``A - sigma BK`` is ``A`` perturbed below its own error
    bound: undecided, not the mode ``A``)."""
    x = np.linspace(a, b, n)
    k = round(-a * (n - 1) / (b - a)) if a < 0 < b else -1
    if 0 <= k < n and abs(x[k]) <= 4 * n * np.finfo(float).eps * max(-a, b):
        x[k] = 0.0
    return x


def _grid(A, B, K, extent, n, tol, dt):
    try:
        x0, x1, y0, y1 = (float(v) for v in extent)
    except (TypeError, ValueError):
        raise ParameterError("extent must be (re_min, re_max, im_min, im_max), got "
                             f"{extent!r}") from None
    if not (x0 < x1 and y0 < y1) or not all(map(math.isfinite, (x0, x1, y0, y1))):
        raise ParameterError(f"extent must be finite with min < max, got {extent!r}")
    nx, ny = (n, n) if isinstance(n, numbers.Integral) else n
    nx, ny = int(nx), int(ny)
    if nx < 2 or ny < 2:
        raise ParameterError(f"n must be >= 2 points per axis, got {n!r}")
    re, im = _axis(x0, x1, nx), _axis(y0, y1, ny)
    S = re[None, :] + 1j * im[:, None]
    flags, unc, absc = _region_mask(A, B, K, S.ravel(), tol, is_discrete(dt))
    return re, im, flags.reshape(S.shape), unc.reshape(S.shape), absc.reshape(S.shape)


def _default_omega(A, BK):
    """Boundary frequencies relative to the agent's time scale ``||A||_2``."""
    s = float(np.linalg.norm(A, 2)) or float(np.linalg.norm(BK, 2)) or 1.0
    mags = np.abs(np.linalg.eigvals(A))
    nz = mags[mags > np.finfo(float).eps * s]
    lo = 1e-3 * min(s, float(nz.min()) if nz.size else s)
    pos = np.unique(np.concatenate([np.geomspace(lo, 1e3 * s, 1500),
                                    np.linspace(0.0, 10.0 * s, 1501)[1:]]))
    return np.concatenate([-pos[::-1], [0.0], pos])


def _default_theta(A):
    """Boundary angles: the unit circle, refined near the angles of A's eigenvalues."""
    base = np.linspace(-np.pi, np.pi, 4001)
    ang = np.angle(np.linalg.eigvals(A))
    off = np.geomspace(1e-6, 1e-2, 200)
    near = (ang[:, None] + np.concatenate([-off[::-1], off])[None, :]).ravel()
    near = (near + np.pi) % (2 * np.pi) - np.pi
    return np.unique(np.concatenate([base, near, ang]))


def _boundary(A, B, K, omega, discrete=False):
    m = B.shape[1]
    sys = control.ss(A, B, K, np.zeros((m, m)), True if discrete else 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        with np.errstate(all="ignore"):
            pts = np.exp(1j * omega) if discrete else 1j * omega
            G = np.asarray(sys(pts), dtype=complex)
            if m == 1:
                G = G.reshape(-1)
                sig = -1.0 / G
                sig = np.where(np.isfinite(sig), sig, 0.0)   # imaginary pole
                return sig, omega.copy(), "curve"
            G = np.moveaxis(G.reshape(m, m, -1), -1, 0)
            mu = np.linalg.eigvals(np.where(np.isfinite(G), G, 0.0))
            sig = -1.0 / mu
    w = np.repeat(omega, m)
    sig = sig.reshape(-1)
    keep = np.isfinite(sig)
    return sig[keep], w[keep], "points"


def consensus_region(*args, dt=None, extent=None, n=(241, 201), omega=None,
                     tol=None):
    """The consensus region ``{sigma in C : A - sigma BK Hurwitz}`` (Schur in discrete time).

    Each point of a grid is decided as :func:`~gcons_control.modal_stability`
    decides a mode (in the agent's balanced realization, each eigenvalue
    against its own error bound): inside, outside or undecided
    (``.uncertain``).  The curve ``det(j omega I - A + sigma BK) = 0``
    (``e^{j theta}`` in discrete time), which contains the boundary, is
    traced from python-control's frequency response.

    Parameters
    ----------
    agent : control.StateSpace, control.TransferFunction or AgentPort
        The agent, or in its place ``A, B, K``; see :mod:`~gcons_control.protocol.agent`.
    A, B, K : array_like
        Agent model and gain, shapes (n, n), (n, n_u), (n_u, n).
    dt : None, 0, True or float, optional
        Sampling time, python-control's meaning.
    extent : (float, float, float, float), optional
        Grid window ``(re_min, re_max, im_min, im_max)``; default ``(-w, 3 w,
        -2 w, 2 w)``, ``w = 2 ||A||_2 / ||BK||_2``.
    n : int or (int, int), optional
        Grid points along the real and imaginary axes.
    omega : array_like, optional
        Frequencies (discrete time: angles) of the boundary curve.
    tol : float, optional
        Relative factor of each eigenvalue's error bound (default
        ``HURWITZ_RTOL``), as in :func:`~gcons_control.modal_stability`.

    Returns
    -------
    ConsensusRegion
        The grid, the boundary and the membership test ``.contains(sigma)``.

    Raises
    ------
    DimensionError, ParameterError
        Bad arguments, named in the message.

    Warns
    -----
    PrecisionWarning
        When some grid points are undecided in double precision.

    Examples
    --------
    >>> import gcons_control as gc
    >>> A, B = gc.harmonic_oscillator()
    >>> reg = gc.consensus_region(A, B, gc.consensus_gain(A, B)[0], n=21)
    >>> reg.contains(0.01), reg.contains(100.0), reg.contains(0.1 + 3j)
    (True, True, False)

    See Also
    --------
    admissible_coupling, mode_coupling_set
    """
    port, _ = agent_arguments(args, (), "consensus_region", dt=dt, strict_dtype=True)
    A, B, K, dt = port.A, port.B_w, port.C_z, port.dt
    tol = check_tol(tol, "tol", _tolerances.HURWITZ_RTOL)
    discrete = is_discrete(dt)
    BK = B @ K
    if extent is None:
        w = _region_scale(A, BK)
        extent = (-w, 3 * w, -2 * w, 2 * w)
    if omega is None:
        omega = _default_theta(A) if discrete else _default_omega(A, BK)
    else:
        omega = np.asarray(omega, dtype=float).ravel()
        if omega.size == 0 or not np.all(np.isfinite(omega)):
            raise ParameterError("omega must be a nonempty array of finite frequencies")
        omega = np.sort(omega)
    re, im, mask, unc, absc = _grid(A, B, K, extent, n, tol, dt)
    _warn_uncertain("consensus_region", unc, dt)
    sig, w, kind = _boundary(A, B, K, omega, discrete)
    readonly(A, B, K, re, im, mask, unc, absc, sig, w)
    return ConsensusRegion(A, B, K, re, im, mask, unc, absc, sig, w, kind, tol, dt)
