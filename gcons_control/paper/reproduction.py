"""The paper's Section IV-B reproduced: published numbers, comparison, figures.

:func:`paper_comparison` computes every number the paper publishes for its
example and compares each with :data:`PAPER_PUBLISHED` at the printed
precision (with ``dt=h`` it adds the example sampled with a zero-order
hold); :func:`write_paper_figures` draws Figs. 1-4 from the comparison.
The network is :func:`~gcons_control.paper.example.paper_network`, a
reconstruction of Fig. 2 consistent with every published number.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under
Nonnegative Directed Graphs".

K. Hengster-Movric, K. You, F. L. Lewis and L. Xie, "Synchronization of
discrete-time multi-agent systems on graphs using Riccati design",
Automatica 49(2):414-423, 2013.
"""

import math
import os
from dataclasses import dataclass, field

import numpy as np

import control

from .._results import Result
from .._tolerances import IMAG_RTOL
from .._validation import check_int, check_positive
from ..exceptions import ParameterError
from ..graph import (ClusteredNetwork, eigenvalues, lambda_underline,
                     min_re_reduced_eigenvalue)
from ..protocol import (admissible_coupling, consensus_gain, consensus_groups,
                        coupling_bounds, modal_stability, random_initial_state, simulate)
from .example import harmonic_oscillator, paper_network

__all__ = ["paper_comparison", "write_paper_figures", "PaperComparison", "PAPER_PUBLISHED",
           "DEFAULT_SEED", "PAPER_HORIZON", "LONG_HORIZON", "SAMPLES_PER_SECOND",
           "SAMPLING_PERIODS"]

#: Every number the paper publishes for its example (Section IV-B), as printed.
PAPER_PUBLISHED = {
    "K": (0.4142, 1.3522),
    "min_re_reduced": 1.09,
    "lambda_underline": 0.2,
    "delta_pattern": 2.5,
    "delta_group": 0.4587,
    "groups_at_delta_pattern": ((0, 1, 3), (2,), (4,)),   # C1, C2, C4 merge
    "groups_at_delta_group": ((0,), (1,), (2,), (3,), (4,)),
}

#: Seed of the random initial states of ``gcons-control paper``.
DEFAULT_SEED = 0

#: Simulation horizon (s) of Figs. 3 and 4: the delta = 2.5 groups settle, the
#: slow inter-cluster modes at delta = 0.4587 are still visible.
PAPER_HORIZON = 40.0

#: Long horizon (s) showing the delta = 0.4587 groups merge.
LONG_HORIZON = 300.0

#: Time samples per second of the simulations.
SAMPLES_PER_SECOND = 20

#: Sampling periods (s) of the h-sweep of ``paper_comparison(dt=H)``.
SAMPLING_PERIODS = tuple(float(h) for h in np.geomspace(0.01, 1.0, 41))


# ----------------------------------------------------------------------
# the comparison
def _decimals(published):
    """Number of decimals a published number is printed with (``1.09`` -> 2)."""
    s = repr(float(published))
    return 0 if "." not in s or "e" in s else len(s.split(".")[1].rstrip("0") or "")


def _matches(computed, published):
    """``computed`` equals ``published`` at the published precision."""
    d = _decimals(published)
    return abs(float(computed) - float(published)) <= 0.5 * 10.0 ** (-d) * (1 + 1e-9)


def _cluster_set(groups):
    return " ".join("{" + ",".join(f"C{i + 1}" for i in g) + "}" for g in groups)


@dataclass(frozen=True, repr=False)
class PaperComparison(Result):
    """Result of :func:`paper_comparison`.

    Attributes
    ----------
    rows, notes : list of dict
        One row per published quantity (``key``, ``quantity``, ``published``,
        ``computed``, ``match``, ``values``), and the computed facts the paper
        does not publish (``key``, ``text``, ``values``).
    seed, horizon, long_horizon : int, float, float
        The arguments of the run.
    data : dict
        Objects for the figures (network, gain, responses); not JSON.
    dt : float
        0, or the sampling period ``h`` of ``paper_comparison(dt=h)``.
    discrete : dict or None
        The sampled example's numbers; None without ``dt``.
    """

    rows: list
    notes: list
    seed: int
    horizon: float
    long_horizon: float
    data: dict = field(default_factory=dict, repr=False)
    dt: float = 0.0
    discrete: dict = None

    _dict_omit = ("data",)
    _dict_add = ("all_match",)
    _repr_fields = ("all_match", "seed", "horizon", "dt")

    @property
    def all_match(self):
        """True when every published quantity matches."""
        return all(r["match"] for r in self.rows)

    def _to_dict(self, d):
        d["network"] = ("gcons_control.paper.example.paper_network() (a reconstruction "
                        "of the paper's Fig. 2 consistent with every published number)")
        if self.discrete is None:
            del d["dt"], d["discrete"]
        return d

    def __str__(self):
        head = ("quantity", "published", "computed", "check")
        rows = [(r["quantity"], r["published"], r["computed"],
                 "match" if r["match"] else "MISMATCH") for r in self.rows]
        w = [max(len(str(x[i])) for x in rows + [head]) for i in range(4)]
        line = lambda x: "  ".join(f"{str(c):<{w[i]}}" for i, c in enumerate(x)).rstrip()  # noqa: E731
        out = [
            "Liu & Wong, Section IV-B: published numbers vs gcons_control",
            "network: gcons_control.paper.example.paper_network(), a reconstruction of "
            "Fig. 2 (the figure is not",
            "  in the paper's source) consistent with every published number; "
            "agents: harmonic oscillators (33)",
            f"simulation: seed {self.seed} (x(0) i.i.d. N(0, 1)), horizon "
            f"{self.horizon:.0f} s (Figs. 3-4), long run {self.long_horizon:.0f} s; "
            "groups compared at the final time",
            "",
            line(head),
            line(["-" * k for k in w]),
        ]
        out += [line(r) for r in rows]
        n_ok = sum(r["match"] for r in self.rows)
        out += ["", f"{n_ok}/{len(self.rows)} published quantities match"
                + ("" if self.all_match else "  (MISMATCH above)")]
        if self.notes:
            out += ["", "Not in the paper (computed from the eigenvalues and the simulation):"]
            out += [f"  * {n['text']}" for n in self.notes]
        if self.discrete is not None:
            out += ["", *_sampled_text(self.discrete)]
        return "\n".join(out)


def _fig1_network():
    """A small Fig.-1-like example (illustrative; Fig. 1 is not in the paper's source)."""
    W = np.zeros((8, 8))
    for k, l in ((0, 1), (1, 2), (2, 0), (3, 4), (4, 3), (5, 6), (6, 7), (7, 5)):
        W[l, k] = 1.0
    W[3, 0] = W[4, 1] = 0.5                  # G1 -> G2
    W[5, 3] = W[6, 4] = W[7, 3] = 0.3        # G2 -> G3
    W[5, 2] = W[6, 2] = W[7, 2] = 0.2        # G1 -> G3
    return ClusteredNetwork(W, [[0, 1, 2], [3, 4], [5, 6, 7]], convention="in")


def _timepts(T):
    return np.linspace(0.0, T, int(round(T * SAMPLES_PER_SECOND)) + 1)


def _between(net, resp, tail_fraction=0.25):
    """Is C5's state a convex combination of C1's and C3's (by Pi and by the simulation)?"""
    Pi = np.asarray(net.final_state_matrix())
    reps = net.representatives
    p1, p3, p5 = Pi[reps[0]], Pi[reps[2]], Pi[reps[4]]
    d = p1 - p3
    a_pi = float((p5 - p3) @ d / (d @ d))
    res_pi = float(np.linalg.norm(p5 - p3 - a_pi * d))
    t = np.asarray(resp.time)
    L = net.n_agents
    X = np.asarray(resp.states).reshape(L, -1, t.size)
    m = np.stack([X[list(c)].mean(axis=0) for c in net.cluster_positions])
    tail = t >= t[-1] * (1 - tail_fraction)
    D = (m[0] - m[2])[:, tail]
    E = (m[4] - m[2])[:, tail]
    a_sim = float((D * E).sum() / (D * D).sum())
    res_sim = float(np.sqrt(((E - a_sim * D) ** 2).sum() / (D * D).sum()))
    ok_pi = res_pi <= 1e-9 and -1e-9 <= a_pi <= 1 + 1e-9
    ok_sim = res_sim <= 1e-2 and 0.0 <= a_sim <= 1.0
    return {"a_pi": a_pi, "residual_pi": res_pi, "a_sim": a_sim,
            "residual_sim": res_sim, "between_pi": ok_pi, "between_sim": ok_sim}


def _row(key, quantity, published, computed, match, values):
    return {"key": key, "quantity": quantity, "published": published, "computed": computed,
            "match": bool(match), "values": values}


def _groups_row(key, quantity, published, found, match):
    return _row(key, quantity, f"{len(published)}: {_cluster_set(published)}",
                f"{len(found)}: {_cluster_set(found)}", match, [list(g) for g in found])


def _published_rows(net, K, mre, lam, bounds, g_pat, g_grp, btw, horizon):
    """One row per number the paper publishes, computed vs published."""
    pub = PAPER_PUBLISHED
    d_pat, d_grp = bounds.pattern, bounds.group
    eq, cst = net.is_equitable(), net.has_cluster_spanning_trees()
    pub_pat = tuple(tuple(g) for g in pub["groups_at_delta_pattern"])
    pub_grp = tuple(tuple(g) for g in pub["groups_at_delta_group"])
    g_pred = tuple(tuple(g) for g in net.final_state_groups())
    ok_btw = btw["between_pi"] and btw["between_sim"]
    T = f"{horizon:.0f}"
    k = K.ravel()
    return [
        _row("K", "K = B^T P (Riccati eq. (16), Q = I)",
             "[" + ", ".join(f"{v:.4f}" for v in pub["K"]) + "]",
             "[" + ", ".join(f"{v:.4f}" for v in k) + "]",
             k.size == len(pub["K"]) and all(map(_matches, k, pub["K"])), k.tolist()),
        _row("min_re_reduced", "min Re lambda(L-hat)", f"{pub['min_re_reduced']}",
             f"{mre:.4f}", _matches(mre, pub["min_re_reduced"]), mre),
        _row("lambda_underline", "lambda_underline", f"{pub['lambda_underline']}",
             f"{lam:.4f}", _matches(lam, pub["lambda_underline"]), lam),
        _row("delta_pattern", "delta = 1/(2 lambda_underline), eq. (23)",
             f"{pub['delta_pattern']}", f"{d_pat:.4f}",
             _matches(d_pat, pub["delta_pattern"]), float(d_pat)),
        _row("delta_group", "delta = 1/(2 min Re lambda(L-hat)), eq. (17)",
             f"{pub['delta_group']}", f"{d_grp:.5f}",
             _matches(d_grp, pub["delta_group"]), float(d_grp)),
        _row("assumptions", "Assumption 1 and cluster spanning trees", "yes, yes",
             f"{'yes' if eq else 'no'}, {'yes' if cst else 'no'}", eq and cst,
             {"equitable": eq, "cluster_spanning_trees": cst}),
        _groups_row("groups_at_delta_pattern",
                    f"groups at delta = {pub['delta_pattern']} (simulation, t = {T} s)",
                    pub_pat, g_pat.groups, g_pat.matches(pub_pat)),
        _groups_row("groups_theorem3",
                    f"groups at delta >= {pub['delta_pattern']} (Theorem 3, Pi)",
                    pub_pat, g_pred, g_pred == tuple(sorted(pub_pat))),
        _row("c5_between", f"C5 between C1 and C3 at delta = {pub['delta_pattern']}", "yes",
             f"{'yes' if ok_btw else 'no'}: C5 = {btw['a_pi']:.3f} C1 + "
             f"{1 - btw['a_pi']:.3f} C3 (Pi), {btw['a_sim']:.3f} (simulation)", ok_btw, btw),
        _groups_row("groups_at_delta_group",
                    f"groups at delta = {pub['delta_group']} (simulation, t = {T} s)",
                    pub_grp, g_grp.groups, g_grp.matches(pub_grp)),
    ]


def _every_delta_note(net, A, B, K):
    """The note that every ``delta > 0`` works, when ``A - c BK`` is Hurwitz for all ``c > 0``."""
    # one input: det(A - c BK) affine in c, the trace linear; signs at 0+ and slope
    if A.shape != (2, 2) or B.shape[1] != 1:
        return None
    BK = B @ K
    tr0, tr1 = float(np.trace(A)), float(np.trace(BK))
    d0 = float(np.linalg.det(A))
    c1 = float(np.linalg.det(A - BK)) - d0
    always = tr0 <= 0 and tr1 > 0 and d0 > 0 and c1 >= 0
    nz = eigenvalues(net, nonzero=True)
    real_pos = bool(np.all(np.abs(nz.imag) <= IMAG_RTOL * np.abs(nz)) and np.all(nz.real > 0))
    if not (always and real_pos):
        return None
    tr_s = (f"{tr0:.4g} - " if tr0 != 0 else "-") + f"{tr1:.4f} c"
    return {
        "key": "bounds_sufficient",
        "text": ("the bounds (17) and (23) are sufficient, not necessary: here "
                 f"trace(A - c BK) = {tr_s} < 0 and det(A - c BK) = "
                 f"{d0:.4g} + {c1:.4f} c > 0, so A - c BK is Hurwitz for "
                 "every real c > 0; every nonzero eigenvalue of L is real and "
                 "positive, so every delta > 0 gives group consensus with "
                 "Theorem 3's three groups as t -> infinity"),
        "values": {"trace": [tr0, -tr1], "det": [d0, c1, 0.0]}}


def _notes(net, A, B, K, d_grp, g_grp, g_long, horizon, long_horizon):
    """What the paper does not say about ``delta = 0.4587``."""
    ms_q = modal_stability(A, B, K, net, d_grp, modes="quotient")
    ms_r = modal_stability(A, B, K, net, d_grp, modes="reduced")
    rate = -ms_q.abscissa
    lam_c = ms_q.critical_eigenvalue
    shrink = math.exp(-rate * horizon)
    shrink_long = math.exp(-rate * long_horizon)
    notes = [
        {"key": "inter_cluster_decay_rate",
         "text": (f"at delta = {d_grp:.4f} the inter-cluster modes A - delta*lambda*BK, "
                  f"lambda = {lam_c.real:.4g} in sigma(L_G), are stable but slow: decay "
                  f"rate {rate:.4f} 1/s (time constant {1 / rate:.1f} s; the intra-cluster "
                  f"modes of sigma(L-hat) decay at {-ms_r.abscissa:.3f} 1/s)"),
         "values": {"delta": float(d_grp), "lambda": [lam_c.real, lam_c.imag],
                    "decay_rate": float(rate),
                    "intra_cluster_decay_rate": float(-ms_r.abscissa),
                    "stable": bool(ms_q.is_stable)}},
        {"key": "groups_on_paper_horizon",
         "text": (f"over the plotted horizon of {horizon:.0f} s the differences between "
                  f"C1, C2 and C4 shrink only by exp(-{rate:.4f}*{horizon:.0f}) = "
                  f"{shrink:.3f}: {g_grp.n_groups} groups, the five distinct groups of Fig. 4"),
         "values": {"horizon": float(horizon), "shrink": shrink,
                    "n_groups": g_grp.n_groups}},
        {"key": "groups_on_long_horizon",
         "text": (f"at t = {long_horizon:.0f} s (shrink {shrink_long:.1e}) the "
                  f"simulation at delta = {d_grp:.4f} has {g_long.n_groups} groups "
                  f"{_cluster_set(g_long.groups)}: as t -> infinity the five groups of "
                  "Fig. 4 merge into the three groups of Fig. 3"),
         "values": {"horizon": float(long_horizon), "shrink": shrink_long,
                    "n_groups": g_long.n_groups,
                    "groups": [list(g) for g in g_long.groups]}},
    ]
    extra = _every_delta_note(net, A, B, K)
    if extra is not None:
        notes.append(extra)
    return notes, rate, -ms_r.abscissa


def _check_run(seed, horizon, long_horizon, dt=None):
    """The checked arguments of :func:`paper_comparison`; returns the sampling period (0 for none)."""
    check_int(seed, "seed", minimum=0)
    check_positive(horizon, "horizon (s)")
    check_positive(long_horizon, "long_horizon (s)")
    if dt is None or (not isinstance(dt, (bool, np.bool_)) and dt == 0):
        return 0.0
    dt = check_positive(dt, "dt (None or 0 for continuous agents, else a sampling "
                        "period > 0 s for control.c2d)")
    if dt > horizon:
        raise ParameterError(f"dt = {dt!r} s is longer than horizon = {horizon!r} s: "
                             "the sampled simulations need at least one step")
    return float(dt)


def paper_comparison(*, seed=DEFAULT_SEED, horizon=PAPER_HORIZON,
                     long_horizon=LONG_HORIZON, dt=None):
    """Compute every number of the paper's Section IV-B and compare.

    The gain (16), ``min Re lambda(L-hat)``, ``lambda_underline``, the bounds
    (17) and (23) and the groups of Figs. 3-4 and of Theorem 3, each against
    :data:`PAPER_PUBLISHED`; with ``dt=h`` also the example sampled by
    `control.c2d` (``.discrete``).

    Parameters
    ----------
    seed : int
        Seed of the random initial states.
    horizon : float
        Horizon (s) of the simulations of Figs. 3-4.
    long_horizon : float
        Horizon (s) of the long run at the group bound.
    dt : None, 0 or float, optional
        Sampling period ``h > 0`` (s) of the sampled example (default none).

    Returns
    -------
    PaperComparison
        ``str()`` is the table of ``gcons-control paper``.

    Raises
    ------
    ParameterError
        A bad ``seed``, horizon or ``dt``.

    Examples
    --------
    >>> from gcons_control.paper import paper_comparison
    >>> cmp = paper_comparison()
    >>> cmp.all_match, [r["key"] for r in cmp.rows][:2]
    (True, ['K', 'min_re_reduced'])

    See Also
    --------
    write_paper_figures, paper_network
    """
    h = _check_run(seed, horizon, long_horizon, dt)
    net = paper_network()
    A, B = harmonic_oscillator()
    K, _, _ = consensus_gain(A, B)
    bounds = coupling_bounds(net)
    mre = float(min_re_reduced_eigenvalue(net))
    lam = float(lambda_underline(net))
    x0 = random_initial_state(net, A.shape[0], seed=seed)
    r_pat = simulate(A, B, K, net, bounds.pattern, _timepts(horizon), x0)
    r_grp = simulate(A, B, K, net, bounds.group, _timepts(horizon), x0)
    r_long = simulate(A, B, K, net, bounds.group, _timepts(long_horizon), x0)
    g_pat, g_grp, g_long = (consensus_groups(r, net) for r in (r_pat, r_grp, r_long))
    rows = _published_rows(net, K, mre, lam, bounds, g_pat, g_grp, _between(net, r_pat),
                           horizon)
    notes, rate, intra_rate = _notes(net, A, B, K, bounds.group, g_grp, g_long, horizon,
                                     long_horizon)
    data = {"net": net, "A": A, "B": B, "K": K, "bounds": bounds, "x0": x0,
            "r_pattern": r_pat, "r_group": r_grp, "r_long": r_long,
            "groups_pattern": g_pat.groups, "groups_group": g_grp.groups,
            "groups_long": g_long.groups, "decay_rate": rate,
            "intra_cluster_decay_rate": intra_rate}
    discrete = None
    if h:
        discrete, data["sampled"] = _sampled_section(net, A, B, h, bounds, x0, horizon,
                                                     SAMPLING_PERIODS)
    return PaperComparison(
        rows=rows, notes=notes, seed=seed, horizon=float(horizon),
        long_horizon=float(long_horizon), data=data, dt=h, discrete=discrete)


# ----------------------------------------------------------------------
# sampled agents: the example with a zero-order hold at period h
def _sampled_design(net, A, B, h):
    """Gain, exact sets and discrete bound of the agents (33) sampled by a ZOH at ``h``."""
    ag = control.c2d(control.ss(A, B, np.eye(A.shape[0]), 0), h, method="zoh")
    K, P, _ = consensus_gain(ag)
    adm = admissible_coupling(ag, None, K, net, progress=False)
    cb = coupling_bounds(ag, net=net)
    s = cb.group_interval
    bound = (math.nan, math.nan) if s.is_empty else (float(s.infimum), float(s.supremum))
    return {"agent": ag, "A": np.asarray(ag.A, dtype=float),
            "B": np.asarray(ag.B, dtype=float), "K": K, "P": P, "admissible": adm,
            "bound": bound, "coupling_bounds": cb}


def _sampled_modes(ag, K, net, delta):
    """``(stable, spectral radius)`` of the group-consensus and of the pattern modes at ``delta``."""
    return [(bool(ms.is_stable), float(ms.abscissa))       # the radius in discrete time
            for ms in (modal_stability(ag, None, K, net, delta, modes=m, progress=False)
                       for m in ("reduced", "laplacian"))]


def _sampling_sweep(net, A, B, periods):
    """Upper ends of the exact sets and the discrete bound against ``h``."""
    ds = [_sampled_design(net, A, B, h) for h in periods]
    sup = lambda which: np.asarray([float(getattr(d["admissible"], which).set.supremum)  # noqa: E731
                                    for d in ds])
    return {"h": np.asarray(periods, dtype=float), "group_upper": sup("group"),
            "pattern_upper": sup("pattern"),
            "bound": tuple(np.asarray([d["bound"][k] for d in ds]) for k in (0, 1))}


def _crossing(net, A, B, sweep, delta):
    """The sampling period where ``delta`` leaves the group set (Brent), or None."""
    import scipy.optimize

    hs, up = sweep["h"], sweep["group_upper"]
    inside = up > delta
    idx = np.flatnonzero(inside[:-1] & ~inside[1:])
    if not idx.size:
        return None
    i = int(idx[0])

    def f(h):
        return float(_sampled_design(net, A, B, h)["admissible"].group.set.supremum) - delta

    return float(scipy.optimize.brentq(f, hs[i], hs[i + 1], xtol=1e-9, rtol=1e-10))


def _sampled_section(net, A, B, h, bounds, x0, horizon, periods):
    """The numbers of ``paper --dt H``: plain data and the objects of the figures."""
    d = _sampled_design(net, A, B, h)
    ag, K, adm = d["agent"], d["K"], d["admissible"]
    t = h * np.arange(int(math.floor(horizon / h * (1 + 1e-12))) + 1)   # multiples of h
    rows, sims = [], {}
    for key, which, delta in (("pattern", "eq. (23)", bounds.pattern),
                              ("group", "eq. (17)", bounds.group)):
        (g_ok, g_rho), (p_ok, p_rho) = _sampled_modes(ag, K, net, delta)
        resp = simulate(ag, None, K, net, delta, t, x0, progress=False)
        cg = consensus_groups(resp, net)
        sims[key] = (resp, cg)
        rows.append({"delta": float(delta), "which": which,
                     "group_consensus": g_ok, "spectral_radius": g_rho,
                     "pattern": p_ok, "pattern_spectral_radius": p_rho,
                     "in_group_set": bool(delta in adm.group.set),
                     "in_bound": bool(d["bound"][0] < delta < d["bound"][1]),
                     "time": float(t[-1]), "groups": [list(gr) for gr in cg.groups],
                     "intra_cluster_consensus": bool(cg.intra_cluster_consensus)})
    if not periods[0] <= h <= periods[-1]:      # the sweep covers this h
        periods = tuple(np.geomspace(min(periods[0], h), max(periods[-1], h),
                                     len(periods)))
    sweep = _sampling_sweep(net, A, B, periods)
    crossings = {f"{delta:.4g}": _crossing(net, A, B, sweep, delta)
                 for delta in (bounds.pattern, bounds.group)}
    plain = {
        "dt": float(h), "method": "zoh (control.c2d)",
        "A": d["A"].tolist(), "B": d["B"].tolist(), "K": np.ravel(K).tolist(),
        "group_set": adm.group.set.to_dict(), "pattern_set": adm.pattern.set.to_dict(),
        "group_upper": float(adm.group.set.supremum),
        "pattern_upper": float(adm.pattern.set.supremum),
        "bound": list(d["bound"]), "bound_radius": float(d["coupling_bounds"].radius),
        "bound_pattern_set": d["coupling_bounds"].pattern_interval.to_dict(),
        "deltas": rows, "crossings": crossings,
        "sweep": {"h": sweep["h"].tolist(), "group_upper": sweep["group_upper"].tolist(),
                  "pattern_upper": sweep["pattern_upper"].tolist(),
                  "bound": [b.tolist() for b in sweep["bound"]]},
    }
    objects = {"design": d, "sweep": sweep, "timepts": t,
               "r_pattern": sims["pattern"][0], "r_group": sims["group"][0],
               "groups_pattern": sims["pattern"][1].groups,
               "groups_group": sims["group"][1].groups}
    return plain, objects


def _sampled_text(sd):
    """The lines of the sampled section of ``str(PaperComparison)``."""
    h = sd["dt"]
    k = ", ".join(f"{v:.6f}" for v in sd["K"])
    lo, hi = sd["bound"]
    out = [
        f"Sampled agents, h = {h:g} s (zero-order hold, control.c2d; not in the paper):",
        f"  K = (R + B_h^T P B_h)^-1 B_h^T P A_h (discrete Riccati equation, Q = I, "
        f"R = 1) = [{k}]",
        "  exact admissible delta (A_h - delta lambda B_h K Schur):",
        f"    group consensus, lambda in sigma(L-hat):        {_ivs_plain(sd['group_set'])}",
        "    Theorem 3 pattern, nonzero lambda in sigma(L):  "
        f"{_ivs_plain(sd['pattern_set'])}",
        "  discrete bound (Hengster-Movric, You, Lewis & Xie 2013: |1 - delta lambda| < "
        f"r = {sd['bound_radius']:.4f} suffices):",
        "    group consensus: " + (f"({lo:.4f}, {hi:.4f})" if math.isfinite(lo) else "empty")
        + f"; Theorem 3 pattern: {_ivs_plain(sd['bound_pattern_set'])}",
    ]
    for r in sd["deltas"]:
        verdict = "group consensus" if r["group_consensus"] else "NO group consensus"
        cmp_ = "<" if r["group_consensus"] else ">="
        sim = (f"{len(r['groups'])} groups {_cluster_set(r['groups'])} at "
               f"t = {r['time']:g} s" if r["intra_cluster_consensus"] else
               f"diverges (no intra-cluster consensus at t = {r['time']:g} s)")
        out.append(f"  delta = {r['delta']:.4g} ({r['which']}): {verdict}: spectral radius "
                   f"of the error modes {r['spectral_radius']:.4f} {cmp_} 1")
        out.append(f"    sampled simulation: {sim}")
    hs = sd["sweep"]["h"]
    for dlt, hc in sd["crossings"].items():
        out.append(f"  delta = {dlt} leaves the group-consensus set at h = {hc:.4f} s "
                   f"(admissible for h < {hc:.4f} s)" if hc is not None else
                   f"  delta = {dlt} stays in the group-consensus set for every h of "
                   f"{hs[0]:g} .. {hs[-1]:g} s")
    return out


def _ivs_plain(sd):
    """The intervals of a ``CouplingIntervals.to_dict()`` as text."""
    return " U ".join(f"({lo:.7g}, {'inf' if hi is None else f'{hi:.7g}'})"
                      for lo, hi in sd["intervals"]) or "empty"


# ----------------------------------------------------------------------
# figures
def _figure(figsize):
    """A pyplot-free Figure (no global state, any backend)."""
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, layout="constrained")


def _network_figure(net, title, labels=None, edge_labels=False):
    from ..plotting import plot_network, plot_quotient

    fig = _figure((10, 4.2))
    a1, a2 = fig.subplots(1, 2)
    plot_network(net, ax=a1, one_based=True, label=labels, edge_kw={"labels": edge_labels})
    plot_quotient(net, ax=a2, one_based=True, label=labels)
    fig.suptitle(title, fontsize="medium")
    return fig, (a1, a2)


def _trajectory_figure(resp, net, title):
    from ..plotting import plot_trajectories

    fig = _figure((8, 5))
    axs = fig.subplots(2, 1, sharex=True)
    plot_trajectories(resp, net=net, ax=axs, one_based=True, envelope=False)
    fig.suptitle(title, fontsize="medium")
    return fig


def _amplitude_panel(ax, resp, net):
    """``||mean_i(t)||_2`` per cluster (merged clusters' equal curves all visible)."""
    from ..plotting import cluster_colors
    from ..plotting.timeresp import coinciding_styles

    X = np.asarray(resp.states).reshape(net.n_agents, resp.n_agent_states, -1)
    lab, N = np.asarray(net.labels), net.n_clusters
    colors = cluster_colors(N)
    t = np.asarray(resp.time)
    styles = coinciding_styles(N, t.size, 1.0)
    for i in range(N):
        amp = np.linalg.norm(X[lab == i].mean(axis=0), axis=0)
        ax.plot(t, amp, color=colors[i], **styles[i], label=f"C{i + 1}")
    ax.set_xlim(t[0], t[-1])
    ax.set_ylabel("amplitude")
    ax.set_xlabel("Time [s]")


def _long_figure(cmp):
    """``delta = 0.4587`` over the long horizon: two windows, the amplitudes and the separations."""
    from matplotlib.lines import Line2D

    from ..plotting import cluster_colors, plot_cluster_separation, plot_trajectories

    d = cmp.data
    net, resp = d["net"], d["r_long"]
    T, delta, rate = cmp.long_horizon, d["bounds"].group, d["decay_rate"]
    win = min(cmp.horizon, T / 2)
    n_short, g_long = len(d["groups_group"]), d["groups_long"]
    fig = _figure((12, 9.5))
    axs = fig.subplot_mosaic([["first", "last"], ["all", "all"], ["sep", "sep"]],
                             height_ratios=[1, 0.75, 1.2])
    axs["last"].sharey(axs["first"])
    # one legend for both windows, right of the last one (beside the separation
    # panel's), where it covers no curve
    for key, window in (("first", (0, win)), ("last", (T - win, T))):
        plot_trajectories(resp, net=net, ax=axs[key], components=[0], time_window=window,
                          envelope=False, one_based=True, legend_loc=False)
    axs["last"].legend([Line2D([], [], color=c) for c in cluster_colors(net.n_clusters)],
                       [f"C{i + 1}" for i in range(net.n_clusters)], loc="upper left",
                       bbox_to_anchor=(1.01, 1.0), fontsize="small")
    axs["first"].set_title(f"first {win:g} s: {n_short} groups at t = {win:g} s",
                           fontsize="small", loc="left")
    axs["last"].set_title(f"last {win:g} s: {len(g_long)} groups {_cluster_set(g_long)}",
                          fontsize="small", loc="left")
    # the whole run at a glance: each cluster's amplitude, the radius ||mean_i(t)|| of
    # the oscillator's rotation (smooth, unlike a running max over a period)
    _amplitude_panel(axs["all"], resp, net)
    for t0, t1 in ((0, win), (T - win, T)):
        axs["all"].axvspan(t0, t1, color="0.9", zorder=0)
    axs["all"].set_title(f"the whole {T:g} s: amplitude ||mean of the cluster's states|| "
                         "(shaded: the windows above)", fontsize="small", loc="left")
    plot_cluster_separation(resp, net=net, ax=axs["sep"], one_based=True, legend_loc="outside",
                            rates={"inter-cluster modes": rate,
                                   "intra-cluster modes": d["intra_cluster_decay_rate"]})
    fig.suptitle(f"delta = {delta:.4g} over {T:g} s: the inter-cluster modes decay "
                 f"at {rate:.3f} 1/s, so the {n_short} groups at t = {cmp.horizon:g} s "
                 f"become {len(g_long)} at t = {T:g} s", fontsize="medium")
    return fig


def _sampling_figure(cmp):
    """The admissible delta interval against the sampling period (h-sweep)."""
    from ..plotting import plot_coupling_vs_sampling

    sd, sw = cmp.discrete, cmp.data["sampled"]["sweep"]
    bounds = cmp.data["bounds"]
    fig = _figure((8.5, 5.5))
    ax = fig.subplots()
    deltas = {f"delta = {bounds.pattern:.4g} (paper, eq. (23))": bounds.pattern,
              f"delta = {bounds.group:.4g} (paper, eq. (17))": bounds.group}
    crossings = {f"delta = {k} leaves": (hc, float(k))
                 for k, hc in sd["crossings"].items() if hc is not None}
    plot_coupling_vs_sampling(
        sw["h"], sw["group_upper"], pattern_upper=sw["pattern_upper"],
        bound=sw["bound"], deltas=deltas, crossings=crossings, ax=ax, legend_loc=False,
        title="The paper's example sampled (ZOH, K from the discrete Riccati "
              "equation, Q = I, R = 1)")
    h = cmp.dt
    ax.axvline(h, color="tab:purple", linewidth=1.0, linestyle=":",
               label=f"h = {h:g} s (this run): group set {_ivs_plain(sd['group_set'])}")
    handles, labels = ax.get_legend_handles_labels()
    ax.legend(handles, labels, loc="upper right", fontsize="small")
    return fig


def write_paper_figures(cmp, out_dir):
    """Write the paper's figures into ``out_dir`` (created if needed).

    ``fig1.png`` .. ``fig4.png`` and ``fig4_long.png``; a sampled comparison
    adds ``sampled_coupling.png``, ``fig3_sampled.png`` and ``fig4_sampled.png``.

    Parameters
    ----------
    cmp : PaperComparison
        From :func:`paper_comparison`.
    out_dir : str or os.PathLike

    Returns
    -------
    list of (str, str)
        ``(path, description)`` of every file written.

    Raises
    ------
    OSError
        ``out_dir`` cannot be created or written.

    Examples
    --------
    >>> import os, tempfile
    >>> from gcons_control.paper import paper_comparison, write_paper_figures
    >>> written = write_paper_figures(paper_comparison(), tempfile.mkdtemp())
    >>> [os.path.basename(p) for p, _ in written]
    ['fig1.png', 'fig2.png', 'fig3.png', 'fig4.png', 'fig4_long.png']

    See Also
    --------
    paper_comparison
    """
    os.makedirs(out_dir, exist_ok=True)
    d = cmp.data
    net = d["net"]
    written = []

    def save(fig, name, what):
        path = os.path.join(out_dir, name)
        fig.savefig(path, dpi=120)
        written.append((path, what))

    fig, (a1, a2) = _network_figure(
        _fig1_network(), "Fig. 1-like example", labels=["G1", "G2", "G3"])
    a1.set_title("(a) a graph G partitioned into G1, G2, G3")
    a2.set_title("(b) the quotient graph of G")
    save(fig, "fig1.png", "a small Fig.-1-like 3-cluster example (illustrative, not "
                          "the paper's drawing) and its quotient graph")

    fig, (a1, a2) = _network_figure(
        net, "Fig. 2: the example's network (paper_network(), a reconstruction)",
        edge_labels=True)
    a1.set_title("G with its weights: intra-cluster 1, inter-cluster 0.1")
    a2.set_title("quotient graph")
    save(fig, "fig2.png", "the example's network (paper_network()) and its quotient")

    bounds, T = d["bounds"], cmp.horizon
    g_pat = d["groups_pattern"]
    fig = _trajectory_figure(
        d["r_pattern"], net, f"Fig. 3: {len(g_pat)} groups {_cluster_set(g_pat)} at "
                             f"t = {T:g} s: delta = {bounds.pattern:.4g} (seed {cmp.seed})")
    save(fig, "fig3.png", f"trajectories at delta = {bounds.pattern:.4g} over {T:g} s")
    fig = _trajectory_figure(
        d["r_group"], net, f"Fig. 4: {len(d['groups_group'])} groups at t = {T:g} s "
                           f"(the plotted horizon): delta = {bounds.group:.4g} "
                           f"(seed {cmp.seed})")
    save(fig, "fig4.png", f"trajectories at delta = {bounds.group:.4g} over {T:g} s")

    save(_long_figure(cmp), "fig4_long.png",
         f"trajectories at delta = {bounds.group:.4g} over {cmp.long_horizon:g} s: "
         "the five groups merge into three")
    if cmp.discrete is not None:
        _write_sampled_figures(cmp, save)
    return written


def _symlog_axis(a):
    """A symmetric log y-axis (linear in [-1, 1]) with a few decades as ticks."""
    top = max((np.nanmax(np.abs(ln.get_ydata())) for ln in a.get_lines()), default=1.0)
    E = max(int(math.ceil(math.log10(max(top, 10.0)))), 1)
    exps = np.unique(np.round(np.linspace(E / 3, E, 3)).astype(int))
    ticks = [-(10.0 ** e) for e in exps[::-1]] + [0.0] + [10.0 ** e for e in exps]
    a.set_yscale("symlog", linthresh=1.0)
    a.set_yticks(ticks, [("-" if t < 0 else "") + (f"1e{int(round(math.log10(abs(t))))}"
                                                   if t else "0") for t in ticks])
    a.set_ylim(-(10.0 ** E), 10.0 ** E)


def _write_sampled_figures(cmp, save):
    """``sampled_coupling.png``, ``fig3_sampled.png``, ``fig4_sampled.png``."""
    sd, sm, net = cmp.discrete, cmp.data["sampled"], cmp.data["net"]
    h = cmp.dt
    save(_sampling_figure(cmp), "sampled_coupling.png",
         f"admissible delta against the sampling period h = {sd['sweep']['h'][0]:g} .. "
         f"{sd['sweep']['h'][-1]:g} s, with delta = 2.5 and 0.4587")
    for name, fig_no, key, row in (("fig3_sampled.png", 3, "r_pattern", sd["deltas"][0]),
                                   ("fig4_sampled.png", 4, "r_group", sd["deltas"][1])):
        delta, T = row["delta"], row["time"]
        verdict = (f"{len(row['groups'])} groups {_cluster_set(row['groups'])} at "
                   f"t = {T:g} s" if row["group_consensus"] else
                   f"diverges, spectral radius {row['spectral_radius']:.3f} > 1 "
                   "(symlog axes)")
        fig = _trajectory_figure(
            sm[key], net, f"Fig. {fig_no} sampled at h = {h:g} s, delta = {delta:.4g}: "
                          f"{verdict}; seed {cmp.seed}")
        if not row["group_consensus"]:           # divergent: a readable growth
            for a in fig.axes:
                _symlog_axis(a)
        save(fig, name, f"sampled trajectories (h = {h:g} s) at delta = {delta:.4g} "
                        f"over {T:g} s")
