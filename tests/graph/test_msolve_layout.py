"""The sparse layouts the M-matrix solver builds by hand equal scipy's own.

``gcons_control.graph._msolve`` permutes, splits and scales CSR matrices by
index arithmetic instead of scipy's fancy indexing and products; the
iterative solve's rounding depends on each row's entry order, so every
helper must give the very arrays (order included) scipy's operation gives,
on rows with unsorted and repeated columns too.
"""

import numpy as np
import pytest
import scipy.sparse as sp

from gcons_control.graph import _msolve


def _random_csr(rng, n, density, *, unsorted, repeats):
    k = max(1, int(density * n * n))
    r, c = rng.integers(0, n, k), rng.integers(0, n, k)
    r, c = np.r_[r, np.arange(n)], np.r_[c, np.arange(n)]
    v = rng.uniform(-1.0, 1.0, r.size)
    M = sp.csr_array((v, (r, c)), shape=(n, n))     # canonical
    if repeats:                                      # a repeated column in some rows
        rows = np.repeat(np.arange(n), np.diff(M.indptr))
        extra = rng.random(M.nnz) < 0.2
        keys = np.r_[rows, rows[extra]]
        by = np.argsort(keys, kind="stable")
        M = sp.csr_array((np.r_[M.data, 2 * M.data[extra]][by],
                          np.r_[M.indices, M.indices[extra]][by],
                          np.r_[0, np.cumsum(np.bincount(keys, minlength=n))]), shape=(n, n))
    if unsorted:                                     # each row's entries shuffled
        rows = np.repeat(np.arange(n), np.diff(M.indptr))
        by = np.lexsort((rng.random(M.nnz), rows))
        M = sp.csr_array((M.data[by], M.indices[by], M.indptr), shape=(n, n))
    return M


def _same(A, B):
    assert A.shape == B.shape
    np.testing.assert_array_equal(A.indptr, B.indptr)
    np.testing.assert_array_equal(A.indices, B.indices)
    np.testing.assert_array_equal(A.data.view(np.int64), B.data.view(np.int64))


@pytest.mark.parametrize("unsorted", [False, True])
@pytest.mark.parametrize("repeats", [False, True])
def test_permutation_and_block_rows_equal_scipy_slicing(unsorted, repeats):
    rng = np.random.default_rng(11)
    for n in (1, 2, 9, 60):
        M = _random_csr(rng, n, 0.15, unsorted=unsorted, repeats=repeats)
        order = rng.permutation(n)
        _same(_msolve._permuted(M, order), sp.csr_array(M[order][:, order]))
        # a block lower triangular matrix: the rows of a segment split into
        # their diagonal block and the part left of it
        L = sp.csr_array(sp.tril(M, format="csr"))
        if unsorted:
            L = _random_csr_rows_shuffled(rng, L)
        for lo, hi in ((0, n), (0, (n + 1) // 2), (n // 3, n), (n // 3, max(n // 3 + 1, 2 * n // 3))):
            left, A = _msolve._block_rows(L, lo, hi)
            _same(A, sp.csr_array(L[lo:hi][:, lo:hi]))
            if lo:
                _same(left, sp.csr_array(L[lo:hi][:, :lo]))
            else:
                assert left is None


def _random_csr_rows_shuffled(rng, M):
    rows = np.repeat(np.arange(M.shape[0]), np.diff(M.indptr))
    by = np.lexsort((rng.random(M.nnz), rows))
    return sp.csr_array((M.data[by], M.indices[by], M.indptr), shape=M.shape)


@pytest.mark.parametrize("unsorted", [False, True])
@pytest.mark.parametrize("repeats", [False, True])
def test_row_scaling_and_norm_equal_scipy(unsorted, repeats):
    rng = np.random.default_rng(12)
    for n in (1, 3, 40, 200):
        M = _random_csr(rng, n, 0.1, unsorted=unsorted, repeats=repeats)
        C = _msolve._canonical(M)
        ref = sp.csr_array(M, copy=True)
        ref.sum_duplicates()
        _same(C, ref)
        np.testing.assert_array_equal(C.toarray(), M.toarray())
        s = 1.0 / rng.uniform(0.1, 3.0, n)
        _same(_msolve._row_scaled(C, s), sp.csr_array(sp.diags_array(s) @ C))
        # scipy's row sums exactly (their order of additions), the dense ones to rounding
        assert _msolve._inf_norm(C) == float(abs(C).sum(axis=1).max())
        assert _msolve._inf_norm(C) == pytest.approx(np.abs(C.toarray()).sum(axis=1).max(),
                                                     rel=1e-14)
    Z = sp.csr_array(np.array([[1.0, 0, 2], [0, 3, 0], [4, 0, 5]]))
    Z.data[1] = 0.0                                   # an explicit zero: dropped by the product
    _same(_msolve._row_scaled(Z, np.ones(3)), sp.csr_array(sp.diags_array(np.ones(3)) @ Z))
    assert _msolve._inf_norm(sp.csr_array((4, 4))) == 0.0


def test_msolve_on_unsorted_rows_matches_a_dense_solve():
    # a strongly connected M-matrix above DIRECT_BLOCK (the iterative route),
    # given with each row's entries shuffled
    rng = np.random.default_rng(13)
    n = 300
    nxt = (np.arange(n) + 1) % n
    W = sp.csr_array((rng.uniform(0.5, 1.0, n), (np.arange(n), nxt)), shape=(n, n))
    M = sp.csr_array(sp.diags_array(2.0 * W.sum(axis=1)) - W)
    rows = np.repeat(np.arange(n), np.diff(M.indptr))
    by = np.lexsort((rng.random(M.nnz), rows))
    Mu = sp.csr_array((M.data[by], M.indices[by], M.indptr), shape=(n, n))
    given = (Mu.data.copy(), Mu.indices.copy(), Mu.indptr.copy())
    B = rng.standard_normal((n, 2))
    X = _msolve.msolve(Mu, B, progress=False)
    np.testing.assert_allclose(X, np.linalg.solve(M.toarray(), B), rtol=1e-9, atol=1e-12)
    for a, b in zip(given, (Mu.data, Mu.indices, Mu.indptr)):
        np.testing.assert_array_equal(a, b)           # the caller's arrays untouched
