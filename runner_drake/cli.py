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

from .config import ConfigError, Scenario, load_scenario, with_overrides


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number")
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return value


def _parse_value(text: str):
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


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
        overrides[key.strip()] = _parse_value(value.strip())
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


def cmd_trot(args) -> int:
    from .simulate import simulate
    scenario = _scenario(args)
    update, close = _progress_bar(scenario.simulation.sim_time, args.quiet)
    try:
        result = simulate(scenario, progress=update)
    finally:
        close()
    _emit(result.summary, args, TROT_HEADLINE)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="runner-drake",
        description="The CPG lateral-impact controller of Luo et al. on a Drake "
                    "model of the quadruped Runner.")
    sub = parser.add_subparsers(dest="command", required=True)
    trot = sub.add_parser("trot", help="simulate the steady CPG trot")
    _add_common(trot)
    trot.set_defaults(func=cmd_trot)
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
