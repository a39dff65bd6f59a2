"""The options the runner-drake commands share, each declared once in a
group (a list of (flag, add_argument keywords)); :func:`parent` makes the
argparse parent parser a command takes them from; and the argparse types
that check their values."""

from __future__ import annotations

import argparse
import math

from ..config import STRATEGIES, ConfigError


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


def _port(text: str) -> int:
    """A TCP port Meshcat can listen on (1024..65535)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer")
    if not 1024 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} must be a port in 1024..65535")
    return value


def _direction(text: str) -> float:
    """left, right or an angle in degrees (0 = right, 180 = left)."""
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


def _directions(text: str) -> list[float]:
    """Comma-separated directions."""
    return [_direction(v.strip()) for v in text.split(",") if v.strip()]


def _reflex_settings(text: str) -> list[bool]:
    """on, off or on,off as reflex-enabled flags."""
    values = []
    for v in text.split(","):
        v = v.strip().lower()
        if v not in ("on", "off"):
            raise argparse.ArgumentTypeError(f"{v!r}: --reflex takes on, off or on,off")
        values.append(v == "on")
    return values


def _names(text: str) -> list[str]:
    """A comma-separated list (checked by the scenario)."""
    return [v for v in text.split(",") if v]


def _grid_type(parser_name: str):
    """An argparse type from a parser of ``experiments.sweep`` (imported on
    first use), its ConfigError as the argument's error."""
    def parse(text: str):
        from ..experiments import sweep
        try:
            return getattr(sweep, parser_name)(text)
        except ConfigError as e:
            raise argparse.ArgumentTypeError(str(e))
    return parse


_values = _grid_type("parse_values")
_phases = _grid_type("parse_phases")


Option = tuple[str, dict]    # (flag, add_argument keywords)


def parent(*groups: list[Option]) -> argparse.ArgumentParser:
    """A parent parser (``add_help=False``, for ``parents=[...]``) declaring
    the options of ``groups``."""
    p = argparse.ArgumentParser(add_help=False)
    for group in groups:
        for flag, keywords in group:
            p.add_argument(flag, **keywords)
    return p


SCENARIO = [
    ("--scenario", dict(metavar="FILE", help=(
        "scenario YAML file (see scenarios/); flags override its fields"))),
    ("--set", dict(metavar="KEY=VALUE", action="append", default=[], help=(
        "override one scenario field, e.g. --set cpg.coupling_lambda=5"))),
]
SIM_TIME = [("--sim-time", dict(type=_positive_float, metavar="S", help=(
    "simulated time (s); default the scenario's: 10 for trot, 8 for push, compare "
    "and bench; each limit run ends 2 s after its push")))]
OUTPUT = [
    ("--json", dict(nargs="?", const="-", metavar="PATH", help=(
        "write the JSON summary to PATH (stdout without PATH)"))),
    ("--quiet", dict(action="store_true", help="no progress bar")),
]
COMMON = [*SCENARIO, *SIM_TIME, *OUTPUT]
JOBS = [("--jobs", dict(type=_positive_int, default=2, metavar="N",
                        help="local processes (default 2)"))]

PUSH_SHAPE = [
    ("--duration", dict(type=_positive_float, metavar="D",
                        help="push duration (s); default 0.2")),
    ("--direction", dict(type=_direction, metavar="left|right|DEG",
                         help=("push direction: right (towards the robot's right), left, or "
                               "degrees (0 = right, 90 = forward, 180 = left); default "
                               "right"))),
]
PUSH = [
    ("--force", dict(type=_non_negative_float, metavar="N",
                     help="push magnitude (N); default 220 (the paper's)")),
    ("--start", dict(type=_non_negative_float, metavar="S",
                     help="push start time (s); default 2.5")),
    *PUSH_SHAPE,
]
NO_REFLEX = [("--no-reflex", dict(action="store_true",
                                  help="no reflex (the 4-oscillator trot network alone)"))]
REFLEX = [*NO_REFLEX, ("--strategy", dict(choices=STRATEGIES, help=(
    "how the LM joints step (default: the scenario's, 'brace')")))]


SCHEDULER = [("--scheduler", dict(metavar="ADDRESS", help=(
    "run on a Dask distributed cluster (e.g. tcp://host:8786)")))]


def grid(forces_default: str, phases_default: str, out_default: str) -> list[Option]:
    """The grid options of sweep and map; the defaults named are the
    command's (they differ)."""
    return [
        ("--out", dict(metavar="DIR", default=None, help=(
            "output directory (results.csv, scenario.yaml, provenance.json, figures); "
            f"default ./{out_default}"))),
        ("--forces", dict(type=_values, metavar="SPEC", help=(
            f"magnitudes (N): start:stop:count or a comma list; default {forces_default}"))),
        ("--directions", dict(type=_directions, metavar="LIST", help=(
            "left, right or degrees, comma separated (default right)"))),
        ("--phases", dict(type=_phases, metavar="SPEC", help=(
            "push start phases in the gait cycle: a count N (k/N) or values in [0, 1); "
            f"default {phases_default}"))),
        ("--durations", dict(type=_values, metavar="SPEC",
                             help="push durations (s), default 0.2")),
        ("--reflex", dict(type=_reflex_settings, metavar="on,off",
                          help="reflex settings to run (default on,off)")),
        ("--strategies", dict(type=_names, metavar="LIST",
                              help=f"reflex strategies ({', '.join(STRATEGIES)})")),
        ("--replicas", dict(type=_positive_int, metavar="N", help=(
            "runs per grid point (perturbed initial state, seeded)"))),
        *JOBS,
        *SCHEDULER,
        ("--resume", dict(action="store_true", help=(
            "complete an interrupted table: run only the missing rows"))),
    ]
