"""The commands that run many simulations: limit, sweep, map, figures, bench."""

from __future__ import annotations

from ..config import with_overrides
from .progress import Progress
from .scenarios import _batch_scenario, _push_overrides, _scenario, _sweep_scenario
from .tables import BENCH_HEADLINE, LIMIT_HEADLINE, MAP_HEADLINE, SWEEP_HEADLINE, _emit, write_json

# The recovery map's grid when --forces / --phases are not given.
MAP_FORCES = "20:300:15"
MAP_PHASES = "6"


def _default_force(args, scenario) -> None:
    """``--force`` not given: the scenario's push.magnitude (the paper's
    220 N on Runner; the same fraction of the weight on another robot)."""
    if getattr(args, "force", None) is None:
        args.force = scenario.push.magnitude


def cmd_limit(args) -> int:
    from ..experiments.limit import PROTOCOLS, protocol_scenario, push_timings, robust_limit
    scenario = _batch_scenario(args)
    if args.protocol:
        scenario = protocol_scenario(scenario, args.protocol)
    over = _push_overrides(args)
    if over:
        scenario = with_overrides(scenario, **over)
    timings = push_timings(scenario, args.timings)
    max_force = args.max_force or PROTOCOLS[args.protocol or "paper"].max_force
    with Progress(args, "sim", desc="limit") as bar:
        result = robust_limit(scenario, timings=timings, jobs=args.jobs,
                              max_force=max_force, progress=bar.add)
    result["protocol"] = args.protocol
    _emit(result, args, LIMIT_HEADLINE)
    return 0


def _throughput(result) -> str:
    """A batch's simulations, wall time and runs a minute, as one line."""
    rate = result.get("runs_per_minute")
    return (f"{result['simulations']} simulations in {result['wall_time']:.1f} s"
            + (f" ({rate:.0f} runs a minute)" if rate else ""))


def cmd_ablation(args) -> int:
    from pathlib import Path
    from ..errors import ConfigError
    from ..experiments.ablation import ELEMENTS, run_ablation, write_outputs
    from .tables import print_table
    if args.start_from or args.add or args.remove:
        return _cmd_change_ablation(args)
    if args.protocol or args.grid != 10.0:
        raise ConfigError("--protocol and --grid go with --from (the element ablation "
                          "measures the paper's protocol on a 10 N grid)")
    args.max_force = args.max_force or 600.0
    letters = args.elements
    unknown = sorted(set(letters) - set(ELEMENTS))
    if not letters or unknown or len(set(letters)) != len(letters):
        raise ConfigError(f"--elements {letters!r}: give each of the letters "
                          f"{''.join(ELEMENTS)} at most once")
    scenario = _batch_scenario(args)
    _default_force(args, scenario)
    with Progress(args, "sim", desc="ablation") as bar:
        result = run_ablation(scenario, letters=letters, force=args.force,
                              timings=args.timings, max_force=args.max_force,
                              jobs=args.jobs, scheduler=args.scheduler, progress=bar.add)
    result["files"] = write_outputs(result, Path(args.out))
    if write_json(result, args):
        return 0
    for point, lim in result["no_reflex_by_push_point"].items():
        print(f"no reflex, push at {point}: {lim['paper_protocol_limit_n']:g} N at "
              f"t = 2.5 s, {lim['robust_limit_n']:g} N at every timing")
    for x, e in result["elements"].items():
        print(f"  {x}: {e['meaning']} ({e['field']}: {e['literal']} -> {e['faithful']})")
    print_table(result["rows"], [
        ("row", "row"), ("push_right_withstood", f"{args.force:g} N right"),
        ("push_left_withstood", f"{args.force:g} N left"),
        ("push_point", "push at"), ("paper_protocol_limit_n", "t = 2.5 s (N)"),
        ("paper_protocol_ratio", "x no reflex"), ("robust_limit_n", "every timing (N)"),
        ("no_reflex_robust_limit_n", "no reflex (N)"), ("harms", "harms"),
        ("acc_threshold", "threshold (m/s^2)")])
    print(_throughput(result))
    for name, path in result["files"].items():
        print(f"{name}  {path}")
    return 0


def cmd_crosscheck(args) -> int:
    from pathlib import Path
    from ..experiments.crosscheck import run_crosscheck, write_outputs
    from ..config import with_overrides as _with
    from .tables import print_table
    scenario = _batch_scenario(args)
    _default_force(args, scenario)
    if scenario.simulation.engine != "drake":
        scenario = _with(scenario, **{"simulation.engine": "drake"})
    with Progress(args, "sim", desc="crosscheck") as bar:
        result = run_crosscheck(scenario, protocol=args.protocol or "paper", force=args.force,
                                timings=args.timings, grid=args.grid,
                                max_force=args.max_force, trot_time=args.trot_time,
                                rows=not args.no_rows, jobs=args.jobs,
                                scheduler=args.scheduler, progress=bar.add)
    if args.out:
        result["files"] = write_outputs(result, Path(args.out))
    if write_json(result, args):
        return 0
    print_table(result["pairs"], [("quantity", "quantity"), ("drake", "drake"),
                                  ("mujoco", "mujoco"), ("verdict", "")])
    print(f"{result['agree']} agree, {result['differ']} differ")
    print(result["verdict"])
    print(_throughput(result))
    for name, path in result.get("files", {}).items():
        print(f"{name}  {path}")
    return 0


def _cmd_change_ablation(args) -> int:
    """ablation --from paper --add LIST | --from brace --remove LIST."""
    from pathlib import Path
    from ..errors import ConfigError
    from ..experiments.ablation import CHANGES, FROM, run_change_ablation, write_outputs
    from .tables import print_table
    flag = {"add": "--add", "remove": "--remove"}
    if not args.start_from:
        raise ConfigError("--add and --remove go with --from paper or --from brace")
    wanted = FROM[args.start_from]
    given = args.add if wanted == "add" else args.remove
    other = args.remove if wanted == "add" else args.add
    if other:
        raise ConfigError(f"--from {args.start_from} takes {flag[wanted]}, not "
                          f"{flag['remove' if wanted == 'add' else 'add']}")
    if not given:
        raise ConfigError(f"--from {args.start_from} needs {flag[wanted]} LIST (of "
                          f"{', '.join(CHANGES)}, or all)")
    names = list(CHANGES) if given.strip() == "all" else [
        n.strip() for n in given.split(",") if n.strip()]
    bad = [n for n in names if n not in CHANGES]
    if bad:
        raise ConfigError(f"{flag[wanted]}: {bad[0]!r} is not a change: must be one of "
                          f"{', '.join(CHANGES)}")
    scenario = _batch_scenario(args)
    _default_force(args, scenario)
    with Progress(args, "sim", desc="ablation") as bar:
        result = run_change_ablation(
            scenario, start_from=args.start_from, changes=names,
            protocol=args.protocol or "paper", force=args.force, timings=args.timings,
            max_force=args.max_force, grid=args.grid, jobs=args.jobs,
            scheduler=args.scheduler, progress=bar.add)
    result["files"] = write_outputs(result, Path(args.out))
    if write_json(result, args):
        return 0
    p = result["push"]
    print(f"protocol {result['protocol']}: {p['duration_s']:g} s at the {p['point']}; "
          f"no reflex: {result['no_reflex_paper_protocol_limit_n']:g} N at t = 2.5 s, "
          f"{result['no_reflex_robust_limit_n']:g} N at every timing")
    for n, c in result["changes"].items():
        print(f"  {n}: {c['meaning']} ({c['fields']})")
    print_table(result["rows"], [
        ("row", "row"), ("push_right_withstood", f"{args.force:g} N right"),
        ("push_left_withstood", f"{args.force:g} N left"),
        ("paper_protocol_limit_n", "t = 2.5 s (N)"), ("paper_protocol_ratio", "x no reflex"),
        ("robust_limit_n", "every timing (N)"), ("robust_ratio", "x no reflex"),
        ("limit_at_cap", "at the cap"), ("harms", "harms"),
        ("acc_threshold", "threshold (m/s^2)")])
    print(_throughput(result))
    for name, path in result["files"].items():
        print(f"{name}  {path}")
    return 0


def cmd_robustness(args) -> int:
    from ..errors import ConfigError
    from ..experiments.robustness import (CONDITIONS, CONTROLLERS, run_robustness, select,
                                          write_outputs)
    from .tables import print_table
    if args.list:
        for c in CONDITIONS:
            print(f"{c.name:16s} {c.group}: {c.setting}")
        return 0
    controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
    bad = [c for c in controllers if c not in CONTROLLERS]
    if bad or not controllers:
        raise ConfigError(f"--controllers {args.controllers!r}: choose from "
                          f"{', '.join(CONTROLLERS)}")
    conditions = select(args.conditions)
    scenario = _batch_scenario(args)
    _default_force(args, scenario)
    with Progress(args, "sim", desc="robustness") as bar:
        result = run_robustness(
            scenario, args.out, conditions=conditions, controllers=controllers,
            force=args.force, timings=args.timings, limits=not args.no_limits,
            grid=args.limit_grid, max_force=args.max_force, resume=args.resume,
            jobs=args.jobs, scheduler=args.scheduler, progress=bar.add)
    result["files"] = write_outputs(result, args.out, force=args.force)
    if write_json(result, args):
        return 0
    print_table(result["rows"], [
        ("condition", "condition"), ("controller", "controller"),
        ("outcomes", f"{args.force:g} N at each timing"),
        ("recovered", "recovered"), ("fell", "fell"),
        ("robust_limit_n", "robust limit (N)"), ("limit_at_cap", "at the cap")])
    print("outcomes: R recovered, U upright (not recovered), F fell, D diverged, E error")
    print(_throughput(result))
    for name, path in result["files"].items():
        print(f"{name}  {path}")
    return 0


def cmd_bench(args) -> int:
    from ..experiments.bench import benchmark
    scenario = _scenario(args)
    result = benchmark(repeats=args.repeats, sim_time=args.sim_time or 8.0, base=scenario)
    _emit(result, args, BENCH_HEADLINE)
    return 0


def _run_grid(args, make, default_out: str, desc: str, headline) -> int:
    """sweep and map: the grid scenario, a progress bar, ``make(scenario,
    out, ...)`` on the chosen engine, the summary."""
    scenario = _sweep_scenario(args)
    with Progress(args, "run", desc=desc) as bar:
        result = make(scenario, args.out or default_out, resume=args.resume,
                      jobs=args.jobs, scheduler=args.scheduler, progress=bar.reach)
    _emit(result, args, headline)
    return 0


def cmd_sweep(args) -> int:
    from ..experiments.sweep import run_sweep
    return _run_grid(args, run_sweep, "sweep", "sweep", SWEEP_HEADLINE)


def cmd_map(args) -> int:
    from ..experiments.sweep import parse_phases, parse_values
    from ..recovery_map import make_map
    if args.forces is None:
        args.forces = parse_values(MAP_FORCES)
    if args.phases is None:
        args.phases = parse_phases(MAP_PHASES)
    return _run_grid(args, make_map, "recovery_map", "map", MAP_HEADLINE)


def cmd_figures(args) -> int:
    from ..figures import make_figures
    scenario = _scenario(args)
    _default_force(args, scenario)
    with Progress(args, "sim", desc="figure simulations") as bar:
        result = make_figures(scenario, args.out, force=args.force, quick=args.quick,
                              jobs=args.jobs, progress=bar.add)
    write_json(result, args)
    for name, path in result["figures"].items():
        print(f"{name}  {path}")
    return 0
