"""Running many scenarios: one at a time or on local processes."""

from __future__ import annotations

import multiprocessing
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


def make_pool(jobs: int, scheduler: str | None = None):
    """A pool of ``jobs`` local worker processes (None for jobs <= 1), or
    with ``scheduler`` (an address) an executor on that Dask cluster."""
    if scheduler:
        from distributed import Client
        return Client(scheduler).get_executor(pure=False)
    if jobs <= 1:
        return None
    return ProcessPoolExecutor(max_workers=jobs,
                               mp_context=multiprocessing.get_context("spawn"))


def run_many(scenarios, jobs: int = 1, progress=None, pool=None, worker=summary_of):
    """``worker(scenario)`` (by default the summary) of each scenario in
    order, on ``jobs`` local processes (or on ``pool``, kept open by the
    caller across batches)."""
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
        futures = {pool.submit(worker, s): i for i, s in enumerate(scenarios)}
        for f in as_completed(futures):
            results[futures[f]] = f.result()
            if progress:
                progress(1)
    finally:
        if own:
            pool.shutdown()
    return results
