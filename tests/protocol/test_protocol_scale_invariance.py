"""Property tests: the protocol's decisions do not depend on the
units of the weights, nor on how nodes and clusters are numbered.

For a random equitable network ``W`` (weights ``10^U(-8, 8)``: 16 decades
inside one network), a random agent and a coupling ``delta``, the instance
``(c W, delta / c)`` with ``c = 10^U(-12, 12)`` and the nodes and clusters
relabelled at random must give

* the same ``modal_stability`` verdicts (all three spectra), zero counts and
  abscissas;
* ``coupling_bounds`` scaled by exactly ``1 / c``;
* ``admissible_coupling`` sets whose endpoints scale by ``1 / c``;
* the same ``asymptotic_pattern`` groups (clusters renamed).

A decision is only defined to the precision of the data: an instance whose
reference decision would change under a perturbation of the eigenvalues
within their first-order error bound (``eps ||M|| / s``, computed here with
numpy/scipy) is discarded with ``assume`` -- the package is never asked to
decide what double precision cannot.  Everything the comparison needs is
computed here independently (numpy, scipy, networkx via tests.references).
"""

import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import gcons_control as gc
from tests.references import (
    ref_forest_size,
    ref_laplacian,
    ref_quotient_laplacian,
    ref_reduced_laplacian,
)

EPS = np.finfo(float).eps
SETTINGS = dict(deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


# ---------------------------------------------------------------------------
# instances
# ---------------------------------------------------------------------------

def spread_lift(rng, decades=16):
    """Equitable by construction: 2-3 clusters of 1-3 nodes, each a directed
    ring (strongly connected, so G has cluster spanning trees); every node
    of C_i receives alpha_ij (probability 0.6 per pair) from C_j, split over
    a random subset of C_j; all weights 10^U(-decades/2, decades/2)."""
    N = int(rng.integers(2, 4))
    sizes = rng.integers(1, 4, N)
    if sizes.max() < 2:
        sizes[0] = 2
    off = np.r_[0, np.cumsum(sizes)]
    clusters = [list(range(off[i], off[i + 1])) for i in range(N)]
    W = np.zeros((off[-1], off[-1]))

    def weight():
        return 10.0 ** rng.uniform(-decades / 2, decades / 2)

    for i in range(N):
        for j in range(N):
            if i != j and rng.random() < 0.6:
                a = weight()
                for l in clusters[i]:
                    k = rng.choice(clusters[j], size=int(rng.integers(1, len(clusters[j]) + 1)),
                                   replace=False)
                    u = rng.uniform(0.2, 1.0, k.size)
                    W[l, k] += a * u / u.sum()
        c = clusters[i]
        if len(c) > 1:
            for a_, b_ in zip(c, c[1:] + c[:1]):
                W[b_, a_] += weight()
    return W, clusters


def relabel(rng, W, clusters):
    """New node p[v] is old node v; clusters listed in a random order q (new
    cluster k is old cluster q[k]), members in a random order (so another
    representative)."""
    n = W.shape[0]
    p = rng.permutation(n)
    P = np.zeros((n, n))
    P[p, np.arange(n)] = 1.0
    q = rng.permutation(len(clusters))
    new = [[int(p[v]) for v in rng.permutation(clusters[k])] for k in q]
    return P @ W @ P.T, new, q


def agent(rng, n, riccati):
    """An unstable agent (abscissa in [0.1, 1]), B with 1 or 2 inputs, the
    Riccati gain or a random one (bounded coupling sets)."""
    A = rng.standard_normal((n, n))
    A += (rng.uniform(0.1, 1.0) - np.max(np.linalg.eigvals(A).real)) * np.eye(n)
    B = rng.standard_normal((n, int(rng.integers(1, min(n, 2) + 1))))
    if riccati:
        K = gc.consensus_gain(A, B)[0]
    else:
        K = rng.standard_normal((B.shape[1], n))
    return A, B, K


@st.composite
def instances(draw):
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    W, clusters = spread_lift(rng)
    n = draw(st.integers(1, 3))
    A, B, K = agent(rng, n, draw(st.booleans()))
    lhat = np.linalg.eigvals(ref_reduced_laplacian(W, clusters))
    delta = 10.0 ** rng.uniform(-2, 2) / float(np.exp(np.mean(np.log(np.abs(lhat)))))
    c = 10.0 ** draw(st.floats(-12, 12))
    W2, clusters2, q = relabel(rng, c * W, clusters)
    return dict(W=W, clusters=clusters, A=A, B=B, K=K, delta=delta, c=c,
                W2=W2, clusters2=clusters2, q=q)


def networks(case):
    return (gc.ClusteredNetwork(case["W"], case["clusters"], convention="in"),
            gc.ClusteredNetwork(case["W2"], case["clusters2"], convention="in"))


# ---------------------------------------------------------------------------
# independent reference: eigenvalues, their error bounds, robust verdicts
# ---------------------------------------------------------------------------

def eig_with_errors(M):
    """Eigenvalues of M and first-order error bounds eps ||M||_F / s_i."""
    if M.size == 0:
        return np.zeros(0, complex), np.zeros(0)
    w, vl, vr = sla.eig(M, left=True, right=True)
    s = np.abs(np.sum(vl.conj() * vr, axis=0)) / (
        np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0))
    return w, EPS * np.linalg.norm(M) / np.maximum(s, 1e-300)


def nonzero(M, count):
    """Eigenvalues (and error bounds) without the `count` nearest 0."""
    w, err = eig_with_errors(M)
    keep = np.argsort(np.abs(w))[count:]
    return w[keep], err[keep]


def robust_verdict(A, BK, delta, lams, errs, rel=1e-6):
    """Hurwitz verdict of every mode, or None when a perturbation of some
    lambda within max(1e3 * its error bound, rel * |lambda|) changes it."""
    out = []
    for lam, e in zip(lams, errs):
        r = max(1e3 * e, rel * abs(lam))
        verdicts = set()
        for z in lam + r * np.exp(2j * np.pi * np.arange(6) / 6) + [0]:
            M = A - delta * z * BK
            a = np.max(np.linalg.eigvals(M).real)
            # the package's rule, and a margin the verdict must clear
            if abs(a) <= 1e-9 * np.linalg.norm(M, 2):
                return None
            verdicts.add(bool(a < -1e-12 * np.linalg.norm(M, 2)))
        if len(verdicts) > 1:
            return None
        out.append(verdicts.pop())
    return out


def spectra(case):
    """Reference spectra of L-hat, L_G and nonzero L with error bounds."""
    W, C = case["W"], case["clusters"]
    Lq = ref_quotient_laplacian(W, C)
    f = ref_forest_size(W)
    f_q = ref_forest_size(np.where(Lq < 0, -Lq, 0.0))
    return {"reduced": eig_with_errors(ref_reduced_laplacian(W, C)),
            "quotient": nonzero(Lq, f_q),
            "laplacian": nonzero(ref_laplacian(W), f),
            "f": f, "f_q": f_q}


def well_conditioned(lams, errs, rel):
    return bool(np.all(errs <= rel * np.abs(lams)))


# ---------------------------------------------------------------------------
# the properties
# ---------------------------------------------------------------------------

@pytest.mark.slow
@settings(max_examples=600, **SETTINGS)
@given(instances())
def test_modal_stability_verdicts_are_scale_and_label_free(case):
    ref = spectra(case)
    A, B, K = case["A"], case["B"], case["K"]
    net, net2 = networks(case)
    for modes in ("reduced", "quotient", "laplacian"):
        lams, errs = ref[modes]
        verdict = robust_verdict(A, B @ K, case["delta"], lams, errs)
        assume(verdict is not None)
        ms = gc.modal_stability(A, B, K, net, case["delta"], modes=modes)
        ms2 = gc.modal_stability(A, B, K, net2, case["delta"] / case["c"], modes=modes)
        assert ms.is_stable == ms2.is_stable == all(verdict)
        assert ms.n_zero == ms2.n_zero == {"reduced": ref["f"] - ref["f_q"],
                                            "quotient": ref["f_q"],
                                            "laplacian": ref["f"]}[modes]
        assert ms.n_modes == ms2.n_modes
        if ms.n_modes:
            assert abs(ms.abscissa - ms2.abscissa) <= 1e-6 * abs(ms.abscissa) + 1e-9 * (
                np.linalg.norm(A, 2) + case["delta"] * np.abs(lams).max()
                * np.linalg.norm(B @ K, 2))


@pytest.mark.slow
@settings(max_examples=500, **SETTINGS)
@given(instances())
def test_coupling_bounds_scale_by_one_over_c(case):
    ref = spectra(case)
    lams, errs = ref["reduced"]
    assume(well_conditioned(lams, errs, 1e-8))
    low = np.concatenate([ref["quotient"][0], ref["reduced"][0]])
    low_err = np.concatenate([ref["quotient"][1], ref["reduced"][1]])
    assume(well_conditioned(low, low_err, 1e-8))
    net, net2 = networks(case)
    b, b2 = gc.coupling_bounds(net), gc.coupling_bounds(net2)
    c = case["c"]
    assert abs(b.group * 2 * lams.real.min() - 1) <= 1e-7
    assert abs(b.pattern * 2 * low.real.min() - 1) <= 1e-7
    assert abs(b2.group * c / b.group - 1) <= 1e-7
    assert abs(b2.pattern * c / b.pattern - 1) <= 1e-7


def _endpoints(s):
    return [e for iv in s.intervals for e in iv]


def assert_endpoints_scaled(s, s2, c):
    """The endpoints of ``s2`` are those of ``s`` divided by ``c``."""
    e, e2 = _endpoints(s), _endpoints(s2)
    assert len(e) == len(e2), (s, s2)
    for x, y in zip(e, e2):
        assert (x == y == 0) or (x == y == np.inf) or abs(y * c / x - 1) <= 1e-6, (x, y)


@pytest.mark.slow
@settings(max_examples=250, **SETTINGS)
@given(instances())
def test_admissible_sets_scale_by_one_over_c(case):
    ref = spectra(case)
    for key in ("reduced", "quotient"):
        assume(well_conditioned(*ref[key], 1e-8))
    A, B, K = case["A"], case["B"], case["K"]
    net, net2 = networks(case)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # random continuous agents may look sampled (every |log lambda| <= 1): said, not wrong
        warnings.simplefilter("ignore", gc.SamplingWarning)
        res = gc.admissible_coupling(A, B, K, net)
        res2 = gc.admissible_coupling(A, B, K, net2)
    c = case["c"]
    for s, s2 in ((res.group, res2.group), (res.pattern, res2.pattern)):
        assert_endpoints_scaled(s.set, s2.set, c)
        assert (s.paper_bound == s2.paper_bound == 0) or \
            abs(s2.paper_bound * c / s.paper_bound - 1) <= 1e-7
        # membership of the delta of the instance matches modal_stability
        kind = "reduced" if s.kind == "group" else "laplacian"
        verdict = robust_verdict(A, B @ K, case["delta"], *ref[kind])
        if verdict is not None:
            assert (case["delta"] in s) == all(verdict)
            assert (case["delta"] / c in s2) == all(verdict)


@pytest.mark.slow
@settings(max_examples=500, **SETTINGS)
@given(instances())
def test_asymptotic_pattern_groups_are_scale_and_label_free(case):
    ref = spectra(case)
    A, B, K = case["A"], case["B"], case["K"]
    Lq = ref_quotient_laplacian(case["W"], case["clusters"])
    lq, lq_err = eig_with_errors(Lq)
    nz = np.argsort(np.abs(lq))[ref["f_q"]:]
    assume(well_conditioned(lq[nz], lq_err[nz], 1e-8))
    assume(robust_verdict(A, B @ K, case["delta"], lq[nz], lq_err[nz]) is not None)
    assume(robust_verdict(A, B @ K, case["delta"], *ref["reduced"]) is not None)
    net, net2 = networks(case)
    pat = gc.asymptotic_pattern(A, B, K, net, case["delta"])
    pat2 = gc.asymptotic_pattern(A, B, K, net2, case["delta"] / case["c"])
    q = case["q"]                       # new cluster k is old cluster q[k]
    renamed = tuple(sorted(tuple(sorted(int(q[k]) for k in g)) for g in pat2.groups))
    assert renamed == pat.groups
    assert pat.group_consensus == pat2.group_consensus
    np.testing.assert_array_equal(np.sort(pat.multiplicities), np.sort(pat2.multiplicities))


def _sampled(case, h=0.1):
    """The instance's agent sampled by ZOH (exact: the matrix exponential of
    the augmented [[A, B], [0, 0]] h), with the discrete Riccati gain."""
    A, B = case["A"], case["B"]
    n, m = B.shape
    E = sla.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * h)
    Ad, Bd = E[:n, :n], E[:n, n:]
    return Ad, Bd, gc.consensus_gain(Ad, Bd, dt=h)[0], h


@pytest.mark.slow
@settings(max_examples=150, **SETTINGS)
@given(instances())
def test_discrete_admissible_sets_scale_by_one_over_c(case):
    """Discrete time: the bounded sets scale by 1/c and are free
    of the labelling, with complex modes and weights over 16 decades."""
    ref = spectra(case)
    for key in ("reduced", "quotient"):
        assume(well_conditioned(*ref[key], 1e-8))
    Ad, Bd, Kd, h = _sampled(case)
    net, net2 = networks(case)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # random continuous agents may look sampled (every |log lambda| <= 1): said, not wrong
        warnings.simplefilter("ignore", gc.SamplingWarning)
        res = gc.admissible_coupling(Ad, Bd, Kd, net, dt=h, progress=False)
        res2 = gc.admissible_coupling(Ad, Bd, Kd, net2, dt=h, progress=False)
    c = case["c"]
    for s, s2 in ((res.group, res2.group), (res.pattern, res2.pattern)):
        assert_endpoints_scaled(s.set, s2.set, c)
