"""The frequency-response route to a mode's coupling set, as a test oracle.

For a single-input, single-output loop ``G(s) = K (sI - A)^{-1} B = N(s) /
D(s)``, ``det(sI - A + d lam BK) = D(s) + d lam N(s)`` (``BK`` has rank
one), so ``A - d lam BK`` has the eigenvalue ``j w`` iff ``D(jw) + d lam
N(jw) = 0``: ``d = -D(jw) / (lam N(jw))`` real and positive, i.e. ``w`` a
real root of ``Im(D(jw) conj(lam N(jw)))``.  ``D`` and ``N`` come from
``np.poly`` of the agent (in the time unit ``1 / rho(A)``, every
coefficient kept); each candidate is polished by bisection on the
brute-force verdict (``np.linalg.eigvals``), and the intervals between
candidates are classified by ``np.linalg.eigvals`` at their geometric
midpoints.  Nothing here uses the package.
"""

import math

import numpy as np


def _stable(A, BK, lam, d):
    return bool(np.max(np.linalg.eigvals(A - d * lam * BK).real) < 0)


def _polish(A, BK, lam, d, rel=1e-3):
    """The change of verdict nearest ``d`` within ``d (1 +- rel)`` (bisection
    to 1e-13), or ``d`` when the verdict is the same at both ends."""
    a, b = d * (1 - rel), d * (1 + rel)
    va, vb = _stable(A, BK, lam, a), _stable(A, BK, lam, b)
    if va == vb:
        return d
    while b - a > 1e-13 * b:
        m = math.sqrt(a * b)
        if _stable(A, BK, lam, m) == va:
            a = m
        else:
            b = m
    return 0.5 * (a + b)


def frequency_set(A, B, K, lam):
    """``[(lo, hi), ...]``: the open intervals of ``d > 0`` with ``A - d lam
    BK`` Hurwitz, single input and output, continuous time."""
    A, B, K = (np.asarray(X, dtype=float) for X in (A, B, K))
    lam = complex(lam)
    BK = B @ K
    w0 = float(np.max(np.abs(np.linalg.eigvals(A)))) or 1.0
    # in the time unit 1 / w0: s = w0 z
    As = A / w0
    D = np.poly(As)                                   # det(zI - A/w0)
    N = np.poly(As - BK / w0) - D                     # d lam N(z) term at d lam = 1
    N = N[1:] if N.size > 1 else N

    def at_jw(c):
        deg = len(c) - 1
        return np.array([c[k] * (1j) ** (deg - k) for k in range(len(c))])

    q = np.imag(np.polymul(at_jw(D), np.conj(lam * at_jw(N))))
    q = np.trim_zeros(q, "f")
    roots = np.roots(q) if q.size > 1 else np.zeros(0)
    w = np.unique(np.r_[roots.real[np.abs(roots.imag) <= 1e-6 * np.maximum(1, np.abs(roots))],
                        0.0])
    cands = []
    for x in w:
        Nj = np.polyval(N, 1j * x)
        if Nj == 0:
            continue
        d = -np.polyval(D, 1j * x) / (lam * Nj)
        if d.real > 0 and abs(d.imag) <= 1e-6 * abs(d):
            cands.append(_polish(A, BK, lam, d.real))
    merged = []
    for c in sorted(cands):                # one crossing to within 1e-9
        if not merged or c > merged[-1] * (1 + 1e-9):
            merged.append(c)
    cands = merged
    edges = [0.0] + cands + [math.inf]
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        mid = (math.sqrt(lo * hi) if lo > 0 and math.isfinite(hi)
               else (hi / 2 if lo == 0 and math.isfinite(hi)
                     else (2 * lo if lo > 0 else 1.0)))
        if _stable(A, BK, lam, mid):
            if out and out[-1][1] == lo and _stable(A, BK, lam, lo):
                out[-1] = (out[-1][0], hi)
            else:
                out.append((lo, hi))
    return out
