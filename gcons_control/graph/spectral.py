"""Spectra of L, L_G and L-hat, their zero counts, and the two bounds' quantities.

``min Re lambda(L-hat)`` sets the group-consensus bound (17) and
``lambda_underline = min{Re lambda(L) : lambda != 0}`` the pattern bound
(23).  Every routine works block by block over the strong components; the
zero eigenvalues are those Lemma 1 counts, set to exactly 0, never decided
by a threshold (``docs/architecture.md``, *Algorithms*).

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under
Nonnegative Directed Graphs".
"""

import math
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._progress import honours_progress
from .._components import first_node_of, strong_components, unique_ints
from .._grouping import algebraic_zero_count, deflate_zeros_grouped
from .._memo import NetworkMemo
from .._results import read_only, to_json
from .._routes import check_dense_size, dense_route
from .._tolerances import ZERO_RTOL
from .._validation import check_choice, check_network, check_progress, check_tol
from ..exceptions import GconsWarning, ParameterError, warn
from . import _invariant, quotient, topology

__all__ = [
    "SpectralValue",
    "eigenvalues",
    "zero_eigenvalue_count",
    "min_re_reduced_eigenvalue",
    "lambda_underline",
]

_memo = NetworkMemo()

#: Dense blocks are stacked for LAPACK in chunks of at most this many entries.
_STACK_ENTRIES = 1 << 22


class SpectralValue(float):
    """A smallest real part (the float value) and where it came from.

    A ``float`` subclass: ``float(v)``, ``1 / (2 * v)`` and comparisons use the
    real part.

    Attributes
    ----------
    value : float
        The real part (``inf`` for an empty spectrum).
    eigenvalue : complex
        The eigenvalue attaining it (``nan`` for an empty spectrum).
    method : str
        ``"dense"`` (LAPACK), ``"sparse"`` (ARPACK, see ``residual``) or
        ``"combinatorial"`` (0 known from Lemma 1).
    residual : float
        ``||M v - lambda v|| / ||v||`` of the eigenpair (0 unless sparse).
    source : str
        Which matrix attained it: ``"reduced"``, ``"quotient"`` or ``"laplacian"``.
    """

    __slots__ = ("_eigenvalue", "_method", "_residual", "_source")

    def __new__(cls, value, eigenvalue=complex(math.nan), method="", residual=0.0,
                source=""):
        self = super().__new__(cls, value)
        self._eigenvalue = complex(eigenvalue)
        self._method = str(method)
        self._residual = float(residual)
        self._source = str(source)
        return self

    value = property(lambda self: float(self), doc="The real part, ``float(self)``.")
    eigenvalue = property(lambda self: self._eigenvalue, doc="The attaining eigenvalue.")
    method = property(lambda self: self._method, doc="How it was obtained.")
    residual = property(lambda self: self._residual, doc="ARPACK residual (0 if dense).")
    source = property(lambda self: self._source, doc="The matrix that attained it.")

    def __reduce__(self):
        return (type(self), (float(self), self._eigenvalue, self._method, self._residual,
                             self._source))

    def __repr__(self):
        return (f"SpectralValue({float(self)!r}, eigenvalue={self._eigenvalue!r}, "
                f"method={self._method!r}, residual={self._residual:.3g}, "
                f"source={self._source!r})")

    def to_dict(self):
        """Plain JSON-safe data (the package's JSON encoding)."""
        return to_json({"value": float(self), "eigenvalue": self._eigenvalue,
                        "method": self._method, "residual": self._residual,
                        "source": self._source})


# the three matrices as families of strong-component blocks
_WHICH = ("laplacian", "quotient", "reduced")


class _Blocks(NamedTuple):
    matrix: object          # csr_array (n, n); only its diagonal blocks matter
    block: np.ndarray       # (n,) strong-component block of each row
    sizes: np.ndarray       # (n_blocks,) block sizes
    group: np.ndarray       # (n_blocks,) group of each block (for the zero counts)
    zeros: np.ndarray       # (n_groups,) exact zero count of each group (Lemma 1)


def _check_which(which):
    check_choice(which, "which", _WHICH)


def _make_blocks(net, which):
    if which in ("laplacian", "quotient"):
        c = (topology.condensation(net) if which == "laplacian"
             else topology.quotient_condensation(net))
        M = net.csr.laplacian if which == "laplacian" else net.csr.quotient_laplacian
        blk, group = c.labels, np.arange(c.n_components)
        zeros = c.is_source.astype(np.intp)
    else:
        # blocks: the strong components of L-hat's own pattern, which refine
        # the quotient's (L-hat has the quotient's block pattern); groups: the
        # quotient's components, whose zero counts Lemmas 1-2 give
        g, q = topology.condensation(net), topology.quotient_condensation(net)
        M = quotient.reduced_laplacian_sparse(net)
        nb, blk = strong_components(M)
        group = np.zeros(nb, dtype=np.intp)
        group[blk] = q.labels[net.labels[net.nonrepresentatives]]
        roots = first_node_of(g.labels, np.flatnonzero(g.is_source))
        f_t = np.bincount(q.labels[net.labels[roots]], minlength=q.n_components)
        zeros = np.where(q.is_source, f_t - 1, 0).astype(np.intp)
    sizes = np.bincount(blk, minlength=group.size).astype(np.intp)
    return _Blocks(M, np.asarray(blk, dtype=np.intp), sizes, group, zeros)


def strong_component_blocks(net, which):
    """The diagonal blocks of ``L``, ``L_G`` or ``L-hat`` in strong-component order, with Lemma 1's zero counts (cached)."""
    _check_which(which)
    if which == "reduced":
        net.check_equitable()       # L-hat's zero count is Lemma 2's (Assumption 1)
    return _memo.get(net, ("blocks", which), lambda: _make_blocks(net, which))


def check_block_size(b, what, alternative, dense_limit):
    """The dense-size guard on the largest block of :func:`strong_component_blocks`."""
    if b.sizes.size:
        check_dense_size(int(b.sizes.max()), what=f"{what} (largest strong-component block)",
                         alternative=alternative, dense_limit=dense_limit)


def _dense_eigenvalues(b, selected=None):
    """``(ev, owner, norms)``: eigenvalues of the selected blocks by LAPACK, their block, the blocks' 1-norms."""
    M, blk, sizes = b.matrix, b.block, b.sizes
    nb = sizes.size
    sel = np.ones(nb, dtype=bool) if selected is None else selected
    order = np.argsort(blk, kind="stable")
    start = np.r_[0, np.cumsum(sizes)[:-1]].astype(np.intp)
    pos = np.empty(blk.size, dtype=np.intp)
    pos[order] = np.arange(blk.size)
    coo = M.tocoo()
    r, c, v = coo.row, coo.col, coo.data
    keep = (blk[r] == blk[c]) & sel[blk[r]]
    r, c, v = r[keep], c[keep], v[keep]
    eb = blk[r]
    o = np.argsort(eb, kind="stable")
    r, c, v, eb = r[o], c[o], v[o], eb[o]
    lr, lc = pos[r] - start[eb], pos[c] - start[eb]
    ev = np.zeros(blk.size, dtype=complex)
    norms = np.zeros(nb)
    one = np.flatnonzero(sel & (sizes == 1))
    diag = np.zeros(nb)
    np.add.at(diag, eb[sizes[eb] == 1], v[sizes[eb] == 1])
    ev[start[one]] = diag[one]
    norms[one] = np.abs(diag[one])
    for s in unique_ints(sizes[sel & (sizes > 1)]).tolist():
        ids = np.flatnonzero(sel & (sizes == s))
        step = max(1, _STACK_ENTRIES // (s * s))
        for lo in range(0, ids.size, step):
            chunk = ids[lo:lo + step]
            a, z = np.searchsorted(eb, chunk[0]), np.searchsorted(eb, chunk[-1], "right")
            local = np.searchsorted(chunk, eb[a:z])
            inside = chunk[np.minimum(local, chunk.size - 1)] == eb[a:z]
            stack = np.zeros((chunk.size, s, s))
            stack[local[inside], lr[a:z][inside], lc[a:z][inside]] = v[a:z][inside]
            ev[(start[chunk][:, None] + np.arange(s)).ravel()] = np.linalg.eigvals(stack).ravel()
            norms[chunk] = np.abs(stack).sum(axis=1).max(axis=1)
    idx = np.flatnonzero(sel[blk[order]])
    return ev[idx], blk[order][idx], norms


def _spectrum(net, which):
    """All eigenvalues (sorted, the Lemma-1 zeros exactly 0) and the zero mask."""
    def compute():
        b = strong_component_blocks(net, which)
        ev, owner, _ = _dense_eigenvalues(b)
        zero = deflate_zeros_grouped(ev, b.group[owner], b.zeros)
        ev[zero] = 0.0
        o = np.lexsort((ev.imag, ev.real))
        return read_only(ev[o]), read_only(zero[o])      # memoized per network
    return _memo.get(net, ("spectrum", which), compute)


def eigenvalues(net, which="laplacian", *, nonzero=False, dense_limit=None):
    """All eigenvalues of L, L_G or L-hat, sorted by real part, then imaginary part.

    The zero eigenvalues -- exactly as many as Lemma 1 counts -- are exactly 0.

    Parameters
    ----------
    net : ClusteredNetwork
        The network.
    which : {"laplacian", "quotient", "reduced"}
        L, the quotient Laplacian L_G (eq. (7)) or L-hat (eqs. (10)-(13)).
    nonzero : bool
        Drop the zero eigenvalues (by their count, never by a threshold).
    dense_limit : int, optional
        Largest strong-component block formed densely.

    Returns
    -------
    (n,) complex ndarray

    Raises
    ------
    ParameterError, DenseTooLargeError
        Unknown ``which``; a block larger than ``dense_limit``.
    NotEquitableError
        ``which="reduced"`` and Assumption 1 fails.

    Examples
    --------
    >>> from gcons_control import eigenvalues, paper_network
    >>> eigenvalues(paper_network(), "quotient", nonzero=True).real.round(2)
    array([0.2, 0.2, 0.2])

    See Also
    --------
    zero_eigenvalue_count, min_re_reduced_eigenvalue, lambda_underline
    """
    _check_which(which)
    check_block_size(strong_component_blocks(net, which), f"eigenvalues(which={which!r})",
                     "min_re_reduced_eigenvalue(net, method='sparse') "
                     "or lambda_underline(net, method='sparse')", dense_limit)
    ev, zero = _spectrum(net, which)
    return ev[~zero] if nonzero else ev.copy()


# zero counts
def zero_eigenvalue_count(net, *, which="laplacian", method="combinatorial", zero_tol=None):
    """Multiplicity of the eigenvalue 0 of L, L_G or L-hat (Lemmas 1 and 2).

    Parameters
    ----------
    net : ClusteredNetwork
        The network.
    which : {"laplacian", "quotient", "reduced"}
        ``L``, ``L_G`` or ``L-hat``.
    method : {"combinatorial", "algebraic"}
        The spanning-forest sizes (default, exact), or a cross-check counting
        ``|lambda| <= zero_tol * ||block||_1`` per block (a disagreement warns).
    zero_tol : float, optional
        Tolerance of the algebraic count.

    Returns
    -------
    int

    Raises
    ------
    ParameterError, DenseTooLargeError, NotEquitableError
        Bad arguments; an algebraic count on a too large block; ``which="reduced"``
        without Assumption 1.

    Warns
    -----
    GconsWarning
        The algebraic count differs from Lemma 1's.

    Examples
    --------
    >>> from gcons_control import paper_network, zero_eigenvalue_count
    >>> net = paper_network()           # two roots: C3 and C1 + C4
    >>> zero_eigenvalue_count(net), zero_eigenvalue_count(net, method="algebraic")
    (2, 2)

    See Also
    --------
    ClusteredNetwork.spanning_forest_size, eigenvalues
    """
    check_choice(method, "method", ("combinatorial", "algebraic"))
    b = strong_component_blocks(net, which)
    exact = int(b.zeros.sum())
    if method == "combinatorial":
        if zero_tol is not None:
            raise ParameterError("zero_tol applies to method='algebraic' only (the "
                                 "combinatorial count is exact)")
        return exact
    zero_tol = check_tol(zero_tol, "zero_tol", ZERO_RTOL)
    check_block_size(b, f"zero_eigenvalue_count(which={which!r}, method='algebraic')",
                     "method='combinatorial'", None)
    ev, owner, norms = _dense_eigenvalues(b)
    count = algebraic_zero_count(ev, norms[owner], zero_tol)
    if count != exact:
        warn(
            f"zero_eigenvalue_count(which={which!r}): the algebraic count {count} "
            f"(|lambda| <= zero_tol x block norm, zero_tol={zero_tol:g}) disagrees with "
            f"Lemma 1's combinatorial count {exact} (spanning-forest sizes), which is "
            f"exact; the difference comes from zero_tol and rounding", GconsWarning)
    return count


# least real parts: dense blocks by LAPACK, large blocks by ARPACK
def _block_operator(net, b, which, k):
    """Block ``k`` as ``(LinearOperator, inf-norm bound)``, never densified."""
    rows = np.flatnonzero(b.block == k)
    if which != "reduced":
        Mk = sp.csr_array(b.matrix[rows][:, rows])
        return spla.aslinearoperator(Mk), float(abs(Mk).sum(axis=1).max())
    A, Bm, R = quotient.reduced_laplacian_parts(net)
    clusters = unique_ints(net.labels[net.nonrepresentatives[rows]])
    Ak, Bk = sp.csr_array(A[rows][:, rows]), sp.csr_array(Bm[clusters][:, rows])
    op = quotient.parts_operator(Ak, Bk, sp.csr_array(R[rows][:, clusters]))
    return op, float(abs(Ak).sum(axis=1).max() + abs(Bk).sum(axis=1).max())


def _arpack_least_real(op, scale, deflate):
    """Smallest real part of ``op`` by ARPACK ``which="SR"`` with a residual check.

    With ``deflate`` the block's zero eigenvalue (right eigenvector ``1``) is
    moved to ``2 * scale`` first (Brauer), beyond every eigenvalue.
    """
    n = op.shape[0]
    if deflate:
        c, base = 2.0 * scale, op
        op = spla.LinearOperator(
            (n, n), dtype=np.float64,
            matvec=lambda v: base.matvec(v) + c * np.ravel(v)[0],
            matmat=lambda V: base.matmat(V) + c * np.asarray(V)[:1, :])
        scale = 3.0 * scale
    k = min(6, n - 2)
    return _invariant.arpack_least_real(op, scale, k=k, ncv=max(2 * k + 1, 20), tol=0,
                                        what=f"a {n} x {n} block")


def _least_real(net, which, method, dense_limit):
    """``(value, eigenvalue, residual, route)`` of the least nonzero real part of ``which`` (memoized).

    None when a block of L-hat that holds zeros would need ARPACK.
    """
    b = strong_component_blocks(net, which)
    dense = np.array([dense_route(method, int(s), dense_limit=dense_limit) == "dense"
                      for s in b.sizes.tolist()], dtype=bool)
    sparse_ids = tuple(np.flatnonzero(~dense).tolist())
    zeros = b.zeros.copy()
    zeros[b.group[~dense]] = 0            # a sparse block's zero: Brauer (L, L_G)
    if which == "reduced" and np.any(b.zeros[b.group[~dense]]):
        return None                       # L-hat's null vectors are not known here

    def compute():
        best = (math.inf, complex(math.nan), 0.0, "dense")
        if dense.any():
            ev, owner, _ = _dense_eigenvalues(b, dense)
            ev = ev[~deflate_zeros_grouped(ev, b.group[owner], zeros)]
            if ev.size:
                i = int(np.argmin(ev.real))
                best = (float(ev[i].real), complex(ev[i]), 0.0, "dense")
        for k in sparse_ids:
            op, scale = _block_operator(net, b, which, k)
            val, ev, res = _arpack_least_real(op, scale, bool(b.zeros[b.group[k]]))
            if val < best[0]:
                best = (val, ev, res, "sparse")
        return best
    return _memo.get(net, ("least_real", which, sparse_ids), compute)


def _least_real_reduced(net, method, dense_limit, progress):
    """``min Re lambda(L-hat)``: the blocks a lower bound cannot exclude, dense or by ARPACK."""
    b = strong_component_blocks(net, "reduced")
    dense = _invariant.routes(method, b.sizes, dense_limit)
    key = ("least_real_reduced", tuple(np.flatnonzero(~dense).tolist()))

    def compute():
        q = topology.quotient_condensation(net)
        lower = _invariant.quotient_lower_bounds(net, q.labels, q.n_components)
        return _invariant.pruned_least_real(b, lower, dense, _dense_eigenvalues,
                                            progress=progress)
    return _memo.get(net, key, compute)


def _check_method(method):
    check_choice(method, "method", ("auto", "dense", "sparse"))


def _guard_dense(net, which, method, dense_limit, what):
    if method == "dense":
        check_block_size(strong_component_blocks(net, which), f"{what}(method='dense')",
                         "method='sparse'", dense_limit)


@honours_progress
def min_re_reduced_eigenvalue(net, *, method="auto", dense_limit=None, progress=True):
    """``min Re lambda(L-hat)``: positive iff group consensus is possible (Lemma 2).

    Sets the bound (17); exactly 0, known without computing, when the forest
    sizes differ.

    Parameters
    ----------
    net : ClusteredNetwork
        The network.
    method : {"auto", "dense", "sparse"}
        Per strong-component block: LAPACK, or ARPACK with its residual
        checked; ``"auto"`` dense up to ``AUTO_DENSE_SIZE`` rows while the
        total dense work stays moderate, ARPACK otherwise.
    dense_limit : int, optional
        Largest block formed densely.
    progress : bool
        Show a progress bar on long computations.

    Returns
    -------
    SpectralValue
        ``inf`` when L-hat is empty (all clusters singletons).

    Raises
    ------
    NotEquitableError, DenseTooLargeError, ConvergenceError
        Assumption 1 fails; a dense block above ``dense_limit``; ARPACK fails.

    Examples
    --------
    >>> from gcons_control import min_re_reduced_eigenvalue, paper_network
    >>> round(float(min_re_reduced_eigenvalue(paper_network())), 4)
    1.0901

    See Also
    --------
    lambda_underline, eigenvalues, coupling_bounds
    """
    check_network(net, equitable=False)
    _check_method(method)
    check_progress(progress)
    b = strong_component_blocks(net, "reduced")
    if b.block.size == 0:
        return SpectralValue(math.inf, complex(math.nan), "dense", 0.0, "reduced")
    if b.zeros.sum():
        return SpectralValue(0.0, 0j, "combinatorial", 0.0, "reduced")
    _guard_dense(net, "reduced", method, dense_limit, "min_re_reduced_eigenvalue")
    val, ev, res, how = _least_real_reduced(net, method, dense_limit, progress)
    return SpectralValue(val, ev, how, res, "reduced")


@honours_progress
def lambda_underline(net, *, method="auto", dense_limit=None, progress=True):
    """``lambda_underline = min{Re lambda(L) : lambda != 0}`` of eq. (23).

    Sets the bound (23); under Assumption 1 the smaller of the values of L_G
    and L-hat (Lemma 2).  The zero eigenvalues are excluded by their count.

    Parameters
    ----------
    net : ClusteredNetwork
        The network.
    method, dense_limit, progress
        As in :func:`min_re_reduced_eigenvalue`.

    Returns
    -------
    SpectralValue
        ``source`` names the matrix that attained it; ``inf`` if every eigenvalue is 0.

    Raises
    ------
    DenseTooLargeError, ConvergenceError
        A dense block above ``dense_limit``; ARPACK fails.

    Examples
    --------
    >>> from gcons_control import lambda_underline, paper_network
    >>> v = lambda_underline(paper_network())
    >>> round(float(v), 4), v.source
    (0.2, 'quotient')

    See Also
    --------
    min_re_reduced_eigenvalue, eigenvalues, coupling_bounds
    """
    _check_method(method)
    check_progress(progress)
    f, f_q = topology.forest_sizes(net)
    if net.is_equitable():
        _guard_dense(net, "quotient", method, dense_limit, "lambda_underline")
        _guard_dense(net, "reduced", method, dense_limit, "lambda_underline")
        if f == f_q:
            red = min_re_reduced_eigenvalue(net, method=method, dense_limit=dense_limit,
                                            progress=progress)
            red = (float(red), red.eigenvalue, red.residual, red.method)
        else:
            red = _least_real(net, "reduced", method, dense_limit)
        if red is not None:
            quo = _least_real(net, "quotient", method, dense_limit)
            val, ev, res, how, src = min((*quo, "quotient"), (*red, "reduced"),
                                         key=lambda c: c[0])
            return SpectralValue(val, ev, how, res, src)
    _guard_dense(net, "laplacian", method, dense_limit, "lambda_underline")
    val, ev, res, how = _least_real(net, "laplacian", method, dense_limit)
    return SpectralValue(val, ev, how, res, "laplacian")
