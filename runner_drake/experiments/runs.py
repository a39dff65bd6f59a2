"""Running many scenarios: one at a time or on local processes."""

from __future__ import annotations

import multiprocessing
import queue
import threading
from concurrent.futures import ProcessPoolExecutor, as_completed

from ..config import Scenario, with_overrides


def push_scenario(base: Scenario, *, magnitude: float, start: float,
                  duration: float | None = None, direction_deg: float | None = None,
                  reflex: bool | None = None, strategy: str | None = None,
                  after: float = 2.5) -> Scenario:
    """``base`` with a push, simulated until ``after`` seconds past its end."""
    duration = base.push.duration if duration is None else float(duration)
    overrides = {"push.enabled": True, "push.magnitude": float(magnitude),
                 "push.start": float(start), "push.duration": duration,
                 # One override, so the push and the run's end change together.
                 "simulation.sim_time": float(start) + duration + after}
    if direction_deg is not None:
        overrides["push.direction_deg"] = float(direction_deg)
    if reflex is not None:
        overrides["reflex.enabled"] = bool(reflex)
    if strategy is not None:
        overrides["reflex.strategy"] = strategy
    return with_overrides(base, **overrides)


def summary_of(scenario: Scenario) -> dict:
    """Simulates one scenario of a batch (from a reused prefix where one
    applies: simulate's ``reuse_prefix``, the same result); a failure to
    simulate is a result too."""
    from ..simulate import simulate
    try:
        return simulate(scenario, reuse_prefix=True).summary
    except Exception as e:   # recorded, never fatal for a batch
        return {"error": f"{type(e).__name__}: {e}", "fell": None}


def summary_and_logs_of(scenario: Scenario):
    """(summary, logs) of one scenario, for figures; logs are numpy arrays
    (picklable, so this runs on worker processes too)."""
    from ..simulate import simulate
    result = simulate(scenario)
    return result.summary, result.logs


class LocalPool:
    """``jobs`` local workers: this process and ``jobs - 1`` spawned ones.

    This process is already warm (imported, its compiled kernels loaded, its
    diagrams built and its prefixes simulated), so it takes runs itself
    while the spawned workers start, and after. :meth:`map_unordered`
    yields (index, result) as runs finish, keeping every spawned worker
    fed.
    """

    def __init__(self, jobs: int):
        self.jobs = int(jobs)
        self._executor = (ProcessPoolExecutor(
            max_workers=self.jobs - 1, mp_context=multiprocessing.get_context("spawn"))
            if self.jobs > 1 else None)

    def map_unordered(self, fn, items):
        items = list(items)
        lock = threading.Lock()
        cursor = [0]
        finished = queue.Queue()

        def take():
            with lock:
                if cursor[0] >= len(items):
                    return None
                cursor[0] += 1
                return cursor[0] - 1

        def feed():
            i = take()
            if i is None:
                return
            try:
                future = self._executor.submit(fn, items[i])
            except RuntimeError as e:      # shut down: report it as the run's
                finished.put((i, None, e))
                return
            future.add_done_callback(lambda f, i=i: (finished.put((i, f, None)), feed()))

        for _ in range(self.jobs - 1):
            feed()
        left = len(items)
        while left:
            try:
                i, future, error = finished.get_nowait()
            except queue.Empty:
                i = take()
                if i is not None:               # this process takes a run
                    result = fn(items[i])
                    left -= 1
                    yield i, result
                    continue
                i, future, error = finished.get()
            left -= 1
            if error is not None:
                raise error
            yield i, future.result()

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        if self._executor is not None:
            self._executor.shutdown(wait=wait, cancel_futures=cancel_futures)


def make_pool(jobs: int, scheduler: str | None = None):
    """``jobs`` local workers (a LocalPool: this process and jobs - 1
    spawned ones; None for jobs <= 1), or with ``scheduler`` (an address)
    an executor on that Dask cluster."""
    if scheduler:
        from distributed import Client
        return Client(scheduler).get_executor(pure=False)
    if jobs <= 1:
        return None
    return LocalPool(jobs)


def run_many(scenarios, jobs: int = 1, progress=None, pool=None, worker=summary_of):
    """``worker(scenario)`` (by default the summary) of each scenario in
    order, on ``jobs`` local workers (or on ``pool``, kept open by the
    caller across batches: a LocalPool or a Dask executor)."""
    scenarios = list(scenarios)
    results = [None] * len(scenarios)
    if pool is None and jobs <= 1:
        for i, s in enumerate(scenarios):
            results[i] = worker(s)
            if progress:
                progress(1)
        return results
    own = pool is None
    pool = pool or make_pool(jobs)
    try:
        if isinstance(pool, LocalPool):
            for i, result in pool.map_unordered(worker, scenarios):
                results[i] = result
                if progress:
                    progress(1)
        else:
            futures = {pool.submit(worker, s): i for i, s in enumerate(scenarios)}
            for f in as_completed(futures):
                results[futures[f]] = f.result()
                if progress:
                    progress(1)
    finally:
        if own:
            pool.shutdown()
    return results
