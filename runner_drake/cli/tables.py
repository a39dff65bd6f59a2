"""What the commands print: the JSON summary, the headline (the summary keys
a command shows on the terminal) and the comparison table."""

from __future__ import annotations

import json
from pathlib import Path

TROT_HEADLINE = ["engine", "robot", "fell", "fall_time", "sim_time", "wall_time", "compile_time", "real_time_factor",
                 "gait_frequency_hz", "forward_speed", "expected_forward_speed",
                 "peak_filtered_lateral_acc", "roll_deg", "pitch_deg", "yaw_drift_deg",
                 "reflex_firings"]
PUSH_HEADLINE = ["engine", "robot", "push_force", "push_g", "push_direction_deg", "push_start",
                 "push_duration",
                 "push_impulse", "push_point", "fell", "fall_time", "recovered", "peak_filtered_lateral_acc",
                 "reflex_on_time", "reflex_fired_by", "reflex_off_time", "lateral_steps", "roll_deg",
                 "pitch_deg", "lateral_travel_m", "compile_time", "real_time_factor"]
LIMIT_HEADLINE = ["engine", "robot", "protocol", "push_point", "duration", "max_force",
                  "max_force_g", "max_impulse", "at_cap",
                  "grid_limit", "simulations", "per_timing_limits", "peak_joint_speed_ratio",
                  "peak_joint_speed_joint",
                  "reflex_enabled", "strategy", "wall_time", "runs_per_minute"]
BENCH_HEADLINE = ["trot_rtf", "push_rtf", "plant_only_rtf", "mujoco_push_rtf",
                  "mujoco_plant_only_rtf", "mujoco_over_drake_push",
                  "mujoco_over_drake_plant_only", "overhead_ratio",
                  "idle_controller_overhead_ratio", "compiled_floor_ratio",
                  "callback_floor_ratio", "time_step", "contact_approximation", "repeats"]
SWEEP_HEADLINE = ["results", "total", "done", "new_runs", "skipped", "outcomes",
                  "runs_per_minute"]
MAP_HEADLINE = ["figure", "results", "robust_limits", "tipping_force_narrow",
                "tipping_force_spread", "tipping_force_spread_crouched", "done",
                "runs_per_minute"]

# The unit of each headline key; "" for counts, words and flags.
UNITS = {
    "engine": "", "robot": "", "push_g": "g", "max_force_g": "g", "fell": "", "fall_time": "s", "sim_time": "s", "wall_time": "s", "compile_time": "s", "real_time_factor": "x",
    "gait_frequency_hz": "Hz", "forward_speed": "m/s", "expected_forward_speed": "m/s",
    "peak_filtered_lateral_acc": "m/s^2", "roll_deg": "deg", "pitch_deg": "deg",
    "yaw_drift_deg": "deg", "reflex_firings": "", "push_force": "N",
    "push_direction_deg": "deg", "push_start": "s", "push_duration": "s", "recovered": "",
    "reflex_on_time": "s", "reflex_fired_by": "", "reflex_off_time": "s",
    "lateral_steps": "", "max_force": "N", "grid_limit": "N", "simulations": "",
    "per_timing_limits": "N", "reflex_enabled": "", "strategy": "", "trot_rtf": "x",
    "push_rtf": "x", "plant_only_rtf": "x", "overhead_ratio": "", "mujoco_push_rtf": "x",
    "mujoco_plant_only_rtf": "x", "mujoco_over_drake_push": "x",
    "mujoco_over_drake_plant_only": "x", "acc_threshold": "m/s^2",
    "idle_controller_overhead_ratio": "", "compiled_floor_ratio": "", "callback_floor_ratio": "", "time_step": "s", "contact_approximation": "",
    "repeats": "", "runs_per_minute": "/min", "results": "", "total": "", "done": "", "new_runs": "", "skipped": "",
    "outcomes": "", "figure": "", "robust_limits": "", "tipping_force_narrow": "N",
    "tipping_force_spread": "N", "tipping_force_spread_crouched": "N",
    "lateral_travel_m": "m", "push_impulse": "N s", "max_impulse": "N s", "duration": "s",
    "protocol": "", "at_cap": "", "push_point": "", "push_height_m": "m",
    "peak_joint_speed_ratio": "x rated", "peak_joint_speed_joint": "",
}

COMPARE_COLUMNS = [("controller", "controller"), ("fell", "fell"), ("fall_time", "fall t (s)"),
                   ("recovered", "recovered"),
                   ("peak_filtered_lateral_acc", "peak acc (m/s^2)"),
                   ("reflex_on_time", "reflex on (s)"), ("reflex_off_time", "reflex off (s)"),
                   ("lateral_steps", "steps"), ("roll_deg", "roll (deg)"),
                   ("pitch_deg", "pitch (deg)"), ("lateral_travel_m", "travel (m)")]


def _fmt(v) -> str:
    """One table cell."""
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
    """``rows`` in aligned ``columns`` of (key, heading)."""
    widths = [max(len(h), *(len(_fmt(r.get(k))) for r in rows)) for k, h in columns]
    print("  ".join(h.ljust(w) for (_, h), w in zip(columns, widths)))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print("  ".join(_fmt(r.get(k)).ljust(w) for (k, _), w in zip(columns, widths)))


def write_json(data, args) -> bool:
    """``data`` as JSON to the --json file, or to stdout for a bare --json;
    whether it went to stdout."""
    if not args.json:
        return False
    text = json.dumps(data, indent=2)
    if args.json == "-":
        print(text)
        return True
    Path(args.json).write_text(text + "\n")
    return False


def headline_value(v) -> str:
    """A headline value: floats to 4 significant digits (times to the ms),
    lists and dicts of them, None as "-"."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return f"{v:.4g}" if abs(v) < 1e4 else f"{v:.0f}"
    if isinstance(v, list):
        return "[" + ", ".join(headline_value(u) for u in v) + "]"
    if isinstance(v, dict):
        return ", ".join(f"{k}: {headline_value(u)}" for k, u in v.items())
    return str(v)


def _emit(summary: dict, args, headline: list[str]) -> None:
    """The summary as --json asks, and its ``headline`` keys unless the JSON
    went to stdout."""
    if not write_json(summary, args):
        for key in headline:
            value = headline_value(summary.get(key))
            if key == "recovered" and summary.get(key) is None and summary.get("recovery_note"):
                value = f"not judged: {summary['recovery_note']}"
            unit = UNITS.get(key, "")
            if unit and value != "-" and not value.startswith("not judged"):
                value = f"{value} {unit}"
            print(f"{key:28s} {value}")
