"""The consensus region and the port root locus in any state units.

``consensus_region`` decides each point ``sigma`` of its grid as
``modal_stability`` decides a mode (inside, outside, or undecided in
``.uncertain``), and ``port_root_locus`` carries the undecided gains of
``mode_coupling_set``.  Expected values: ``np.linalg.eigvals`` of each mode
with its first-order error bound (``_certain_verdict``), and where double
precision cannot tell, exact rational arithmetic on the user's floating-point
matrices (:mod:`tests.protocol.exact_modes`).
"""

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcons_control import consensus_region, modal_stability, mode_coupling_set, port_root_locus
from gcons_control.exceptions import PrecisionWarning
from tests.protocol.exact_modes import exact_product, exact_stable
from tests.protocol.test_realization_invariance import (
    A3, AGENTS, B3, K3, N_DENSE, NET4, SETTINGS, _certain_verdict, _dense_case, _diagonal,
    _well_conditioned, change_units, dense, sampled_chain)


def _truth(A, B, K, G, sigma, discrete):
    """Whether ``A - sigma BK`` is stable: the double-precision brute force,
    exact arithmetic where that cannot tell."""
    t = _certain_verdict(A - sigma * (B @ K), discrete)
    return exact_stable(A, G, sigma, discrete) if t is None else t


def _region(A, B, K, dt, extent, n):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        reg = consensus_region(A, B, K, dt=dt, extent=extent, n=n, omega=[0.0, 1.0])
    assert any(issubclass(x.category, PrecisionWarning) for x in w) == bool(reg.uncertain.any())
    assert not np.any(reg.mask & reg.uncertain)
    return reg


def _region_case(A, B, K, At, Bt, Kt, dt, n=(11, 7)):
    """Both realizations' regions on one window (around the lambda = 1 mode
    set): every decided point agrees with the truth of its own matrices, and
    a point decided in both has one verdict unless the two exact truths
    differ (rounding ``T A T^-1`` moved the boundary).  Returns counts."""
    disc = dt is not None
    ends = [x for iv in mode_coupling_set(A, B, K, 1.0, dt=dt).set.intervals for x in iv
            if 0 < x < math.inf] or [1.0]
    s = max(ends)
    ext = (-0.25 * s, 1.5 * s, -0.5 * s, 0.5 * s)
    regs = [_region(*m, dt, ext, n) for m in ((A, B, K), (At, Bt, Kt))]
    S = (regs[0].re[None, :] + 1j * regs[0].im[:, None]).ravel()
    counts = dict(points=S.size, same=0, undecided=0, changed=0, wrong=0)
    truths = []
    for reg, (X, Y, Z) in zip(regs, ((A, B, K), (At, Bt, Kt))):
        G = exact_product(Y, Z)
        decided = ~reg.uncertain.ravel()
        t = np.array([_truth(X, Y, Z, G, x, disc) if d else None for x, d in zip(S, decided)])
        counts["wrong"] += int(np.sum(reg.mask.ravel()[decided] != t[decided].astype(bool)))
        truths.append(t)
    both = ~regs[0].uncertain.ravel() & ~regs[1].uncertain.ravel()
    differ = both & (regs[0].mask.ravel() != regs[1].mask.ravel())
    counts["undecided"] = int(np.sum(~both))
    counts["changed"] = int(np.sum(differ))
    counts["same"] = int(np.sum(both & ~differ))
    assert counts["wrong"] == 0, (counts, ext)
    # a changed verdict is a change of the exact matrices' own region
    assert np.all(truths[0][differ] != truths[1][differ])
    return counts


def _diagonal_case(k, log_cond, seed):
    _, A, B, K, dt = AGENTS[k]
    return (A, B, K) + change_units(A, B, K, _diagonal(A.shape[0], log_cond, seed)) + (dt,)


def _dense(k, log_cond, seed):
    (A, B, K), (At, Bt, Kt), dt = _dense_case(k, log_cond, seed)
    return A, B, K, At, Bt, Kt, dt


@settings(max_examples=4, **SETTINGS)
@given(st.integers(0, len(AGENTS) - 1), st.floats(0.0, 6.0), st.integers(0, 2**31))
def test_region_in_diagonal_units(k, log_cond, seed):
    """``x -> D x`` (``D`` diagonal, up to 6 decades): no point decided
    wrongly; the balanced realization does not depend on ``D``, so every
    point decided in both realizations keeps its verdict."""
    c = _region_case(*_diagonal_case(k, log_cond, seed))
    assert c["changed"] == 0, c


@settings(max_examples=4, **SETTINGS)
@given(st.integers(0, N_DENSE - 1), st.floats(0.0, 6.0), st.integers(0, 2**31))
def test_region_in_dense_coordinates(k, log_cond, seed):
    """``x -> T x``, ``cond(T)`` up to 1e6, continuous and sampled down to
    ``h = 1e-3``: no point decided wrongly."""
    _region_case(*_dense(k, log_cond, seed))


@pytest.mark.slow
def test_region_in_any_coordinates_many():
    """60 realizations (diagonal and dense ``T``, ``cond(T)`` up to 1e6);
    the counts are printed (``pytest -s``)."""
    total = dict(points=0, same=0, undecided=0, changed=0, wrong=0)
    rng = np.random.default_rng(21)
    for case in range(60):
        log_cond, seed = float(rng.uniform(0.0, 6.0)), int(rng.integers(2**31))
        if case % 2:
            c = _region_case(*_dense(case % N_DENSE, log_cond, seed))
        else:
            c = _region_case(*_diagonal_case(case % len(AGENTS), log_cond, seed))
            assert c["changed"] == 0, c
        for key in total:
            total[key] += c[key]
    print("consensus_region over 60 realizations:", total)
    assert total["wrong"] == 0


def test_region_reports_what_the_two_valued_rule_guessed():
    """The chain of integrators sampled at ``h = 1e-3`` (poles placed at
    0.2, 0.4, 0.6 +- 0.3j) in coordinates ``x -> T x`` (dense, ``cond(T) =
    10^2.1``): at ``sigma = 1.0391`` the mode is Schur in exact arithmetic
    (inside the original set ``(0.5115, 1.3855)``), but its computed
    eigenvalues' error bounds reach the unit circle.  A two-valued rule
    (stable or not) put the point outside the region; the region reports it
    undecided with a ``PrecisionWarning`` -- and the same verdict as
    ``modal_stability`` on every mode of a network."""
    A, B, K, At, Bt, Kt, dt = _dense(3, 2.1, 3)
    assert dt == 1e-3
    sigma = 1.0391409789247332
    assert _certain_verdict(At - sigma * Bt @ Kt, True) is None
    assert exact_stable(At, exact_product(Bt, Kt), sigma, True)
    with pytest.warns(PrecisionWarning, match="undecided"):
        reg = consensus_region(At, Bt, Kt, dt=dt, extent=(sigma - 0.1, sigma + 0.1, -0.1, 0.1),
                               n=(3, 3))
    assert reg.re[1] == pytest.approx(sigma, rel=1e-15) and reg.im[1] == 0.0
    assert reg.uncertain[1, 1] and not reg.mask[1, 1]
    with pytest.warns(PrecisionWarning, match="undecided"):
        assert not reg.contains(sigma)
    assert "undecided" in str(reg)
    # one rule with modal_stability: sigma(L-hat) of NET4 is {2, 2.5}
    lam = np.linalg.eigvals(dense(NET4.reduced_laplacian))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ms = modal_stability(At, Bt, Kt, NET4, 0.45, dt=dt)
        got = [reg.contains(0.45 * x) for x in ms.eigenvalues]
    assert np.allclose(np.sort(lam.real), [2.0, 2.5])
    assert got == list(ms.hurwitz) == [False, False] and ms.uncertain.all()
    # in the original coordinates the same point is certified inside
    assert consensus_region(A, B, K, dt=dt, n=3).contains(sigma)


def test_region_plot_marks_undecided_points():
    A, B, K, At, Bt, Kt, dt = _dense(3, 2.1, 3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reg = consensus_region(At, Bt, Kt, dt=dt, extent=(0.9, 1.2, -0.1, 0.1), n=(3, 3))
        out = reg.plot()
    import matplotlib.pyplot as plt

    labels = [ln.get_label() for ln in out.axes[0, 0].lines]
    assert "undecided" in labels
    plt.close(out.figure)


def test_region_grid_holds_zero_exactly():
    """A window that contains 0 at a grid point has it exactly (linspace
    leaves a rounding error there, where the mode of the oscillator is
    ``A`` perturbed below its error bound); the mode of 0 is ``A``, whose
    eigenvalues +-j no coupling moves: outside, decided."""
    from gcons_control import consensus_gain, harmonic_oscillator

    A, B = harmonic_oscillator()
    K = consensus_gain(A, B)[0]
    for n in (21, (41, 31)):
        with warnings.catch_warnings():
            warnings.simplefilter("error", PrecisionWarning)
            reg = consensus_region(A, B, K, n=n)
        assert 0.0 in reg.re and 0.0 in reg.im and not reg.uncertain.any()


def test_port_root_locus_carries_undecided_gains():
    """The chain at ``h = 1e-3`` in coordinates mixed by a random orthogonal
    ``T``: ``mode_coupling_set`` leaves gains undecided; the locus reports
    the same ones (``.uncertain``), none of them in ``stable_gains``, and
    says so in text and with a ``PrecisionWarning``.  A well-scaled agent
    has none."""
    A, B, K = sampled_chain(1e-3)
    At, Bt, Kt = change_units(A, B, K, _well_conditioned(4, 0.0, 0))
    with pytest.warns(PrecisionWarning, match="undecided"):
        ref = mode_coupling_set(At, Bt, Kt, 1.0, dt=1e-3)
    with pytest.warns(PrecisionWarning, match="undecided"):
        rl = port_root_locus(At, Bt, Kt, dt=1e-3, net=NET4)
    assert rl.uncertain and str(rl.uncertain) == str(ref.uncertain)
    assert str(rl.stable_gains) == str(ref.set)
    assert 1.0 not in rl.stable_gains and 1.0 in rl.uncertain
    assert _certain_verdict(At - Bt @ Kt, True) is None
    assert exact_stable(At, exact_product(Bt, Kt), 1.0, True)
    assert "undecided in double precision" in str(rl)
    assert "uncertain" in rl.to_dict()
    with warnings.catch_warnings():
        warnings.simplefilter("error", PrecisionWarning)
        clean = port_root_locus(A3, B3, K3)
    assert not clean.uncertain


def test_region_decides_near_the_boundary_in_other_units():
    """The companion agent ``(A3, B3, K3)`` sampled at ``h = 1e-3`` in units
    ``x -> diag(887.09, 158489, 3.0845) x``: within ``1e-7`` of the ends
    ``0.99850638`` and ``2.00399237`` of the mode set, inside it, the mode is
    Schur in exact arithmetic, and the double-precision brute force cannot
    tell.  The two-valued rule on the user's matrices put these points
    outside; in the balanced realization they are certified inside."""
    _, A, B, K, dt = AGENTS[2]
    assert dt == 1e-3
    At, Bt, Kt = change_units(A, B, K, np.diag([887.089752, 158489.319, 3.08449373]))
    G = exact_product(Bt, Kt)
    for sigma in (0.9985062804376861, 2.0039925688156583):
        assert _certain_verdict(At - sigma * Bt @ Kt, True) is None
        assert exact_stable(At, G, sigma, True)
    with warnings.catch_warnings():
        warnings.simplefilter("error", PrecisionWarning)
        reg = consensus_region(At, Bt, Kt, dt=dt, n=3, omega=[0.0, 1.0])
        assert reg.contains([0.9985062804376861, 2.0039925688156583]).all()
