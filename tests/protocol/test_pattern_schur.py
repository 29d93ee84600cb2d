"""The quotient modes of the pattern tools from one real Schur form.

Expected values: numpy's eigenvalues, scipy's left and right eigenvectors
(the reciprocal condition numbers ``|y^H x| / (||y|| ||x||)``), and the
defining equations ``T Y = Y diag(T)`` of triangular eigenvectors.
"""

import numpy as np
import pytest
import scipy.linalg as sla

from gcons_control.protocol import modal as modal_mod, pattern as pattern_mod
from gcons_control.protocol._spectra import triangular_eigenvectors


def _random_real(n, seed):
    rng = np.random.default_rng(seed)
    return rng.standard_normal((n, n))


@pytest.mark.parametrize("n, seed", [(1, 0), (2, 1), (7, 2), (40, 3), (130, 4)])
def test_schur_eigenvalues_are_exact_pairs_on_the_diagonal(n, seed):
    M = _random_real(n, seed)
    T, Z, w = pattern_mod._complex_schur(M, eigenvalues=True)
    np.testing.assert_allclose(Z @ T @ Z.conj().T, M, atol=1e-12 * np.abs(M).max() * n)
    # w[j] sits at T[j, j]
    np.testing.assert_allclose(w, np.diag(T), atol=1e-12 * np.linalg.norm(M))
    # the same spectrum as numpy's, real ones exactly real, pairs exactly conjugate
    ref = np.linalg.eigvals(M)
    np.testing.assert_allclose(np.sort_complex(w), np.sort_complex(ref),
                               atol=1e-10 * np.linalg.norm(M))
    upper = w[w.imag > 0]
    lower = w[w.imag < 0]
    assert sorted(upper.tolist(), key=lambda z: (z.real, z.imag)) == \
        sorted(np.conj(lower).tolist(), key=lambda z: (z.real, z.imag))


def test_condition_numbers_from_the_schur_form_match_scipy_eig():
    M = _random_real(60, 5)
    T, _, w = pattern_mod._complex_schur(M, eigenvalues=True)
    Y, Yl = triangular_eigenvectors(T, left=True)
    s = 1.0 / (np.linalg.norm(Y, axis=0) * np.linalg.norm(Yl, axis=0))
    ev, vl, vr = sla.eig(M, left=True, right=True)
    s_ref = np.abs(np.sum(vl.conj() * vr, axis=0)) / (
        np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0))
    # match each eigenvalue of w to scipy's (all distinct here)
    idx = np.argmin(np.abs(w[:, None] - ev[None, :]), axis=1)
    assert np.unique(idx).size == w.size
    np.testing.assert_allclose(s, s_ref[idx], rtol=1e-8)


@pytest.mark.parametrize("n", [1, 2, 63, 64, 65, 200])
def test_blocked_triangular_eigenvectors_solve_their_equations(n):
    rng = np.random.default_rng(n)
    T = np.triu(rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n)))
    Y, Yl = triangular_eigenvectors(T, left=True)
    t = np.diag(T)
    assert np.allclose(np.triu(Y), Y) and np.allclose(np.diag(Y), 1)
    assert np.allclose(np.tril(Yl), Yl) and np.allclose(np.diag(Yl), 1)
    np.testing.assert_allclose(T @ Y, Y * t, atol=1e-11 * np.abs(Y).max())
    np.testing.assert_allclose(Yl.conj().T @ T, t[:, None] * Yl.conj().T,
                               atol=1e-11 * np.abs(Yl).max())


def test_equal_diagonal_entries_give_finite_vectors_with_the_floor():
    # a repeated eigenvalue: without a floor the column is not finite, with
    # it (LAPACK ztrevc's perturbation) finite; a defective pair then has a
    # huge vector (reciprocal condition number near 0)
    T = np.array([[1.0, 1.0, 0.5], [0, 1.0, 2.0], [0, 0, 3.0]], dtype=complex)
    Y0 = triangular_eigenvectors(T)
    assert not np.all(np.isfinite(Y0[:, 1]))
    Y = triangular_eigenvectors(T, floor=1e-14)
    assert np.all(np.isfinite(Y))
    assert np.linalg.norm(Y[:, 1]) > 1e12


def test_selected_unit_eigenvectors_of_a_ritz_matrix():
    # modal's Krylov path: unit eigenvectors of chosen diagonal entries, a
    # repeated entry floored to a finite vector; each against its equation
    rng = np.random.default_rng(5)
    S = np.triu(rng.standard_normal((30, 30)) + 1j * rng.standard_normal((30, 30)))
    S[7, 7] = S[3, 3]
    idx = [0, 3, 7, 29]
    X = modal_mod._triangular_eigenvectors(S, idx)
    np.testing.assert_allclose(np.linalg.norm(X, axis=0), 1.0, rtol=1e-13)
    for j in (0, 3, 29):                      # distinct entries: exact equations
        c = idx.index(j)
        np.testing.assert_allclose(S @ X[:, c], S[j, j] * X[:, c], atol=1e-11)
    assert np.all(np.isfinite(X[:, 2]))
