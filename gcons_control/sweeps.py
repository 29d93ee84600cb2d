"""Executor-based parameter sweeps and Monte Carlo studies.

:func:`sweep` runs ``fn(**params, rng=...)`` once per point of a parameter
grid on any :class:`concurrent.futures.Executor` and returns one record per
grid point, in grid order.  Task ``i`` gets
``numpy.random.default_rng(SeedSequence(seed).spawn(n)[i])``, so the results
do not depend on the executor, the workers or ``chunksize``.
"""

import concurrent.futures as cf
import contextlib
import itertools
import numbers
import pickle
import time
import traceback
from collections.abc import Mapping

import numpy as np

from ._progress import honours_progress, progress_bar
from ._validation import check_int
from .exceptions import ParameterError, ParameterTypeError, SweepTaskError

__all__ = ["sweep", "grid_product", "to_structured", "SweepResult"]


class SweepResult(list):
    """The records of a sweep (a ``list`` of dicts, in grid order).

    Attributes
    ----------
    seed_entropy : int
        Entropy of the root ``SeedSequence``: ``sweep(..., seed=seed_entropy)``
        reproduces the run.
    elapsed : float
        Wall time of the sweep in seconds.
    """

    seed_entropy = None
    elapsed = 0.0

    def to_structured(self):
        """The records as a numpy structured array (:func:`to_structured`)."""
        return to_structured(self)


def grid_product(**axes):
    """Cartesian product of parameter axes, as a list of dicts (the first axis varies slowest).

    Parameters
    ----------
    **axes : iterable
        ``name=values`` for each parameter.

    Returns
    -------
    list of dict

    Raises
    ------
    ParameterTypeError
        An axis that is a string or not iterable.

    Examples
    --------
    >>> from gcons_control import grid_product
    >>> grid_product(n=[1, 2], delta=[0.5])
    [{'n': 1, 'delta': 0.5}, {'n': 2, 'delta': 0.5}]

    See Also
    --------
    sweep
    """
    for k, v in axes.items():
        if isinstance(v, (str, bytes)) or not _iterable(v):
            raise ParameterTypeError(f"axis {k!r} must be an iterable of values, got {v!r}")
    return [dict(zip(axes, combo)) for combo in itertools.product(*map(list, axes.values()))]


def _iterable(x):
    try:
        iter(x)
    except TypeError:
        return False
    return True


def _normalize_grid(grid):
    if isinstance(grid, Mapping):
        if "rng" in grid:
            raise ParameterError("grid has a parameter named 'rng', which sweep passes itself")
        return grid_product(**grid)
    if isinstance(grid, (str, bytes)) or not _iterable(grid):
        raise ParameterTypeError(
            "grid must be an iterable of dicts (one per task) or a dict of lists "
            f"(a cartesian product), got {type(grid).__name__}")
    tasks = []
    for i, p in enumerate(grid):
        if not isinstance(p, Mapping):
            raise ParameterTypeError(f"grid[{i}] must be a dict of parameters, got {p!r}")
        if "rng" in p:
            raise ParameterError(f"grid[{i}] has a parameter named 'rng', which sweep "
                             "passes itself")
        bad = [k for k in p if not isinstance(k, str)]
        if bad:
            raise ParameterTypeError(f"grid[{i}] has non-string parameter names {bad!r}")
        tasks.append(dict(p))
    return tasks


def _run_chunk(fn, items):
    """Run ``[(index, params, seedseq), ...]`` in a worker, stopping at the first failure."""
    out = []
    for index, params, ss in items:
        try:
            res = fn(**params, rng=np.random.default_rng(ss))
            if not isinstance(res, Mapping):
                raise ParameterTypeError(
                    f"fn must return a dict of results, got {type(res).__name__}")
            res = dict(res)
            clash = [k for k in res if k in params]
            if clash:
                raise ParameterError(f"fn returned keys {clash!r} that are also parameter "
                                 "names; rename them")
            out.append((index, True, res))
        except Exception as exc:
            tb = traceback.format_exc()
            desc = f"{type(exc).__name__}: {exc}"
            try:                 # it must also unpickle in the parent
                pickle.loads(pickle.dumps(exc))
                sendable = exc
            except Exception:
                sendable = None
            out.append((index, False, (sendable, desc, tb)))
            break
    return out


class _SerialExecutor(cf.Executor):
    """Runs each task at submit time, in the calling process."""

    def submit(self, fn, /, *args, **kwargs):
        f = cf.Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001
            f.set_exception(exc)
        return f


def _stop(executor, own, futures):
    """Cancel every task not started; a pool this call created is shut down and its processes ended."""
    for f in futures:
        f.cancel()
    if not own:
        return
    executor.shutdown(wait=False, cancel_futures=True)
    for proc in list((getattr(executor, "_processes", None) or {}).values()):
        with contextlib.suppress(OSError, AttributeError, ValueError):
            proc.terminate()


def _chunks_done(executor, fn, chunks, futures, processes):
    """Yield the records of each chunk as it finishes (serially: one after the other)."""
    if isinstance(executor, _SerialExecutor):
        for c in chunks:
            yield _run_chunk(fn, c)
        return
    futures.extend(executor.submit(_run_chunk, fn, c) for c in chunks)
    for fut in cf.as_completed(futures):
        yield _chunk_result(fut, processes)


_PICKLE_FIX = ("define fn at module level (not a lambda, a closure or a function "
               "defined inside another), or run in this process with "
               "executor='thread' or executor='serial'")


def _check_picklable(fn, tasks):
    """Raise a ParameterTypeError naming the fix when ``fn`` or a grid point does not pickle."""
    try:
        pickle.dumps(fn)
    except Exception as exc:
        name = getattr(fn, "__qualname__", type(fn).__name__)
        raise ParameterTypeError(
            f"fn {name!r} cannot be sent to the worker processes of a process pool "
            f"({type(exc).__name__}: {exc}); {_PICKLE_FIX}") from None
    for i, p in enumerate(tasks):
        try:
            pickle.dumps(p)
        except Exception as exc:
            raise ParameterTypeError(
                f"grid[{i}] = {p!r} cannot be sent to the worker processes of a "
                f"process pool ({type(exc).__name__}: {exc}); pass plain data "
                "(numbers, strings, arrays) as parameters, or use executor='thread' "
                "or executor='serial'") from None


def _check_executor(executor):
    if executor is None:
        return
    if isinstance(executor, str):
        if executor not in ("serial", "thread"):
            raise ParameterError(f"executor must be an Executor, 'serial', 'thread' or "
                                 f"None, got {executor!r}")
    elif not hasattr(executor, "submit"):
        raise ParameterTypeError("executor must be a concurrent.futures.Executor (with "
                                 f"submit), got {type(executor).__name__}")


@honours_progress
def sweep(fn, grid, *, executor=None, progress=True, seed=None, max_workers=None,
          chunksize=1, desc="sweep"):
    """Run ``fn`` over a parameter grid on an executor; reproducible, in grid order.

    Parameters
    ----------
    fn : callable
        Called as ``fn(**params, rng=rng)`` per grid point (``rng`` private to
        the task); returns a mapping of results whose keys are not parameter
        names.  A process pool needs it picklable (module level).
    grid : iterable of dict, or dict of iterables
        One dict of parameters per task, or ``{name: values}`` expanded by
        :func:`grid_product`; no parameter may be named ``rng``.
    executor : concurrent.futures.Executor, "thread", "serial" or None
        None: a process pool of this call; ``"thread"``: a thread pool of this
        call; ``"serial"``: in this process; an Executor is used as given.
    progress : bool
        Show the package's progress bar, one step per task.
    seed : None, int or sequence of int
        Root of the ``numpy.random.SeedSequence`` (None: fresh, kept in
        ``result.seed_entropy``).
    max_workers : int, optional
        Workers of the default process pool or of ``"thread"``.
    chunksize : int
        Tasks sent to a worker together; does not change the results.
    desc : str
        Progress-bar label.

    Returns
    -------
    SweepResult
        The records ``{**params, **results}`` in grid order.

    Raises
    ------
    SweepTaskError
        A task raised or returned a bad result (the task, its params and the
        worker's traceback are named); the sweep stops at once, as on Ctrl-C.
    ParameterTypeError, ParameterError
        Bad arguments; for a process pool, an ``fn``, grid point or result that
        does not pickle (named before any worker starts).

    Examples
    --------
    >>> from gcons_control import sweep
    >>> def f(a, rng):
    ...     return {"b": 2 * a}
    >>> sweep(f, {"a": [1, 2]}, executor="serial", progress=False)
    [{'a': 1, 'b': 2}, {'a': 2, 'b': 4}]

    See Also
    --------
    grid_product, to_structured, SweepResult
    """
    if not callable(fn):
        raise ParameterTypeError(f"fn must be callable, got {type(fn).__name__}")
    check_int(chunksize, "chunksize", minimum=1)
    check_int(max_workers, "max_workers", minimum=1, optional=True)
    _check_executor(executor)
    tasks = _normalize_grid(grid)
    root = np.random.SeedSequence(seed)
    children = root.spawn(len(tasks))
    result = SweepResult()
    result.seed_entropy = root.entropy
    t0 = time.perf_counter()
    if not tasks:
        return result
    processes = executor is None or isinstance(executor, cf.ProcessPoolExecutor)
    if processes:
        _check_picklable(fn, tasks)
    own = executor is None or executor == "thread"
    if executor is None:
        executor = cf.ProcessPoolExecutor(max_workers=max_workers)
    elif executor == "thread":
        executor = cf.ThreadPoolExecutor(max_workers=max_workers)
    elif executor == "serial":
        executor = _SerialExecutor()
    items = [(i, p, ss) for i, (p, ss) in enumerate(zip(tasks, children))]
    chunks = [items[k:k + chunksize] for k in range(0, len(items), chunksize)]
    records = [None] * len(tasks)
    futures = []
    finished = False
    try:
        with progress_bar(len(tasks), desc=desc, unit="task", enabled=progress) as bar:
            for done in _chunks_done(executor, fn, chunks, futures, processes):
                for index, ok, payload in done:
                    if not ok:
                        exc, text, tb = payload
                        raise SweepTaskError(
                            f"sweep task {index} with params {tasks[index]!r} raised "
                            f"{text}\n--- traceback in the worker ---\n{tb}",
                            index=index, params=tasks[index], remote_traceback=tb,
                        ) from exc
                    records[index] = {**tasks[index], **payload}
                bar.update(len(done))
        finished = True
    finally:
        if not finished:             # a task failed, or Ctrl-C: stop now
            _stop(executor, own, futures)
        elif own:
            executor.shutdown(wait=True)
    result.extend(records)
    result.elapsed = time.perf_counter() - t0
    return result


def _chunk_result(fut, processes):
    """The records of a finished chunk; a result that does not pickle back is named as such."""
    try:
        return fut.result()
    except (pickle.PicklingError, TypeError, AttributeError) as exc:
        if not processes:
            raise
        raise ParameterTypeError(
            f"the results of fn cannot be sent back from a worker process "
            f"({type(exc).__name__}: {exc}); return plain data (numbers, strings, "
            "arrays), or use executor='thread' or executor='serial'") from exc


def _field_dtype(values):
    vals = list(values)
    if all(isinstance(v, (bool, np.bool_)) for v in vals):
        return np.dtype(bool), ()
    if all(isinstance(v, (numbers.Integral, np.integer)) and not isinstance(v, bool)
           for v in vals):
        return np.dtype(np.int64), ()
    if all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in vals):
        return np.dtype(np.float64), ()
    if all(isinstance(v, numbers.Complex) for v in vals):
        return np.dtype(np.complex128), ()
    if all(isinstance(v, str) for v in vals):
        return np.dtype(f"U{max(1, max(len(v) for v in vals))}"), ()
    if all(isinstance(v, np.ndarray) for v in vals):
        shapes = {v.shape for v in vals}
        kinds = {v.dtype for v in vals}
        if len(shapes) == 1 and len(kinds) == 1 and next(iter(kinds)).kind in "biufc":
            return next(iter(kinds)), next(iter(shapes))
    return np.dtype(object), ()


def to_structured(records):
    """Records (dicts with the same keys) as a numpy structured array, field types inferred.

    Parameters
    ----------
    records : sequence of dict
        The records, in the key order of the first.

    Returns
    -------
    numpy.ndarray, shape (len(records),)

    Raises
    ------
    ParameterError
        If the records do not all have the same keys.

    Examples
    --------
    >>> from gcons_control import to_structured
    >>> to_structured([{"delta": 0.5}, {"delta": 1.0}])["delta"].tolist()
    [0.5, 1.0]

    See Also
    --------
    sweep
    """
    records = list(records)
    if not records:
        return np.zeros(0, dtype=[])
    keys = list(records[0])
    for i, r in enumerate(records):
        if set(r) != set(keys):
            raise ParameterError(
                f"record {i} has keys {sorted(r)} but record 0 has {sorted(keys)}; "
                "to_structured needs the same keys in every record")
    out = np.empty(len(records), dtype=[(k, *_field_dtype(r[k] for r in records)) for k in keys])
    for k in keys:
        if out.dtype[k].kind == "O":
            col = np.empty(len(records), dtype=object)
            col[:] = [r[k] for r in records]
            out[k] = col
        else:
            out[k] = [r[k] for r in records]
    return out
