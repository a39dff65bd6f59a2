"""Batch speed on both engines: python benchmarks/engines.py [--json PATH]
[--jobs N] [--skip-drake-limit] [--quick]

Times, on each engine (``simulation.engine: drake``, then ``mujoco``), in
a fresh process each (timed from just after its imports, so both pay the
loading of the compiled kernels and the first builds, as a user does):

* the default limit search, ``runner-drake limit`` (the paper's protocol,
  6 timings, on ``--jobs`` local processes);
* the Fig. 24 sweep, ``runner-drake sweep`` with its defaults (50-340 N,
  11 values, with and without the reflex, one phase: 22 runs).

Reports each wall time, the simulations and the ratio Drake / MuJoCo. A
benchmark, not a test; ``--skip-drake-limit`` leaves out Drake's limit
search (about 8 minutes on 2 cores).
"""

import argparse
import json
import subprocess
import sys
import tempfile


def timed(args, engine: str) -> dict:
    """Wall time (s) of ``runner-drake ARGS --set simulation.engine=ENGINE``
    in a fresh process, from just after its imports, and its JSON."""
    code = (
        "import json, sys, time\n"
        "import runner_drake.simulate\n"
        "from runner_drake.cli import main\n"
        "t0 = time.perf_counter()\n"
        "rc = main(sys.argv[1:])\n"
        "print('WALL', time.perf_counter() - t0, file=sys.stderr)\n"
        "sys.exit(rc)\n")
    cmd = [sys.executable, "-c", code, *args, "--set", f"simulation.engine={engine}",
           "--quiet", "--json"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(r.stderr)
    wall = float([line for line in r.stderr.splitlines() if line.startswith("WALL")][-1]
                 .split()[1])
    return dict(wall_time=wall, result=json.loads(r.stdout))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="PATH")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--skip-drake-limit", action="store_true")
    ap.add_argument("--quick", action="store_true", help=(
        "a tiny limit (1 timing, up to 40 N) and sweep (2 forces, reflex on): the "
        "script's plumbing, for tests"))
    args = ap.parse_args(argv)
    limit_args = ["--timings", "1", "--max-force", "40"] if args.quick else []
    sweep_args = ["--forces", "50,100", "--reflex", "on"] if args.quick else []
    out = {}
    for engine in ("mujoco", "drake"):
        row = {}
        if engine == "mujoco" or not args.skip_drake_limit:
            lim = timed(["limit", "--jobs", str(args.jobs), *limit_args], engine)
            row["limit"] = dict(wall_time=lim["wall_time"],
                                simulations=lim["result"]["simulations"],
                                max_force=lim["result"]["max_force"])
        with tempfile.TemporaryDirectory() as tmp:
            sweep = timed(["sweep", "--out", tmp, "--jobs", str(args.jobs), *sweep_args],
                          engine)
            row["sweep"] = dict(wall_time=sweep["wall_time"],
                                runs=sweep["result"].get("new_runs"),
                                outcomes=sweep["result"].get("outcomes"))
        out[engine] = row
        print(engine, json.dumps(row), flush=True)
    ratios = {}
    for job in ("limit", "sweep"):
        if job in out["drake"] and job in out["mujoco"]:
            ratios[job] = out["drake"][job]["wall_time"] / out["mujoco"][job]["wall_time"]
    out["drake_over_mujoco"] = ratios
    out["jobs"] = args.jobs
    print("drake / mujoco:", {k: round(v, 1) for k, v in ratios.items()})
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
