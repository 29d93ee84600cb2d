"""Tests of gcons_control.protocol.admissible: exact coupling sets and consensus regions.

The oracle is brute force: eigenvalues of the *full* error system
``I (x) A - delta L-hat (x) BK`` (eq. (9)) or of the shifted closed loop on a
fine grid of delta -- never the implementation's own decomposition.
"""

import json
import math
import warnings

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from tests.protocol.frequency_oracle import frequency_set  # noqa: E402
from gcons_control import ClusteredNetwork, paper_network  # noqa: E402
from gcons_control.exceptions import (  # noqa: E402
    DimensionError,
    HurwitzWarning,
    NotEquitableError,
)
from gcons_control.protocol.admissible import (  # noqa: E402
    AdmissibleCoupling,
    CouplingIntervals,
    admissible_coupling,
    mode_coupling_set,
)
from gcons_control.protocol.region import consensus_region  # noqa: E402

try:
    from gcons_control.graph.generators import random_equitable_network
except ImportError:  # pragma: no cover
    random_equitable_network = None

from tests.references import quotient_lift, riccati_oscillator  # noqa: E402

# ---------------------------------------------------------------------------
# fixtures and oracles
# ---------------------------------------------------------------------------

A_OSC, B_OSC, K_RIC = riccati_oscillator()

# conditionally stable agent: A - d BK is the companion matrix of
# s^3 + d s^2 + d s + (3d - 2): Hurwitz iff d in (2/3, 1) U (2, inf) (Routh)
A_CS = np.array([[0.0, 1, 0], [0, 0, 1], [2, 0, 0]])
B_CS = np.array([[0.0], [0], [1]])
K_CS = np.array([[3.0, 1, 1]])


def _random_network(seed, n_clusters=4, spanning="cycle"):
    rng = np.random.default_rng(seed)
    sizes = rng.integers(2, 4, size=n_clusters).tolist()
    if random_equitable_network is not None:
        return random_equitable_network(n_clusters, sizes, spanning=spanning,
                                        seed=seed, n_roots=1)
    alpha = rng.uniform(0.5, 2, (n_clusters, n_clusters)) * \
        (rng.random((n_clusters, n_clusters)) < 0.5)
    np.fill_diagonal(alpha, 0)
    return ClusteredNetwork(*quotient_lift(alpha, sizes, cycle=True), convention="in")


def _abscissas(Ms):
    return np.linalg.eigvals(Ms).real.max(axis=-1)


def _oracle_group(A, B, K, net, deltas):
    """Spectral abscissa of the full error system (9) per delta."""
    Lh = np.asarray(net.reduced_laplacian)
    BK = B @ K
    big = np.kron(np.eye(Lh.shape[0]), A)[None] - \
        deltas[:, None, None] * np.kron(Lh, BK)[None]
    return _abscissas(big)


def _oracle_pattern(A, B, K, net, deltas):
    """Abscissa of I(x)A - delta L(x)BK - s (Pi_0 (x) I): the zero modes of L
    (projector Pi_0 = Theorem 3's final-state matrix) shifted far left."""
    L = net.laplacian
    L = L.toarray() if hasattr(L, "toarray") else np.asarray(L)
    Pi = net.final_state_matrix()
    BK = B @ K
    n = A.shape[0]
    s = 10.0 * (1 + np.abs(np.linalg.eigvals(A)).max())
    base = np.kron(np.eye(L.shape[0]), A) - s * np.kron(Pi, np.eye(n))
    big = base[None] - deltas[:, None, None] * np.kron(L, BK)[None]
    return _abscissas(big)


def _check_against(result_set, deltas, absc, crossings):
    """Membership agrees with the brute force off a neighbourhood of the
    boundaries and of marginal points."""
    pred = result_set.contains(deltas)
    truth = absc < 0
    near = np.abs(absc) < 1e-7
    for c in crossings:
        near |= np.abs(deltas - c) <= 1e-6 * c
    bad = (pred != truth) & ~near
    assert not bad.any(), (f"mismatch at delta = {deltas[bad][:5]} "
                           f"(set {result_set}, abscissa {absc[bad][:5]})")
    assert (~near).sum() > 0.9 * deltas.size


DELTAS = np.geomspace(1e-3, 1e2, 1500)


# ---------------------------------------------------------------------------
# the paper's example
# ---------------------------------------------------------------------------

def test_paper_example_riccati_gain_every_delta_is_admissible():
    assert np.allclose(K_RIC, [[0.41421356, 1.35219345]])
    net = paper_network()
    res = admissible_coupling(A_OSC, B_OSC, K_RIC, net)
    assert isinstance(res, AdmissibleCoupling)
    assert res.group.intervals == ((0.0, math.inf),)
    assert res.pattern.intervals == ((0.0, math.inf),)
    assert str(res.group.set) == "(0, inf)"
    assert res.paper_bound == pytest.approx(0.4587, abs=5e-5)
    assert res.pattern.paper_bound == pytest.approx(2.5)
    assert res.conservatism == math.inf and res.pattern.conservatism == math.inf
    assert res.group.paper_bound_valid and res.pattern.paper_bound_valid
    assert res.group.exact_bound == 0.0
    assert 1e-3 in res and 1e3 in res and 0.4587 in res.group
    # brute force (the infinite gain margin of the Riccati gain on Re > 0)
    grid = np.geomspace(1e-4, 1e4, 2000)
    assert np.all(_oracle_group(A_OSC, B_OSC, K_RIC, net, grid) < 0)
    assert np.all(_oracle_pattern(A_OSC, B_OSC, K_RIC, net, grid) < 0)
    json.dumps(res.to_dict())
    assert "(0, inf)" in str(res)


def test_paper_example_non_riccati_gain_bounded():
    net = paper_network()
    K = np.array([[-0.5, 1.0]])        # A - s BK Hurwitz iff 0 < s < 2 (real s)
    res = admissible_coupling(A_OSC, B_OSC, K, net)
    lam_max = np.linalg.eigvals(net.reduced_laplacian).real.max()
    assert len(res.intervals) == 1
    lo, hi = res.intervals[0]
    assert lo == 0 and hi == pytest.approx(2 / lam_max, rel=1e-12)
    assert res.group.boundaries[0][1] == pytest.approx(lam_max)
    assert not res.group.paper_bound_valid and math.isnan(res.conservatism)
    assert "NOT inside" in res.group.conservatism_note
    _check_against(res.group.set, DELTAS, _oracle_group(A_OSC, B_OSC, K, net, DELTAS),
                   [hi])
    _check_against(res.pattern.set, DELTAS,
                   _oracle_pattern(A_OSC, B_OSC, K, net, DELTAS),
                   res.pattern.set.intervals[0][1:])


# ---------------------------------------------------------------------------
# one mode: analytic answers, both candidate sources
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("lam", [0.5, 1.0, 3.0])
def test_conditionally_stable_mode_two_intervals(lam):
    r = mode_coupling_set(A_CS, B_CS, K_CS, lam)
    assert len(frequency_set(A_CS, B_CS, K_CS, lam)) == 2
    expect = ((2 / 3 / lam, 1 / lam), (2 / lam, math.inf))
    assert len(r.intervals) == 2
    for (lo, hi), (elo, ehi) in zip(r.intervals, expect):
        assert lo == pytest.approx(elo, rel=1e-10)
        assert hi == pytest.approx(ehi, rel=1e-10) or hi == ehi
    assert r.crossings == pytest.approx([2 / 3 / lam, 1 / lam, 2 / lam], rel=1e-10)
    assert 0.8 / lam in r and 1.5 / lam not in r and 0.5 / lam not in r


def test_complex_mode_riccati_gain_threshold_and_conservatism():
    lam = 0.1339745962155613 + 0.5j          # 1 - exp(i pi / 6)
    r = mode_coupling_set(A_OSC, B_OSC, K_RIC, lam)
    assert len(r.intervals) == 1 and r.intervals[0][1] == math.inf
    d_star = r.intervals[0][0]
    assert d_star > 0
    # at the threshold an eigenvalue sits on the imaginary axis
    mu = np.linalg.eigvals(A_OSC - d_star * lam * B_OSC @ K_RIC)
    assert np.abs(mu.real).min() < 1e-10
    # the paper's Lyapunov argument gives delta >= 1 / (2 Re lambda)
    assert 1 / (2 * lam.real) > d_star
    # the conjugate has the same set
    r2 = mode_coupling_set(A_OSC, B_OSC, K_RIC, np.conj(lam))
    assert r2.intervals == r.intervals


def test_network_with_complex_spectrum_threshold_and_conservatism():
    # directed 12-cycle quotient (eigenvalues 1 - exp(2 pi i k / 12)) and
    # intra-cluster 3-cycles (complex L-hat eigenvalues)
    N = 12
    alpha = np.zeros((N, N))
    for i in range(N):
        alpha[(i + 1) % N, i] = 1.0
    net = ClusteredNetwork(*quotient_lift(alpha, [3] * N, intra=1.0, cycle=True), convention="in")
    red = np.linalg.eigvals(net.reduced_laplacian)
    assert np.abs(red.imag).max() > 0.5
    res = admissible_coupling(A_OSC, B_OSC, K_RIC, net)
    for s in (res.group, res.pattern):
        assert len(s.intervals) == 1 and s.intervals[0][1] == math.inf
        assert s.paper_bound_valid
        if s.exact_bound == 0:
            assert s.conservatism == math.inf
        else:
            assert s.conservatism == pytest.approx(s.paper_bound / s.exact_bound)
        assert s.conservatism >= 1
    # the 12-cycle mode 1 - exp(i pi / 6) of L_G sets the pattern threshold
    assert res.pattern.exact_bound > 0.3
    assert res.pattern.boundaries[0][1] == pytest.approx(1 - np.exp(-1j * np.pi / 6))
    assert 1 < res.pattern.conservatism < math.inf
    grid = np.geomspace(1e-2, 10, 150)
    _check_against(res.group.set, grid, _oracle_group(A_OSC, B_OSC, K_RIC, net, grid),
                   [e for e, _ in res.group.boundaries])
    _check_against(res.pattern.set, grid,
                   _oracle_pattern(A_OSC, B_OSC, K_RIC, net, grid),
                   [e for e, _ in res.pattern.boundaries])


@pytest.mark.parametrize("seed", [3, 11, 29])
def test_random_networks_several_intervals_against_brute_force(seed):
    net = _random_network(seed)
    assert net.is_consensusable()
    res = admissible_coupling(A_CS, B_CS, K_CS, net)
    assert len(res.group.intervals) >= 1
    _check_against(res.group.set, DELTAS, _oracle_group(A_CS, B_CS, K_CS, net, DELTAS),
                   [e for e, _ in res.group.boundaries])
    _check_against(res.pattern.set, DELTAS,
                   _oracle_pattern(A_CS, B_CS, K_CS, net, DELTAS),
                   [e for e, _ in res.pattern.boundaries])
    # the pattern set is inside the group set (sigma(L-hat) subset sigma(L)\0)
    inside = res.pattern.set.contains(DELTAS)
    assert np.all(res.group.set.contains(DELTAS)[inside])
    # the frequency-response oracle, mode by mode
    for m in res.group.modes + res.pattern.modes:
        if m.eigenvalue != 0:
            f = frequency_set(A_CS, B_CS, K_CS, m.eigenvalue)
            assert len(f) == len(m.intervals)
            assert np.allclose(np.array(f), np.array(m.intervals), rtol=1e-8)


def _two_cluster_network():
    # L-hat = diag(1, 1.15), L_G eigenvalues {0, 0.05}
    W = np.zeros((4, 4))
    W[1, 0] = 1.0          # 0 -> 1
    W[3, 2] = 1.1          # 2 -> 3
    W[2, 0] = W[3, 0] = 0.05
    return ClusteredNetwork(W, [[0, 1], [2, 3]])


def test_conditionally_stable_network_several_pieces():
    net = _two_cluster_network()
    res = admissible_coupling(A_CS, B_CS, K_CS, net)
    assert np.allclose(np.sort(np.linalg.eigvals(net.reduced_laplacian).real), [1, 1.15])
    # (2/3, 1) U (2, inf) intersected with the same scaled by 1/1.15
    assert len(res.group.intervals) == 2
    assert np.allclose(np.array(res.group.intervals),
                       [[2 / 3, 1 / 1.15], [2, math.inf]], rtol=1e-10)
    assert str(res.group.set) == "(0.666667, 0.869565) U (2, inf)"
    assert [lam for _, lam in res.group.boundaries] == pytest.approx([1, 1.15, 1])
    # pattern: also lambda = 0.05 of L_G -> (40/3, 20) U (40, inf)
    assert np.allclose(np.array(res.pattern.intervals), [[40 / 3, 20], [40, math.inf]],
                       rtol=1e-10)
    assert res.group.paper_bound == pytest.approx(0.5)
    assert not res.group.paper_bound_valid
    _check_against(res.group.set, DELTAS, _oracle_group(A_CS, B_CS, K_CS, net, DELTAS),
                   [e for e, _ in res.group.boundaries])
    _check_against(res.pattern.set, DELTAS,
                   _oracle_pattern(A_CS, B_CS, K_CS, net, DELTAS), [40 / 3, 20, 40])
    # on the paper's network the first pieces do not overlap: one interval
    pn = admissible_coupling(A_CS, B_CS, K_CS, paper_network())
    lmin = np.linalg.eigvals(paper_network().reduced_laplacian).real.min()
    assert len(pn.group.intervals) == 1
    assert pn.group.intervals[0] == pytest.approx((2 / lmin, math.inf))


def test_random_systems_pencil_frequency_and_brute_force_agree():
    rng = np.random.default_rng(2024)
    grid = np.geomspace(1e-3, 1e3, 3000)
    for trial in range(40):
        n = int(rng.integers(1, 5))
        m = 1 if trial % 2 == 0 else int(rng.integers(1, 3))
        A = rng.normal(size=(n, n))
        B = rng.normal(size=(n, m))
        K = rng.normal(size=(m, n))
        lam = complex(rng.uniform(0.1, 2.0), rng.normal() if trial % 3 else 0.0)
        r = mode_coupling_set(A, B, K, lam)
        absc = _abscissas(A[None] - grid[:, None, None] * lam * (B @ K)[None])
        _check_against(r.set, grid, absc, r.crossings)
        if m == 1:
            f = frequency_set(A, B, K, lam)
            assert len(f) == len(r.intervals)
            assert np.allclose(np.array(f), np.array(r.intervals), rtol=1e-7)


# ---------------------------------------------------------------------------
# degenerate cases
# ---------------------------------------------------------------------------

def test_singular_pencil_is_empty():
    # K = [1, 0]: trace(A - d lam BK) = 0 for real lam -> never Hurwitz; the
    # Kronecker pencil is singular (det = 0 for every d)
    K = np.array([[1.0, 0.0]])
    for lam in (0.5, 2.0):
        assert mode_coupling_set(A_OSC, B_OSC, K, lam).set.is_empty
    assert admissible_coupling(A_OSC, B_OSC, K, paper_network()).group.is_empty


def test_fixed_unstable_mode_and_zero_gain_are_empty():
    A = np.diag([1.0, -1.0])
    B = np.array([[0.0], [1.0]])                 # the unstable mode is uncontrollable
    K = np.array([[5.0, 5.0]])
    assert mode_coupling_set(A, B, K, 1.0).set.is_empty
    assert mode_coupling_set(A_OSC, B_OSC, np.zeros((1, 2)), 1.0).set.is_empty
    r = mode_coupling_set(A_OSC, B_OSC, np.zeros((1, 2)), 1.0)
    assert r.method == "constant"


def test_zero_eigenvalue_and_hurwitz_A():
    assert mode_coupling_set(A_OSC, B_OSC, K_RIC, 0).set.is_empty
    Ah = np.array([[-1.0, 1.0], [0.0, -2.0]])
    assert mode_coupling_set(Ah, B_OSC, K_RIC, 0).intervals == ((0.0, math.inf),)
    with pytest.warns(HurwitzWarning):
        admissible_coupling(Ah, B_OSC, K_RIC, paper_network())


def test_not_consensusable_network_group_set_empty():
    # cluster {0, 1}: two nodes without in-edges, no tree spans both
    W = np.zeros((4, 4))
    W[2, 0] = W[2, 1] = W[3, 0] = W[3, 1] = 0.5
    W[2, 3] = W[3, 2] = 1.0
    net = ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in")
    assert not net.is_consensusable()
    res = admissible_coupling(A_OSC, B_OSC, K_RIC, net)
    assert res.group.is_empty and res.paper_bound == math.inf
    assert res.group.modes[0].eigenvalue == 0
    assert "no delta > 0 works" in res.group.conservatism_note


def test_repeated_and_conjugate_eigenvalues_deduplicated():
    net = paper_network()
    res = admissible_coupling(A_OSC, B_OSC, K_RIC, net)
    lams = [m.eigenvalue for m in res.group.modes]
    assert len(lams) == 4                          # 1.09, 1.2 (x2), 2, 2.11
    assert sum(m.multiplicity for m in res.group.modes) == 5
    assert sum(m.multiplicity for m in res.pattern.modes) == 8   # 10 minus 2 zeros


# ---------------------------------------------------------------------------
# interval sets
# ---------------------------------------------------------------------------

def test_coupling_intervals_api():
    s = CouplingIntervals(((0.31, 2.4), (5.1, math.inf)))
    assert str(s) == "(0.31, 2.4) U (5.1, inf)"
    assert 1 in s and 2.4 not in s and 0.31 not in s and 1e9 in s
    assert s.infimum == 0.31 and s.supremum == math.inf and not s.is_bounded
    assert len(s) == 2 and list(s) == [(0.31, 2.4), (5.1, math.inf)]
    assert str(CouplingIntervals()) == "empty" and CouplingIntervals().is_empty
    assert math.isnan(CouplingIntervals().infimum)
    assert s.to_dict() == {"intervals": [[0.31, 2.4], [5.1, "inf"]],
                           "text": "(0.31, 2.4) U (5.1, inf)"}
    assert s.contains([0.1, 1, 3, 6]).tolist() == [False, True, False, True]
    with pytest.raises(ValueError):
        CouplingIntervals(((2.0, 1.0),))
    with pytest.raises(ValueError):
        CouplingIntervals(((0.0, 2.0), (1.0, 3.0)))


# ---------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------

def test_validation_errors_name_the_matrix():
    net = paper_network()
    with pytest.raises(DimensionError, match="A"):
        admissible_coupling(np.ones((2, 3)), B_OSC, K_RIC, net)
    with pytest.raises(DimensionError, match="B"):
        admissible_coupling(A_OSC, np.ones((3, 1)), K_RIC, net)
    with pytest.raises(DimensionError, match="K"):
        admissible_coupling(A_OSC, B_OSC, np.ones((1, 3)), net)
    with pytest.raises(DimensionError, match="K"):
        consensus_region(A_OSC, B_OSC, np.ones((2, 2)))
    with pytest.raises(TypeError, match="method"):
        admissible_coupling(A_OSC, B_OSC, K_RIC, net, method="frequency")
    with pytest.raises(ValueError):
        mode_coupling_set(A_OSC, B_OSC, K_RIC, complex("nan"))
    with pytest.raises(ValueError):
        admissible_coupling(A_OSC, B_OSC, K_RIC, net, tol=-1)
    with pytest.raises(TypeError):
        admissible_coupling(A_OSC, B_OSC, K_RIC, np.eye(3))
    with pytest.raises(ValueError):
        admissible_coupling(A_OSC + 0j, B_OSC, K_RIC, net)


def test_non_equitable_network_raises():
    W = np.zeros((4, 4))
    W[1, 0] = W[3, 2] = 1.0
    W[2, 0] = 1.0                         # node 2 hears cluster 0, node 3 does not
    net = ClusteredNetwork(W, [[0, 1], [2, 3]])
    with pytest.raises(NotEquitableError):
        admissible_coupling(A_OSC, B_OSC, K_RIC, net)


def test_inputs_not_mutated():
    A, B, K = A_OSC.copy(), B_OSC.copy(), K_RIC.copy()
    admissible_coupling(A, B, K, paper_network())
    consensus_region(A, B, K, n=11)
    assert np.array_equal(A, A_OSC) and np.array_equal(B, B_OSC)
    assert np.array_equal(K, K_RIC)


# ---------------------------------------------------------------------------
# consensus region
# ---------------------------------------------------------------------------

def test_consensus_region_matches_mode_sets_and_boundary():
    reg = consensus_region(A_OSC, B_OSC, K_RIC, extent=(-1, 3, -3, 3), n=(81, 61))
    # grid mask = exact membership
    S = reg.re[None, :] + 1j * reg.im[:, None]
    assert np.array_equal(reg.mask, reg.contains(S))
    # symmetric about the real axis
    assert np.array_equal(reg.mask, reg.mask[::-1])
    # delta * lambda in S  <=>  delta in the mode set
    for lam in (1.0, 0.134 + 0.5j, 0.3 + 2j):
        r = mode_coupling_set(A_OSC, B_OSC, K_RIC, lam)
        d = np.geomspace(1e-2, 1e2, 300)
        near = np.zeros(d.shape, bool)
        for c in r.crossings:
            near |= np.abs(d - c) <= 1e-6 * c
        assert np.array_equal(reg.contains(d * lam)[~near], r.set.contains(d)[~near])
    # boundary points: -1 / G(j omega), an eigenvalue on the imaginary axis
    assert reg.boundary_kind == "curve"
    b = reg.boundary[::25]
    w = reg.boundary_omega[::25]
    ok = np.abs(1 - w ** 2) > 1e-6
    b, w = b[ok], w[ok]
    G = (K_RIC[0, 1] * 1j * w + K_RIC[0, 0]) / (1 - w ** 2)
    assert np.allclose(b, -1 / G)
    M = A_OSC[None] - b[:, None, None] * (B_OSC @ K_RIC)[None]
    assert np.abs(np.linalg.eigvals(M).real).min(axis=1).max() < 1e-9
    assert 0.5 in reg and (0.05 + 3j) not in reg
    json.dumps(reg.to_dict())
    assert "Consensus region" in str(reg)


def test_consensus_region_multi_input_boundary_points():
    rng = np.random.default_rng(5)
    A = rng.normal(size=(3, 3))
    B = rng.normal(size=(3, 2))
    K = rng.normal(size=(2, 3))
    reg = consensus_region(A, B, K, n=15, omega=np.linspace(-20, 20, 401))
    assert reg.boundary_kind == "points" and reg.boundary.size > 0
    M = A[None] - reg.boundary[:, None, None] * (B @ K)[None]
    mu = np.linalg.eigvals(M)
    # each boundary point has an eigenvalue j omega
    dist = np.abs(mu - 1j * reg.boundary_omega[:, None]).min(axis=1)
    assert dist.max() < 1e-6 * (1 + np.abs(reg.boundary).max())
    with pytest.raises(ValueError):
        consensus_region(A, B, K, extent=(1, 0, 0, 1))


def test_plots_headless():
    import matplotlib.pyplot as plt

    net = paper_network()
    reg = consensus_region(A_OSC, B_OSC, K_RIC, n=31)
    out = reg.plot(net=net, delta=2.5)
    # the overlays (up to 2.5 * 2.11) forced a wider grid
    assert out.axes[0, 0].get_xlim()[1] > 2.5 * 2.1
    assert len(out.artists["reduced"].get_xdata()) == 5
    assert len(out.artists["quotient"].get_xdata()) == 5
    plt.close(out.figure)
    fig, ax = plt.subplots()
    out = reg.plot(ax=ax)
    assert out.artists["reduced"] is None and out.figure is fig
    plt.close(fig)
    with pytest.raises(ValueError):
        reg.plot(net=net)
    out = admissible_coupling(A_CS, B_CS, K_CS, _two_cluster_network()).plot()
    assert len(out.artists["group"]) == 2
    plt.close(out.figure)


def test_warnings_clean_for_normal_use():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        admissible_coupling(A_OSC, B_OSC, K_RIC, paper_network())
        consensus_region(A_OSC, B_OSC, K_RIC, n=11)


# ---------------------------------------------------------------------------
# keywords and scale-free defaults (issues 9 and 10)
# ---------------------------------------------------------------------------

def test_tolerance_keywords():
    net = paper_network()
    with pytest.raises(TypeError, match="zero_tol"):
        admissible_coupling(A_OSC, B_OSC, K_RIC, net, zero_tol=1e-8)
    res = admissible_coupling(A_OSC, B_OSC, K_RIC, net, eig_tol=1e-6)
    d = res.to_dict()
    assert d["eig_tol"] == 1e-6 and d["tol"] == 100 * np.finfo(float).eps and "zero_tol" not in d
    with pytest.raises(ValueError, match="eig_tol"):
        admissible_coupling(A_OSC, B_OSC, K_RIC, net, eig_tol=-1.0)


@pytest.mark.parametrize("s", [1e-6, 1.0, 1e6])
def test_mode_set_is_free_of_the_time_unit(s):
    """(s A, B, s K): the mode matrices are s (A - d lambda BK), Hurwitz
    exactly when the unscaled ones are, so the set is the same -- Routh
    gives (2/3, 1) U (2, inf) for the conditionally stable agent at lambda = 1
    -- for agents a million times slower or faster (no search window or
    realness filter with a floor of 1)."""
    r = mode_coupling_set(s * A_CS, B_CS, s * K_CS, 1.0)
    np.testing.assert_allclose([e for iv in r.intervals for e in iv],
                               [2 / 3, 1, 2, math.inf], rtol=1e-9)


@pytest.mark.parametrize("c", [1e-9, 1e9])
def test_network_sets_scale_by_one_over_c(c):
    """(c W): every endpoint of the exact sets divided by c, the number of
    intervals unchanged (the bounded set of the conditionally stable agent)."""
    net = _two_cluster_network()
    W = np.asarray(net.adjacency)
    res = admissible_coupling(A_CS, B_CS, K_CS, net)
    res_c = admissible_coupling(A_CS, B_CS, K_CS,
                                ClusteredNetwork(c * W, [list(x) for x in net.cluster_positions], convention="in"))
    for s, sc in ((res.group, res_c.group), (res.pattern, res_c.pattern)):
        assert len(s.intervals) == len(sc.intervals) >= 2
        np.testing.assert_allclose(np.array(sc.intervals) * c, np.array(s.intervals),
                                   rtol=1e-9)


@pytest.mark.parametrize("s", [1e-6, 1.0, 1e6])
def test_consensus_region_default_window_is_relative(s):
    """The default extent is (-w, 3w, -2w, 2w) with w = 2 ||A|| / ||BK||: a
    slower agent gets a proportionally smaller window, no floor at 1."""
    reg = consensus_region(s * A_OSC, B_OSC, K_RIC, n=5)
    w = 2 * s * np.linalg.norm(A_OSC, 2) / np.linalg.norm(B_OSC @ K_RIC, 2)
    np.testing.assert_allclose(reg.extent, (-w, 3 * w, -2 * w, 2 * w), rtol=1e-12)
    # time scaling of the whole agent (s A, s K) leaves the region unchanged
    reg2 = consensus_region(s * A_OSC, B_OSC, s * K_RIC, n=(41, 31))
    ref = consensus_region(A_OSC, B_OSC, K_RIC, n=(41, 31))
    np.testing.assert_allclose(reg2.extent, ref.extent, rtol=1e-12)
    assert np.array_equal(reg2.mask, ref.mask)
