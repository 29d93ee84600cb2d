"""One call that checks every graph condition of the paper: :func:`analyze`.

Assumption 1, Lemma 1's forests and zero counts, cluster spanning trees,
Theorems 1-2 and Proposition 1, the reaches, Theorem 3's final-state groups
and the spectral quantities of the bounds (17), (23), with the reasons a
network is not group consensusable.  Imports numpy and scipy only.
"""

from collections.abc import Sequence
from dataclasses import dataclass, field
import json
import warnings

import numpy as np

from .._progress import honours_progress
from . import final_states, spectral, topology
from .._grouping import lists_from_sets
from .._results import Result
from .._riccati import coupling_bound
from .._tolerances import AUTO_DENSE_SIZE
from .._validation import check_network, check_progress
from ..exceptions import DenseTooLargeError, GconsWarning, NotEquitableError
from .equitable import TRANSPOSE_HINT, coarsest_equitable_refinement

__all__ = ["GroupConsensusReport", "ItemList", "SetList", "analyze"]

#: ``str(report)`` lists up to this many sets (and clusters of one set) in full;
#: more are summarised by their count, sizes and the ``SUMMARY_LARGEST`` largest.
SUMMARY_ITEMS = 20
SUMMARY_LARGEST = 5
#: Where the text of many sets sends the reader for all of them.
ALL_SETS_HINT = "report.write_groups(path) or to_json()"


class _AsList(Sequence):
    """What SetList and ItemList share: they iterate, compare, concatenate
    and print as the lists they stand for (``_lists()``)."""

    __slots__ = ()

    def __iter__(self):
        return iter(self._lists())

    def __eq__(self, other):
        if isinstance(other, (type(self), list)):
            return self._lists() == list(other)
        return NotImplemented

    __hash__ = None

    def __repr__(self):
        return repr(self._lists())

    def __add__(self, other):
        return self._lists() + list(other)

    def __radd__(self, other):
        return list(other) + self._lists()


class SetList(_AsList):
    """A list of sets of names, kept as two arrays (flat, offsets) until a set is read.

    Behaves as the list of lists it stands for; :meth:`tolist` builds it once,
    :meth:`sizes` gives the set sizes without building it.  With ``source``
    (a callable returning ``(flat, offsets)``) in place of the arrays, they
    are computed when first needed.

    Examples
    --------
    >>> import numpy as np
    >>> s = SetList(np.array([0, 2, 1]), np.array([0, 2, 3]))
    >>> s, len(s), s[1], s.sizes().tolist()
    ([[0, 2], [1]], 2, [1], [2, 1])
    >>> s == [[0, 2], [1]]
    True
    """

    __slots__ = ("_flat", "_ptr", "_names", "_list", "_source")

    def __init__(self, flat=None, ptr=None, names=None, *, source=None):
        # source: a callable giving (flat, ptr) when a set is first read
        self._flat, self._ptr, self._names = flat, ptr, names
        self._list, self._source = None, source

    def _arrays(self):
        if self._source is not None:
            self._flat, self._ptr = self._source()
            self._source = None
        return self._flat, self._ptr

    def __getstate__(self):
        return (*self._arrays(), self._names)

    def __setstate__(self, state):
        self._flat, self._ptr, self._names = state
        self._list = self._source = None

    def tolist(self):
        """The sets as a new list of lists of names."""
        return [list(g) for g in self._lists()]

    def _lists(self):
        if self._list is None:
            with final_states.gc_paused():
                self._list = lists_from_sets(*self._arrays(), names=self._names)
        return self._list

    def sizes(self):
        """The size of each set, ``(len(self),)`` int array."""
        return np.diff(self._arrays()[1])

    def _one(self, k):
        flat, ptr = self._arrays()
        part = flat[ptr[k]:ptr[k + 1]]
        return (part if self._names is None else self._names[part]).tolist()

    def __len__(self):
        return self._arrays()[1].size - 1

    def __getitem__(self, k):
        if self._list is not None:
            return self._list[k]
        if isinstance(k, slice):
            return [self._one(i) for i in range(*k.indices(len(self)))]
        return self._one(range(len(self))[k])        # IndexError, TypeError as a list's



class ItemList(_AsList):
    """A list of names (or ints) kept as an array or a range until it is read.

    Behaves as the list it stands for; :meth:`tolist` builds it.

    Examples
    --------
    >>> import numpy as np
    >>> s = ItemList(np.array([2, 0]), np.array(["a", "b", "c"], dtype=object))
    >>> s, len(s), s[0], s == ["c", "a"], s + ["d"], ["z"] + s
    (['c', 'a'], 2, 'c', True, ['c', 'a', 'd'], ['z', 'c', 'a'])
    """

    __slots__ = ("_items", "_names", "_list")

    def __init__(self, items, names=None):
        self._items, self._names, self._list = items, names, None

    def __getstate__(self):
        return (self._items, self._names)

    def __setstate__(self, state):
        (self._items, self._names), self._list = state, None

    def _plain(self, items):
        # a part of the items as a list of names (or plain ints)
        if self._names is not None:
            items = self._names[np.asarray(items, dtype=np.intp)]
        return items.tolist() if isinstance(items, np.ndarray) else list(items)

    def _lists(self):
        if self._list is None:
            self._list = self._plain(self._items)
        return self._list

    def tolist(self):
        """The items as a new list."""
        return list(self._lists())

    def __len__(self):
        return len(self._items)

    def __getitem__(self, k):
        if self._list is None and isinstance(k, slice):
            return self._plain(self._items[k])         # (a slice read alone)
        return self._lists()[k]



@dataclass(frozen=True, repr=False)
class GroupConsensusReport(Result):
    """Everything :func:`analyze` found, as plain data (``str``: a table;
    ``to_dict`` / ``to_json``: JSON data).

    Fields not computed (spectral quantities of large networks, what needs a
    failing Assumption 1) are None; the zero counts are Lemma 1's (exact),
    ``algebraic_zero_counts`` the algebraic cross-check of small networks.
    Clusters and nodes appear by the user's names; ``final_state_groups`` and
    the ``"reaches"``, ``"exclusive"``, ``"roots"`` of ``reaches`` are
    :class:`SetList` s, ``reaches["common"]``, ``cluster_names`` and
    ``cluster_sizes`` :class:`ItemList` s (lists built when read).
    """

    n_agents: int
    n_clusters: int
    n_edges: int
    cluster_sizes: ItemList
    cluster_names: ItemList
    weakly_connected: bool
    equitable: bool
    eep_violations: list
    suggested_clusters: list | None
    spanning_forest_size: int
    quotient_spanning_forest_size: int | None
    zero_eigenvalue_count: int
    quotient_zero_eigenvalue_count: int | None
    algebraic_zero_counts: dict | None
    cluster_spanning_trees: bool
    unspanned_clusters: list
    theorem1: bool | None
    theorem2: bool | None
    proposition1_holds: bool | None
    consensusable: bool | None
    reaches: dict | None
    reaches_without_single_root: list
    final_state_groups: list | None
    min_re_reduced: float | None
    lambda_underline: float | None
    group_bound: float | None
    pattern_bound: float | None
    spectral_method: str | None
    reasons: list = field(default_factory=list)

    _repr_fields = ("n_agents", "n_clusters", "equitable", "consensusable")

    def _to_dict(self, d):
        d["cluster_names"], d["cluster_sizes"] = (_as_lists(d[k]) for k in
                                                  ("cluster_names", "cluster_sizes"))
        if d["reaches"] is not None:
            d["reaches"] = {k: _as_lists(v) for k, v in d["reaches"].items()}
        d["final_state_groups"] = _as_lists(d["final_state_groups"])
        return d

    def to_json(self, **kwargs):
        """JSON text of :meth:`to_dict`."""
        return json.dumps(self.to_dict(), **kwargs)

    def write_groups(self, path):
        """Write the final-state groups and the reaches in full, one set a line.

        Lines ``group<TAB>k<TAB>names...`` (Theorem 3), then ``reach<TAB>p<TAB>
        names...``, ``exclusive<TAB>p<TAB>...`` and ``common<TAB>names...``.

        Parameters
        ----------
        path : str or os.PathLike

        Returns
        -------
        int
            The number of lines written.

        Examples
        --------
        >>> import os, tempfile
        >>> import numpy as np
        >>> from gcons_control import ClusteredNetwork, analyze
        >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
        >>> rep = analyze(ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in"))
        >>> path = os.path.join(tempfile.mkdtemp(), "groups.tsv")
        >>> rep.write_groups(path)
        4
        >>> print(open(path).read(), end="")
        group	0	0	1
        reach	0	0	1
        exclusive	0	0	1
        common
        """
        def line(*items):
            return "\t".join(map(str, items))

        lines = []
        if self.final_state_groups is not None:
            lines += [line("group", k, *g) for k, g in enumerate(self.final_state_groups)]
        if self.reaches is not None:
            for kind, key in (("reach", "reaches"), ("exclusive", "exclusive")):
                lines += [line(kind, p, *g) for p, g in enumerate(self.reaches[key])]
            lines.append(line("common", *self.reaches["common"]))
        with open(path, "w", encoding="utf-8") as fh:
            fh.write("".join(ln + "\n" for ln in lines))
        return len(lines)

    def __str__(self):
        yes = {True: "yes", False: "no", None: "not determined"}

        def num(x, fmt=".6g"):
            return "not computed" if x is None else format(x, fmt)

        alg = self.algebraic_zero_counts
        check = ("" if alg is None else " (algebraic check: "
                 + " / ".join(num(alg.get(k), "d") for k in ("laplacian", "quotient")) + ")")

        rows = [
            ("agents L / clusters N / edges", f"{self.n_agents} / {self.n_clusters} / {self.n_edges}"),
            ("weakly connected", yes[self.weakly_connected]),
            ("Assumption 1 (external equitable partition)", yes[self.equitable]),
            ("spanning forest of G: min # trees (Lemma 1c)", str(self.spanning_forest_size)),
            ("spanning forest of quotient (Lemma 1c)", num(self.quotient_spanning_forest_size, "d")),
            ("zero eigenvalues of L / L_G (Lemma 1b)",
             f"{num(self.zero_eigenvalue_count, 'd')} / "
             f"{num(self.quotient_zero_eigenvalue_count, 'd')}" + check),
            ("cluster spanning trees (Sec. II-B)", yes[self.cluster_spanning_trees]),
            ("Theorem 1 (equal forest sizes)", yes[self.theorem1]),
            ("Theorem 2 (cluster spanning trees)", yes[self.theorem2]),
            ("Proposition 1 (Thm 1 <=> Thm 2) holds", yes[self.proposition1_holds]),
            ("group consensusable", yes[self.consensusable]),
            ("min Re lambda(L-hat)", num(self.min_re_reduced)),
            ("lambda_underline", num(self.lambda_underline)),
            ("group bound 1/(2 min Re lambda(L-hat)), eq. (17)", num(self.group_bound)),
            ("pattern bound 1/(2 lambda_underline), eq. (23)", num(self.pattern_bound)),
        ]
        def group(g):
            if len(g) > SUMMARY_ITEMS:
                return ("{" + ", ".join(map(str, g[:SUMMARY_ITEMS]))
                        + f", ... ({len(g)} clusters)}}")
            return "{" + ", ".join(map(str, g)) + "}"

        def groups(gs):
            if not len(gs):
                return "none"
            if len(gs) <= SUMMARY_ITEMS:
                return " ".join(map(group, gs))
            # many: the count, the sizes, and the largest ones
            sizes = (gs.sizes() if isinstance(gs, SetList)
                     else np.array([len(g) for g in gs]))
            top = _largest(sizes, SUMMARY_LARGEST)
            return (f"{len(gs)} sets of {sizes.min()} to {sizes.max()} clusters; largest: "
                    + " ".join(group(gs[i]) for i in top.tolist())
                    + f" (all of them: {ALL_SETS_HINT})")

        if self.reaches is not None:
            rows.append(("reaches R_p (clusters)", groups(self.reaches["reaches"])))
            rows.append(("exclusive parts V_p", groups(self.reaches["exclusive"])))
            rows.append(("common part F", group(self.reaches["common"])))
        if self.final_state_groups is not None:
            rows.append(("final groups (Theorem 3)", groups(self.final_state_groups)))
        if self.unspanned_clusters:
            rows.append(("clusters no single tree spans", group(self.unspanned_clusters)))
        width = max(len(r[0]) for r in rows)
        out = ["Group consensus analysis (Liu & Wong; edges k -> l read as "
               "adjacency[l, k], row l = in-weights)", "=" * (width + 20)]
        out += [f"{k:<{width}}  {v}" for k, v in rows]
        if self.reasons:
            out.append("")
            out.append("Why not group consensusable:"
                       if self.consensusable is False or not self.equitable else "Notes:")
            out += [f"  - {r}" for r in self.reasons]
        return "\n".join(out)


@honours_progress
def analyze(net, *, spectral_quantities=None, zero_tol=None, suggest_refinement=True,
            progress=True):
    """Check every graph condition of the paper on ``net``.

    Parameters
    ----------
    net : ClusteredNetwork
    spectral_quantities : bool, optional
        Compute ``min Re lambda(L-hat)``, ``lambda_underline``, the bounds
        (17), (23) and the algebraic cross-check of the zero counts (default:
        when ``n_agents <= 1500``; True on larger networks uses ARPACK).
        Everything else is combinatorial, O(V + E).
    zero_tol : float, optional
        Tolerance of the algebraic cross-check
        (:func:`~gcons_control.graph.spectral.zero_eigenvalue_count`).
    suggest_refinement : bool
        When Assumption 1 fails, compute the coarsest equitable refinement
        of the clustering as the suggested fix.
    progress : bool
        Progress bars on the long steps (Theorem 3's solves, ARPACK).

    Returns
    -------
    GroupConsensusReport

    Raises
    ------
    ParameterTypeError
        ``net`` is not a :class:`~gcons_control.graph.network.ClusteredNetwork`.

    Examples
    --------
    >>> import numpy as np
    >>> from gcons_control import ClusteredNetwork, analyze
    >>> W = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [.5, 0, 0, 1], [0, .5, 1, 0]])
    >>> rep = analyze(ClusteredNetwork(W, [[0, 1], [2, 3]], convention="in"))
    >>> rep.consensusable, rep.group_bound, rep.pattern_bound
    (True, 0.25, 1.0)

    See Also
    --------
    ClusteredNetwork.is_consensusable, gcons_control.graph.spectral.lambda_underline
    """
    check_progress(progress)
    check_network(net, equitable=False)
    if spectral_quantities is None:
        spectral_quantities = net.n_agents <= AUTO_DENSE_SIZE
    reasons = []
    by_index = getattr(net, "_by_index", False)    # named by their indices: no lookup
    cname = range(net.n_clusters) if by_index else _plain_names(net.cluster_names)
    by_index = by_index or _is_range(cname)
    names = None if by_index else np.array(cname + [None], dtype=object)[:-1]

    def clusters_named(ids):
        return list(ids) if by_index else [cname[i] for i in ids]

    def all_named(sets):
        return SetList(*sets, names=names)

    def sets_named(r, kind):
        # the reach sets' arrays built when the report's set is first read
        return SetList(names=names, source=lambda: r.sets(kind))

    equitable = net.is_equitable()
    violations, suggested = [], None
    if not equitable:
        transposed = False
        try:
            net.check_equitable()
        except NotEquitableError as exc:
            violations = [[cname[v["i"]], cname[v["j"]]] for v in exc.violations]
            transposed = exc.transposed
        reasons.append(
            f"Assumption 1 fails for {len(violations)} pair(s) of clusters (i, j) "
            f"{violations[:10]}: nodes of cluster i receive unequal in-weights from "
            "cluster j, so the group consensus manifold is not invariant")
        if transposed:
            reasons.append(TRANSPOSE_HINT)
        if suggest_refinement:
            # node names for a named network, as the refinement returns them
            suggested = [[_plain(v) for v in c] for c in coarsest_equitable_refinement(net)]
            reasons.append(
                f"the coarsest equitable refinement of the clustering has "
                f"{len(suggested)} clusters: {suggested[:10]}"
                + (" ..." if len(suggested) > 10 else ""))
    fg, fq_all = topology.forest_sizes(net)
    unspanned = clusters_named(net.unspanned_clusters())
    cst = not unspanned
    fq = th1 = th2 = prop = cons = reach = groups = None
    no_root = []
    if equitable:
        fq, th1, th2 = fq_all, fg == fq_all, cst
        prop, cons = th1 == th2, th1
        r = net.reaches()
        reach = {"reaches": sets_named(r, "reaches"),
                 "exclusive": sets_named(r, "exclusive"),
                 "common": ItemList(r.sets("common")[0], names),
                 "roots": sets_named(r, "roots")}
        no_root = _reaches_without_single_root(net, r)
        if cons:
            groups = all_named(final_states.final_state_groups(net, outputs="arrays",
                                                               progress=progress))
        else:
            reasons.append(
                f"the spanning forest of G needs {fg} trees but that of the quotient "
                f"graph {fq} (Theorem 1): L-hat has {fg - fq} zero eigenvalue(s)")
            reasons.append(
                f"clusters {unspanned} cannot be spanned by one directed tree "
                "(Theorem 2)")
            for p, k in no_root:
                reasons.append(
                    f"the exclusive part V_{p} = {reach['exclusive'][p]} of reach R_{p} "
                    f"is fed by {k} root components of G instead of one (Lemma 6)")
        if not prop:
            reasons.append("Proposition 1 check FAILED: Theorem 1 and Theorem 2 disagree")
    alg = mre = lam = gb = pb = method = None
    if spectral_quantities:
        alg = _algebraic_counts(net, equitable, zero_tol, reasons)
    if spectral_quantities and equitable:
        s1 = spectral.min_re_reduced_eigenvalue(net, progress=progress)
        s2 = spectral.lambda_underline(net, progress=progress)
        mre, lam, method = float(s1), float(s2), s1.method
        if cons:
            gb, pb = coupling_bound(mre), coupling_bound(lam)
    weak = net.is_weakly_connected()
    if not weak:
        reasons.append("G is not weakly connected (the paper assumes it is, Sec. II-C)")
    return GroupConsensusReport(
        n_agents=net.n_agents, n_clusters=net.n_clusters, n_edges=net.n_edges,
        cluster_sizes=ItemList(net.cluster_sizes),
        cluster_names=ItemList(cname),
        weakly_connected=weak, equitable=equitable,
        eep_violations=violations, suggested_clusters=suggested,
        spanning_forest_size=fg, quotient_spanning_forest_size=fq,
        zero_eigenvalue_count=fg, quotient_zero_eigenvalue_count=fq,
        algebraic_zero_counts=alg,
        cluster_spanning_trees=cst, unspanned_clusters=unspanned,
        theorem1=th1, theorem2=th2, proposition1_holds=prop, consensusable=cons,
        reaches=reach, reaches_without_single_root=[p for p, _ in no_root],
        final_state_groups=groups, min_re_reduced=mre, lambda_underline=lam,
        group_bound=gb, pattern_bound=pb, spectral_method=method, reasons=reasons)


def _largest(sizes, k):
    """``np.argsort(-sizes, kind="stable")[:k]`` (the k largest, ties by
    position) without sorting all of them."""
    sizes = np.asarray(sizes)
    n = sizes.size
    if n <= k:
        return np.argsort(-sizes, kind="stable")
    t = np.partition(sizes, n - k)[n - k]              # the k-th largest
    above = np.flatnonzero(sizes > t)                   # (fewer than k)
    pick = np.sort(np.r_[above, np.flatnonzero(sizes == t)[:k - above.size]])
    return pick[np.argsort(-sizes[pick], kind="stable")]


def _is_range(names):
    """Whether the plain names are ``0, 1, ..., N - 1``."""
    n = len(names)
    if n == 0:
        return True
    if not (names[0] == 0 and names[-1] == n - 1):
        return False
    try:
        values = np.fromiter(names, dtype=float, count=n)
    except (TypeError, ValueError):
        return False
    return bool(np.array_equal(values, np.arange(n)))


def _as_lists(sets):
    return sets.tolist() if isinstance(sets, (SetList, ItemList)) else sets


def _plain_names(names):
    """:func:`_plain` of every name (one pass when they are all ints)."""
    if set(map(type, names)) <= {int}:          # every one a plain int (C-level pass)
        return list(names)
    return [_plain(x) for x in names]


def _plain(x):
    """A node or cluster name as JSON-safe plain data (its ``str`` otherwise)."""
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x)
    return x if isinstance(x, str) else str(x)


def _algebraic_counts(net, equitable, zero_tol, reasons):
    """The algebraic zero counts (None if too large); disagreements go to ``reasons``."""
    which = ("laplacian", "quotient", "reduced") if equitable else ("laplacian",)
    out = {}
    for w in which:
        exact = net.zero_eigenvalue_count(which=w)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GconsWarning)
            try:
                out[w] = net.zero_eigenvalue_count(which=w, method="algebraic",
                                                   zero_tol=zero_tol)
            except DenseTooLargeError:
                return None
        if out[w] != exact:
            reasons.append(
                f"the algebraic count of zero eigenvalues of {_NAMES[w]} ({out[w]}) "
                f"differs from Lemma 1's exact count ({exact}): eigenvalues that small "
                f"relative to their strong component's norm are at the rounding level")
    return out


_NAMES = {"laplacian": "L", "quotient": "L_G", "reduced": "L-hat"}


def _reaches_without_single_root(net, r):
    """(p, k) for reaches whose exclusive block holds k != 1 root components of G."""
    n_comp, comp, is_src = topology.condensation(net)
    # one node of each source component of G: the clusters of a strong
    # component of G lie in one strong component of the quotient, one block
    node = np.empty(n_comp, dtype=np.intp)
    node[comp] = np.arange(comp.size)
    owner = r.cluster_blocks[net.labels[node[is_src]]]
    counts = np.bincount(owner[owner < r.n_reaches], minlength=r.n_reaches)
    bad = np.flatnonzero(counts != 1)
    return list(zip(bad.tolist(), counts[bad].tolist()))
