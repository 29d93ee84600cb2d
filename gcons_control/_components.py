"""Strong and source components (private): the condensation of Lemma 1(c).

``W[l, k]`` is the weight of the edge k -> l (in-adjacency).
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

__all__ = []


def _as_csr(W):
    return W if isinstance(W, sp.csr_array) else sp.csr_array(W)


def strong_components(W):
    """Strong components of the digraph with in-adjacency ``W`` (``W[l, k]``:
    edge k -> l): ``(n_components, labels)``, O(V + E) by csgraph."""
    W = _as_csr(W)
    if not W.has_canonical_format:
        # csgraph's strong search never returns on a row with a repeated
        # column (scipy 1.17): the entries summed on a copy first
        W = W.copy()
        W.sum_duplicates()
    n, labels = csgraph.connected_components(W, directed=True, connection="strong")
    return int(n), labels.astype(np.intp, copy=False)


def source_components(W, labels=None, n_components=None):
    """Which strong components receive no edge from another one (the
    sources of the condensation); ``(n_components,)`` bool array."""
    W = _as_csr(W)
    if labels is None:
        n_components, labels = strong_components(W)
    has_in = np.zeros(n_components, dtype=bool)
    if W.nnz:
        # the component of each edge's head and tail: an edge between two
        # components marks the head's as heard
        own = np.repeat(labels, np.diff(W.indptr))
        has_in[np.take(own, np.flatnonzero(labels[W.indices] != own))] = True
    return ~has_in


def ranges(starts, counts):
    """The index ranges ``starts[i], ..., starts[i] + counts[i] - 1``, one after
    the other (the entries of listed CSR rows, the members of listed
    clusters), without a Python loop."""
    counts = np.asarray(counts)
    return (np.repeat(starts - np.r_[0, np.cumsum(counts)[:-1]], counts)
            + np.arange(int(counts.sum())))


def unique_ints(x):
    """The sorted distinct values of an integer array (``np.unique(x)``) by
    one sort, several times faster than numpy's hashing route for int arrays."""
    x = np.asarray(x).ravel()
    if x.size < 2:
        return x.copy()
    if not np.all(x[1:] >= x[:-1]):          # (sorted already: one pass)
        x = np.sort(x)
    keep = np.empty(x.size, dtype=bool)
    keep[0] = True
    np.not_equal(x[1:], x[:-1], out=keep[1:])
    return x[keep]


def stable_order(x):
    """``np.argsort(x, kind="stable")`` of a nonnegative integer array: keys
    below 2**16 by numpy's radix sort of them as 16-bit integers, larger ones
    by one ``np.sort`` of the distinct keys ``x * n + position`` (each
    several times faster than numpy's stable argsort of 64-bit integers);
    other input, or keys that would overflow, by ``np.argsort``."""
    x = np.asarray(x)
    n = x.size
    if n < 2 or x.dtype.kind not in "iub":
        return np.argsort(x, kind="stable")
    if np.all(x[1:] >= x[:-1]):
        return np.arange(n)                        # already sorted: one pass
    top = int(x.max())
    if x.min() < 0 or top >= (2**62) // n:
        return np.argsort(x, kind="stable")
    if top < 2**16:
        # numpy's stable sort of 8- and 16-bit keys is a radix sort, O(n)
        return np.argsort(x.astype(np.uint8 if top < 2**8 else np.uint16), kind="stable")
    key = x.astype(np.int64) * n
    key += np.arange(n)
    key.sort()
    key -= (key // n) * n
    return key.astype(np.intp, copy=False)


def run_extremes(values, starts, *, sums=False):
    """``(np.minimum.reduceat(values, starts), np.maximum.reduceat(values,
    starts))`` for nonempty runs, and ``np.add.reduceat(values, starts)``
    with ``sums``; runs of one short length (clusters of equal size) by
    strided passes, several times faster (the sums of runs of at most
    ``_STRIDED_SUM`` in reduceat's order, so equal to the last bit)."""
    n = values.size
    c = n // starts.size if starts.size else 0
    if 0 < c <= 16 and c * starts.size == n and np.array_equal(
            starts, np.arange(0, n, c)):
        lo, hi = values[0::c].copy(), values[0::c].copy()
        for q in range(1, c):
            np.minimum(lo, values[q::c], out=lo)
            np.maximum(hi, values[q::c], out=hi)
        if not sums:
            return lo, hi
        if c <= _STRIDED_SUM:
            # reduceat adds a run's first value to the sum of the others,
            # taken from -0.0 in order (numpy's pairwise sum of < 8 values)
            rest = np.full(starts.size, -0.0)
            for q in range(1, c):
                rest += values[q::c]
            return lo, hi, (values[0::c] + rest if c > 1 else values.copy())
        return lo, hi, np.add.reduceat(values, starts)
    out = np.minimum.reduceat(values, starts), np.maximum.reduceat(values, starts)
    return out + (np.add.reduceat(values, starts),) if sums else out


#: Longest runs summed by strided passes (beyond it reduceat is faster; the
#: order above holds below 9).
_STRIDED_SUM = 6


def first_node_of(labels, components):
    """The smallest node index of each listed component."""
    labels = np.asarray(labels)
    n_comp = int(labels.max()) + 1 if labels.size else 0
    first = np.full(n_comp, -1, dtype=np.intp)
    idx = np.arange(labels.size)[::-1]
    first[labels[idx]] = idx
    return first[np.asarray(components, dtype=np.intp)]


def topological_components(W):
    """Strong components numbered in a topological order of the condensation.

    Returns ``(n_components, labels)`` with every edge k -> l between
    components going from a smaller to a larger label, so that ``L`` (and
    any matrix with ``W``'s pattern) permuted by ``argsort(labels)`` is block
    lower triangular with the strong components as diagonal blocks.
    """
    W = _as_csr(W)
    n, lab = strong_components(W)
    if n <= 1:
        return n, lab
    rows = np.repeat(np.arange(W.shape[0]), np.diff(W.indptr))
    a, b = lab[W.indices], lab[rows]                 # component edge a -> b
    keep = a != b
    C = sp.csr_array((np.ones(int(keep.sum())), (a[keep], b[keep])), shape=(n, n))
    C.sum_duplicates()
    indeg = np.diff(sp.csc_array(C).indptr).astype(np.int64)
    order = np.empty(n, dtype=np.intp)
    frontier = np.flatnonzero(indeg == 0)
    pos = 0
    Cp, Ci = C.indptr, C.indices
    while frontier.size:
        order[pos:pos + frontier.size] = frontier
        pos += frontier.size
        starts, ends = Cp[frontier], Cp[frontier + 1]
        counts = ends - starts
        if counts.sum() == 0:
            break
        idx = ranges(starts, counts)
        succ = Ci[idx]
        np.subtract.at(indeg, succ, 1)
        cand = unique_ints(succ)
        frontier = cand[indeg[cand] == 0]
    rank = np.empty(n, dtype=np.intp)
    rank[order] = np.arange(n)
    return n, rank[lab]
