"""Running many scenarios (experiments/runs.py): the local pool and its plan."""

import functools
import math
import os

import pytest

from runner_drake.config import Scenario, with_overrides
from runner_drake.experiments.runs import (LocalPool, _Plan, prefix_affinity, push_scenario,
                                           run_many, start_method, summary_of)


def _exit_unless_in(pid: int, code: int) -> int:
    """Returns ``code`` in process ``pid``; ends any other process with it."""
    if os.getpid() != pid:
        os._exit(code)
    return code


def key(*fields):
    return frozenset(fields)


def test_plan_keeps_each_worker_to_its_keys_in_order():
    a, b = key(("x", 1), ("r", 0)), key(("x", 2), ("r", 1))
    items = ["a1", "a2", "b1", "b2", "a3"]
    plan = _Plan(items, lambda it: a if it[0] == "a" else b)
    taken = [(w, items[plan.take(w)]) for w in (0, 1, 0, 1, 0)]
    assert taken == [(0, "a1"), (1, "b1"), (0, "a2"), (1, "b2"), (0, "a3")]
    assert plan.take(0) is None and plan.take(1) is None


def test_plan_moves_a_worker_to_the_nearest_free_key():
    """A worker whose keys are done takes the free key with the fewest
    differing fields (the same reflex, say), not the first one."""
    off0, on0 = key(("phase", 0), ("reflex", 0)), key(("phase", 0), ("reflex", 1))
    on5, off5 = key(("phase", 5), ("reflex", 1)), key(("phase", 5), ("reflex", 0))
    items = [off0, on0, on5, off5]
    plan = _Plan(items, lambda k: k)
    assert [items[plan.take(w)] for w in (0, 1)] == [off0, on0]
    assert items[plan.take(0)] == off5          # one field from off0; on5 is two
    assert items[plan.take(1)] == on5
    # With every key held by another worker, the first left is taken.
    plan = _Plan([off0, on0, on0], lambda k: k)
    plan.take(0), plan.take(1)
    assert plan.take(0) == 2


def test_plan_without_affinity_goes_in_order():
    plan = _Plan(list("abcd"), None)
    assert [plan.take(w) for w in (0, 1, 1, 0, 0)] == [0, 1, 2, 3, None]


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_local_pool_gives_every_item_once(method):
    items = [float(v) for v in range(40)]
    pool = LocalPool(3, method=method)
    workers = list(pool._workers)
    assert len(workers) == 2
    try:
        got = dict(pool.map_unordered(math.sqrt, items))
        assert got == {i: math.sqrt(v) for i, v in enumerate(items)}
        # The same pool runs a second map.
        assert dict(pool.map_unordered(math.exp, items[:5])) == {
            i: math.exp(v) for i, v in enumerate(items[:5])}
    finally:
        pool.shutdown()
    assert all(w.process.exitcode == 0 for w in workers)


def test_local_pool_raises_a_workers_exception():
    pool = LocalPool(2, method="fork")
    try:
        with pytest.raises(ValueError, match="math domain error"):
            list(pool.map_unordered(math.sqrt, [1.0, -1.0] * 10))
    finally:
        pool.shutdown()


def test_local_pool_reports_a_dead_worker():
    pool = LocalPool(2, method="fork")
    fn = functools.partial(_exit_unless_in, os.getpid())
    try:
        with pytest.raises(RuntimeError, match=r"worker process .* died \(exit code 7\)"):
            list(pool.map_unordered(fn, [7] * 4))
    finally:
        pool.shutdown(cancel_futures=True)


def test_local_pool_after_an_abandoned_map():
    """A map left midway (the caller stopped reading) leaves a worker's
    reply unread: the next map drops it and gives its own results."""
    pool = LocalPool(2, method="fork")
    try:
        first = pool.map_unordered(math.sqrt, [float(v) for v in range(20)])
        next(first)
        first.close()
        assert dict(pool.map_unordered(math.exp, [0.0, 1.0])) == {0: 1.0, 1: math.e}
    finally:
        pool.shutdown()


def test_start_method_forks_a_single_threaded_linux_process(monkeypatch):
    import sys
    import threading
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setattr(threading, "active_count", lambda: 1)
    assert start_method() == "fork"
    monkeypatch.setattr(threading, "active_count", lambda: 2)
    assert start_method() == "spawn"
    monkeypatch.setattr(threading, "active_count", lambda: 1)
    monkeypatch.setattr(sys, "platform", "darwin")
    assert start_method() == "spawn"


def test_prefix_affinity_ignores_only_the_push_force():
    base = with_overrides(Scenario(), **{"push.start": 0.3})
    one = push_scenario(base, magnitude=100.0, start=0.3, after=0.3, direction_deg=-90.0)
    assert prefix_affinity(one) == prefix_affinity(
        push_scenario(base, magnitude=250.0, start=0.3, after=0.3, direction_deg=90.0))
    later = push_scenario(base, magnitude=100.0, start=0.4, after=0.3)
    differ = {name for name, _ in prefix_affinity(one) ^ prefix_affinity(later)}
    assert differ == {"push.start", "simulation.sim_time"}


def test_a_pooled_batch_gives_the_serial_summaries():
    """Four short pushes on this process and a forked worker: the same
    summaries as one at a time, but for the timing."""
    base = with_overrides(Scenario(), **{"push.start": 0.3})
    scenarios = [push_scenario(base, magnitude=m, start=s, after=0.3)
                 for m in (80.0, 160.0) for s in (0.3, 0.4)]
    serial = [summary_of(s) for s in scenarios]
    pool = LocalPool(2, method="fork")
    try:
        pooled = run_many(scenarios, pool=pool)
    finally:
        pool.shutdown()
    timing = {"wall_time", "compile_time", "real_time_factor"}
    for a, b in zip(serial, pooled):
        assert {k: v for k, v in a.items() if k not in timing} == \
            {k: v for k, v in b.items() if k not in timing}


ORPHANED = """
import math, os, signal
from runner_drake.experiments.runs import LocalPool
pool = LocalPool(3, method="fork")
print(" ".join(str(w.process.pid) for w in pool._workers), flush=True)
list(pool.map_unordered(math.sqrt, [1.0, 2.0, 3.0, 4.0]))
os.kill(os.getpid(), signal.SIGKILL)
"""


def _running(pid: int) -> bool:
    """The process exists and has not exited (a zombie has)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads /proc")
def test_workers_end_when_their_pool_is_killed():
    """SIGKILL leaves no worker behind: each reads the end of its pipe."""
    import subprocess
    import sys
    import time
    done = subprocess.run([sys.executable, "-c", ORPHANED], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == -9, done.stderr
    pids = [int(p) for p in done.stdout.split()]
    assert len(pids) == 2
    deadline = time.monotonic() + 10.0
    while any(_running(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_running(p) for p in pids)
