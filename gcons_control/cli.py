"""The ``gcons-control`` console script (also ``python -m gcons_control``).

Subcommands
-----------
``gcons-control paper [--out DIR] [--seed N] [--dt H] [--no-figures] [--json]``
    Every number of the paper's example (Section IV-B) next to the computed
    one (:func:`gcons_control.paper.paper_comparison`), and the figures
    ``fig1.png`` ... ``fig4_long.png`` in ``DIR`` (default ``./figures``);
    with ``--dt H`` also the example sampled at period ``H`` s.
``gcons-control analyze GRAPH [--clusters CLUSTERS] [--weight NAME] [--A ..] [--B ..] [--delta D] [--groups FILE] [--json]``
    :func:`gcons_control.analyze`'s report of a network read by
    :func:`gcons_control.io.read_network`; with ``--A`` and ``--B`` also the
    gain (eq. (16)), the bounds (17), (23) and the modal stability at
    ``--delta`` (or at both bounds); last a verdict line.  Beyond 20
    clusters, groups or reaches the text lists the first 20 and counts the
    rest; ``--groups FILE`` writes every final-state group and reach
    (:meth:`~gcons_control.graph.analysis.GroupConsensusReport.write_groups`).

Exit status
-----------
====  =================================================================
0     ``paper``: every published number matches.  ``analyze``: the
      network passes every check -- weakly connected (Sec. II-C),
      Assumption 1, group consensusable (cluster spanning trees,
      Theorems 1-2), and with ``--A``/``--B`` group consensus at every
      delta examined (``A - delta lambda BK`` Hurwitz for every lambda in
      sigma(L-hat), Theorem 1).
1     ``paper``: a published number does not match.  ``analyze``: the
      network was read and analysed, and fails one of those checks (the
      report says which and why).
2     Bad input: a bad argument, an unreadable or malformed file (every
      reader error), weights whose sums overflow, matrices
      ``--A``/``--B``/``--Q``/``--R`` without a gain, a report that the
      standard output cannot encode.  One line
      ``gcons-control: error: <file>, line <n>: <what is wrong>`` on
      stderr, in the command line's terms (``--clusters FILE``,
      ``--weight NAME``), no traceback.
3     Internal error (a bug): one line naming the exception and where to
      report it on stderr; the traceback only with ``--debug``.
====  =================================================================

Output into a pipe that closes early ends quietly; Ctrl-C exits with 130.

References
----------
Liu & Wong, "Group Consensus of Linear Multi-agent Systems under Nonnegative
Directed Graphs", Section II-C, Assumption 1, Theorems 1-2, Section IV-B.
"""

import argparse
import contextlib
import json
import math
import os
import re
import sys
import time
import warnings

import numpy as np

from ._results import to_json
from .exceptions import GconsError, NotConsensusableError, NotEquitableError, ParameterError
from .paper.reproduction import (DEFAULT_SEED, PAPER_HORIZON, paper_comparison,
                                 write_paper_figures)

__all__ = ["main", "build_parser", "parse_matrix", "EXIT_OK", "EXIT_FAILED", "EXIT_BAD_INPUT",
           "EXIT_INTERNAL"]

PROG = "gcons-control"

#: Exit status: every check passed (``paper``: every number matches).
EXIT_OK = 0
#: Exit status: analysed, and a check failed (``paper``: a mismatch).
EXIT_FAILED = 1
#: Exit status: bad input (argument or file); one line on stderr.
EXIT_BAD_INPUT = 2
#: Exit status: an internal error (a bug); one line on stderr, the
#: traceback with ``--debug``.
EXIT_INTERNAL = 3

#: Where an internal error is to be reported.
REPORT_TO = ("please report it to the gcons_control maintainers with the command "
             "line and its input files")

EXIT_STATUS_HELP = """exit status:
  0  paper: every published number matches; analyze: the network passes
     every check (weakly connected, Assumption 1, group consensusable =
     cluster spanning trees; with --A/--B also group consensus at each
     delta examined)
  1  paper: a mismatch; analyze: the network was analysed and fails a
     check (the report and its last line say which)
  2  bad input: a bad argument, a malformed or unreadable file, weights
     whose sums overflow, or a report stdout cannot encode (one line on
     stderr)
  3  internal error: a bug (one line on stderr; the traceback with
     --debug)"""


class _CLIError(Exception):
    """A bad argument found after parsing; printed as one line, exit 2."""


_NUMBER = re.compile(r"^[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?$|^[+-]?(?:inf|nan)$", re.I)


def parse_matrix(text):
    """Parse a matrix given MATLAB-like or as JSON.

    Parameters
    ----------
    text : str
        ``"0 1; -1 0"`` (rows separated by ``;``, entries by spaces or
        commas, optional surrounding brackets), or JSON ``"[[0, 1], [-1,
        0]]"``. A JSON flat list ``"[0, 1]"`` stays 1-D (read as a column
        for ``B`` by :func:`gcons_control.protocol.design.consensus_gain`); MATLAB
        ``"0 1"`` is a row and ``"0; 1"`` a column.

    Returns
    -------
    ndarray of float
        2-D (1-D for a flat JSON list).

    Raises
    ------
    ParameterError
        Empty text, a non-numeric entry, ragged rows, or invalid JSON
        (a ``ValueError``).

    See Also
    --------
    gcons_control.protocol.design.consensus_gain

    Examples
    --------
    >>> parse_matrix("0 1; -1 0")
    array([[ 0.,  1.],
           [-1.,  0.]])
    >>> parse_matrix("[[0, 1], [-1, 0]]").tolist()
    [[0.0, 1.0], [-1.0, 0.0]]
    >>> parse_matrix("1 2; 3")
    Traceback (most recent call last):
    ...
    gcons_control.exceptions.ParameterError: row 2 has 1 entries but row 1 has 2
    """
    s = str(text).strip()
    if not s:
        raise ParameterError("empty matrix")
    if s.startswith("[") and ";" not in s and "," in s or s.startswith("[["):
        if len(s) - len(s.lstrip("[")) > 2:
            raise ParameterError("JSON matrix must be 1-D or 2-D (it opens with "
                                 f"{len(s) - len(s.lstrip('['))} brackets)")
        try:
            data = json.loads(s)
        except json.JSONDecodeError as exc:
            raise ParameterError(f"invalid JSON matrix: {exc.msg} (column {exc.colno})") from None
        except (ValueError, RecursionError) as exc:     # integer digits, nesting
            raise ParameterError(f"invalid JSON matrix: {exc}") from None
        try:
            arr = np.array(data, dtype=float)
        except (ValueError, TypeError, OverflowError, RecursionError):
            raise ParameterError("JSON matrix must be a list of equal-length lists of "
                             "numbers") from None
        if arr.ndim not in (1, 2) or arr.size == 0:
            raise ParameterError(f"JSON matrix must be 1-D or 2-D and non-empty, got "
                             f"shape {arr.shape}")
        return _finite(arr)
    if s.startswith("["):
        if not s.endswith("]"):
            raise ParameterError("unbalanced brackets")
        s = s[1:-1]
    rows = re.split(r"[;\n]", re.sub(r";[ \t]*\r?\n", ";", s.strip()))
    if rows and not rows[-1].strip():
        rows = rows[:-1]                      # trailing ';'
    out = []
    for i, r in enumerate(rows, 1):
        entries = [e for e in re.split(r"[,\s]+", r.strip()) if e]
        if not entries:
            raise ParameterError(f"row {i} is empty")
        bad = next((e for e in entries if not _NUMBER.match(e)), None)
        if bad is not None:
            raise ParameterError(f"entry {bad!r} (row {i}) is not a number")
        if out and len(entries) != len(out[0]):
            raise ParameterError(f"row {i} has {len(entries)} entries but row 1 has "
                                 f"{len(out[0])}")
        out.append([float(e) for e in entries])
    return _finite(np.array(out, dtype=float))


def _finite(arr):
    if not np.all(np.isfinite(arr)):
        raise ParameterError("matrix entries must be finite")
    return arr


def _matrix_arg(text):
    try:
        return parse_matrix(text)
    except ValueError as exc:
        shown = text if len(text) <= 60 else text[:60] + "..."
        raise argparse.ArgumentTypeError(f"invalid matrix {shown!r}: {exc}") from None


def _positive_float(text):
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(x) or x <= 0:
        raise argparse.ArgumentTypeError(f"must be finite and > 0, got {text!r}")
    return x


def _sampling_period(text):
    """``--dt H``: finite, > 0 and at most the horizon of the simulations."""
    x = _positive_float(text)
    if x > PAPER_HORIZON:
        raise argparse.ArgumentTypeError(
            f"must be at most the simulation horizon of {PAPER_HORIZON:g} s, got {text!r}")
    return x


def _nonnegative_int(text):
    try:
        x = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if x < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return x


_CLI_SYNTAX = (
    (re.compile(r"; in Python also [^)]*"), ""),
    (re.compile(r"\bweight=None\b"), "--weight none"),
    (re.compile(r"\bweight=(?=[\s,;)]|$)"), "--weight NAME"),
    (re.compile(r"\bclusters=(?=[\s,;)]|$)"), "--clusters FILE"),
    (re.compile(r"\bclusters=(\S+)"), r"--clusters \1"),
    (re.compile(r"\bformat=(\[[^\]]*\]|\S+)"), "--format {csv,graphml,json}"),
    (re.compile(r"\bself_loops=['\"]ignore['\"]"), "--self-loops"),
    (re.compile(r"\ballow_trivial=True\b"), "--allow-trivial"),
    (re.compile(r"\beep_tol=(?=\S)"), "--eep-tol "),
)


def _cli_message(msg):
    """A library message on one line, its Python keywords as options."""
    text = " ".join(str(msg).split())
    for pattern, repl in _CLI_SYNTAX:
        text = pattern.sub(repl, text)
    return text


def _cmd_paper(args):
    t0 = time.perf_counter()
    cmp = paper_comparison(seed=args.seed, dt=args.dt)
    figures = [] if args.no_figures else write_paper_figures(cmp, args.out)
    elapsed = time.perf_counter() - t0
    status = EXIT_OK if cmp.all_match else EXIT_FAILED
    if args.json:
        d = {**cmp.to_dict(), "figures": [{"path": p, "description": w} for p, w in figures],
             "elapsed_seconds": elapsed, "exit_status": status}
        return json.dumps(d, indent=2), status
    text = [str(cmp)]
    if figures:
        text += ["", f"figures written to {args.out}:"]
        width = max(len(os.path.basename(p)) for p, _ in figures) + 1
        text += [f"  {os.path.basename(p):<{width}} {w}" for p, w in figures]
    text += ["", f"done in {elapsed:.1f} s"]
    return "\n".join(text), status


def _read(args):
    from .io import read_network

    kwargs = {k: v for k, v in (("self_loops", "ignore" if args.self_loops else None),
                                ("allow_trivial", args.allow_trivial or None),
                                ("eep_tol", args.eep_tol)) if v is not None}
    try:
        return read_network(args.graph, args.clusters, weight=args.weight,
                            format=args.format, **kwargs)
    except GconsError as exc:
        if getattr(exc, "path", None) or args.graph in str(exc):
            raise
        raise _CLIError(f"{args.graph}: {exc}") from None


def _graph_checks(report):
    """The paper's conditions on the graph that fail, in words."""
    return [what for bad, what in (
        (not report.weakly_connected, "not weakly connected (Sec. II-C)"),
        (not report.equitable, "Assumption 1 fails"),
        (not report.cluster_spanning_trees, "no cluster spanning trees (Theorem 2)"),
        (report.consensusable is False, "not group consensusable (Theorem 1)")) if bad]


def _modal_summary(ms):
    return f"stable: {'yes' if ms.is_stable else 'no'} (spectral abscissa {ms.abscissa:.4g})"


def _dynamics(args, net, text, result):
    """Append gain, bounds, modal stability of ``--A``/``--B``; return the failed checks."""
    from .protocol.design import consensus_gain, coupling_bounds
    from .protocol.modal import modal_stability

    try:
        K, P, _ = consensus_gain(args.A, args.B, args.Q, args.R)
    except (GconsError, ValueError) as exc:   # a bad --A/--B/--Q/--R
        raise _CLIError(f"--A/--B/--Q/--R: {exc}") from None
    result["gain"] = {"K": K.tolist(), "P": P.tolist()}
    text += ["", "Consensus gain K = R^-1 B^T P (Riccati eq. (16)):",
             "  K = " + np.array2string(K, precision=5, separator=", ")]
    bounds, why = None, None
    try:
        bounds = coupling_bounds(net)
    except (NotConsensusableError, NotEquitableError) as exc:
        why = str(exc)
    if bounds is not None and not (math.isfinite(bounds.group)
                                   and math.isfinite(bounds.pattern)):
        # 1 / (2 lambda) of eqs. (17), (23) beyond the largest float: weights
        # so small (e.g. subnormal) that no delta can be printed or examined
        raise _CLIError(
            f"the coupling bounds of eqs. (17), (23) overflow a 64-bit float (group "
            f"{bounds.group:.6g}, pattern {bounds.pattern:.6g}): the weights are too "
            "small; rescale them (weights times c and delta divided by c change no "
            "result)")
    result["bounds"] = None if bounds is None else bounds.to_dict()
    if bounds is None:
        result["bounds_error"] = why
        text += ["", f"Coupling bounds: none ({why})"]
    else:
        text += ["", str(bounds)]
    if args.delta is not None:
        deltas = [("--delta", args.delta)]
    elif bounds is not None:
        deltas = [("group bound, eq. (17)", bounds.group),
                  ("pattern bound, eq. (23)", bounds.pattern)]
    else:
        deltas = []
    stab, failed = [], []
    if deltas and net.is_equitable():
        text += ["", "Modal stability of A - delta*lambda*BK:"]
        for what, delta in deltas:
            ms_r = modal_stability(args.A, args.B, K, net, delta, modes="reduced")
            ms_l = modal_stability(args.A, args.B, K, net, delta, modes="laplacian")
            stab.append({"delta": float(delta), "which": what,
                         "group_consensus": bool(ms_r.is_stable),
                         "pattern": bool(ms_l.is_stable),
                         "reduced": ms_r.to_dict(), "laplacian": ms_l.to_dict()})
            text += [f"  delta = {delta:.6g} ({what}):",
                     f"    group consensus, sigma(L-hat) modes (Theorem 1): "
                     f"{_modal_summary(ms_r)}",
                     f"    final-state pattern, nonzero sigma(L) modes (Theorem 3): "
                     f"{_modal_summary(ms_l)}"]
            if not ms_r.is_stable:
                failed.append(f"no group consensus at delta = {delta:.6g}")
    elif deltas:
        text += ["", "Modal stability: not available (Assumption 1 fails)"]
    result["modal_stability"] = stab
    return failed


def _cmd_analyze(args):
    from .graph.analysis import ALL_SETS_HINT, SUMMARY_ITEMS, analyze

    net = _read(args)
    report = analyze(net)
    source = (f"from {args.clusters}" if args.clusters else
              "from the node attribute 'cluster'")
    text = [f"graph {args.graph}: {net.n_agents} agents, {net.n_clusters} clusters "
            f"({source})", "clusters:"]
    # many clusters: the first ones and a count (the user's file has them all)
    clusters = net.clusters
    shown = min(net.n_clusters, SUMMARY_ITEMS)
    def members(c):
        more = f", ... ({len(c)} agents)" if len(c) > SUMMARY_ITEMS else ""
        return ", ".join(map(str, c[:SUMMARY_ITEMS])) + more

    text += [f"  {name}: {members(clusters[i])}"
             for i, name in enumerate(net.cluster_names[:shown])]
    if net.n_clusters > shown:
        lo, hi = int(net.cluster_sizes.min()), int(net.cluster_sizes.max())
        text.append(f"  ... and {net.n_clusters - shown} more ("
                    + (f"{lo}" if lo == hi else f"{lo} to {hi}")
                    + f" agents each; all of them in {args.clusters or args.graph})")
    # many sets: the report points at the command line's option, not the method
    text += ["", str(report).replace(ALL_SETS_HINT, "--groups FILE or --json")]
    result = {"graph": args.graph, "clusters": args.clusters,
              "nodes": list(net.nodes), "cluster_names": list(net.cluster_names),
              "cluster_members": [list(c) for c in clusters], "analysis": report.to_dict()}
    if args.groups is not None:
        lines = _write_groups(report, args.groups)
        text += ["", f"wrote every final-state group and reach ({lines} lines) to "
                     f"{args.groups}"]
        result["groups_file"] = args.groups
    failed = _graph_checks(report)
    if args.A is not None:
        failed += _dynamics(args, net, text, result)
    status = EXIT_FAILED if failed else EXIT_OK
    result.update(checks_failed=failed, exit_status=status)
    if args.json:
        return json.dumps(to_json(result), indent=2), status
    text += ["", ("verdict: passes every check" if not failed
                  else "verdict: fails: " + "; ".join(failed))
             + f" (exit status {status})"]
    return "\n".join(text), status


def _write_groups(report, path):
    """``report.write_groups`` into ``path`` atomically (a temporary file in
    its folder, then renamed): an interrupted run leaves no partial file."""
    folder = os.path.dirname(os.path.abspath(path))
    tmp = os.path.join(folder, f".{os.path.basename(path)}.{os.getpid()}.tmp")
    try:
        lines = report.write_groups(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        raise
    return lines


def build_parser():
    """The ``argparse`` parser of ``gcons-control``.

    Returns
    -------
    argparse.ArgumentParser
        Subcommands ``paper`` and ``analyze``; the exit status in the epilog.

    See Also
    --------
    main

    Examples
    --------
    >>> args = build_parser().parse_args(["paper", "--seed", "3", "--no-figures"])
    >>> args.command, args.seed, args.no_figures
    ('paper', 3, True)
    >>> "exit status" in build_parser().format_help()
    True
    """
    from . import __version__

    kw = dict(epilog=EXIT_STATUS_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Group consensus of linear multi-agent systems over weighted "
                    "digraphs (Liu & Wong).", **kw)
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    debug_help = "on an internal error (exit status 3), print the traceback"
    p.add_argument("--debug", action="store_true", help=debug_help)
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    pp = sub.add_parser(
        "paper", help="reproduce the paper's simulation example (Section IV-B)",
        description="Print every number the paper publishes next to the computed one "
                    "and write fig1.png ... fig4_long.png.", **kw)
    pp.add_argument("--out", default="figures", metavar="DIR",
                    help="directory for the figures (default: ./figures)")
    pp.add_argument("--seed", type=_nonnegative_int, default=DEFAULT_SEED,
                    help=f"seed of the random initial states (default {DEFAULT_SEED})")
    pp.add_argument("--dt", type=_sampling_period, metavar="H", default=None,
                    help="also sample the example with a zero-order hold at period H "
                         "(s): discrete Riccati gain, exact admissible delta sets, the "
                         "discrete bound, delta = 2.5 and 0.4587 at this h; figures "
                         "sampled_coupling.png, fig3_sampled.png, fig4_sampled.png")
    pp.add_argument("--no-figures", action="store_true", help="do not write figures")
    pp.add_argument("--json", action="store_true", help="print JSON instead of the table")
    pp.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                    help=debug_help)
    pp.set_defaults(func=_cmd_paper, subparser=pp)

    pa = sub.add_parser(
        "analyze", help="analyze a network read from files",
        description="Check every graph condition of the paper on a network read from "
                    "a graph file (CSV edge list source,target[,weight], GraphML, or "
                    "JSON node-link) and a clustering; with --A and --B also the "
                    "gain, the coupling bounds and the modal stability.", **kw)
    pa.add_argument("graph", metavar="GRAPH", help="graph file (.csv, .graphml, .json)")
    pa.add_argument("--clusters", metavar="FILE", default=None,
                    help="clusters file (CSV node,cluster or JSON) or the name of a "
                         "node attribute of GRAPH (default: the 'cluster' attribute)")
    pa.add_argument("--weight", default="weight", metavar="NAME",
                    help="edge attribute / CSV column of the weights (default "
                         "'weight'; every edge must have it); 'none' for unit weights")
    pa.add_argument("--format", choices=("csv", "graphml", "json"), default=None,
                    help="format of GRAPH (default: from the suffix)")
    pa.add_argument("--self-loops", action="store_true",
                    help="drop self-loops instead of rejecting them")
    pa.add_argument("--allow-trivial", action="store_true",
                    help="accept one cluster or all-singleton clusters")
    pa.add_argument("--eep-tol", type=_positive_float, metavar="TOL", default=None,
                    help="relative tolerance of Assumption 1 (default 1e-9)")
    pa.add_argument("--A", type=_matrix_arg, metavar="MATRIX",
                    help='agent matrix A, e.g. "0 1; -1 0" or "[[0,1],[-1,0]]"')
    pa.add_argument("--B", type=_matrix_arg, metavar="MATRIX",
                    help='agent input matrix B, e.g. "0; 1"')
    pa.add_argument("--Q", type=_matrix_arg, metavar="MATRIX",
                    help="Riccati state weight (default I)")
    pa.add_argument("--R", type=_matrix_arg, metavar="MATRIX",
                    help="Riccati input weight (default I)")
    pa.add_argument("--delta", type=_positive_float, metavar="D",
                    help="coupling strength for the modal stability (default: both "
                         "bounds); needs --A and --B")
    pa.add_argument("--groups", metavar="FILE", default=None,
                    help="also write every final-state group and reach to FILE, one "
                         "set a line (tab-separated: kind, index, cluster names); the "
                         "report lists only the first 20 sets of each kind")
    pa.add_argument("--json", action="store_true", help="print JSON")
    pa.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                    help=debug_help)
    pa.set_defaults(func=_cmd_analyze, subparser=pa)
    return p


def _check_analyze_args(args):
    if (args.A is None) != (args.B is None):
        args.subparser.error("--A and --B must be given together")
    if args.A is None and (args.delta is not None or args.Q is not None
                           or args.R is not None):
        args.subparser.error("--delta, --Q and --R need --A and --B")
    if args.weight is not None and args.weight.lower() == "none":
        args.weight = None
    if args.groups is not None:
        # checked before any work: no analysis is lost to a bad output path
        out = os.path.abspath(args.groups)
        inputs = [args.graph] + ([args.clusters] if args.clusters else [])
        if os.path.exists(out) and any(os.path.exists(f) and os.path.samefile(f, out)
                                       for f in inputs):
            args.subparser.error(f"--groups {args.groups} is an input file; name another "
                                 "file")
        if not os.path.isdir(os.path.dirname(out)) or os.path.isdir(out):
            args.subparser.error(f"--groups {args.groups}: no such folder, or a folder "
                                 "rather than a file")


def _unencodable(text, stream):
    """The error line when ``stream`` cannot encode ``text``, else None."""
    encoding = getattr(stream, "encoding", None)
    if not text or not encoding:
        return None
    try:
        text.encode(encoding, getattr(stream, "errors", None) or "strict")
    except UnicodeEncodeError as exc:
        bad = exc.object[exc.start:exc.end]
        return (f"{PROG}: error: the standard output ({encoding}) cannot encode "
                f"{bad!a} in the report; set PYTHONIOENCODING=utf-8 (or a UTF-8 "
                "locale), or use --json")
    except LookupError:
        pass
    return None


def _emit(text, stream):
    """Write ``text`` and flush; a closed pipe ends quietly (stdout then to /dev/null)."""
    try:
        if text:
            stream.write(text + "\n")
        stream.flush()
    except BrokenPipeError:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), stream.fileno())


def _run(args):
    """(output text or None, exit status, warnings) of one command."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            text, status = args.func(args)
        except (GconsError, _CLIError) as exc:
            text, status = None, EXIT_BAD_INPUT
            print(f"{PROG}: error: {_cli_message(exc)}", file=sys.stderr)
        except OSError as exc:
            if isinstance(exc, BrokenPipeError):
                raise
            what = exc.strerror or str(exc)
            where = f"{exc.filename}: " if exc.filename else ""
            text, status = None, EXIT_BAD_INPUT
            print(f"{PROG}: error: {where}{what}", file=sys.stderr)
        except Exception as exc:  # noqa: BLE001 - a bug: status 3, never 1
            text, status = None, EXIT_INTERNAL
            if getattr(args, "debug", False):
                import traceback

                traceback.print_exc(file=sys.stderr)
            first = " ".join(str(exc).split())[:300]
            print(f"{PROG}: internal error: {type(exc).__name__}: {first}; {REPORT_TO}"
                  + ("" if getattr(args, "debug", False)
                     else " (rerun with --debug for the traceback)"), file=sys.stderr)
    shown = dict.fromkeys(f"{PROG}: warning: {w.category.__name__}: {_cli_message(w.message)}"
                          for w in caught if not issubclass(
                              w.category, (DeprecationWarning, PendingDeprecationWarning)))
    return text, status, list(shown)


def main(argv=None):
    """Run ``gcons-control`` with ``argv`` (default ``sys.argv[1:]``).

    Parameters
    ----------
    argv : list of str, optional

    Returns
    -------
    int
        The exit status (the module's *Exit status*): :data:`EXIT_OK`,
        :data:`EXIT_FAILED`, :data:`EXIT_BAD_INPUT` or :data:`EXIT_INTERNAL`.

    Raises
    ------
    SystemExit
        From :mod:`argparse`: ``--help``/``--version`` (0), a rejected argument (2).

    See Also
    --------
    build_parser, gcons_control.paper.paper_comparison, gcons_control.analyze

    Examples
    --------
    >>> main(["paper", "--no-figures"])      # doctest: +ELLIPSIS
    Liu & Wong, Section IV-B: published numbers vs gcons_control
    ...
    0
    """
    try:
        args = build_parser().parse_args(argv)
    except SystemExit:
        _emit("", sys.stdout)            # --help into a closed pipe: quiet
        raise
    if args.command == "analyze":
        _check_analyze_args(args)
    try:
        text, status, shown = _run(args)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    for msg in shown:
        print(msg, file=sys.stderr)
    problem = _unencodable(text, sys.stdout)
    if problem is not None:
        print(problem, file=sys.stderr)
        return EXIT_BAD_INPUT
    _emit(text, sys.stdout)
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
