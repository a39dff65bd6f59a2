"""Running many scenarios: one at a time or on local processes."""

from __future__ import annotations

import json
import multiprocessing
import queue
import signal
import sys
import threading
from concurrent.futures import as_completed
from importlib import import_module
from multiprocessing.connection import wait

from ..config import Scenario, flat_raw, with_overrides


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


def prefix_affinity(scenario: Scenario) -> frozenset:
    """The fields of the stored prefix a batch run of ``scenario`` starts
    from (runs.prefix_key), as (dotted name, value) pairs: a LocalPool
    gives the runs of one prefix to one worker where it can, and a worker
    alike ones (_Plan)."""
    from ..runs import prefix_key
    return frozenset((name, _frozen(value))
                     for name, value in flat_raw(json.loads(prefix_key(scenario))).items())


def _frozen(value):
    return tuple(_frozen(v) for v in value) if isinstance(value, list) else value


def summary_and_logs_of(scenario: Scenario):
    """(summary, logs) of one scenario, for figures; logs are numpy arrays
    (picklable, so this runs on worker processes too)."""
    from ..simulate import simulate
    result = simulate(scenario)
    return result.summary, result.logs


def start_method() -> str:
    """How LocalPool starts its workers: ``fork`` on Linux when this process
    runs no Python thread but its main one, so that a worker begins with
    this process's imports and loaded compiled kernels instead of paying
    them again; ``spawn`` elsewhere (a fresh interpreter), since forking a
    process whose other threads may hold a lock can deadlock the child
    (the numerical libraries' own thread pools re-initialise at a fork)."""
    if sys.platform.startswith("linux") and threading.active_count() == 1:
        return "fork"
    return "spawn"


def _serve(conn, inherited) -> None:
    """A LocalPool worker: runs ``fn(item)`` for each (fn, item) it
    receives and sends back ("ok", result) or ("error", exception), until
    it receives None or the pool's end of the pipe closes. ``inherited``
    are the pool's ends of the pipes (its own and earlier workers'), which a
    forked worker closes so that each pipe ends with its own two processes:
    a worker whose pool dies, even by SIGKILL, reads the end of its pipe
    and exits. Ctrl-C is the pool's to handle: it ends its workers."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for other in inherited:
        other.close()
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        fn, item = task
        try:
            reply = ("ok", fn(item))
        except Exception as e:       # the caller's to raise
            reply = ("error", e)
        try:
            conn.send(reply)
        except (BrokenPipeError, OSError):
            return
        except Exception as e:       # a result or an exception that does not pickle
            conn.send(("error", RuntimeError(f"{type(e).__name__}: {e}")))


class _Plan:
    """Which item each worker takes next. With ``affinity`` (item -> a
    frozenset of (field, value) pairs, e.g. the scenario a run's course
    before its push depends on) a worker keeps to what it has already made:
    it takes an item of a key it has run; else one of the key nearest to
    those (fewest differing fields) that no other worker has run; else the
    first left. Diagrams, prefixes and compiled kernels are then made once
    per worker, and a worker's keys stay alike (the same reflex, say, so
    that it loads one strategy's kernels). Items of one key go in their
    order."""

    def __init__(self, items, affinity):
        self.lock = threading.Lock()
        self.held: dict = {}                      # worker -> keys it has run
        self.groups: dict = {}                    # key -> its items left, in order
        for i, item in enumerate(items):
            self.groups.setdefault(affinity(item) if affinity else None, []).append(i)
        self._distance: dict = {}

    def distance(self, a, b) -> int:
        if (a, b) not in self._distance:
            self._distance[(a, b)] = self._distance[(b, a)] = len(a ^ b)
        return self._distance[(a, b)]

    def take(self, worker):
        with self.lock:
            keys = [k for k, left in self.groups.items() if left]
            if not keys:
                return None
            mine = self.held.setdefault(worker, set())
            key = next((k for k in keys if k in mine), None)
            if key is None:
                others = set().union(*(v for w, v in self.held.items() if w != worker))
                free = [k for k in keys if k not in others] or keys
                key = (min(free, key=lambda k: min(self.distance(k, h) for h in mine))
                       if mine and free[0] is not None else free[0])
                mine.add(key)
            return self.groups[key].pop(0)


class _Worker:
    def __init__(self, process, conn):
        self.process, self.conn = process, conn
        self.pending = False          # a task sent whose reply is not read


class LocalPool:
    """``jobs`` local workers: this process and ``jobs - 1`` worker
    processes, started at once (:func:`start_method`).

    This process is already warm (imported, its compiled kernels loaded, its
    diagrams built and its prefixes simulated), so it takes runs itself
    while the workers start, and after. :meth:`map_unordered` yields
    (index, result) as runs finish; a thread keeps every worker fed, one
    run at a time, so that none waits for this process's run to end.
    """

    def __init__(self, jobs: int, method: str | None = None):
        self.jobs = int(jobs)
        self.method = method or start_method()
        if self.method == "fork":         # imported once, before the workers fork
            import_module("..simulate", __package__)
        ctx = multiprocessing.get_context(self.method)
        self._workers: list[_Worker] = []
        for _ in range(self.jobs - 1):
            ours, theirs = ctx.Pipe()
            # A forked worker closes this process's ends of the pipes, its own
            # included: a pipe whose other end dies then reads as closed.
            inherited = ([w.conn for w in self._workers] + [ours]
                         if self.method == "fork" else [])
            process = ctx.Process(target=_serve, args=(theirs, inherited), daemon=True,
                                  name=f"runner-drake-worker-{len(self._workers) + 1}")
            process.start()
            theirs.close()
            self._workers.append(_Worker(process, ours))

    def _settle(self) -> None:
        """Reads and drops the replies of runs an abandoned map left running."""
        for w in self._workers:
            if w.pending:
                try:
                    w.conn.recv()
                except (EOFError, OSError):
                    pass
                w.pending = False

    def map_unordered(self, fn, items, affinity=None):
        """(index, ``fn(item)``) for each of ``items``, as runs finish.
        ``affinity`` (item -> key): see _Plan. An exception raised by ``fn``
        on a worker is raised here; so is a worker's death."""
        items = list(items)
        self._settle()
        plan = _Plan(items, affinity)
        finished: queue.Queue = queue.Queue()
        stop = threading.Event()

        def send(w, i) -> None:
            try:
                w.conn.send((fn, items[i]))
            except (BrokenPipeError, OSError):
                finished.put((i, "error", RuntimeError(
                    f"worker process {w.process.name} died "
                    f"(exit code {w.process.exitcode}) before item {i}")))
                return
            w.pending = True
            busy[w.conn] = (w, i)

        def feed() -> None:
            for k, w in enumerate(self._workers):
                i = plan.take(k + 1)
                if i is not None:
                    send(w, i)
            while busy and not stop.is_set():
                for conn in wait(list(busy), timeout=0.1):
                    w, i = busy.pop(conn)
                    try:
                        status, value = conn.recv()
                    except (EOFError, OSError):
                        w.pending = False
                        w.process.join(timeout=5.0)       # for its exit code
                        finished.put((i, "error", RuntimeError(
                            f"worker process {w.process.name} died "
                            f"(exit code {w.process.exitcode}) running item {i}")))
                        continue
                    w.pending = False
                    finished.put((i, status, value))
                    j = plan.take(self._workers.index(w) + 1)
                    if j is not None:
                        send(w, j)

        busy: dict = {}
        feeder = threading.Thread(target=feed, name="runner-drake-feeder", daemon=True)
        feeder.start()
        left = len(items)
        try:
            while left:
                try:
                    i, status, value = finished.get_nowait()
                except queue.Empty:
                    i = plan.take(0)
                    if i is not None:           # this process takes a run
                        result = fn(items[i])
                        left -= 1
                        yield i, result
                        continue
                    i, status, value = finished.get()
                left -= 1
                if status == "error":
                    raise value
                yield i, value
        finally:
            stop.set()
            feeder.join()

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        """Ends the workers: an idle one when it reads the end of its
        tasks, one still running an abandoned run at once (or, with
        ``wait`` and not ``cancel_futures``, after that run)."""
        for w in self._workers:
            if w.pending and (cancel_futures or not wait):
                w.process.terminate()
                w.pending = False
        self._settle()
        for w in self._workers:
            if w.process.is_alive():
                try:
                    w.conn.send(None)
                except (BrokenPipeError, OSError):
                    pass
        for w in self._workers:
            w.process.join(timeout=None if wait else 0)
            w.conn.close()
        self._workers = []


def make_pool(jobs: int, scheduler: str | None = None):
    """``jobs`` local workers (a LocalPool: this process and jobs - 1
    worker processes; None for jobs <= 1), or with ``scheduler`` (an address)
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
            affinity = prefix_affinity if worker is summary_of else None
            for i, result in pool.map_unordered(worker, scenarios, affinity=affinity):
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
