"""What a fresh install pays before its first result: the kernels' compilation.

    python benchmarks/first_use.py [--command trot|push] [--sim-time S]
        [--repeats N] [--jit tiered|wait] [--cache DIR] [--json PATH]

Each round runs ``runner-drake COMMAND [--sim-time S] --json`` (without
``--sim-time``, the command's own length) twice, each in a
fresh process and with ``RUNNER_DRAKE_JIT`` set to ``--jit`` (default
``tiered``, the package's default: core/compiled.jit_mode): first on an
empty kernel cache (a new directory; ``--cache DIR`` uses DIR instead),
then, once the background compilation the first run started has ended,
on the cache it filled. It reports both wall times from the command's
start to its exit (medians and the range over the rounds), their ratio,
the ``compile_time`` each run's summary gives (the time the run waited
for compilation), and, in ``tiered``, how long after the cold run's start
the background compilation ended. Then one more process, on another empty
cache and in ``wait``, runs the same simulation with numba's compile
events recorded: the compilation time of
each kernel and signature, outermost (what the run waited for) and
inclusive (with the kernels compiled inside it). Only the run's own
process is recorded: a kernel a helper compiled beside it
(core/compiled.compile_side_by_side: the sensing tick on a cold cache) is
not in the profile, and the run's ``compile_time`` counts the wait for it.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

PROFILE = r"""
import collections, json, sys, time
from numba.core import event
records, stack = [], []

class Listener(event.Listener):
    def on_start(self, ev):
        d = ev.data["dispatcher"]
        stack.append((d.py_func.__module__ + "." + d.py_func.__qualname__,
                      str(ev.data.get("args")), time.perf_counter()))
    def on_end(self, ev):
        name, args, t0 = stack.pop()
        records.append(dict(kernel=name, signature=args, seconds=time.perf_counter() - t0,
                            outermost=not stack))

event.register("numba:compile", Listener())
from runner_drake.config import Scenario, with_overrides
from runner_drake.simulate import simulate
over = json.loads(sys.argv[1])
cpu0 = time.process_time()
summary = simulate(with_overrides(Scenario(), **over)).summary
print(json.dumps(dict(records=records, cpu=time.process_time() - cpu0,
                      compile_time=summary["compile_time"])))
"""


def _background(cache) -> list:
    """The process ids of the background compilers (core/compile_worker
    --queue) working on ``cache``."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            cmdline = (proc / "cmdline").read_bytes()
            if b"runner_drake.core.compile_worker" not in cmdline:
                continue
            environ = (proc / "environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if f"RUNNER_DRAKE_NUMBA_CACHE={cache}".encode() in environ:
            found.append(int(proc.name))
    return found


def _wait_for_background(cache, timeout=900.0) -> bool:
    """Waits for the background compilers on ``cache`` to end; whether there
    were any."""
    end = time.perf_counter() + timeout
    found = False
    while _background(cache):
        found = True
        if time.perf_counter() > end:
            raise TimeoutError(f"background compilation on {cache} still running")
        time.sleep(0.2)
    return found


def _run_command(command, sim_time, cache, jit):
    env = dict(os.environ, RUNNER_DRAKE_NUMBA_CACHE=str(cache), RUNNER_DRAKE_JIT=jit)
    length = [] if sim_time is None else ["--sim-time", str(sim_time)]
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "runner_drake.cli", command, *length,
                           "--json", "--quiet"], cwd=REPO, env=env,
                          capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    behind = _wait_for_background(cache)
    background = time.perf_counter() - t0
    summary = json.loads(done.stdout)
    return dict(wall=wall, compile_time=summary["compile_time"], sim_time=summary["sim_time"],
                real_time_factor=summary["real_time_factor"],
                compiled_by=background if behind else None,
                said_compiling="compiling the controller's kernels, once" in done.stderr,
                said_compiling_behind=("compiling the controller's kernels in the background"
                                       in done.stderr))


def _profile(command, sim_time, cache):
    over = {} if sim_time is None else {"simulation.sim_time": sim_time}
    if command == "push":
        over["push.enabled"] = True
    env = dict(os.environ, RUNNER_DRAKE_NUMBA_CACHE=str(cache), RUNNER_DRAKE_JIT="wait")
    done = subprocess.run([sys.executable, "-c", PROFILE, json.dumps(over)], cwd=REPO, env=env,
                          capture_output=True, text=True, check=True)
    data = json.loads(done.stdout.splitlines()[-1])
    by_kernel = {}
    for r in data["records"]:
        k = by_kernel.setdefault(r["kernel"], dict(kernel=r["kernel"], signatures=0,
                                                   inclusive_s=0.0, outermost_s=0.0))
        k["signatures"] += 1
        k["inclusive_s"] += r["seconds"]
        k["outermost_s"] += r["seconds"] if r["outermost"] else 0.0
    kernels = sorted(by_kernel.values(), key=lambda k: -k["inclusive_s"])
    return dict(cpu_s=data["cpu"], compile_time_s=data["compile_time"],
                outermost_s=sum(k["outermost_s"] for k in kernels), kernels=kernels)


def _spread(values):
    return dict(median=statistics.median(values), min=min(values), max=max(values))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--command", choices=("trot", "push"), default="trot")
    parser.add_argument("--sim-time", type=float,
                        help="simulated time (s; default: the command's own)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--jit", choices=("tiered", "wait"), default="tiered",
                        help="RUNNER_DRAKE_JIT for the runs (default tiered)")
    parser.add_argument("--cache", help="the 'cold' cache directory (default: a new one "
                                        "per round)")
    parser.add_argument("--no-profile", action="store_true",
                        help="skip the per-kernel compile profile")
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args(argv)
    rounds = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeats):
            cache = Path(args.cache) if args.cache else Path(tmp) / f"round{k}"
            cold = _run_command(args.command, args.sim_time, cache, args.jit)
            warm = _run_command(args.command, args.sim_time, cache, args.jit)
            rounds.append(dict(cold=cold, warm=warm, ratio=cold["wall"] / warm["wall"]))
            behind = ("" if cold["compiled_by"] is None else
                      f", compiled in the background by {cold['compiled_by']:.1f} s")
            print(f"round {k + 1}: cold {cold['wall']:.1f} s (waited {cold['compile_time']:.1f}"
                  f" s for compiling{behind}), warm {warm['wall']:.1f} s (waited "
                  f"{warm['compile_time']:.1f} s), ratio {rounds[-1]['ratio']:.1f}", flush=True)
        profile = None if args.no_profile else _profile(
            args.command, args.sim_time, Path(args.cache) if args.cache else Path(tmp) / "profile")
    result = dict(
        command=f"runner-drake {args.command}"
        + ("" if args.sim_time is None else f" --sim-time {args.sim_time:g}"),
        jit=args.jit, repeats=args.repeats, rounds=rounds,
        cold_wall_s=_spread([r["cold"]["wall"] for r in rounds]),
        warm_wall_s=_spread([r["warm"]["wall"] for r in rounds]),
        cold_over_warm=_spread([r["ratio"] for r in rounds]),
        profile=profile)
    print(f"cold {result['cold_wall_s']['median']:.1f} s, warm "
          f"{result['warm_wall_s']['median']:.1f} s (medians of {args.repeats}); cold / warm "
          f"{result['cold_over_warm']['median']:.1f} "
          f"({result['cold_over_warm']['min']:.1f}-{result['cold_over_warm']['max']:.1f})")
    if profile:
        print(f"profile: {profile['outermost_s']:.1f} s compiling (outermost), "
              f"{profile['cpu_s']:.1f} s CPU in the run")
        for k in profile["kernels"][:15]:
            print(f"  {k['inclusive_s']:7.2f} s incl  {k['outermost_s']:7.2f} s outermost  "
                  f"x{k['signatures']}  {k['kernel']}")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
