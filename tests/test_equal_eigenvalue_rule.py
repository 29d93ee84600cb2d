"""The equal-eigenvalue rule, just inside and just outside, at several scales.

``lambda_i`` and ``lambda_j`` are one eigenvalue when ``|lambda_i -
lambda_j| <= eig_tol * max(|lambda_i|, |lambda_j|) + 100 eps ||M||_F
(1/s_i + 1/s_j)`` (the tolerance table of ``gcons_control._tolerances``).  On a
diagonal (normal, ``s = 1``) matrix the error-bound term is ``~ 4e-14``
times the scale, far below the relative part, so the decision is the
relative part alone: a gap of half the tolerance merges, twice splits, at
the scale of the eigenvalues whatever it is.
"""

import numpy as np
import pytest

from gcons_control import _grouping


@pytest.mark.parametrize("scale", [1e-6, 1.0, 1e6])
@pytest.mark.parametrize("eig_tol", [None, 1e-6])
@pytest.mark.parametrize("factor, merged", [(0.5, True), (2.0, False)])
def test_equal_eigenvalues_relative(scale, eig_tol, factor, merged):
    rtol = 1e-9 if eig_tol is None else eig_tol     # documented default
    lam = scale * np.array([1.0, 1.0 + factor * rtol, 3.0, -2.0 + 1j])
    M = np.diag(lam)
    w, s = _grouping.eigenvalue_condition(M)
    np.testing.assert_allclose(s, 1.0)
    groups = _grouping.eigenvalue_groups(w, s, np.linalg.norm(M), eig_tol=eig_tol)
    # the groups in terms of lam's positions (LAPACK may reorder a diagonal's
    # eigenvalues)
    pos = [int(np.argmin(np.abs(lam - x))) for x in w]
    found = sorted(tuple(sorted(pos[k] for k in g)) for g in groups)
    expected = [(0, 1), (2,), (3,)] if merged else [(0,), (1,), (2,), (3,)]
    assert found == expected
