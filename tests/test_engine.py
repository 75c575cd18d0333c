"""The Dask engine (diagrams/engine.py) on a 2-worker LocalCluster.

One cluster for the module (starting worker processes is the slow part).
The functions below are defined in this importable test module, so the
workers import them the way they import the project's run functions.
"""

import os
import time

import pytest

from diagrams.engine import Engine, default_worker_count, task_error_text


def square_with_pid(x):
    return {"square": x * x, "pid": os.getpid()}


def fail_on_three(x):
    if x == 3:
        raise ValueError(f"bad payload {x}")
    return x


def die(_):
    os._exit(7)  # the worker process dies under the task


def sleep_then_return(x):
    time.sleep(x)
    return x


@pytest.fixture(scope="module")
def engine():
    with Engine(workers=2) as engine:
        yield engine


def test_two_single_threaded_worker_processes(engine):
    assert engine.is_local
    assert engine.worker_count() == 2 and engine.thread_count() == 2
    identities = engine.worker_identities()
    pids = {int(w.rsplit(":", 1)[1]) for w in identities}
    assert len(pids) == 2 and os.getpid() not in pids
    assert engine.describe()["kind"] == "LocalCluster"


def test_every_payload_once_with_its_value_in_worker_processes(engine):
    results = list(engine.map_unordered(square_with_pid, range(8)))
    assert sorted(r.index for r in results) == list(range(8))
    for r in results:
        assert r.error == "" and r.value["square"] == r.payload ** 2 == r.index ** 2
        assert r.value["pid"] != os.getpid()
        assert r.worker.endswith(f":{r.value['pid']}")
        assert r.run_s >= 0 and r.turnaround_s >= r.run_s


def test_results_arrive_as_they_finish(engine):
    # Two workers: the 0.05 s tasks finish (and are yielded) before the 3 s one.
    order = [r.payload for r in engine.map_unordered(sleep_then_return, [3.0, 0.05, 0.05, 0.05])]
    assert order[-1] == 3.0 and sorted(order[:3]) == [0.05] * 3


def test_a_raising_function_is_an_error_result_not_the_end(engine):
    results = {r.index: r for r in engine.map_unordered(fail_on_three, range(6))}
    assert len(results) == 6
    assert results[3].value is None and results[3].error == "ValueError: bad payload 3"
    assert "fail_on_three" in results[3].traceback
    assert all(results[i].value == i and results[i].error == "" for i in (0, 1, 2, 4, 5))


def test_a_dying_worker_is_an_error_result_and_the_rest_finish(engine):
    results = list(engine.map_unordered(die, [0]))
    assert results[0].error.startswith("KilledWorker")
    # The nanny restarts the process; the cluster goes on.
    after = list(engine.map_unordered(square_with_pid, range(4)))
    assert sorted(r.value["square"] for r in after) == [0, 1, 4, 9]


def test_stopping_the_iteration_cancels_what_is_pending(engine):
    t0 = time.perf_counter()
    iterator = engine.map_unordered(sleep_then_return, [0.05] + [2.0] * 8)
    first = next(iterator)
    iterator.close()  # what a Ctrl-C or a break does
    assert first.payload == 0.05
    # 8 x 2 s of pending work on 2 workers would take 8 s; cancelled, the
    # cluster is free again for a quick task within the one running 2 s task.
    quick = list(engine.map_unordered(square_with_pid, [5]))
    assert quick[0].value["square"] == 25
    assert time.perf_counter() - t0 < 6.0


class _StopAfter:
    """A poll that raises KeyboardInterrupt from its calls-th call on (a recorded, lost Ctrl-C)."""

    def __init__(self, calls: int):
        self.calls, self.count, self.times = calls, 0, []

    def __call__(self):
        self.count += 1
        self.times.append(time.perf_counter())
        if self.count >= self.calls:
            raise KeyboardInterrupt


def test_poll_runs_while_waiting_and_what_it_raises_ends_the_iteration(engine):
    from diagrams.engine import POLL_PERIOD_S
    # Each task sleeps 3 s: without the poll the first result would come
    # after 3 s; the poll is called every POLL_PERIOD_S meanwhile, and its
    # KeyboardInterrupt (the 4th call) ends the wait long before that.
    poll = _StopAfter(4)
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        list(engine.map_unordered(sleep_then_return, [3.0] * 6, poll=poll))
    took = time.perf_counter() - t0
    assert poll.count == 4
    assert took < 1.5, took
    gaps = [b - a for a, b in zip(poll.times, poll.times[1:])]
    assert all(0.5 * POLL_PERIOD_S <= g < 5 * POLL_PERIOD_S for g in gaps), gaps
    # The pending tasks were cancelled: a quick task runs once the two
    # running 3 s tasks end (not after all six, 9 s).
    quick = list(engine.map_unordered(square_with_pid, [6], poll=lambda: None))
    assert quick[0].value["square"] == 36
    assert time.perf_counter() - t0 < 6.5


def test_a_poll_that_never_raises_changes_nothing(engine):
    calls = []
    results = list(engine.map_unordered(square_with_pid, range(5), poll=lambda: calls.append(1)))
    assert sorted(r.value["square"] for r in results) == [0, 1, 4, 9, 16]
    assert len(calls) >= 5  # at least once before each result


def test_arguments_refused():
    with pytest.raises(ValueError, match="not both"):
        Engine(workers=2, scheduler="tcp://127.0.0.1:1")
    with pytest.raises(ValueError, match="workers must be >= 1"):
        Engine(workers=0)
    assert default_worker_count() >= 1
    assert task_error_text(KeyError("x")) == "KeyError: 'x'"
    assert task_error_text(RuntimeError("")) == "RuntimeError"
