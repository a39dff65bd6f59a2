"""Sweep throughput: python benchmarks/sweep_scaling.py [--json PATH] [--repeats N] [--forces LIST]

Times the same 16-run grid (4 magnitudes x 2 phases x reflex on/off, pushes
at 0.5 s, 1.5 s simulated after) with ``--jobs 1`` and ``--jobs 2`` through
``run_sweep`` (process start-up included, as a user sees it: with ``--jobs
2`` this process and one spawned worker) and reports the ratio jobs-2 time
/ jobs-1 time and runs per minute. Medians of ``--repeats`` (default 3). A benchmark, not a test.
"""

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

from runner_drake.config import Scenario, set_overrides, with_overrides
from runner_drake.experiments.sweep import grid, run_sweep


FORCES = [60.0, 120.0, 180.0, 240.0]


def grid_scenario(forces=FORCES) -> Scenario:
    return with_overrides(Scenario(), **{
        "push.start": 0.5, "sweep.after": 1.5,
        "sweep.forces": list(forces), "sweep.phases": [0.0, 0.5],
        "sweep.reflex": [True, False]})


def timed(base, jobs: int) -> float:
    """One sweep's wall time, as a fresh process would see it: the prefixes
    this process kept from an earlier sweep are dropped first."""
    from runner_drake import simulate
    simulate._PREFIXES.clear()
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        out = run_sweep(base, Path(d), jobs=jobs)
        wall = time.perf_counter() - t0
        assert out["done"] == len(grid(base))
    return wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="PATH")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--forces", type=lambda t: [float(v) for v in t.split(",")],
                    default=FORCES, help="push magnitudes of the grid (N); "
                    "default 60,120,180,240 (the 16-run grid)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a scenario field, e.g. --set sensing.mode=truth")
    args = ap.parse_args(argv)
    base = with_overrides(grid_scenario(args.forces), **set_overrides(args.set))
    runs = len(grid(base))
    one, two = [], []
    for _ in range(args.repeats):
        one.append(timed(base, 1))
        two.append(timed(base, 2))
    med = statistics.median
    result = dict(runs=runs, jobs1_wall=med(one), jobs2_wall=med(two),
                  ratio_jobs2_over_jobs1=med(two) / med(one),
                  runs_per_minute_jobs1=60 * runs / med(one),
                  runs_per_minute_jobs2=60 * runs / med(two),
                  repeats=args.repeats, walls=dict(jobs1=one, jobs2=two))
    print(json.dumps(result, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
