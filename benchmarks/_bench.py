"""Shared helpers of the benchmark scripts (timing, memory, Markdown tables).

Timing: every case of a comparison is run in turn (A, B, A, B, ...), so that
load from other processes hits all cases alike; each figure is the median of
``repeat`` wall-clock runs (``time.perf_counter``).

Memory: ``peak_rss_mb`` runs a snippet in a fresh Python subprocess and reads
``resource.getrusage(RUSAGE_SELF).ru_maxrss`` at its end: the true peak
resident set of that process (interpreter, imports and data included).
``tracemalloc_peak_mb`` is the peak of Python-level allocations (numpy
buffers included) of one call in this process.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
import tracemalloc

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def parse_args(description):
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--quick", action="store_true", help="small sizes, for CI")
    p.add_argument("--full", action="store_true",
                   help="the issue's full sizes where the default mode scales down")
    p.add_argument("--repeat", type=int, default=3, help="runs per case (median)")
    return p.parse_args()


def interleaved_medians(cases, repeat=3):
    """{name: callable} -> {name: (median seconds, [all runs], last result)}."""
    runs = {k: [] for k in cases}
    last = {}
    for _ in range(repeat):
        for name, fn in cases.items():
            t0 = time.perf_counter()
            last[name] = fn()
            runs[name].append(time.perf_counter() - t0)
    return {k: (statistics.median(v), v, last[k]) for k, v in runs.items()}


def run_child(code, timeout=900):
    """Run ``code`` in a fresh interpreter; it must print one JSON line last.

    The child gets the helpers ``_peak_mb()`` (ru_maxrss in MB) and ``_T()``
    (perf_counter) predefined.
    """
    prelude = (
        "import resource, time, json, sys\n"
        f"sys.path.insert(0, {ROOT!r})\n"
        "def _peak_mb():\n"
        "    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0\n"
        "_T = time.perf_counter\n")
    proc = subprocess.run([sys.executable, "-c", prelude + code], capture_output=True,
                          text=True, timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"child failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def tracemalloc_peak_mb(fn):
    tracemalloc.start()
    try:
        fn()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak / 2**20


def fmt_s(x):
    return "-" if x is None else (f"{x:.3g} s" if x >= 0.01 else f"{x * 1e3:.3g} ms")


def table(headers, rows):
    out = ["| " + " | ".join(headers) + " |",
           "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def verdict(ok):
    return "PASS" if ok else "FAIL"


#: Kinds of target: ``"accuracy"`` (an answer agrees with a reference) is
#: judged in every mode; ``"speed"`` and ``"memory"`` (ratios measured side
#: by side) are judged in the default and ``--full`` modes only: at the
#: small sizes of ``--quick`` (CI, a shared noisy machine) they are printed
#: but never decide the exit status, so no timing is ever a test assertion.
KINDS = ("accuracy", "speed", "memory")


def report(targets, *, quick=False):
    """Print the ``| target | measured | verdict |`` table and return the
    exit status: 1 when a judged target FAILs, else 0.

    ``targets`` are ``(name, ok, measured)`` (accuracy) or ``(name, ok,
    measured, kind)`` tuples, ``kind`` in :data:`KINDS`; with ``quick``
    the speed and memory verdicts read ``"met (quick mode, not judged)"``
    or ``"not met (quick mode, not judged)"``, so that the ``PASS`` and
    ``FAIL`` rows of a quick run are exactly its accuracy targets.
    """
    rows, judged = [], []
    for t in targets:
        name, ok, measured = t[:3]
        kind = t[3] if len(t) > 3 else "accuracy"
        if kind not in KINDS:
            raise ValueError(f"unknown target kind {kind!r}")
        if quick and kind != "accuracy":
            rows.append([name, measured,
                         f"{'met' if ok else 'not met'} (quick mode, not judged)"])
        else:
            rows.append([name, measured, verdict(ok)])
            judged.append(ok)
    print()
    print(table(["target", "measured", "verdict"], rows))
    return 0 if all(judged) else 1


def machine_note():
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, "
            f"load average {load:.2f} at start")
