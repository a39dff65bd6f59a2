"""The runner-drake argument parser: one subcommand a command, each with a
parent parser of the shared option groups of :mod:`.options` and its own."""

from __future__ import annotations

import argparse

from . import options as opt
from .diagram import cmd_config, cmd_diagram
from .experiments import (MAP_FORCES, MAP_PHASES, cmd_ablation, cmd_bench, cmd_crosscheck,
                          cmd_figures, cmd_limit, cmd_map, cmd_robustness, cmd_sweep)
from .live import cmd_live
from .simulate import cmd_compare, cmd_push, cmd_trot


def _replay(drawn: str) -> list[opt.Option]:
    return [("--replay", dict(metavar="FILE.html", help=(
        f"write a Meshcat replay{drawn} that opens offline in a browser")))]


PROTOCOL = [("--protocol", dict(choices=("paper", "kick"), help=(
    "the push: 'paper' 0.2 s at the CoG, 'kick' 0.1 s on the torso's side at its "
    "top (sets push.point, push.height and push.duration; default: the scenario's "
    "push, the paper's)")))]
LIMIT = [
    ("--timings", dict(type=opt._positive_int, default=6, metavar="N", help=(
        "push start times spread over one gait cycle (default 6)"))),
    ("--max-force", dict(type=opt._positive_float, metavar="N", help=(
        "stop the search here (N; default 600, 1500 with --protocol kick)"))),
    *PROTOCOL,
]
FIGURES = [
    ("--out", dict(metavar="DIR", default="figures",
                   help="output directory (default ./figures)")),
    ("--force", dict(type=opt._non_negative_float, metavar="N", help=(
        "push magnitude of Figs. 9, 19-23 (default push.magnitude: 220, the "
        "paper's; its share of the weight on another robot.model)"))),
    ("--quick", dict(action="store_true", help="short runs and 3 magnitudes (for tests)")),
]
DIAGRAM = [
    ("--out", dict(metavar="FILE.svg", default="diagram.svg", help=(
        "output file: .svg, .png, .pdf or .dot (default diagram.svg)"))),
    ("--max-depth", dict(type=opt._positive_int, default=3, metavar="N",
                         help="sub-diagram levels drawn expanded (default 3)")),
    ("--fused", dict(action="store_true", help=(
        "draw the fused controller (one system) instead of the block diagram "
        "of the paper's modules that it runs"))),
]
ABLATION = [
    ("--out", dict(metavar="DIR", default="ablation", help=(
        "output directory (ablation.csv, ablation.json, ablation.png); default ./ablation"))),
    ("--elements", dict(default="abcdef", metavar="LETTERS", help=(
        "the elements to switch (default abcdef: a release, b threshold, c stance, "
        "d lead screw, e push point, f foothold)"))),
    ("--force", dict(type=opt._non_negative_float, metavar="N", help=(
        "the push each row takes from both sides (N; default push.magnitude, "
        "220)"))),
    ("--timings", dict(type=opt._positive_int, default=6, metavar="N", help=(
        "push times over a gait cycle for the robust limit (default 6)"))),
    ("--max-force", dict(type=opt._positive_float, metavar="N", help=(
        "stop each limit search here (N; default 600, 1500 with --protocol kick)"))),
    ("--from", dict(dest="start_from", choices=("paper", "brace"), help=(
        "the other way: start from the paper strategy and --add the default's "
        "changes, or from brace and --remove them (default: the element ablation)"))),
    ("--add", dict(metavar="LIST", help=(
        "with --from paper: the changes to add, comma separated (fast_trigger, crouch, "
        "widen, plant_yield, compliant_lm; 'all' for every one)"))),
    ("--remove", dict(metavar="LIST", help="with --from brace: the changes to take away")),
    ("--grid", dict(type=opt._positive_float, default=10.0, metavar="N", help=(
        "the limit searches' grid (N; default 10, resolution half of it)"))),
    *PROTOCOL,
]
CROSSCHECK = [
    ("--out", dict(metavar="DIR", help=(
        "also write crosscheck.json, crosscheck.csv and crosscheck.png there"))),
    ("--force", dict(type=opt._non_negative_float, metavar="N", help=(
        "the push each controller takes from both sides (N; default "
        "push.magnitude, 220)"))),
    ("--timings", dict(type=opt._positive_int, default=6, metavar="N", help=(
        "push times over a gait cycle for the robust limits (default 6)"))),
    ("--grid", dict(type=opt._positive_float, default=10.0, metavar="N", help=(
        "the limit searches' grid (N; default 10, resolution half of it)"))),
    ("--max-force", dict(type=opt._positive_float, metavar="N", help=(
        "stop each limit search here (N; default 600, 1500 with --protocol kick)"))),
    ("--trot-time", dict(type=opt._positive_float, default=10.0, metavar="S", help=(
        "the trot compared (s; default 10)"))),
    ("--no-rows", dict(action="store_true", help=(
        "skip the element ablation's literal and best rows"))),
    *PROTOCOL,
]
ROBUSTNESS = [
    ("--out", dict(metavar="DIR", default="robustness", help=(
        "output directory (robustness.csv, robustness.json, robustness.png, "
        "scenario.yaml, provenance.json); default ./robustness"))),
    ("--conditions", dict(metavar="LIST", help=(
        "conditions or groups to run, comma separated (default all; "
        "runner-drake robustness --list names them)"))),
    ("--controllers", dict(default="default,paper,none", metavar="LIST", help=(
        "default (the scenario's reflex), paper (the paper's controller), none "
        "(no reflex); default all three"))),
    ("--force", dict(type=opt._non_negative_float, metavar="N", help=(
        "the push at each timing (N; default push.magnitude, 220)"))),
    ("--timings", dict(type=opt._positive_int, default=6, metavar="N", help=(
        "push times over a gait cycle (default 6)"))),
    ("--no-limits", dict(action="store_true", help=(
        "skip the robust-limit searches (the 220 N outcomes only)"))),
    ("--limit-grid", dict(type=opt._positive_float, default=20.0, metavar="N", help=(
        "the limit search's grid (N; default 20, resolution half of it)"))),
    ("--max-force", dict(type=opt._positive_float, default=400.0, metavar="N",
                         help="stop each limit search here (N; default 400)")),
    ("--resume", dict(action="store_true", help=(
        "complete an interrupted table: run only the missing rows"))),
    ("--list", dict(action="store_true", help="list the conditions and exit")),
]
LIVE = [
    ("--port", dict(type=opt._port, metavar="P", help=(
        "Meshcat's port on localhost (default: the first free one from 7000)"))),
    ("--sim-time", dict(type=opt._positive_float, metavar="S", help=(
        "stop after S s simulated, or at a fall (default: run until Stop or Ctrl-C)"))),
]
BENCH = [("--repeats", dict(type=opt._positive_int, default=5, metavar="N", help=(
    "rounds of paired runs; medians and the spread are reported (default 5)")))]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="runner-drake",
        description="The CPG lateral-impact controller of Luo et al. on a Drake "
                    "model of the quadruped Runner.")
    sub = parser.add_subparsers(dest="command", required=True)

    def command(name, func, summary, *groups, **defaults):
        p = sub.add_parser(name, help=summary, parents=[opt.parent(*groups)])
        p.set_defaults(func=func, **defaults)

    command("trot", cmd_trot, "simulate the steady CPG trot", opt.COMMON, _replay(""))
    command("push", cmd_push, "the paper's lateral push experiment",
            opt.COMMON, opt.PUSH, opt.REFLEX, _replay(" (push arrow and CoM drawn)"))
    command("compare", cmd_compare,
            "the paper's comparison: the push with and without the reflex",
            opt.COMMON, opt.PUSH, opt.JOBS, no_reflex=False, strategy=None)
    command("limit", cmd_limit, "the robust largest push withstood",
            opt.COMMON, opt.REFLEX, opt.PUSH_SHAPE, LIMIT, opt.JOBS)
    command("sweep", cmd_sweep, "a grid of push experiments into a results table (CSV)",
            opt.COMMON, opt.grid("50:340:11 (the paper's Fig. 24)", "0 (one phase)",
                                 "sweep"))
    command("map", cmd_map,
            "recovery map: magnitude against gait phase, with and without the reflex",
            opt.COMMON, opt.grid(MAP_FORCES, f"{MAP_PHASES} (k/{MAP_PHASES})",
                                 "recovery_map"))
    command("ablation", cmd_ablation,
            "the paper's controller element by element: 220 N outcomes and limits",
            opt.COMMON, ABLATION, opt.JOBS, opt.SCHEDULER)
    command("crosscheck", cmd_crosscheck,
            "the same experiments on Drake and on MuJoCo, side by side, and the verdict",
            opt.COMMON, CROSSCHECK, opt.JOBS, opt.SCHEDULER)
    command("robustness", cmd_robustness,
            "controllers against a world and sensors unlike the defaults, one at a time",
            opt.COMMON, ROBUSTNESS, opt.JOBS, opt.SCHEDULER)
    command("figures", cmd_figures, "the paper's figures, from simulations (PNG)",
            opt.COMMON, FIGURES, opt.JOBS)
    command("diagram", cmd_diagram, "render the block diagram (Graphviz)",
            opt.SCENARIO, opt.NO_REFLEX, DIAGRAM, sim_time=None, strategy=None)
    command("bench", cmd_bench, "real-time factors (benchmark, not a test)",
            opt.COMMON, BENCH)
    command("live", cmd_live,
            "the trotting robot in the browser, paced to real time: push it yourself",
            opt.SCENARIO, LIVE)
    command("config", cmd_config,
            "print the resolved scenario as YAML, each field with its unit and range",
            opt.SCENARIO, sim_time=None)
    return parser
