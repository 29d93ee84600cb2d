"""Executor-based parameter sweeps and Monte Carlo studies.

:func:`sweep` runs ``fn(**params, rng=...)`` once per point of a parameter
grid on any :class:`concurrent.futures.Executor` (a process pool by
default; a ``dask.distributed`` ``Client.get_executor()`` works as well)
and returns the results as a tidy table: one record (a dict of the
parameters and the results) per grid point, **in grid order**, whatever the
order of completion. Randomness is reproducible from one ``seed``: task
``i`` gets ``numpy.random.default_rng(SeedSequence(seed).spawn(n)[i])``,
independent of the executor, the number of workers and ``chunksize``.

This module imports the standard library and numpy only (tqdm if present).

Examples
--------
>>> from gcons_control.sweeps import grid_product, sweep
>>> def f(a, b, rng):
...     return {"s": a + b, "u": float(rng.uniform())}
>>> res = sweep(f, grid_product(a=[1, 2], b=[10, 20]), executor="serial",
...             seed=0, progress=False)
>>> [(r["a"], r["b"], r["s"]) for r in res]
[(1, 10, 11), (1, 20, 21), (2, 10, 12), (2, 20, 22)]
>>> res.to_structured()["s"]
array([11, 21, 12, 22])
"""

import concurrent.futures as cf
import itertools
import numbers
import time
import traceback
from collections.abc import Mapping

import numpy as np

from .exceptions import SweepTaskError
from .exceptions import ParameterError, ParameterTypeError  # noqa: E402

__all__ = ["sweep", "grid_product", "to_structured", "SweepResult"]


class SweepResult(list):
    """The records of a sweep (a ``list`` of dicts, in grid order).

    Attributes
    ----------
    seed_entropy : int
        Entropy of the root ``SeedSequence``: ``sweep(..., seed=seed_entropy)``
        reproduces the run (useful when ``seed=None``).
    elapsed : float
        Wall time of the sweep in seconds.
    """

    seed_entropy = None
    elapsed = 0.0

    def to_structured(self):
        """The records as a numpy structured array, see :func:`to_structured`."""
        return to_structured(self)


def grid_product(**axes):
    """Cartesian product of parameter axes, as a list of dicts.

    The first axis varies slowest (the order of :func:`itertools.product`).

    Parameters
    ----------
    **axes : iterable
        ``name=values`` for each parameter.

    Returns
    -------
    list of dict

    Examples
    --------
    >>> grid_product(n=[1, 2], delta=[0.5, 1.0])
    [{'n': 1, 'delta': 0.5}, {'n': 1, 'delta': 1.0}, {'n': 2, 'delta': 0.5}, {'n': 2, 'delta': 1.0}]
    """
    names = list(axes)
    values = []
    for k in names:
        v = axes[k]
        if isinstance(v, (str, bytes)) or not _iterable(v):
            raise ParameterTypeError(f"axis {k!r} must be an iterable of values, got {v!r}")
        values.append(list(v))
    return [dict(zip(names, combo)) for combo in itertools.product(*values)]


def _iterable(x):
    try:
        iter(x)
    except TypeError:
        return False
    return True


def _normalize_grid(grid):
    if isinstance(grid, Mapping):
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
    """Run ``[(index, params, seedseq), ...]`` in a worker.

    Returns ``[(index, True, results)]`` or, at the first failure,
    ``(index, False, (exception or None, "Type: message", traceback))``.
    """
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
        except Exception as exc:  # noqa: BLE001 - reported with the params
            tb = traceback.format_exc()
            desc = f"{type(exc).__name__}: {exc}"
            try:
                import pickle

                pickle.dumps(exc)
                sendable = exc
            except Exception:  # noqa: BLE001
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
        except BaseException as exc:  # noqa: BLE001
            f.set_exception(exc)
        return f


def _progress_bar(total, enabled, desc):
    if not enabled:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm(total=total, desc=desc, delay=2.0, leave=False)


def sweep(fn, grid, *, executor=None, progress=True, seed=None, max_workers=None,
          chunksize=1, desc="sweep"):
    """Run ``fn`` over a parameter grid on an executor; reproducible, in grid order.

    Parameters
    ----------
    fn : callable
        Called as ``fn(**params, rng=rng)`` for each grid point, where
        ``params`` is the grid point's dict and ``rng`` a
        :class:`numpy.random.Generator` private to the task (draw all
        randomness from it, e.g. ``random_equitable_network(..., seed=rng)``).
        It must return a mapping ``{result_name: value}`` whose keys differ
        from the parameter names; values should be plain data (numbers,
        strings, small arrays) so that they pickle cheaply and fit
        :func:`to_structured`. For process pools (the default) ``fn``, its
        arguments and its results must be picklable: define ``fn`` at
        module level (not a lambda or a closure).
    grid : iterable of dict, or dict of iterables
        One dict of keyword parameters per task, or ``{name: values}``
        expanded by :func:`grid_product`. No parameter may be named ``rng``.
    executor : concurrent.futures.Executor, "serial" or None
        Where tasks run. None: a :class:`concurrent.futures.ProcessPoolExecutor`
        with `max_workers` workers, created and shut down by this call.
        ``"serial"``: in this process, one after the other. Any other
        Executor (``ThreadPoolExecutor``, ``dask.distributed.Client(...)
        .get_executor()``, ...) is used as given and not shut down.
    progress : bool
        Show a :mod:`tqdm` progress bar (only once the run has lasted 2 s;
        silently none if tqdm is not installed).
    seed : None, int or sequence of int
        Root of the ``numpy.random.SeedSequence`` whose ``spawn(n)`` children
        seed the tasks by grid index. None draws fresh entropy, kept in
        ``result.seed_entropy`` for reproduction.
    max_workers : int, optional
        Workers of the default process pool.
    chunksize : int
        Tasks sent to a worker together (fewer round trips for short tasks);
        does not change the results.
    desc : str
        Progress-bar label.

    Returns
    -------
    SweepResult
        A list of records ``{**params, **results}`` in grid order, with
        ``.to_structured()``, ``.seed_entropy`` and ``.elapsed``.

    Raises
    ------
    SweepTaskError
        A task raised (or returned something other than a mapping, or a
        result key clashing with a parameter): the message names the task's
        index, params and the original exception; the remaining tasks are
        cancelled; the original exception is the ``__cause__`` when
        picklable.
    TypeError, ValueError
        Bad `grid`, `executor`, `chunksize` or `max_workers`.

    Examples
    --------
    >>> from concurrent.futures import ThreadPoolExecutor
    >>> from gcons_control.sweeps import sweep
    >>> def draw(k, rng):
    ...     return {"x": int(rng.integers(1000))}
    >>> with ThreadPoolExecutor(2) as ex:
    ...     a = sweep(draw, [{"k": i} for i in range(4)], executor=ex, seed=7,
    ...               progress=False)
    >>> b = sweep(draw, [{"k": i} for i in range(4)], executor="serial", seed=7,
    ...           progress=False)
    >>> a == b
    True
    """
    if not callable(fn):
        raise ParameterTypeError(f"fn must be callable, got {type(fn).__name__}")
    if isinstance(chunksize, bool) or not isinstance(chunksize, numbers.Integral) \
            or chunksize < 1:
        raise ParameterError(f"chunksize must be an int >= 1, got {chunksize!r}")
    if max_workers is not None and (isinstance(max_workers, bool)
                                    or not isinstance(max_workers, numbers.Integral)
                                    or max_workers < 1):
        raise ParameterError(f"max_workers must be an int >= 1 or None, got {max_workers!r}")
    own = False
    if executor is None:
        pass
    elif isinstance(executor, str):
        if executor != "serial":
            raise ParameterError(f"executor must be an Executor, 'serial' or None, got "
                             f"{executor!r}")
    elif not hasattr(executor, "submit"):
        raise ParameterTypeError("executor must be a concurrent.futures.Executor (with "
                        f"submit), got {type(executor).__name__}")
    tasks = _normalize_grid(grid)
    root = np.random.SeedSequence(seed)
    children = root.spawn(len(tasks))
    result = SweepResult()
    result.seed_entropy = root.entropy
    t0 = time.perf_counter()
    if not tasks:
        return result
    if executor is None:
        executor, own = cf.ProcessPoolExecutor(max_workers=max_workers), True
    elif executor == "serial":
        executor = _SerialExecutor()
    items = [(i, p, ss) for i, (p, ss) in enumerate(zip(tasks, children))]
    chunks = [items[k:k + chunksize] for k in range(0, len(items), chunksize)]
    records = [None] * len(tasks)
    bar = _progress_bar(len(tasks), progress, desc)
    futures = []
    try:
        futures = [executor.submit(_run_chunk, fn, c) for c in chunks]
        for fut in cf.as_completed(futures):
            for index, ok, payload in fut.result():
                if not ok:
                    exc, text, tb = payload
                    raise SweepTaskError(
                        f"sweep task {index} with params {tasks[index]!r} raised "
                        f"{text}\n--- traceback in the worker ---\n{tb}",
                        index=index, params=tasks[index], remote_traceback=tb,
                    ) from exc
                records[index] = {**tasks[index], **payload}
            if bar is not None:
                bar.update(len(fut.result()))
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    finally:
        if bar is not None:
            bar.close()
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
    result.extend(records)
    result.elapsed = time.perf_counter() - t0
    return result


def _field_dtype(name, values):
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
    """A list of records (dicts with the same keys) as a numpy structured array.

    Field types are inferred per key: bool, int64, float64, complex128,
    unicode strings, fixed-shape numeric arrays (a subarray field), else
    object. Field order is the key order of the first record.

    Parameters
    ----------
    records : sequence of dict

    Returns
    -------
    numpy.ndarray, shape (len(records),)

    Raises
    ------
    ValueError
        If the records do not all have the same keys.

    Examples
    --------
    >>> a = to_structured([{"delta": 0.5, "ok": True, "name": "a"},
    ...                    {"delta": 1.0, "ok": False, "name": "bb"}])
    >>> a.dtype.names, a["delta"].tolist()
    (('delta', 'ok', 'name'), [0.5, 1.0])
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
    fields = []
    for k in keys:
        dt, shape = _field_dtype(k, (r[k] for r in records))
        fields.append((k, dt, shape) if shape else (k, dt))
    out = np.empty(len(records), dtype=fields)
    for k in keys:
        if out.dtype[k] == object:
            col = np.empty(len(records), dtype=object)
            col[:] = [r[k] for r in records]
            out[k] = col
        else:
            out[k] = [r[k] for r in records]
    return out
