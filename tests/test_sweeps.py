"""Tests of gcons_control.sweeps: executors, reproducibility, order, errors."""

import concurrent.futures as cf

import numpy as np
import pytest

from gcons_control.exceptions import ParameterError

from gcons_control.sweeps import (
    SweepResult,
    SweepTaskError,
    grid_product,
    sweep,
    to_structured,
)


# task functions live at module level so that process pools can pickle them
def mc_task(n_clusters, delta, rng):
    """A small Monte Carlo task: random equitable network, its bound, a draw."""
    from gcons_control.graph.generators import random_equitable_network
    from gcons_control.graph.spectral import min_re_reduced_eigenvalue

    net = random_equitable_network(n_clusters, 4, seed=rng)
    mre = min_re_reduced_eigenvalue(net).value
    return {"min_re": float(mre), "ok": bool(delta * mre >= 0.5),
            "noise": float(rng.standard_normal()), "edges": int(net.adjacency.nnz)}


def slow_reversed_task(i, rng):
    """Later tasks finish first, to scramble completion order."""
    import time

    time.sleep(0.02 * (5 - i) if i < 5 else 0.0)
    return {"u": float(rng.uniform()), "sq": i * i}


def failing_task(i, rng):
    if i == 3:
        raise ZeroDivisionError("boom at three")
    return {"v": i}


def bad_return_task(i, rng):
    return [i]


def clash_task(i, rng):
    return {"i": 2}


GRID = grid_product(n_clusters=[2, 3], delta=[0.5, 1.0, 2.0])


@pytest.fixture(scope="module")
def serial_result():
    return sweep(mc_task, GRID, executor="serial", seed=123, progress=False)


def test_grid_product_order():
    g = grid_product(a=[1, 2], b="xy" and ["x", "y"], c=[True])
    assert g == [{"a": 1, "b": "x", "c": True}, {"a": 1, "b": "y", "c": True},
                 {"a": 2, "b": "x", "c": True}, {"a": 2, "b": "y", "c": True}]
    with pytest.raises(TypeError):
        grid_product(a=3)


def test_records_in_grid_order_with_params(serial_result):
    assert isinstance(serial_result, SweepResult)
    assert len(serial_result) == len(GRID)
    for rec, p in zip(serial_result, GRID):
        assert {k: rec[k] for k in p} == p
        assert set(rec) == set(p) | {"min_re", "ok", "noise", "edges"}


def test_process_pool_matches_serial(serial_result):
    with cf.ProcessPoolExecutor(max_workers=2) as ex:
        res = sweep(mc_task, GRID, executor=ex, seed=123, progress=False, chunksize=2)
    assert res == serial_result


def test_default_executor_is_process_pool(serial_result):
    res = sweep(mc_task, GRID, seed=123, progress=False, max_workers=2)
    assert res == serial_result


def test_thread_pool_and_completion_order():
    grid = [{"i": i} for i in range(8)]
    with cf.ThreadPoolExecutor(4) as ex:
        a = sweep(slow_reversed_task, grid, executor=ex, seed=5, progress=False)
    b = sweep(slow_reversed_task, grid, executor="serial", seed=5, progress=False)
    assert a == b
    assert [r["i"] for r in a] == list(range(8))
    assert [r["sq"] for r in a] == [i * i for i in range(8)]


def test_dask_executor_matches(serial_result):
    distributed = pytest.importorskip("distributed")
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2,
                            dashboard_address=None) as client:
        res = sweep(mc_task, GRID, executor=client.get_executor(), seed=123,
                    progress=False)
    assert res == serial_result


def test_seed_semantics():
    grid = [{"i": i} for i in range(4)]
    a = sweep(slow_reversed_task, grid, executor="serial", seed=1, progress=False)
    b = sweep(slow_reversed_task, grid, executor="serial", seed=2, progress=False)
    assert [r["u"] for r in a] != [r["u"] for r in b]
    # tasks get distinct streams
    assert len({r["u"] for r in a}) == 4
    c = sweep(slow_reversed_task, grid, executor="serial", seed=None, progress=False)
    d = sweep(slow_reversed_task, grid, executor="serial", seed=c.seed_entropy,
              progress=False)
    assert c == d
    # the stream of task i does not depend on the grid after it
    e = sweep(slow_reversed_task, grid[:2], executor="serial", seed=1, progress=False)
    assert e == a[:2]


def test_dict_of_lists_grid():
    res = sweep(failing_task, {"i": [0, 1, 2]}, executor="serial", seed=0,
                progress=False)
    assert [r["v"] for r in res] == [0, 1, 2]


@pytest.mark.parametrize("kind", ["serial", "threads", "processes"])
def test_error_propagation_names_params(kind):
    grid = [{"i": i} for i in range(6)]
    if kind == "serial":
        ctx, ex = None, "serial"
    elif kind == "threads":
        ctx = ex = cf.ThreadPoolExecutor(2)
    else:
        ctx = ex = cf.ProcessPoolExecutor(2)
    try:
        with pytest.raises(SweepTaskError, match=r"task 3 with params \{'i': 3\}.*"
                                                 r"ZeroDivisionError: boom at three") as ei:
            sweep(failing_task, grid, executor=ex, seed=0, progress=False)
    finally:
        if ctx is not None:
            ctx.shutdown()
    err = ei.value
    assert err.index == 3 and err.params == {"i": 3}
    assert isinstance(err.__cause__, ZeroDivisionError)
    assert "failing_task" in err.remote_traceback


def test_bad_task_results_and_arguments():
    with pytest.raises(SweepTaskError, match="must return a dict"):
        sweep(bad_return_task, [{"i": 0}], executor="serial", progress=False)
    with pytest.raises(SweepTaskError, match="also parameter"):
        sweep(clash_task, [{"i": 0}], executor="serial", progress=False)
    with pytest.raises(ValueError, match="rng"):
        sweep(failing_task, [{"i": 0, "rng": 1}], executor="serial")
    with pytest.raises(ParameterError, match="rng"):      # the product form too, before any task
        sweep(failing_task, {"i": [0], "rng": [1]}, executor="serial", progress=False)
    with pytest.raises(TypeError, match="grid"):
        sweep(failing_task, 5, executor="serial")
    with pytest.raises(ValueError, match="chunksize"):
        sweep(failing_task, [{"i": 0}], executor="serial", chunksize=0)
    with pytest.raises(ValueError, match="executor"):
        sweep(failing_task, [{"i": 0}], executor="threads")
    with pytest.raises(TypeError, match="executor"):
        sweep(failing_task, [{"i": 0}], executor=object())
    assert sweep(failing_task, [], executor="serial") == []


def test_progress_bar_runs(capsys):
    res = sweep(failing_task, [{"i": i} for i in range(3)], executor="serial",
                progress=True)
    assert len(res) == 3


def test_to_structured(serial_result):
    arr = serial_result.to_structured()
    assert arr.shape == (len(GRID),)
    assert arr.dtype.names == ("n_clusters", "delta", "min_re", "ok", "noise", "edges")
    assert arr["n_clusters"].dtype == np.int64 and arr["ok"].dtype == bool
    np.testing.assert_array_equal(arr["delta"], [g["delta"] for g in GRID])
    mixed = to_structured([{"a": np.arange(3), "b": None, "c": 1 + 2j},
                           {"a": np.arange(3) + 1, "b": [1], "c": 2.0}])
    assert mixed["a"].shape == (2, 3) and mixed.dtype["b"] == np.dtype(object)
    assert mixed["c"].dtype == np.complex128
    with pytest.raises(ValueError, match="same keys"):
        to_structured([{"a": 1}, {"b": 2}])
    assert to_structured([]).shape == (0,)


def test_progress_bar_counts_every_task(monkeypatch):
    tqdm_auto = pytest.importorskip("tqdm.auto")
    made = []

    class Recorder:
        """tqdm as the package's one progress bar calls it."""

        def __init__(self, total, desc, delay, leave, **kw):
            self.total, self.desc, self.n, self.closed = total, desc, 0, False
            assert delay == 2.0 and leave is False       # shown after 2 s, then gone
            made.append(self)

        def update(self, k):
            self.n += k

        def close(self):
            self.closed = True

    monkeypatch.setattr(tqdm_auto, "tqdm", Recorder)
    import gcons_control._progress as prog
    monkeypatch.setattr(prog, "_setting", "always")      # pytest's stderr is no terminal
    grid = [{"i": i} for i in range(7)]
    sweep(slow_reversed_task, grid, executor="serial",
          progress=True, seed=1, desc="mc")
    assert len(made) == 1
    bar = made[0]
    assert (bar.total, bar.desc, bar.n, bar.closed) == (7, "mc", 7, True)
    made.clear()
    sweep(slow_reversed_task, grid, executor="serial", progress=False, seed=1)
    assert made == []


# ---------------------------------------------------------------------------
# what a process pool cannot take: named before any worker starts
# ---------------------------------------------------------------------------

def unpicklable_result_task(i, rng):
    return {"f": lambda: i}


def test_lambda_with_a_process_pool_names_the_fix(monkeypatch):
    started = []

    class NoPool:
        def __init__(self, *a, **k):
            started.append(1)
            raise AssertionError("the pool must not start")

    def make_closure():
        y = 3

        def inner(i, rng):
            return {"v": i + y}
        return inner

    monkeypatch.setattr(cf, "ProcessPoolExecutor", NoPool)
    for fn, name in ((lambda i, rng: {"v": i}, "<locals>.<lambda>"),
                     (make_closure(), "make_closure.<locals>.inner")):
        with pytest.raises(TypeError) as ei:
            sweep(fn, [{"i": 1}], progress=False)
        msg = str(ei.value)
        assert f"{name}' cannot be sent to the worker processes" in msg
        assert "module level" in msg and "executor='thread'" in msg \
            and "executor='serial'" in msg
        assert not isinstance(ei.value, __import__("pickle").PicklingError)
    assert started == []
    # a grid point that cannot travel
    with pytest.raises(TypeError, match=r"grid\[1\] .* cannot be sent"):
        sweep(failing_task, [{"i": 0}, {"i": lambda: 0}], progress=False)
    assert started == []


def test_given_process_pool_is_checked_too():
    with cf.ProcessPoolExecutor(max_workers=1) as ex:
        with pytest.raises(TypeError, match="cannot be sent to the worker processes"):
            sweep(lambda i, rng: {"v": i}, [{"i": 1}], executor=ex, progress=False)
        with pytest.raises(TypeError, match="results of fn cannot be sent back"):
            sweep(unpicklable_result_task, [{"i": 1}], executor=ex, progress=False)


def test_thread_executor_takes_lambdas_and_matches_serial(serial_result):
    fn = lambda n_clusters, delta, rng: mc_task(n_clusters, delta, rng)  # noqa: E731
    res = sweep(fn, GRID, executor="thread", seed=123, progress=False, max_workers=2)
    assert res == serial_result
    with pytest.raises(ValueError, match="max_workers"):
        sweep(fn, GRID, executor="thread", max_workers=0)
