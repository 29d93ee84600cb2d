"""Tests of the numerical rules the protocol layer uses (gcons_control._grouping,
_stability, _riccati, _routes)
and of the protocol layer's spectra (gcons_control.protocol._spectra).

Expected values are by hand: Jordan blocks, exact conjugate pairs, the
paper's sigma(L-hat) = {1.6 -+ sqrt(0.26), 1.2, 1.2, 2}.
"""

import numpy as np
import pytest
import scipy.linalg as sla

from gcons_control import _grouping, _riccati, _routes, _stability
from gcons_control.paper.example import paper_network
from gcons_control.protocol import _spectra


def jordan(lam, k, c=1.0):
    return c * (lam * np.eye(k) + np.diag(np.ones(k - 1), 1))


# ---------------------------------------------------------------------------
# eigenvalue_groups: defective eigenvalues do not swallow distinct ones
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("c", [1e-9, 1.0, 1e9])
def test_exactly_defective_eigenvalue_stays_one_group_and_apart(c):
    """The paper's L-hat: 1.2 is a 2 x 2 Jordan block computed as two equal
    values with s ~ eps; its first-order bound eps ||M|| / s would reach every
    eigenvalue, the Hoelder cap eps^(1/2) does not."""
    Lh = c * np.asarray(paper_network().reduced_laplacian)
    w, s = _grouping.eigenvalue_condition(Lh)
    groups = _grouping.eigenvalue_groups(w, s, np.linalg.norm(Lh))
    values = sorted(tuple(sorted(np.round(w[list(g)].real / c, 6))) for g in groups)
    assert values == [(round(1.6 - np.sqrt(0.26), 6),), (1.2, 1.2), (2.0,),
                      (round(1.6 + np.sqrt(0.26), 6),)]


@pytest.mark.parametrize("k", [2, 3, 4])
@pytest.mark.parametrize("c", [1e-6, 1.0, 1e6])
def test_perturbed_jordan_block_is_one_group(k, c):
    rng = np.random.default_rng(k)
    M = sla.block_diag(jordan(0.5, k, c), np.diag([2.0 * c, 3.0 * c]))
    Q = np.linalg.qr(rng.standard_normal(M.shape))[0]
    M = Q @ M @ Q.T                      # the block's eigenvalues split ~eps^(1/k)
    w, s = _grouping.eigenvalue_condition(M)
    groups = _grouping.eigenvalue_groups(w, s, np.linalg.norm(M))
    sizes = sorted(len(g) for g in groups)
    assert sizes == [1, 1, k]
    block = next(g for g in groups if len(g) == k)
    np.testing.assert_allclose(w[list(block)].mean(), 0.5 * c, rtol=1e-9)


@pytest.mark.parametrize("c", [1e-12, 1.0, 1e12])
def test_close_distinct_well_conditioned_eigenvalues_stay_apart(c):
    M = c * np.diag([1.0, 1.0 + 1e-7, 5.0])
    w, s = _grouping.eigenvalue_condition(M)
    assert len(_grouping.eigenvalue_groups(w, s, np.linalg.norm(M))) == 3
    # within eig_tol relative: one eigenvalue
    assert len(_grouping.eigenvalue_groups(w, s, np.linalg.norm(M), eig_tol=1e-6)) == 2


# ---------------------------------------------------------------------------
# nilpotency_index, riccati_residual, uniform_step
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("k", [1, 2, 3, 5])
@pytest.mark.parametrize("c", [1e-8, 1.0, 1e8])
def test_nilpotency_index_of_jordan_blocks(k, c):
    N = jordan(0.0, k, c)
    assert _stability.nilpotency_index(N, np.linalg.norm(N, 2) if k > 1 else c) == k
    # a perturbation at round-off level does not change it
    E = 1e-16 * c * np.random.default_rng(0).standard_normal((k, k))
    assert _stability.nilpotency_index(N + E, max(np.linalg.norm(N, 2), c)) == k
    assert _stability.nilpotency_index(np.zeros((0, 0)), 1.0) == 0


@pytest.mark.parametrize("s", [1e-8, 1.0, 1e8])
def test_riccati_residual_is_relative(s):
    # scalar a = s, b = 1, q = s^2, r = 1: p = s (1 + sqrt(2)) exactly
    A, B, Q, R = [[s]], [[1.0]], [[s * s]], [[1.0]]
    p = s * (1 + np.sqrt(2))
    assert _riccati.riccati_residual(A, B, Q, R, [[p]]) <= 1e-15
    # P = p (1 + e): residual 2 sqrt(2) e s p to first order, terms'
    # scale s^2 (2 (1 + sqrt 2) + (1 + sqrt 2)^2 + 1)
    r2 = 1 + np.sqrt(2)
    assert _riccati.riccati_residual(A, B, Q, R, [[p * (1 + 1e-6)]]) == pytest.approx(
        2 * np.sqrt(2) * 1e-6 * r2 / (2 * r2 + r2 ** 2 + 1), rel=1e-3)
    assert np.isnan(_riccati.riccati_residual(A, B, Q, R, [[np.inf]]))


@pytest.mark.parametrize("c", [1e-9, 1.0, 1e9])
def test_uniform_step_is_relative_to_the_step(c):
    t = c * np.linspace(0.0, 10.0, 101)
    assert _routes.uniform_step(t) == pytest.approx(0.1 * c, rel=1e-12)
    u = t.copy()
    u[50] += 1e-6 * 0.1 * c
    assert _routes.uniform_step(u) is None
    assert _routes.uniform_step(t[:1]) == 0.0 and _routes.uniform_step(t[:2]) == pytest.approx(0.1 * c)


# ---------------------------------------------------------------------------
# _spectra: exact conjugate folding, distinct modes with zeros by count
# ---------------------------------------------------------------------------

def test_fold_conjugates_is_exact():
    rng = np.random.default_rng(2)
    M = rng.standard_normal((9, 9))
    ev = np.linalg.eigvals(M)
    idx, vals, pair = _spectra.fold_conjugates(ev)
    assert pair.sum() == np.count_nonzero(ev.imag > 0) == np.count_nonzero(ev.imag < 0)
    assert (~pair).sum() == np.count_nonzero(ev.imag == 0)
    assert np.all(vals.imag >= 0)
    # an unmatched lower member (not from one real matrix) is its own pair
    idx, vals, pair = _spectra.fold_conjugates([1 + 2j, 1 - 2j, 3 - 1j, 4.0])
    assert vals.tolist() == [1 + 2j, 3 + 1j, 4 + 0j] and pair.tolist() == [True, True, False]


def test_distinct_modes_zeros_by_count_and_multiplicities():
    net = paper_network()
    red = _spectra.spectrum_with_condition(net, "reduced")
    quo = _spectra.spectrum_with_condition(net, "quotient")
    assert not red[2].any() and quo[2].sum() == 2         # f = f_G = 2 (Lemma 1)
    assert np.all(quo[0][quo[2]] == 0)                      # exactly 0
    modes, mult = _spectra.distinct_modes([quo, red], keep_zero=False)
    np.testing.assert_allclose(np.real(modes), [0.2, 1.6 - np.sqrt(0.26), 1.2, 2.0,
                                                1.6 + np.sqrt(0.26)], rtol=1e-6)
    assert mult == [3, 1, 2, 1, 1]                          # 8 = 10 minus 2 zeros
    modes, mult = _spectra.distinct_modes([quo], keep_zero=True)
    assert modes[0] == 0 and mult == [2, 3]
