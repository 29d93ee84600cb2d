"""Exact verdicts on a mode ``A - sigma G`` of floating-point matrices, for any
size: the characteristic polynomial in rational arithmetic
(``fractions.Fraction``, Faddeev-LeVerrier) and the Routh conditions, through
the bilinear map in discrete time.  Independent of the package."""

from fractions import Fraction


def _fr(x):
    return Fraction(float(x))


def mode_matrix(A, G, sigma):
    """``A - sigma G`` exactly: ``n x n`` for a real ``sigma``, else the real
    ``2n x 2n`` realization ``[[A - Re(s) G, Im(s) G], [-Im(s) G, A - Re(s) G]]``
    (the spectrum of ``A - sigma G`` and its conjugate)."""
    n = A.shape[0]
    sr, si = _fr(complex(sigma).real), _fr(complex(sigma).imag)
    X = [[_fr(A[i, j]) - sr * G[i][j] for j in range(n)] for i in range(n)]
    if si == 0:
        return X
    Y = [[si * G[i][j] for j in range(n)] for i in range(n)]
    return ([X[i] + Y[i] for i in range(n)]
            + [[-y for y in Y[i]] + X[i] for i in range(n)])


def exact_product(B, K):
    """``B K`` of float arrays, exactly (a list of lists of Fraction)."""
    Bf = [[_fr(b) for b in row] for row in B]
    Kf = [[_fr(k) for k in row] for row in K]
    return [[sum((Bf[i][l] * Kf[l][j] for l in range(len(Kf))), Fraction(0))
             for j in range(len(Kf[0]))] for i in range(len(Bf))]


def charpoly(M):
    """``[1, c_1, ..., c_m]`` of ``det(s I - M)`` (Faddeev-LeVerrier)."""
    m = len(M)
    c = [Fraction(1)]
    N = [[Fraction(0)] * m for _ in range(m)]          # M_0 = 0
    for k in range(1, m + 1):
        # M_k = M M_{k-1} + c_{k-1} I ;  c_k = -tr(M M_k) / k
        P = [[sum((M[i][l] * N[l][j] for l in range(m)), Fraction(0))
              for j in range(m)] for i in range(m)]
        for i in range(m):
            P[i][i] += c[-1]
        N = P
        tr = sum((M[i][l] * N[l][i] for i in range(m) for l in range(m)), Fraction(0))
        c.append(-tr / k)
    return c


def hurwitz(p):
    """All roots of ``p`` (highest coefficient first) in the open left
    half-plane: every entry of the Routh array's first column of one sign."""
    if p[0] < 0:
        p = [-x for x in p]
    if p[0] == 0:
        return False
    rows = [p[0::2], p[1::2]]
    while len(rows) < len(p):
        a, b = rows[-2], rows[-1]
        if not b or b[0] <= 0:
            return False
        b = b + [Fraction(0)] * (len(a) - len(b))
        rows.append([(b[0] * a[i + 1] - a[0] * b[i + 1]) / b[0]
                     for i in range(len(a) - 1)] or [Fraction(0)])
    return all(r[0] > 0 for r in rows if r)


def schur(p):
    """All roots of ``p`` in the open unit disc: ``(1 - s)^m p((1 + s) / (1 -
    s))`` Hurwitz (its degree drops iff ``p(-1) = 0``: not Schur)."""
    m = len(p) - 1
    q = [Fraction(0)] * (m + 1)            # lowest coefficient first
    for k, pk in enumerate(reversed(p)):   # p_k z^k
        term = [Fraction(1)]
        for _ in range(k):
            term = polymul(term, [Fraction(1), Fraction(1)])
        for _ in range(m - k):
            term = polymul(term, [Fraction(1), Fraction(-1)])
        for i, t in enumerate(term):
            q[i] += pk * t
    if q[m] == 0:
        return False
    return hurwitz(q[::-1])


def polymul(p, q):
    """The product of two coefficient lists (exact)."""
    out = [Fraction(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            out[i + j] += a * b
    return out


def exact_stable(A, G, sigma, discrete):
    """Whether ``A - sigma G`` (``A`` a float array, ``G`` from
    :func:`exact_product`) is Hurwitz (discrete: Schur), exactly."""
    p = charpoly(mode_matrix(A, G, sigma))
    return schur(p) if discrete else hurwitz(p)
