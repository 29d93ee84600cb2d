"""Scale and relabelling invariance of the graph layer's decisions.

On random equitable networks whose weights spread over 16 decades inside one
network (tests.references.spread_lifts: a factor 10^U(-8, 8) per cluster and per pair
of clusters), scaling every weight by c in [1e-12, 1e12] and relabelling the
nodes and the clusters changes no decision -- Assumption 1 (and its failure
under a relative perturbation), Lemma 1's zero counts, Theorems 1-2,
the reaches, Theorem 3's groups, the coarsest equitable refinement -- and
multiplies the eigenvalues and the bounds' quantities by exactly c, within
rounding.  The decisions are also checked against the brute-force references
of tests/references.py (networkx forest sizes, reachability), and the spectra against
numpy/scipy on the reference matrices, block by block over the strong
components of their patterns (networkx), with the first-order rounding bound
``eps ||B||_F / s`` of each eigenvalue (``s`` its reciprocal condition number
in its block ``B``): "within rounding" for an ill-conditioned eigenvalue.
``GCONS_SCALE_EXAMPLES=4000`` runs more draws than CI's 300.
"""

import os

import networkx as nx
import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

from gcons_control import ClusteredNetwork, coarsest_equitable_refinement
from gcons_control.graph import spectral
from tests.references import (
    ref_alpha,
    ref_forest_size,
    ref_is_equitable,
    ref_laplacian,
    ref_quotient_laplacian,
    ref_reaches,
    ref_reduced_laplacian,
    ref_unspanned,
    spread_lifts,
)

EPS = np.finfo(float).eps

SCALE_SETTINGS = settings(max_examples=int(os.environ.get("GCONS_SCALE_EXAMPLES", 300)),
                          deadline=None,
                          suppress_health_check=[HealthCheck.too_slow,
                                                 HealthCheck.filter_too_much])


def relabelled(W, clusters, rnd):
    """The same network with new node numbers and a new cluster order.

    Returns ``(W2, clusters2, p, q)``: new node ``p[v]`` is old node ``v``;
    new cluster ``k`` is old cluster ``q[k]`` (its nodes listed in a new order).
    """
    n, N = W.shape[0], len(clusters)
    p = np.array(rnd.sample(range(n), n))
    q = rnd.sample(range(N), N)
    W2 = np.zeros_like(W)
    W2[np.ix_(p, p)] = W
    clusters2 = [rnd.sample([int(p[v]) for v in clusters[k]], len(clusters[k])) for k in q]
    return W2, clusters2, p, q


def canonical(groups, mapping):
    """Groups of items, each item mapped, as a sorted tuple of sorted tuples."""
    return tuple(sorted(tuple(sorted(int(mapping[k]) for k in g)) for g in groups))


def ref_block_spectrum(M):
    """Eigenvalues of the dense ``M`` and a rounding bound for each: LAPACK on
    the diagonal blocks given by the strong components of M's pattern
    (networkx), bound ``eps ||B||_F / s`` (first order, ``s`` the reciprocal
    condition number from the left and right eigenvectors)."""
    n = M.shape[0]
    G = nx.DiGraph()
    G.add_nodes_from(range(n))
    r, k = np.nonzero(M - np.diag(np.diag(M)))
    G.add_edges_from(zip(k.tolist(), r.tolist()))
    ev, bound = [], []
    for comp in nx.strongly_connected_components(G):
        idx = sorted(comp)
        B = M[np.ix_(idx, idx)]
        w, vl, vr = sla.eig(B, left=True, right=True)
        s = np.abs(np.sum(vl.conj() * vr, axis=0)) / (
            np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0))
        ev.append(w)
        bound.append(EPS * np.linalg.norm(B) / np.maximum(s, 1e-300))
    if not ev:
        return np.zeros(0, complex), np.zeros(0)
    return np.concatenate(ev), np.concatenate(bound)


def assert_matches(got, ref, bound, c=1.0):
    """``got == c * ref`` as multisets: a one-to-one matching with
    ``|got_i - c ref_j| <= c (1e-9 |ref_j| + 1e3 bound_j)``; returns the
    matched reference indices of ``got``'s entries."""
    got = np.asarray(got, complex)
    assert got.size == ref.size
    if got.size == 0:
        return np.zeros(0, int)
    tol = c * (1e-9 * np.abs(ref) + 1e3 * bound)
    with np.errstate(over="ignore"):
        D = np.minimum(np.abs(got[:, None] - c * ref[None, :])
                       / np.maximum(tol, 1e-300)[None, :], 1e300)
    r, k = linear_sum_assignment(D)
    assert D[r, k].max() <= 1, (D[r, k].max(), got, c * ref, tol)
    out = np.empty(got.size, int)
    out[r] = k
    return out


def assert_least_real(value, got, ref, bound, c, n_zero):
    """``value`` is the least real part of ``got`` other than its ``n_zero``
    exact zeros, and matches the reference eigenvalue it comes from."""
    got = np.asarray(got, complex)
    assert np.count_nonzero(got == 0) == n_zero
    nz = got[got != 0]
    assert float(value) == (nz.real.min() if nz.size else np.inf)
    if nz.size:
        j = assert_matches(got, ref, bound, c)[np.flatnonzero(got != 0)[np.argmin(nz.real)]]
        assert abs(float(value) - c * ref[j].real) <= c * (1e-9 * abs(ref[j]) + 1e3 * bound[j])


@pytest.mark.slow
@SCALE_SETTINGS
@given(spread_lifts(), st.floats(-12, 12), st.randoms(use_true_random=False))
def test_decisions_scale_and_relabelling_invariant(lift, log_c, rnd):
    c = 10.0 ** log_c
    W, C = lift.W, lift.clusters
    n, N = W.shape[0], len(C)
    W2, C2, p, q = relabelled(W, C, rnd)
    base = ClusteredNetwork(W, C, convention="in")
    other = ClusteredNetwork(c * W2, C2, convention="in")

    # Assumption 1 holds at every scale (the lift is equitable by construction)
    assert base.is_equitable() and other.is_equitable()
    assert ref_is_equitable(W, C) and ref_is_equitable(c * W2, C2)
    # ... and a relative perturbation of one in-weight breaks it at every scale
    lab = lift.labels
    inter = [(l, k) for l, k in zip(*np.nonzero(W))
             if lab[l] != lab[k] and len(C[lab[l]]) > 1]
    if inter:
        l, k = inter[rnd.randrange(len(inter))]
        V = W.copy()
        V[l, k] *= 1 + 1e-6
        V2 = np.zeros_like(V)
        V2[np.ix_(p, p)] = V
        assert not ClusteredNetwork(V, C, convention="in").is_equitable()
        assert not ClusteredNetwork(c * V2, C2, convention="in").is_equitable()
        assert not ref_is_equitable(V, C)

    # Lemma 1: zero counts from the forest sizes (networkx), exactly
    f, fq = ref_forest_size(W), ref_forest_size(ref_alpha(W, C))
    for net in (base, other):
        assert [net.zero_eigenvalue_count(which=w) for w in
                ("laplacian", "quotient", "reduced")] == [f, fq, f - fq]
    # Theorems 1-2 / Proposition 1, against brute-force reachability
    cons = not ref_unspanned(W, C)
    assert base.is_consensusable() is other.is_consensusable() is cons
    assert canonical([base.unspanned_clusters()], range(N)) == \
        canonical([[q[k] for k in other.unspanned_clusters()]], range(N))

    # reaches, in the old cluster numbers
    reaches, _, common = ref_reaches(ref_alpha(W, C))
    assert canonical(base.reaches().reaches, range(N)) == canonical(reaches, range(N))
    assert canonical(other.reaches().reaches, q) == canonical(reaches, range(N))
    assert sorted(q[k] for k in other.reaches().common) == list(common)

    # Theorem 3's groups
    if cons:
        assert canonical(other.final_state_groups(), q) == \
            canonical(base.final_state_groups(), range(N))

    # the coarsest equitable refinement of a merge of clusters
    merge = [rnd.randrange(max(1, N // 2)) for _ in range(N)]
    merged = [sum((list(C[i]) for i in range(N) if merge[i] == g), [])
              for g in sorted(set(merge))]
    out = coarsest_equitable_refinement(W, merged)
    out2 = coarsest_equitable_refinement(c * W2, [[int(p[v]) for v in m] for m in merged])
    inv = np.argsort(p)
    assert canonical(out2, inv) == canonical(out, range(n))
    assert ref_is_equitable(W, out)

    # spectra and the bounds' quantities scale by c: against numpy on the
    # reference matrices of both labellings
    refs = {"quotient": (ref_quotient_laplacian(W, C), ref_quotient_laplacian(W2, C2)),
            "reduced": (ref_reduced_laplacian(W, C), ref_reduced_laplacian(W2, C2)),
            "laplacian": (ref_laplacian(W), ref_laplacian(W2))}
    zeros = {"quotient": fq, "reduced": f - fq, "laplacian": f}
    for which, (M, M2) in refs.items():
        def f_(net, which=which, **kw):
            return spectral.eigenvalues(net, which, **kw)
        for net, R, scale in ((base, M, 1.0), (other, M2, c)):
            got = f_(net)
            # Lemma 1's zeros are exact zeros; an eigenvalue below the
            # rounding level of its block may also come out as 0.0
            assert np.count_nonzero(got == 0) >= zeros[which]
            assert f_(net, nonzero=True).size == got.size - zeros[which]
            assert_matches(got, *ref_block_spectrum(R), scale)
    for net, which, scale in ((base, 0, 1.0), (other, 1, c)):
        red = spectral.eigenvalues(net, "reduced")
        red_ref = ref_block_spectrum(refs["reduced"][which])
        if cons:
            assert_least_real(spectral.min_re_reduced_eigenvalue(net), red, *red_ref, scale, 0)
        # Assumption 1: lambda_underline from sigma(L_G) u sigma(L-hat) (Lemma 2)
        both = np.r_[spectral.eigenvalues(net, "quotient"), red]
        quo_ref = ref_block_spectrum(refs["quotient"][which])
        assert_least_real(spectral.lambda_underline(net), both,
                          np.r_[quo_ref[0], red_ref[0]], np.r_[quo_ref[1], red_ref[1]],
                          scale, f)
    assert (float(spectral.min_re_reduced_eigenvalue(base)) > 0) is cons
    assert (float(spectral.min_re_reduced_eigenvalue(other)) > 0) is cons
