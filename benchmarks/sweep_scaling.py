"""Sweep throughput: python benchmarks/sweep_scaling.py [--json PATH] [--repeats N]
[--forces LIST] [--method fork|spawn]

Times the same 16-run grid (4 magnitudes x 2 phases x reflex on/off, pushes
at 0.5 s, 1.5 s simulated after) with ``--jobs 1`` and ``--jobs 2`` through
``run_sweep`` and reports the ratio jobs-2 time / jobs-1 time (the median of
each round's own ratio, with its spread (max - min) / median) and runs per
minute. Each timed sweep runs in a fresh process, timed from just after its
imports: both pay the loading of the compiled kernels and the first builds,
and with ``--jobs 2`` the worker's start-up (a LocalPool: this process and
one worker, started as ``--method`` says) is inside the time, as a user
sees it. The two settings alternate; medians of ``--repeats`` (default 3).
A benchmark, not a test.
"""

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import runner_drake.simulate  # noqa: F401  imported before the timing starts
from runner_drake.config import Scenario, set_overrides, with_overrides
from runner_drake.experiments.sweep import grid, run_sweep


FORCES = [60.0, 120.0, 180.0, 240.0]


def grid_scenario(forces=FORCES) -> Scenario:
    return with_overrides(Scenario(), **{
        "push.start": 0.5, "sweep.after": 1.5,
        "sweep.forces": list(forces), "sweep.phases": [0.0, 0.5],
        "sweep.reflex": [True, False]})


def timed(base, jobs: int) -> float:
    """One sweep's wall time in this process (which should be fresh: only
    imported)."""
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        out = run_sweep(base, Path(d), jobs=jobs)
        wall = time.perf_counter() - t0
        assert out["done"] == len(grid(base))
    return wall


def timed_fresh(argv, jobs: int) -> float:
    """One sweep's wall time in a fresh process (``--one JOBS``)."""
    done = subprocess.run([sys.executable, __file__, *argv, "--one", str(jobs)],
                          capture_output=True, text=True, check=True)
    return float(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="PATH")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--forces", type=lambda t: [float(v) for v in t.split(",")],
                    default=FORCES, help="push magnitudes of the grid (N); "
                    "default 60,120,180,240 (the 16-run grid)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a scenario field, e.g. --set sensing.mode=truth")
    ap.add_argument("--method", choices=("fork", "spawn"), help=(
        "how the local pool starts its worker (default: as runner-drake "
        "chooses, experiments/runs.py start_method)"))
    ap.add_argument("--one", type=int, metavar="JOBS", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    base = with_overrides(grid_scenario(args.forces), **set_overrides(args.set))
    if args.one:
        if args.method:
            from runner_drake.experiments import runs
            runs.start_method = lambda: args.method
        print(timed(base, args.one))
        return 0
    runs = len(grid(base))
    scenario_argv = ["--forces", ",".join(f"{f:g}" for f in args.forces),
                     *(a for kv in args.set for a in ("--set", kv)),
                     *(["--method", args.method] if args.method else [])]
    one, two = [], []
    for _ in range(args.repeats):
        one.append(timed_fresh(scenario_argv, 1))
        two.append(timed_fresh(scenario_argv, 2))
    med = statistics.median
    ratios = [b / a for a, b in zip(one, two)]
    result = dict(runs=runs, start_method=args.method or "default", jobs1_wall=med(one),
                  jobs2_wall=med(two),
                  # Paired: the median of each round's own ratio, and its spread.
                  ratio_jobs2_over_jobs1=med(ratios),
                  ratio_spread=(max(ratios) - min(ratios)) / med(ratios),
                  runs_per_minute_jobs1=60 * runs / med(one),
                  runs_per_minute_jobs2=60 * runs / med(two),
                  repeats=args.repeats, walls=dict(jobs1=one, jobs2=two))
    print(json.dumps(result, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
