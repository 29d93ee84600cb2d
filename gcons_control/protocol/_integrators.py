"""Integrators of the closed loop (4) on the Kronecker operator (private).

:func:`krylov_run` is a restarted Arnoldi exponential integrator with the a
posteriori error estimate of Saad (1992), the input handled by the
augmented-matrix trick of Sidje (1998, ``phiv``); :func:`recursion_run` is
the exact discrete-time recursion.  Both feed an output reducer block by
block; the input is linear between grid points, as in
``control.forced_response``.

References
----------
Y. Saad, "Analysis of some Krylov subspace approximations to the matrix
exponential operator", SIAM J. Numer. Anal. 29 (1992); R. B. Sidje,
"Expokit", ACM TOMS 24 (1998).
"""

import numpy as np
import scipy.linalg

from .. import _tolerances
from .._tolerances import EPS
from ..exceptions import ConvergenceError

__all__ = []

#: At most this many states are materialized at once (32 MB).
CHUNK_NUMBERS = 2**22

#: Dimensions at which an Arnoldi process with a known target step asks
#: whether its basis is already enough (:func:`_arnoldi`'s ``stop``).
_STOP_CHECKS = frozenset((4, 6, 9, 13, 18, 24, 30, 40, 50))


def _arnoldi(apply_flat, v, m, anorm, stop=None, breakdown=True):
    """Arnoldi with classical Gram-Schmidt and selective reorthogonalization.

    Returns ``(V, H, h_next, beta, v_next)``, ``V`` orthonormal rows; the basis
    ends early at a (near) breakdown, ``||p|| <= BREAKDOWN_RTOL * anorm`` (with
    ``breakdown``; relative to ``||M||``, so scaling ``v`` changes nothing), or
    when ``stop(H, h_next, beta, v_next)`` says so at :data:`_STOP_CHECKS`.
    """
    N = v.size
    beta = float(np.linalg.norm(v))
    V = np.empty((m + 1, N))
    H = np.zeros((m + 1, m))
    V[0] = v / beta
    for k in range(m):
        p = apply_flat(V[k])
        p0 = float(np.linalg.norm(p))
        Vk = V[:k + 1]
        h = Vk @ p
        p -= h @ Vk
        pn = float(np.linalg.norm(p))
        if pn < 0.7 * p0:                       # "twice is enough"
            h2 = Vk @ p
            p -= h2 @ Vk
            h += h2
            pn = float(np.linalg.norm(p))
        H[:k + 1, k] = h
        if pn == 0.0:                           # invariant subspace: exact
            return V[:k + 1], H[:k + 1, :k + 1], 0.0, beta, None
        H[k + 1, k] = pn
        V[k + 1] = p / pn
        if breakdown and k + 1 < m and pn <= _tolerances.BREAKDOWN_RTOL * anorm:
            return V[:k + 1], H[:k + 1, :k + 1], pn, beta, V[k + 1]
        if stop is not None and k + 1 < m and k + 1 in _STOP_CHECKS \
                and stop(H[:k + 1, :k + 1], pn, beta, V[k + 1]):
            return V[:k + 1], H[:k + 1, :k + 1], pn, beta, V[k + 1]
    return V[:m], H[:m, :m], float(H[m, m - 1]), beta, V[m]


def _augmented_expm(H, taus):
    """``expm`` of ``[[tau H, tau e1, 0], [0, 0, tau], [0, 0, 0]]`` per tau (phi_1, phi_2 columns)."""
    taus = np.atleast_1d(np.asarray(taus, dtype=float))
    m = H.shape[0]
    Aug = np.zeros((taus.size, m + 2, m + 2))
    Aug[:, :m, :m] = taus[:, None, None] * H[None]
    Aug[:, 0, m] = taus
    Aug[:, m, m + 1] = taus
    return scipy.linalg.expm(Aug)


def _krylov_solution_and_error(H, h_next, beta, taus, avnorm=0.0):
    """``beta e^{tau H} e1`` ((m, k)) and the error estimates ((k,)) of :class:`_ReducedExp`."""
    m = H.shape[0]
    E = _augmented_expm(H, taus)
    err = beta * h_next * (np.abs(E[:, m - 1, m]) + avnorm * np.abs(E[:, m - 1, m + 1]))
    return beta * E[:, :m, 0].T, err


def _estimate_floor(H, h_next, beta, taus, avnorm=0.0):
    """The round-off level of the estimates of :func:`_krylov_solution_and_error`."""
    m = H.shape[0]
    E = np.abs(_augmented_expm(H, taus))
    size = E[:, :m, m].max(axis=1) + avnorm * E[:, :m, m + 1].max(axis=1)
    return beta * h_next * EPS * size


class _ReducedExp:
    """``beta e^{tau H} e1`` and its error estimate for many ``tau`` at once.

    The estimate is the first two terms of Saad's (1992, Theorem 5.1) error
    series, ``beta h_{m+1,m} (tau |e_m^T phi_1(tau H) e1| + avnorm tau^2 |e_m^T
    phi_2(tau H) e1|)``; the second term matters for stiff operators.  A
    well-conditioned ``H`` is handled by one eigendecomposition, else by a
    batched ``expm`` of the augmented matrix.
    """

    def __init__(self, H, h_next, beta, rtol, avnorm=0.0):
        self.H, self.h_next, self.beta, self.avnorm = H, h_next, beta, avnorm
        self.eig = None
        try:
            mu, W = np.linalg.eig(H)
            c = np.linalg.solve(W, np.eye(H.shape[0], 1)[:, 0].astype(complex))
            if (np.linalg.cond(W) * EPS <= _tolerances.KRYLOV_EIG_SAFETY * rtol
                    and np.all(np.isfinite(c))):
                self.eig = (mu, W, c)
        except np.linalg.LinAlgError:  # pragma: no cover - defective H
            self.eig = None

    def _phis(self, taus):
        """``(W, phi_1(z), phi_2(z), c tau)`` for ``z = mu tau`` (series near 0)."""
        mu, W, c = self.eig
        z = np.outer(mu, taus)                               # (m, k)
        small = np.abs(z) < 1e-3
        zs = np.where(small, 1.0, z)
        phi1 = np.where(small, 1.0 + z / 2.0 + z * z / 6.0, np.expm1(zs) / zs)
        phi2 = np.where(small, 0.5 + z / 6.0 + z * z / 24.0, (phi1 - 1.0) / zs)
        return W, phi1, phi2, c[:, None] * taus[None, :]

    def error(self, taus):
        taus = np.atleast_1d(np.asarray(taus, dtype=float))
        if self.h_next == 0.0:
            return np.zeros(taus.size)
        if self.eig is None:
            return _krylov_solution_and_error(self.H, self.h_next, self.beta, taus,
                                              self.avnorm)[1]
        W, phi1, phi2, ct = self._phis(taus)
        first = np.abs(W[-1] @ (phi1 * ct))
        second = np.abs(W[-1] @ (phi2 * ct * taus[None, :]))
        return self.beta * self.h_next * (first + self.avnorm * second)

    def floor(self, taus):
        """The round-off level of :meth:`error`: below it the error is not resolved."""
        taus = np.atleast_1d(np.asarray(taus, dtype=float))
        if self.h_next == 0.0:
            return np.zeros(taus.size)
        if self.eig is None:
            return _estimate_floor(self.H, self.h_next, self.beta, taus, self.avnorm)
        W, phi1, phi2, ct = self._phis(taus)
        ct = np.abs(ct)
        aw = np.abs(W[-1])
        size = aw @ (np.abs(phi1) * ct) + self.avnorm * (aw @ (np.abs(phi2) * ct * taus[None, :]))
        return self.beta * self.h_next * EPS * size

    def accepts(self, taus, rate):
        """Whether each estimate is at most ``rate * tau * max(||v||, ||x(t_now + tau)||)`` or its round-off floor."""
        taus = np.atleast_1d(np.asarray(taus, dtype=float))
        with np.errstate(over="ignore", invalid="ignore"):
            err = self.error(taus)
            good = err <= rate * taus * self.beta
            rest = np.flatnonzero(~good & np.isfinite(err))
            if rest.size:
                reach = np.linalg.norm(self.solution(taus[rest]), axis=0)
                fine = np.isfinite(reach)
                ok = fine & (err[rest] <= rate * taus[rest] * reach)
                left = ~ok & fine
                if left.any():
                    ok[left] = err[rest][left] <= self.floor(taus[rest][left])
                good[rest] = ok
        return good

    def solution(self, taus):
        """(m, k) array of ``beta e^{tau_i H} e1``."""
        taus = np.atleast_1d(np.asarray(taus, dtype=float))
        if self.eig is None:
            return _krylov_solution_and_error(self.H, self.h_next, self.beta, taus,
                                              self.avnorm)[0]
        mu, W, c = self.eig
        Y = W @ (np.exp(np.outer(mu, taus)) * c[:, None])
        return self.beta * Y.real


class Forcing:
    """The input term ``B_cl u(t)``, linear between the grid points (flat, in the integrators' order)."""

    def __init__(self, inputs, U, t, order):
        self.inputs, self.U, self.t, self.order = inputs, U, np.asarray(t, float), order
        self.slopes = np.diff(U, axis=1) / np.diff(self.t)[None, :]      # (m, T-1)

    def at(self, cols):
        """``B_cl u(t_c)`` at grid columns ``cols`` (a slice): (L, n, k)."""
        return self.inputs.forcing(self.U[:, cols])[self.order]

    def _flat(self, u):
        return self.inputs.forcing(u[:, None])[self.order, :, 0].reshape(-1)

    def value(self, tt, i):
        """Flat ``B_cl u(tt)`` for ``t[i] <= tt <= t[i + 1]``."""
        return self._flat(self.U[:, i] + (tt - self.t[i]) * self.slopes[:, i])

    def slope(self, i):
        """Flat ``B_cl du/dt`` on interval ``i``."""
        return self._flat(self.slopes[:, i])

    def segments(self):
        """Runs ``(j, e)`` of grid indices with one slope: one polynomial on ``[t[j - 1], t[e]]``."""
        T = self.t.size
        if T < 2:
            return []
        same = np.all(self.slopes[:, 1:] == self.slopes[:, :-1], axis=0)   # (T-2,)
        cut = np.flatnonzero(~same) + 1                 # interval indices starting a run
        starts = np.r_[0, cut]
        ends = np.r_[cut, T - 1]
        return [(int(a) + 1, int(b)) for a, b in zip(starts, ends)]

    def zero_on(self, j, e):
        """True when ``u = 0`` on ``[t[j - 1], t[e]]``."""
        return not np.any(self.U[:, j - 1:e + 1])


def _augmented(f0, f1, tau):
    """The input scale ``eta`` that balances ``[x; eta tau; eta]`` on a run of length ``tau``."""
    eta = float(np.linalg.norm(f0)) * tau + 0.5 * float(np.linalg.norm(f1)) * tau * tau
    return eta if eta > 0 else 1.0


class _Krylov:
    """The restarted Krylov integrator over one time grid."""

    def __init__(self, op, t, out, rtol, m, stats, bar):
        self.op, self.t, self.out, self.rtol, self.stats, self.bar = op, t, out, rtol, stats, bar
        self.L, self.n = op.n_agents, op.n_states
        self.N = self.L * self.n
        self.m = min(m, self.N + 2)
        self.span = t[-1] - t[0]
        self.anorm = op.onenorm_bound()
        self.chunk = max(1, CHUNK_NUMBERS // self.N)
        self.prev = 8

    def apply(self, x):
        return self.op.apply(x.reshape(self.L, self.n)).reshape(-1)

    def plain(self, x, j, e, t_now):
        """Advance ``x' = M x`` from ``t_now`` through grid points ``j..e``."""
        if not x.any():
            zeros = np.zeros((self.L, self.n, min(self.chunk, e - j + 1)))
            for c0 in range(j, e + 1, self.chunk):
                self.out.add(zeros[:, :, :min(self.chunk, e + 1 - c0)], c0)
            self.bar.update(e - j + 1)
            return e + 1, self.t[e], x
        return self.window(self.apply, x, self.anorm, j, e, t_now, None)

    def forced(self, x, f0, f1, j, e, t_now):
        """Advance ``x' = M x + f0 + (t - t_now) f1`` through ``j..e`` (the augmented system)."""
        N = self.N
        eta = _augmented(f0, f1, self.t[e] - t_now)
        g1, g0 = f1 / eta, f0 / eta

        def apply(z):
            return np.concatenate([self.apply(z[:N]) + g1 * z[N] + g0 * z[N + 1],
                                   [z[N + 1], 0.0]])

        anorm = self.anorm + float(np.abs(g1).sum() + np.abs(g0).sum()) + 1.0
        v = np.concatenate([x, [0.0, eta]])
        return self.window(apply, v, anorm, j, e, t_now, self.t[e] - t_now)

    def _accepted(self, red, j, e, t_now, rate):
        """The number of grid points from ``j`` whose error estimate is accepted."""
        t, avail = self.t, e - j + 1
        if red.eig is not None or red.h_next == 0.0:
            # vectorized look-ahead, doubled while every point passes
            n_ok, look = 0, max(8, 2 * self.prev)
            while True:
                hi = min(avail, n_ok + look)
                taus = t[j + n_ok:j + hi] - t_now
                good = red.accepts(taus, rate)
                if not good.all():
                    n_ok += int(np.argmin(good))
                    break
                n_ok = hi
                if hi == avail:
                    break
                look *= 2
            self.prev = max(1, n_ok)
            return n_ok
        # scalar errors (one small expm each): doubling, then bisection
        def ok(c):
            return bool(red.accepts([t[j + c - 1] - t_now], rate)[0])

        n_ok, step, hi = 0, 1, None
        while n_ok < avail:
            cand = min(avail, n_ok + step)
            if ok(cand):
                n_ok, step = cand, 2 * step
            else:
                hi = cand
                break
        if hi is not None:
            lo = n_ok
            while hi - lo > 1:
                mid = (lo + hi) // 2
                lo, hi = (mid, hi) if ok(mid) else (lo, mid)
            n_ok = lo
        return n_ok

    def _emit(self, Vx, red_or_Y, j, last, t_now):
        """Feed the output times ``j..last`` of a window; returns the state at ``t[last]``."""
        t, out = self.t, self.out
        sol = (lambda a, b: red_or_Y) if isinstance(red_or_Y, np.ndarray) \
            else (lambda a, b: red_or_Y.solution(t[a:b] - t_now))
        if out.linear:
            Y = sol(j, last + 1)
            out.add_projected(out.project(Vx), Y, j)
            x = Vx.T @ Y[:, -1]
        else:
            for c0 in range(j, last + 1, self.chunk):
                c1 = min(last + 1, c0 + self.chunk)
                S = (Vx.T @ sol(c0, c1)).reshape(self.L, self.n, c1 - c0)
                out.add(S, c0)
            x = S[:, :, -1].reshape(-1).copy()
        self.bar.update(last - j + 1)
        return x

    def window(self, apply, v, anorm, j, e, t_now, target, breakdown=True):
        """One Arnoldi basis at ``v``; emit the grid points it reaches, return ``(j, t_now, x)``."""
        N, rtol = self.N, self.rtol
        stop, met = None, {}
        if target is not None and target > 0:
            def stop(H, h_next, beta, v_next):
                av = float(np.linalg.norm(apply(v_next)))
                self.stats["matvecs"] += 1
                y, err = _krylov_solution_and_error(H, h_next, beta, target, av)
                reach = float(np.linalg.norm(y[:, 0]))
                if err[0] <= rtol * max(beta, reach) * target / self.span:
                    met["y"] = y
                    return True
                return False
        V, H, h_next, beta, v_next = _arnoldi(apply, v, self.m, anorm, stop, breakdown)
        self.stats["matvecs"] += V.shape[0]
        self.stats["restarts"] += 1
        if "y" in met and met["y"].shape[0] == V.shape[0] and j == e:
            return e + 1, self.t[e], self._emit(V[:, :N], met["y"], j, e, t_now)
        avnorm = 0.0
        if v_next is not None and h_next > 0:
            avnorm = float(np.linalg.norm(apply(v_next)))
            self.stats["matvecs"] += 1
        red = _ReducedExp(H, h_next, beta, rtol, avnorm)
        self.stats["eig_windows"] += red.eig is not None
        # allowed local error: rtol per unit time of the horizon, relative
        # to the larger of |v| and the state reached
        rate = rtol / self.span
        n_ok = self._accepted(red, j, e, t_now, rate)
        t = self.t
        if n_ok == 0 and breakdown and h_next > 0 and V.shape[0] < self.m:
            # the early end of the basis left too large a residual: the
            # whole basis
            return self.window(apply, v, anorm, j, e, t_now, target, breakdown=False)
        if n_ok >= 1:
            last = j + n_ok - 1
            return last + 1, t[last], self._emit(V[:, :N], red, j, last, t_now)
        # even the next output time is too far: take an internal sub-step
        tau = t[j] - t_now
        for _ in range(60):
            tau *= 0.5
            if red.accepts([tau], rate)[0]:
                break
        else:  # pragma: no cover - pathological
            raise ConvergenceError(
                "the Krylov integrator could not meet its error estimate "
                f"(rtol={rtol:g}) even with a step of {tau:.3g}; raise "
                "krylov_dim or rtol")
        return j, t_now + tau, (V.T @ red.solution([tau])[:, 0])[:N]


def krylov_run(op, X0, t, out, rtol, m, stats, forcing=None, bar=None):
    """Propagate ``X0`` (cluster-ordered (L, n)) over ``t`` into ``out``.

    A window's run of output times is accepted when its local error estimate is
    at most ``rtol * ||w|| * tau / (t_end - t_0)``, relative to the propagated
    state ``w``: the local errors add up to at most ``rtol`` over the horizon.
    """
    bar = _progress_none() if bar is None else bar
    out.add(X0[:, :, None], 0)
    bar.update(1)
    if t.size == 1:
        return
    kr = _Krylov(op, t, out, rtol, m, stats, bar)
    x = X0.reshape(-1).copy()
    t_now = t[0]
    for j, e in ([(1, t.size - 1)] if forcing is None else forcing.segments()):
        while j <= e:
            if forcing is None or forcing.zero_on(j, e):
                j, t_now, x = kr.plain(x, j, e, t_now)
            else:
                j, t_now, x = kr.forced(x, forcing.value(t_now, j - 1),
                                        forcing.slope(j - 1), j, e, t_now)


def _progress_none():
    from .._progress import NoBar

    return NoBar()


def recursion_run(op, X0, steps, out, stats, forcing=None, bar=None):
    """Discrete time: ``x(k+1) = M x(k) (+ B_cl u(k))``, emitting ``x`` at every listed step."""
    bar = _progress_none() if bar is None else bar
    L, n = X0.shape
    T = steps.size
    chunk = max(1, min(T, CHUNK_NUMBERS // (L * n)))
    buf = np.empty((L, n, chunk))
    buf[:, :, 0] = X0
    filled, c0 = 1, 0
    x = X0.copy()
    F_next = forcing.at(slice(0, 1))[:, :, 0] if forcing is not None else None
    for i in range(1, T):
        k0, k1 = int(steps[i - 1]), int(steps[i])
        if forcing is not None:
            F_prev, F_next = F_next, forcing.at(slice(i, i + 1))[:, :, 0]
            dF = (F_next - F_prev) / (k1 - k0)
        for k in range(k0, k1):
            x = op.apply(x)
            if forcing is not None:
                x += F_prev + (k - k0) * dF
        stats["steps"] += k1 - k0
        if filled == chunk:
            out.add(buf, c0)
            c0, filled = c0 + chunk, 0
        buf[:, :, filled] = x
        filled += 1
        bar.update(k1 - k0)
    out.add(buf[:, :, :filled], c0)
