"""The ``runner-drake`` command line.

Exit codes: 0 for a finished simulation (a fall is a result, reported in the
summary), 2 for a bad argument or configuration (with a message naming it).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from .config import ConfigError, Scenario, load_scenario, parse_scalar, with_overrides


def _number(cast, minimum, inclusive: bool):
    """An argparse type: a finite number of type ``cast`` above ``minimum``
    (or equal to it when ``inclusive``)."""
    kind = "an integer" if cast is int else "a number"
    bound = f"{'>=' if inclusive else '>'} {minimum:g}"

    def parse(text: str):
        try:
            value = cast(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {kind}")
        ok = value >= minimum if inclusive else value > minimum
        if not math.isfinite(value) or not ok:
            raise argparse.ArgumentTypeError(
                f"{text!r} must be {'a finite number' if cast is float else 'an integer'} {bound}")
        return value
    return parse


_positive_float = _number(float, 0.0, inclusive=False)
_non_negative_float = _number(float, 0.0, inclusive=True)
_positive_int = _number(int, 1, inclusive=True)


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", metavar="FILE",
                   help="scenario YAML file (see scenarios/); flags override its fields")
    p.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                   help="override one scenario field, e.g. --set cpg.coupling_lambda=5")
    p.add_argument("--sim-time", type=_positive_float, metavar="S",
                   help="simulated time (s)")
    p.add_argument("--json", nargs="?", const="-", metavar="PATH",
                   help="write the JSON summary to PATH (stdout without PATH)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _scenario(args) -> Scenario:
    scenario = load_scenario(args.scenario) if args.scenario else Scenario()
    overrides = {}
    for item in args.set:
        if "=" not in item:
            raise ConfigError(f"--set expects KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        overrides[key.strip()] = parse_scalar(value.strip())
    if args.sim_time is not None:
        overrides["simulation.sim_time"] = args.sim_time
    return with_overrides(scenario, **overrides) if overrides else scenario


def _progress_bar(total: float, quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm
    bar = tqdm(total=round(total, 3), unit="sim s", file=sys.stderr,
               bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}]")
    state = {"last": 0.0}

    def update(t: float):
        if t - state["last"] >= 0.05:
            bar.update(round(t - state["last"], 3))
            state["last"] = t

    return update, bar.close


def _emit(summary: dict, args, headline: list[str]) -> None:
    text = json.dumps(summary, indent=2)
    if args.json == "-":
        print(text)
    else:
        if args.json:
            Path(args.json).write_text(text + "\n")
        for key in headline:
            print(f"{key:28s} {summary.get(key)}")


TROT_HEADLINE = ["fell", "fall_time", "sim_time", "wall_time", "real_time_factor",
                 "gait_frequency_hz", "forward_speed", "expected_forward_speed",
                 "max_filtered_lateral_acc", "roll_deg", "pitch_deg", "yaw_drift_deg"]


def _simulate_and_emit(scenario, args, headline) -> int:
    from .simulate import simulate
    update, close = _progress_bar(scenario.simulation.sim_time, args.quiet)
    try:
        if getattr(args, "replay", None):
            from .visual import simulate_with_replay
            result = simulate_with_replay(scenario, args.replay, progress=update)
            headline = [*headline, "replay"]
        else:
            result = simulate(scenario, progress=update)
    finally:
        close()
    _emit(result.summary, args, headline)
    return 0


def cmd_trot(args) -> int:
    return _simulate_and_emit(_scenario(args), args, TROT_HEADLINE)


PUSH_HEADLINE = ["fell", "fall_time", "recovered", "peak_filtered_lateral_acc",
                 "reflex_on_time", "reflex_off_time", "lateral_steps", "roll_deg",
                 "pitch_deg", "real_time_factor"]


def _direction(text: str) -> float:
    low = text.lower()
    if low == "right":
        return 0.0
    if low == "left":
        return 180.0
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a direction: use left, right or an angle in degrees "
            "(0 = right, 90 = forward, 180 = left)")
    if not math.isfinite(value) or not -360.0 <= value <= 360.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be an angle in [-360, 360]")
    return value


def _add_reflex(p: argparse.ArgumentParser) -> None:
    from .config import STRATEGIES
    p.add_argument("--no-reflex", action="store_true",
                   help="the foundation's 4-oscillator trot, no reflex")
    p.add_argument("--strategy", choices=STRATEGIES,
                   help="how the LM joints step (default: the scenario's, 'brace')")


def _reflex_overrides(args) -> dict:
    """--no-reflex / --strategy as scenario fields (``paper`` brings the
    paper's trigger too: the controller as written)."""
    over = {}
    if args.no_reflex:
        over["reflex.enabled"] = False
    if args.strategy:
        over["reflex.strategy"] = args.strategy
        if args.strategy == "paper":
            over["reflex.trigger"] = "paper"
    return over


def _push_scenario(args):
    scenario = _scenario(args)
    over = {"push.enabled": True}
    if args.force is not None:
        over["push.magnitude"] = args.force
    if args.start is not None:
        over["push.start"] = args.start
    if args.duration is not None:
        over["push.duration"] = args.duration
    if args.direction is not None:
        over["push.direction_deg"] = args.direction
    over.update(_reflex_overrides(args))
    if args.sim_time is None and not args.scenario:
        over["simulation.sim_time"] = 8.0
    return with_overrides(scenario, **over)


def cmd_push(args) -> int:
    return _simulate_and_emit(_push_scenario(args), args, PUSH_HEADLINE)


def _fmt(v):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.3g}" if abs(v) < 100 else f"{v:.0f}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(u) for u in v) + "]"
    return str(v)


def print_table(rows: list[dict], columns: list[tuple[str, str]]) -> None:
    widths = [max(len(h), *(len(_fmt(r.get(k))) for r in rows)) for k, h in columns]
    print("  ".join(h.ljust(w) for (_, h), w in zip(columns, widths)))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print("  ".join(_fmt(r.get(k)).ljust(w) for (k, _), w in zip(columns, widths)))


COMPARE_COLUMNS = [("controller", "controller"), ("fell", "fell"), ("fall_time", "fall t (s)"),
                   ("recovered", "recovered"),
                   ("peak_filtered_lateral_acc", "peak acc (m/s^2)"),
                   ("reflex_on_time", "reflex on (s)"), ("reflex_off_time", "reflex off (s)"),
                   ("lateral_steps", "steps"), ("roll_deg", "roll (deg)"),
                   ("pitch_deg", "pitch (deg)")]


def cmd_compare(args) -> int:
    """The paper's comparison: the push without the reflex, with the paper's
    strategy and with the default strategy."""
    from .config import ReflexConfig
    from .experiments.runs import run_many
    base = _push_scenario(args)
    default = ReflexConfig().strategy
    variants = [("no reflex", {"reflex.enabled": False}),
                ("reflex, paper", {"reflex.enabled": True, "reflex.strategy": "paper",
                                   "reflex.trigger": "paper"})]
    if default != "paper":
        variants.append((f"reflex, {default} (default)",
                         {"reflex.enabled": True, "reflex.strategy": default}))
    scenarios = [with_overrides(base, **over) for _, over in variants]
    summaries = run_many(scenarios, jobs=args.jobs)
    rows = []
    for (name, _), s in zip(variants, summaries):
        rows.append(dict(controller=name, **s))
    if args.json:
        text = json.dumps(rows, indent=2)
        if args.json == "-":
            print(text)
            return 0
        Path(args.json).write_text(text + "\n")
    p = base.push
    print(f"{p.magnitude:g} N push at t = {p.start:g} s for {p.duration:g} s, "
          f"direction {p.direction_deg:g} deg (0 = right), {base.simulation.sim_time:g} s simulated\n")
    print_table(rows, COMPARE_COLUMNS)
    return 0


def cmd_limit(args) -> int:
    from .experiments.limit import push_timings, robust_limit
    scenario = _scenario(args)
    over = _reflex_overrides(args)
    if args.duration is not None:
        over["push.duration"] = args.duration
    if args.direction is not None:
        over["push.direction_deg"] = args.direction
    if over:
        scenario = with_overrides(scenario, **over)
    timings = push_timings(scenario, args.timings)
    progress, close = _count_bar(args, "limit")
    try:
        result = robust_limit(scenario, timings=timings, jobs=args.jobs,
                              max_force=args.max_force, progress=progress)
    finally:
        close()
    headline = ["max_force", "grid_limit", "simulations", "per_timing_limits",
                "reflex_enabled", "strategy", "wall_time"]
    _emit(result, args, headline)
    return 0


def cmd_bench(args) -> int:
    from .experiments.bench import benchmark
    scenario = _scenario(args)
    result = benchmark(repeats=args.repeats, sim_time=args.sim_time or 8.0, base=scenario)
    _emit(result, args, ["trot_rtf", "push_rtf", "plant_only_rtf", "overhead_ratio",
                         "idle_controller_overhead_ratio", "time_step",
                         "contact_approximation", "repeats"])
    return 0


def _directions(text: str) -> list[float]:
    return [_direction(v.strip()) for v in text.split(",") if v.strip()]


def _reflex_settings(text: str) -> list[bool]:
    values = []
    for v in text.split(","):
        v = v.strip().lower()
        if v not in ("on", "off"):
            raise argparse.ArgumentTypeError(f"{v!r}: --reflex takes on, off or on,off")
        values.append(v == "on")
    return values


def _values(text: str) -> list[float]:
    from .experiments.sweep import parse_values
    try:
        return parse_values(text)
    except ConfigError as e:
        raise argparse.ArgumentTypeError(str(e))


def _phases(text: str) -> list[float]:
    from .experiments.sweep import parse_phases
    try:
        return parse_phases(text)
    except ConfigError as e:
        raise argparse.ArgumentTypeError(str(e))


def _sweep_scenario(args) -> Scenario:
    """The scenario with the grid flags written into its ``sweep`` section."""
    if args.sim_time is not None:
        raise ConfigError("--sim-time does not apply to sweeps: each run ends "
                          "sweep.after seconds after its push (--set sweep.after=S)")
    scenario = _scenario(args)
    over = {}
    for flag, key in (("forces", "forces"), ("directions", "directions_deg"),
                      ("phases", "phases"), ("durations", "durations"),
                      ("reflex", "reflex"), ("strategies", "strategies"),
                      ("replicas", "replicas")):
        value = getattr(args, flag, None)
        if value is not None:
            over[f"sweep.{key}"] = value
    return with_overrides(scenario, **over) if over else scenario


def _add_grid(p: argparse.ArgumentParser, forces_default: str) -> None:
    from .config import STRATEGIES
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output directory (results.csv, scenario.yaml, figures)")
    p.add_argument("--forces", type=_values, metavar="SPEC",
                   help=f"magnitudes (N): start:stop:count or a comma list; "
                        f"default {forces_default}")
    p.add_argument("--directions", type=_directions, metavar="LIST",
                   help="left, right or degrees, comma separated (default right)")
    p.add_argument("--phases", type=_phases, metavar="SPEC",
                   help="push start phases in the gait cycle: a count N (k/N) or "
                        "values in [0, 1)")
    p.add_argument("--durations", type=_values, metavar="SPEC",
                   help="push durations (s), default 0.2")
    p.add_argument("--reflex", type=_reflex_settings, metavar="on,off",
                   help="reflex settings to run (default on,off)")
    p.add_argument("--strategies", type=lambda t: [v for v in t.split(",") if v],
                   metavar="LIST", help=f"reflex strategies ({', '.join(STRATEGIES)})")
    p.add_argument("--replicas", type=_positive_int, metavar="N",
                   help="runs per grid point (perturbed initial state, seeded)")
    p.add_argument("--jobs", type=_positive_int, default=2, metavar="N",
                   help="local processes (default 2)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on a Dask distributed cluster (e.g. tcp://host:8786)")
    p.add_argument("--resume", action="store_true",
                   help="complete an interrupted table: run only the missing rows")


def _sweep_progress(args, desc):
    if args.quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm
    bar = tqdm(desc=desc, unit="run", file=sys.stderr)

    def update(done, total):
        bar.total = total
        bar.n = done
        bar.refresh()
    return update, bar.close


def _run_grid(args, make, default_out: str, desc: str, headline) -> int:
    """sweep and map: the grid scenario, a progress bar, ``make(scenario,
    out, ...)`` on the chosen engine, the summary."""
    scenario = _sweep_scenario(args)
    update, close = _sweep_progress(args, desc)
    try:
        result = make(scenario, args.out or default_out, resume=args.resume,
                      jobs=args.jobs, scheduler=args.scheduler, progress=update)
    finally:
        close()
    _emit(result, args, headline)
    return 0


def cmd_sweep(args) -> int:
    from .experiments.sweep import run_sweep
    return _run_grid(args, run_sweep, "sweep", "sweep",
                     ["results", "total", "done", "new_runs", "skipped"])


def _count_bar(args, desc: str):
    """(progress(n), close) for a bar counting simulations; no-ops when quiet
    or not on a terminal."""
    if args.quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm
    bar = tqdm(desc=desc, unit="sim", file=sys.stderr)
    return bar.update, bar.close


def cmd_figures(args) -> int:
    from .figures import make_figures
    scenario = _scenario(args)
    progress, close = _count_bar(args, "figure simulations")
    try:
        result = make_figures(scenario, args.out, force=args.force, quick=args.quick,
                              jobs=args.jobs, progress=progress)
    finally:
        close()
    if args.json:
        _emit(result, args, [])
    for name, path in result["figures"].items():
        print(f"{name}  {path}")
    return 0


def cmd_map(args) -> int:
    from .recovery_map import make_map
    from .experiments.sweep import parse_phases, parse_values
    if args.forces is None:
        args.forces = parse_values(MAP_FORCES)
    if args.phases is None:
        args.phases = parse_phases(MAP_PHASES)
    return _run_grid(args, make_map, "recovery_map", "map",
                     ["figure", "results", "robust_limits", "tipping_force_narrow",
                      "tipping_force_spread", "tipping_force_spread_crouched", "done"])


MAP_FORCES = "20:300:15"
MAP_PHASES = "6"


def cmd_diagram(args) -> int:
    from .visual import render_diagram
    scenario = _scenario(args)
    if args.no_reflex:
        scenario = with_overrides(scenario, **{"reflex.enabled": False})
    if not args.fused and scenario.simulation.implementation == "fused":
        # The drawing shows the paper's modules: the block diagram the
        # fused controller runs inside one system.
        scenario = with_overrides(scenario, **{"simulation.implementation": "compiled"})
    path = render_diagram(scenario, args.out, max_depth=args.max_depth)
    print(path)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="runner-drake",
        description="The CPG lateral-impact controller of Luo et al. on a Drake "
                    "model of the quadruped Runner.")
    sub = parser.add_subparsers(dest="command", required=True)
    trot = sub.add_parser("trot", help="simulate the steady CPG trot")
    _add_common(trot)
    trot.add_argument("--replay", metavar="FILE.html",
                      help="write a Meshcat replay that opens offline in a browser")
    trot.set_defaults(func=cmd_trot)

    def push_args(p):
        p.add_argument("--force", type=_non_negative_float, metavar="N",
                       help="push magnitude (N); default 220 (the paper's)")
        p.add_argument("--start", type=_non_negative_float, metavar="S",
                       help="push start time (s); default 2.5")
        p.add_argument("--duration", type=_positive_float, metavar="D",
                       help="push duration (s); default 0.2")
        p.add_argument("--direction", type=_direction, metavar="left|right|DEG",
                       help="push direction; default right (the paper's +x)")

    push = sub.add_parser("push", help="the paper's lateral push experiment")
    _add_common(push)
    push_args(push)
    _add_reflex(push)
    push.add_argument("--replay", metavar="FILE.html",
                      help="write a Meshcat replay (push arrow and CoM drawn) that "
                           "opens offline in a browser")
    push.set_defaults(func=cmd_push)

    compare = sub.add_parser(
        "compare", help="the paper's comparison: the push with and without the reflex")
    _add_common(compare)
    push_args(compare)
    compare.add_argument("--jobs", type=_positive_int, default=2, metavar="N",
                         help="local processes (default 2)")
    compare.set_defaults(func=cmd_compare, no_reflex=False, strategy=None)

    limit = sub.add_parser("limit", help="the robust largest push withstood")
    _add_common(limit)
    _add_reflex(limit)
    limit.add_argument("--duration", type=_positive_float, metavar="D",
                       help="push duration (s); default 0.2")
    limit.add_argument("--direction", type=_direction, metavar="left|right|DEG",
                       help="push direction; default right")
    limit.add_argument("--timings", type=_positive_int, default=6, metavar="N",
                       help="push start times spread over one gait cycle (default 6)")
    limit.add_argument("--max-force", type=_positive_float, default=600.0, metavar="N",
                       help="stop the search here (N)")
    limit.add_argument("--jobs", type=_positive_int, default=2, metavar="N",
                       help="local processes (default 2)")
    limit.set_defaults(func=cmd_limit)

    sweep = sub.add_parser(
        "sweep", help="a grid of push experiments into a results table (CSV)")
    _add_common(sweep)
    _add_grid(sweep, "50:340:11 (the paper's Fig. 24)")
    sweep.set_defaults(func=cmd_sweep)

    rmap = sub.add_parser(
        "map", help="recovery map: magnitude against gait phase, with and without the reflex")
    _add_common(rmap)
    _add_grid(rmap, MAP_FORCES)
    rmap.set_defaults(func=cmd_map)

    figures = sub.add_parser("figures", help="the paper's figures, from simulations (PNG)")
    _add_common(figures)
    figures.add_argument("--out", metavar="DIR", default="figures",
                         help="output directory (default ./figures)")
    figures.add_argument("--force", type=_non_negative_float, default=220.0, metavar="N",
                         help="push magnitude of Figs. 9, 19-23 (default 220, the paper's)")
    figures.add_argument("--quick", action="store_true",
                         help="short runs and 3 magnitudes (for tests)")
    figures.add_argument("--jobs", type=_positive_int, default=2, metavar="N",
                         help="local processes (default 2)")
    figures.set_defaults(func=cmd_figures)

    diagram = sub.add_parser("diagram", help="render the block diagram (Graphviz)")
    diagram.add_argument("--scenario", metavar="FILE", help="scenario YAML file")
    diagram.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                         help="override one scenario field")
    diagram.add_argument("--out", metavar="FILE.svg", default="diagram.svg",
                         help="output file: .svg, .png, .pdf or .dot (default diagram.svg)")
    diagram.add_argument("--max-depth", type=_positive_int, default=3, metavar="N",
                         help="sub-diagram levels drawn expanded (default 3)")
    diagram.add_argument("--no-reflex", action="store_true",
                         help="the foundation's diagram, without the reflex")
    diagram.add_argument("--fused", action="store_true",
                         help="draw the fused controller (one system) instead of the "
                              "block diagram of the paper's modules that it runs")
    diagram.set_defaults(func=cmd_diagram, sim_time=None)

    bench = sub.add_parser("bench", help="real-time factors (benchmark, not a test)")
    _add_common(bench)
    bench.add_argument("--repeats", type=_positive_int, default=3, metavar="N",
                       help="runs per figure; medians are reported (default 3)")
    bench.set_defaults(func=cmd_bench)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as e:
        parser.exit(2, f"runner-drake: error: {e}\n")


if __name__ == "__main__":
    sys.exit(main())
