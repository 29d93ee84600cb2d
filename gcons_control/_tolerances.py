"""The tolerance rules (private): every default tolerance, once, and its table.

Every decision the package makes about numbers -- *equal?*, *zero?*,
*Hurwitz?*, *Schur?*, *equitable?*, *too large to be dense?* -- uses a
default defined here.  Each tolerance is relative to the quantity it
compares; none has an absolute floor such as ``max(1, .)``, so scaling
every weight by ``c`` and ``delta`` by ``1 / c`` changes no decision, and
what combinatorics knows exactly (the number of zero eigenvalues, Lemma 1)
is never re-decided by a threshold.

The table of every tolerance -- its keyword, its constant and default, the
rule -- is :data:`TOLERANCES` (``tolerance_table()`` writes it as the
Markdown table of the documentation's *Conventions* page, generated from it);
it also lists the thresholds that live beside the code that uses them.

This module imports the standard library only.
"""

import sys
from typing import NamedTuple

__all__ = []


# Each rule is written out in TOLERANCES below.

#: Assumption 1 (``eep_tol``).
EEP_RTOL = 1e-9

#: PBH rank test of an unstable eigenvalue of ``A`` (``pbh_tol``).
PBH_RTOL = 1e-8

#: Symmetry and definiteness of ``Q`` and ``R`` (``weight_tol``).
WEIGHT_RTOL = 1e-8

#: Zero eigenvalue of a strong component's block (cross-check only, ``zero_tol``).
ZERO_RTOL = 1e-8

#: Equal eigenvalues: relative part (``eig_tol``).
EIG_RTOL = 1e-9

#: Equal eigenvalues: multiple of the first-order error bound.
EIG_COND_FACTOR = 100.0

#: Machine epsilon of float64.
EPS = sys.float_info.epsilon

#: Hurwitz / Schur margin: the factor of the equal-eigenvalue rule (``tol``).
HURWITZ_RTOL = EIG_COND_FACTOR * EPS

#: Undecided couplings wider than this (relative) are reported.
ENDPOINT_RTOL = 1e-5

#: Realness of the network's spectrum in the paper comparison.
IMAG_RTOL = 1e-6

#: Krylov: early end of the basis (a nearly invariant subspace).
BREAKDOWN_RTOL = 1e-13

#: Krylov accuracy target, relative to the propagated state (``rtol``).
KRYLOV_RTOL = 1e-10

#: ARPACK: accepted eigenpair residual relative to the operator's norm.
ARPACK_RTOL = 1e-6

#: Largest side of a dense matrix the package forms (``dense_limit``).
DENSE_LIMIT = 3000

#: ``method="auto"`` spectral routines use dense LAPACK up to this size.
AUTO_DENSE_SIZE = 1500

#: Equal rows of Theorem 3's final-state weights (``group_tol``).
ROW_RTOL = 1e-9

#: Jordan index: the powers of a nilpotent block end (:func:`nilpotency_index`).
NILPOTENT_RTOL = 1e-8

#: Riccati solution check (:func:`riccati_residual`): relative residual.
RICCATI_RTOL = 1e-8

#: Uniform time grids and sampled time points (:func:`uniform_step`).
GRID_RTOL = 1e-10

#: Krylov: the small exponential by an eigendecomposition only when its
#: round-off stays this fraction of the accuracy target.
KRYLOV_EIG_SAFETY = 0.01

#: ``simulate(method="auto")``: a Laplacian whose eigenvectors have a larger
#: condition number counts as defective (``_routes.laplacian_defective``).
DEFECTIVE_COND_LIMIT = 1e5

#: ``simulate(method="auto")``: python-control's dense ``initial_response``
#: is faster than the Krylov integrator only for ``lo <= n L <= hi`` states on
#: a uniform grid, and below ``lo`` for a defective Laplacian (the Krylov
#: window's eigendecomposition fails there).  Measured by
#: ``benchmarks/measure_simulate_crossover.py`` (``--defective``); the figures
#: are in docs/architecture.md, *Simulation routes*.
AUTO_SIMULATION_STATES = (24, 200)

#: Default ``group_tol`` of ``asymptotic_pattern`` (rows of a spectral
#: projector, relative to its largest row norm).
PATTERN_ROW_RTOL = 1e-7

#: Default ``group_tol`` of ``consensus_groups`` (cluster states relative
#: to the largest agent state).
GROUP_RTOL = 1e-3

#: M-matrix solves of Theorem 3's final states (``graph/_msolve.py``): the
#: normwise backward error ``||b - M x||_inf / (||M||_inf ||x||_inf +
#: ||b||_inf)`` of every strong-component block's solve must be at most this.
SOLVE_RTOL = 1e-12


#: ``simulate(dt=h, method="auto")``: dense ``initial_response`` /
#: ``forced_response`` against the sparse recursion ``x(k+1) = M x(k)``, as
#: :data:`AUTO_SIMULATION_STATES` (``measure_simulate_crossover.py --discrete``).
AUTO_DISCRETE_STATES = (1, 100)

#: ``simulate(inputs=..., method="auto")``: dense ``forced_response`` against
#: the Krylov integrator with the input appended to the Arnoldi block, as
#: :data:`AUTO_SIMULATION_STATES` (``measure_simulate_crossover.py --inputs``).
AUTO_FORCED_STATES = (1, 500)


class Tolerance(NamedTuple):
    """One row of :data:`TOLERANCES`."""

    decision: str        #: what is decided
    rule: str            #: what is compared against what
    constant: str        #: the default's name, ``module.NAME`` outside this module
    default: object      #: its value
    keyword: str         #: the keyword that overrides it ("" when none does)


#: Every tolerance of the package: the user's keywords first (the
#: documentation's *Conventions* table is :func:`tolerance_table` of these), then the fixed
#: rules of the solvers and the automatic routes.
TOLERANCES = (
    Tolerance("zero eigenvalues", "Lemma 1's count (spanning-forest sizes): the `k` "
              "eigenvalues nearest 0 are the zeros", "", "exact", ""),
    Tolerance("zero (cross-check only)", "`abs(lambda) <= zero_tol * norm(block, 1)` per "
              "strong component; a disagreement with Lemma 1 is a warning",
              "ZERO_RTOL", ZERO_RTOL, "zero_tol"),
    Tolerance("Assumption 1", "spread of the in-weights from cluster j over the nodes of "
              "cluster i `<= eep_tol *` the largest of them (per pair of clusters)",
              "EEP_RTOL", EEP_RTOL, "eep_tol"),
    Tolerance("equal eigenvalues", "`abs(l_i - l_j) <= eig_tol * max(abs(l_i), "
              "abs(l_j))` plus their first-order error bounds (condition numbers)",
              "EIG_RTOL", EIG_RTOL, "eig_tol"),
    Tolerance("Hurwitz", "every eigenvalue `mu_i` of the balanced `M = A - sigma*BK`: "
              "`Re mu_i < -tol * norm(M, 'fro') / s_i` (its own error bound; Hoelder cap "
              "for a cluster)",
              "HURWITZ_RTOL", HURWITZ_RTOL, "tol"),
    Tolerance("Schur (discrete time)", "every eigenvalue of the balanced `M`: "
              "`abs(mu_i) < 1 - tol * norm(M, 'fro') / s_i`",
              "HURWITZ_RTOL", HURWITZ_RTOL, "tol"),
    Tolerance("equal final states (Theorem 3)", "rows of the cluster weights `U` "
              "(`Pi = U V^T`) within `group_tol *` the largest row norm",
              "ROW_RTOL", ROW_RTOL, "group_tol"),
    Tolerance("equal projector rows (`asymptotic_pattern`)", "same rule",
              "PATTERN_ROW_RTOL", PATTERN_ROW_RTOL, "group_tol"),
    Tolerance("same consensus state (simulation)", "cluster states within "
              "`group_tol * max_l norm(x_l(T))`", "GROUP_RTOL", GROUP_RTOL, "group_tol"),
    Tolerance("Krylov accuracy", "a posteriori estimate (`phi_1` and `phi_2` terms) `<= rtol "
              "* max(norm(x(t_now)), norm(x(t)))` per unit time, or the estimate's own "
              "round-off level", "KRYLOV_RTOL", KRYLOV_RTOL, "rtol"),
    Tolerance("uncontrollable eigenvalue (PBH)", "`sigma_min([A - lambda I, c B]) <= "
              "pbh_tol * norm([A, c B], 2)`, `c = norm(A, 2) / norm(B, 2)`",
              "PBH_RTOL", PBH_RTOL, "pbh_tol"),
    Tolerance("`Q`, `R` symmetric positive definite", "asymmetry `> weight_tol * "
              "norm(M, 2)` or smallest eigenvalue `<= weight_tol * norm(M, 2)` is an "
              "error", "WEIGHT_RTOL", WEIGHT_RTOL, "weight_tol"),
    Tolerance("dense size", "side of a dense matrix the package forms `<= dense_limit`",
              "DENSE_LIMIT", DENSE_LIMIT, "dense_limit"),
    # fixed rules (no keyword)
    Tolerance("real spectrum (paper comparison)", "`abs(Im lambda) <= 1e-6 * abs(lambda)` "
              "for every nonzero eigenvalue of `L`", "IMAG_RTOL", IMAG_RTOL, ""),
    Tolerance("equal eigenvalues (error bound)", "multiple of the first-order bound "
              "`eps * norm(M, 'fro') / s_i` (`100 eps^(1/k) norm(M, 'fro')` at most for a "
              "cluster of `k`)", "EIG_COND_FACTOR", EIG_COND_FACTOR, ""),
    Tolerance("Krylov early basis end", "`norm(p) <= 1e-13 * norm(M, 1)` after "
              "orthogonalizing `p = M v` (the residual stays in the estimate)", "BREAKDOWN_RTOL", BREAKDOWN_RTOL, ""),
    Tolerance("Krylov small exponential", "eigendecomposition of `H` only when "
              "`cond(W) * eps <= 0.01 * rtol`", "KRYLOV_EIG_SAFETY", KRYLOV_EIG_SAFETY, ""),
    Tolerance("ARPACK eigenpair", "residual `<= 1e-6 * norm(M)`",
              "ARPACK_RTOL", ARPACK_RTOL, ""),
    Tolerance("M-matrix solve (Theorem 3)", "backward error `norm(b - M x, inf) / "
              "(norm(M, inf) norm(x, inf) + norm(b, inf)) <= 1e-12` per block",
              "SOLVE_RTOL", SOLVE_RTOL, ""),
    Tolerance("Jordan index (nilpotent)", "`norm(N^q, 2) <= 1e-8 * norm(M, 2)^q`",
              "NILPOTENT_RTOL", NILPOTENT_RTOL, ""),
    Tolerance("Riccati solution", "relative residual `<= 1e-8` and `lambda_min(P) > 0`",
              "RICCATI_RTOL", RICCATI_RTOL, ""),
    Tolerance("uniform time grid / sampled time point", "every step within `1e-10 * h` "
              "of the mean step; `abs(t / h - k) <= 1e-10 * max(abs(k), 1)`",
              "GRID_RTOL", GRID_RTOL, ""),
    Tolerance("defective Laplacian (`simulate(method=\"auto\")`)", "`cond(V) > 1e5` for "
              "the eigenvectors of `L`", "DEFECTIVE_COND_LIMIT", DEFECTIVE_COND_LIMIT, ""),
    Tolerance("dense spectra (`method=\"auto\"`)", "dense LAPACK up to this many rows",
              "AUTO_DENSE_SIZE", AUTO_DENSE_SIZE, "method"),
    Tolerance("`simulate(method=\"auto\")`", "dense python-control for `lo <= n L <= hi` "
              "states on a uniform grid, Krylov otherwise", "AUTO_SIMULATION_STATES",
              AUTO_SIMULATION_STATES, "method"),
    Tolerance("`simulate(dt=h, method=\"auto\")`", "dense python-control for "
              "`lo <= n L <= hi` states on a uniform grid, the recursion otherwise",
              "AUTO_DISCRETE_STATES", AUTO_DISCRETE_STATES, "method"),
    Tolerance("`simulate(inputs=..., method=\"auto\")`", "dense `forced_response` for "
              "`lo <= n L <= hi` states on a uniform grid, Krylov otherwise",
              "AUTO_FORCED_STATES", AUTO_FORCED_STATES, "method"),
    Tolerance("coupling search window", "candidate crossings above `1e6 * d_scale` "
              "are not searched", "protocol.admissible.DELTA_SEARCH_RANGE", 1e6, ""),
    Tolerance("near-real crossing candidate", "generalized eigenvalues with `abs(Im d) <= "
              "0.05 * abs(d)` are refined and kept only where the mode confirms a crossing",
              "protocol.admissible.NEAR_REAL_RTOL", 0.05, ""),
    Tolerance("undecided couplings", "a range where some mode is within its error "
              "bound of the boundary is reported (`.uncertain`, PrecisionWarning) when "
              "wider than `1e-5` relative (a narrower one is the endpoint's own error)", "ENDPOINT_RTOL", ENDPOINT_RTOL, ""),
    Tolerance("coupling test grid", "every interval also tested on 4 points per decade "
              "over the search window, up to `1e3` above its scale",
              "protocol.admissible.GRID_PER_DECADE", 4, ""),
    Tolerance("one crossing", "refined candidates within a relative `1e-9` merge",
              "protocol.admissible._MERGE_RTOL", 1e-9, ""),
    Tolerance("Krylov-Schur convergence (modal operator route)", "Ritz residuals "
              "`<= 1e-11 *` a bound of `norm(L-hat)`",
              "protocol.modal.OPERATOR_ARPACK_TOL", 1e-11, ""),
    Tolerance("ARPACK stopping (strong-component spectra)", "`norm(r) <= 1e-10 "
              "abs(theta)` up to 100 000 rows", "graph._invariant._TOL", 1e-10, ""),
    Tolerance("ARPACK stopping (large blocks)", "`norm(r) <= 1e-8 abs(theta)` above "
              "100 000 rows", "graph._invariant._TOL_LARGE", 1e-8, ""),
)


def _text(value):
    if isinstance(value, str):
        return value
    if isinstance(value, tuple):
        return "(" + ", ".join(map(_text, value)) + ")"
    mantissa, _, exponent = f"{value:g}".partition("e")
    return mantissa + (f"e{int(exponent)}" if exponent else "")


def tolerance_table():
    """The user's tolerances (rows of :data:`TOLERANCES` with a ``*tol``
    keyword, and the exact zero count) as the Markdown table of the
    documentation's *Conventions* page."""
    rows = ["| decision | rule | default | keyword |", "|---|---|---|---|"]
    for t in TOLERANCES:
        if t.keyword and not t.keyword.endswith("tol"):
            continue
        if not t.keyword and t.constant:
            continue
        key = f"`{t.keyword}`" if t.keyword else "--"
        default = t.default if t.default == "exact" else f"`{_text(t.default)}`"
        rows.append(f"| {t.decision} | {t.rule} | {default} | {key} |")
    return "\n".join(rows) + "\n"
