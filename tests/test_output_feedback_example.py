"""examples/output_feedback.py runs headless and prints what it promises.

The printed numbers are checked against the paper's numbers (K, the bounds
0.4587 and 2.5, the three groups of Theorem 3) and against computations
written here: ``control.lqr`` / ``control.lqe`` gains, dense eigenvalues of
the modes ``A - delta lambda BK`` and ``A - delta lambda FC`` over
``sigma(L-hat)`` from the reference reduced Laplacian, and a bisection of
the discrete group-consensus set on the 4-state mode built by hand.
"""

import math
import re

import control
import numpy as np
import pytest
from tests.references import PAPER_CLUSTERS, paper_adjacency, ref_reduced_laplacian
from tests.test_examples import run_example

A = np.array([[0.0, 1.0], [-1.0, 0.0]])
B = np.array([[0.0], [1.0]])
C = np.array([[1.0, 0.0]])


@pytest.fixture(scope="module")
def output(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("of")
    out = run_example("output_feedback.py", tmp / "figs", cwd=tmp)
    return out, tmp / "figs"


def number(text, pattern):
    m = re.search(pattern, text)
    assert m, pattern
    return [float(g) for g in m.groups()]


def lhat_eigs():
    return np.linalg.eigvals(ref_reduced_laplacian(paper_adjacency(), PAPER_CLUSTERS))


def test_gains_and_bounds(output):
    out, _ = output
    assert "K = [[0.41421, 1.35219]]   (u = -K v)" in out          # the paper's K
    F = control.lqe(A, np.eye(2), C, np.eye(2), 1)[0]
    f1, f2 = number(out, r"F = \[\[([-\d.]+), ([-\d.]+)\]\]\^T")
    np.testing.assert_allclose([f1, f2], F.ravel(), atol=5e-6)
    assert re.search(r"group consensus, eq. \(17\).*1\.0901\s+0\.45867", out)
    assert re.search(r"final-state pattern, eq. \(23\).*0\.2\s+2\.5", out)
    assert "port ['w[0]'] -> ['z[0]']" in out


def test_groups_of_figs_3_and_4(output):
    out, _ = output
    assert "delta = 2.5000: 3 groups at t = 40 s: {C1,C2,C4} {C3} {C5}" in out
    assert "delta = 0.4587: 5 groups at t = 40 s: {C1} {C2} {C3} {C4} {C5}" in out


def test_price_of_measuring_less(output):
    """Slowest group-consensus rates from dense eigenvalues of the modes."""
    out, _ = output
    K = control.lqr(A, B, np.eye(2), 1)[0]
    F = control.lqe(A, np.eye(2), C, np.eye(2), 1)[0]
    lam = lhat_eigs()
    ctrl = -np.linalg.eigvals(A - B @ K).real.max()
    assert number(out, r"controller poles A - BK alone: ([\d.]+)")[0] == \
        pytest.approx(ctrl, abs=5e-5)
    for delta in (2.5, 1 / (2 * (1.6 - math.sqrt(0.26)))):
        full = -max(np.linalg.eigvals(A - delta * l * B @ K).real.max() for l in lam)
        obs = -max(max(np.linalg.eigvals(A - delta * l * F @ C).real.max() for l in lam),
                   -ctrl)
        r_f, r_o, ratio = number(
            out, rf"delta = {delta:.4f}: full state ([\d.]+), output feedback ([\d.]+), "
                 r"ratio ([\d.]+)")
        assert r_f == pytest.approx(full, abs=5e-5)
        assert r_o == pytest.approx(obs, abs=5e-5)
        assert ratio == pytest.approx(obs / full, abs=5e-4)


def _upper_end(mode, lam, lo=1e-3, hi=10.0):
    """Bisection of the first delta at which some mode leaves the unit disc
    (the set is (0, d*) here: stable at lo, unstable at hi)."""
    def ok(d):
        return all(max(abs(np.linalg.eigvals(mode(d * l)))) < 1 for l in lam)

    assert ok(lo) and not ok(hi)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def test_sampled_sets_and_radius(output):
    out, _ = output
    h = 0.5
    sysd = control.c2d(control.ss(A, B, C, 0), h)
    Ad, Bd, Cd = sysd.A, sysd.B, sysd.C
    K = control.dlqr(Ad, Bd, np.eye(2), 1)[0]
    F, S, _ = control.dlqe(Ad, np.eye(2), Cd, np.eye(2), 1)
    H = Ad @ S @ Cd.T @ np.linalg.solve(Cd @ S @ Cd.T + 1, Cd @ S @ Ad.T)
    r = 1 / math.sqrt(np.linalg.eigvalsh(0.5 * (H + H.T)).max())
    assert number(out, r"error mode Schur for \|1 - sigma\| < ([\d.]+)")[0] == \
        pytest.approx(r, abs=5e-7)
    lam = lhat_eigs()

    def obs_mode(s):       # [x; v]: x+ = A x - B K v, v+ = (A - BK) v + s F C (x - v)
        return np.block([[Ad, -Bd @ K], [s * F @ Cd, Ad - Bd @ K - s * F @ Cd]])

    d_obs = _upper_end(obs_mode, lam)
    d_full = _upper_end(lambda s: Ad - s * Bd @ K, lam)
    hi_o = number(out, r"group-consensus set, output feedback: \(0, ([\d.]+)\)\n  "
                       r"group-consensus set, full state")[0]
    hi_f = number(out, r"group-consensus set, full state:      \(0, ([\d.]+)\)\n  pattern")[0]
    assert hi_o == pytest.approx(d_obs, rel=1e-4)
    assert hi_f == pytest.approx(d_full, rel=1e-4)
    assert "delta = 0.5389: 3 groups at t = 200 s: {C1,C2,C4} {C3} {C5}" in out
    # the rates per second at that delta, from the same modes
    lo_i, hi_i = number(out, r"sufficient group interval:  \(([\d.]+), ([\d.]+)\)")
    d = 0.5 * (lo_i + hi_i)
    full = -math.log(max(max(abs(np.linalg.eigvals(Ad - d * l * Bd @ K))) for l in lam)) / h
    obs = -math.log(max(max(abs(np.linalg.eigvals(obs_mode(d * l)))) for l in lam)) / h
    r_f, r_o = number(out, r"full state ([\d.]+), output feedback ([\d.]+) \(1/s\)")
    assert r_f == pytest.approx(full, abs=2e-4) and r_o == pytest.approx(obs, abs=2e-4)


def test_figures_written(output):
    _, figs = output
    pngs = sorted(p.name for p in figs.glob("*.png"))
    assert pngs == ["observer_fig3.png", "observer_fig3_sampled.png", "observer_fig4.png",
                    "observer_vs_full.png"]
    assert all((figs / p).stat().st_size > 10000 for p in pngs)
