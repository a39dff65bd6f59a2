"""The robustness matrix: how the controllers fare when the world or the
sensors differ from the defaults, one condition at a time.

Each named condition (``CONDITIONS``) changes one thing from the base
scenario: the sensor noise (x0, x3), the IMU latency (0, 10, 20 ms; the
default is 5), a payload (+10 %, +20 % of the robot's mass), the ground
friction (1.0, 0.6, 0.5, 0.4; the default is 0.8), the ground's slope (3, 6
deg), its roughness (1, 2 cm), the motors' effort limits (x0.8), the push's
direction (30 to 180 deg; 0 is to the robot's right, 90 forward), and the
simulator's truth in place of onboard sensing. For each condition and each
controller (``default``: the base scenario's reflex; ``paper``: the paper's
controller, faithfully; ``none``: no reflex):

* the 220 N push (the base scenario's duration) at 6 timings over a gait
  cycle, each run ``after`` seconds past its push and judged as ``push``
  judges it (recovered, upright, fell);
* optionally the robust limit (experiments/limit.py) on a ``grid`` N grid
  up to ``max_force``.

Rows (one per condition and controller) are appended to
``DIR/robustness.csv`` as they finish; ``resume`` completes a table, and a
table made under another base scenario is refused (sweep.py's provenance:
scenario.yaml, provenance.json, the scenario id in every row).
"""

from __future__ import annotations

import csv
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

from ..config import ConfigError, Scenario, dump_scenario, with_overrides
from ..metrics import outcome
from .limit import push_timings, robust_limit
from .runs import make_pool, push_scenario, run_many
from .sweep import SCENARIO_HEADER, _write_provenance, open_table, scenario_id

TABLE_FILE = "robustness.csv"
CONTROLLERS = ("default", "paper", "none")
COLUMNS = ["condition", "group", "setting", "controller", "scenario_id", "force_n",
           "timings", "recovered", "upright", "fell", "outcomes", "robust_limit_n",
           "limit_at_cap", "simulations", "wall_time_s"]


@dataclass(frozen=True)
class Condition:
    """One row group of the matrix: ``overrides`` of the base scenario (a
    callable of the base and the robot's mass, for relative settings)."""
    name: str
    group: str
    setting: str
    overrides: object

    def scenario(self, base: Scenario, mass: float) -> Scenario:
        over = self.overrides(base, mass) if callable(self.overrides) else self.overrides
        return with_overrides(base, **over) if over else base


def _noise(k):
    return lambda base, mass: {"sensing.accel_noise": k * base.sensing.accel_noise,
                               "sensing.gyro_noise": k * base.sensing.gyro_noise}


def _payload(fraction):
    return lambda base, mass: {"robot.payload_mass": round(fraction * mass, 6)}


CONDITIONS = (
    [Condition("defaults", "defaults", "-", {})]
    + [Condition(f"noise_x{k}", "sensor noise", f"x{k}", _noise(k)) for k in (0, 3)]
    + [Condition(f"latency_{ms}ms", "IMU latency", f"{ms} ms",
                 {"sensing.latency": ms / 1000.0}) for ms in (0, 10, 20)]
    + [Condition(f"payload_{p}pct", "payload", f"+{p} % of the mass", _payload(p / 100))
       for p in (10, 20)]
    + [Condition(f"friction_{mu:g}", "ground friction", f"mu = {mu:g}",
                 {"ground.friction": mu}) for mu in (1.0, 0.6, 0.5, 0.4)]
    + [Condition(f"slope_{d}deg", "slope", f"{d} deg", {"ground.slope_deg": float(d)})
       for d in (3, 6)]
    + [Condition(f"rough_{cm}cm", "roughness", f"{cm} cm", {"ground.roughness": cm / 100})
       for cm in (1, 2)]
    + [Condition("effort_0.8", "effort limits", "x0.8", {"robot.effort_scale": 0.8})]
    + [Condition(f"push_{d}deg", "push direction", f"{d} deg",
                 {"push.direction_deg": float(d)}) for d in range(30, 181, 30)]
    + [Condition("truth", "sensing", "the simulator's truth", {"sensing.mode": "truth"})]
)
BY_NAME = {c.name: c for c in CONDITIONS}


def select(names: str | None) -> list[Condition]:
    """The conditions named (comma list of names or groups), all by default."""
    if not names:
        return list(CONDITIONS)
    chosen = []
    for word in (w.strip() for w in names.split(",") if w.strip()):
        hits = [c for c in CONDITIONS if word in (c.name, c.group)]
        if not hits:
            raise ConfigError(f"--conditions: {word!r} is neither a condition nor a "
                              f"group; conditions: {', '.join(BY_NAME)}")
        chosen += [c for c in hits if c not in chosen]
    return chosen


def controller_scenario(scenario: Scenario, controller: str) -> Scenario:
    if controller == "none":
        return with_overrides(scenario, **{"reflex.enabled": False})
    if controller == "paper":
        return with_overrides(scenario, **{"reflex.enabled": True,
                                           "reflex.strategy": "paper"})
    return scenario


def robot_mass(base: Scenario) -> float:
    from pydrake.systems.framework import DiagramBuilder
    from ..systems.model import make_runner
    return make_runner(DiagramBuilder(), base, world=False)[3].total_mass


def run_robustness(base: Scenario, out_dir: str | Path, *, conditions=None,
                   controllers=CONTROLLERS, force: float = 220.0, timings: int = 6,
                   after: float = 5.5, limits: bool = True, grid: float = 20.0,
                   max_force: float = 400.0, resume: bool = False, jobs: int = 1,
                   scheduler: str | None = None, progress=None) -> dict:
    """Runs the matrix into ``out_dir`` (module docstring); returns the rows
    and the files."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / TABLE_FILE
    existing = open_table(base, path, lambda: _read(path), lambda rows: _rewrite(path, rows),
                          resume)
    scenario_file = out_dir / "scenario.yaml"
    scenario_file.write_text(SCENARIO_HEADER.replace("sweep table", "robustness table")
                             + dump_scenario(base))
    _write_provenance(out_dir, base)
    done = {(r["condition"], r["controller"]) for r in existing}
    conditions = list(conditions or CONDITIONS)
    mass = robot_mass(base)
    sid = scenario_id(base)
    todo = [(c, k) for c in conditions for k in controllers if (c.name, k) not in done]
    pool = make_pool(jobs, scheduler)
    wall0 = time.perf_counter()
    simulations = 0
    try:
        for condition, controller in todo:
            t0 = time.perf_counter()
            scenario = controller_scenario(condition.scenario(base, mass), controller)
            starts = push_timings(scenario, timings)
            runs = [push_scenario(scenario, magnitude=force, start=t, after=after)
                    for t in starts]
            words = [outcome(s) for s in run_many(runs, jobs=jobs, pool=pool,
                                                  progress=progress)]
            row = dict(condition=condition.name, group=condition.group,
                       setting=condition.setting, controller=controller, scenario_id=sid,
                       force_n=force, timings=len(starts),
                       recovered=words.count("recovered"), upright=words.count("upright"),
                       fell=words.count("fell") + words.count("diverged")
                       + words.count("error"),
                       outcomes="".join(w[0].upper() for w in words),
                       robust_limit_n="", limit_at_cap="", simulations=len(runs))
            if limits:
                lim = robust_limit(scenario, timings=starts, grid=grid,
                                   resolution=grid / 2, max_force=max_force, jobs=jobs,
                                   pool=pool, progress=progress)
                row.update(robust_limit_n=lim["max_force"],
                           limit_at_cap=lim["grid_limit"] >= max_force - 1e-9,
                           simulations=len(runs) + lim["simulations"])
            row["wall_time_s"] = round(time.perf_counter() - t0, 1)
            simulations += row["simulations"]
            _append(path, row)
    finally:
        if pool is not None:
            pool.shutdown()
    wall = time.perf_counter() - wall0
    rows = _read(path)
    return dict(results=str(path), rows=rows, new_rows=len(todo),
                skipped=len(done), scenario=str(scenario_file), simulations=simulations,
                wall_time=wall, runs_per_minute=60.0 * simulations / wall if simulations else None)


def _read(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames != COLUMNS:
            raise ConfigError(f"{path}: not a robustness table of this version; use "
                              "another --out")
        rows, seen = [], set()
        for row in reader:
            key = (row.get("condition"), row.get("controller"))
            if None in row or any(v is None for v in row.values()) or key in seen:
                continue                                  # a torn line, a repeat
            seen.add(key)
            rows.append(row)
    return rows


def _rewrite(path: Path, rows: list[dict]) -> None:
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    os.replace(tmp, path)


def _append(path: Path, row: dict) -> None:
    new = not path.is_file() or path.stat().st_size == 0
    with open(path, "a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        if new:
            writer.writeheader()
        writer.writerow({k: row.get(k, "") for k in COLUMNS})
        f.flush()
        os.fsync(f.fileno())


def heat_map(rows: list[dict], path: str | Path, *, force: float = 220.0) -> str:
    """The matrix as a picture: per condition (rows) and controller
    (columns), the 220 N pushes recovered of the timings, and the robust
    limit where measured."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    names = list(dict.fromkeys(r["condition"] for r in rows))
    label = {r["condition"]: (r["group"] if r["group"] == r["setting"] or r["setting"] == "-"
                              else f"{r['group']}: {r['setting']}") for r in rows}
    ctrls = [c for c in CONTROLLERS if any(r["controller"] == c for r in rows)]
    cell = {(r["condition"], r["controller"]): r for r in rows}
    frac = np.full((len(names), len(ctrls)), np.nan)
    limit = np.full((len(names), len(ctrls)), np.nan)
    for i, n in enumerate(names):
        for j, c in enumerate(ctrls):
            r = cell.get((n, c))
            if r:
                frac[i, j] = float(r["recovered"]) / float(r["timings"])
                if r["robust_limit_n"] not in ("", None):
                    limit[i, j] = float(r["robust_limit_n"])
    has_limits = bool(np.isfinite(limit).any())
    fig, axes = plt.subplots(1, 2 if has_limits else 1, figsize=(
        9.5 if has_limits else 6.0, 0.36 * len(names) + 1.8), squeeze=False)
    panels = [(axes[0, 0], frac, f"{force:g} N pushes recovered (fraction of timings)",
               "RdYlGn", 0.0, 1.0)]
    if has_limits:
        panels.append((axes[0, 1], limit, "robust limit (N)", "viridis", 0.0,
                       float(np.nanmax(limit))))
    for ax, data, title, cmap, lo, hi in panels:
        im = ax.imshow(data, cmap=cmap, vmin=lo, vmax=hi, aspect="auto")
        ax.set_xticks(range(len(ctrls)), ctrls)
        ax.set_yticks(range(len(names)), [label[n] for n in names])
        ax.set_title(title, fontsize=10)
        for i in range(len(names)):
            for j in range(len(ctrls)):
                v = data[i, j]
                if np.isfinite(v):
                    r = cell[(names[i], ctrls[j])]
                    text = (f"{r['recovered']}/{r['timings']}" if data is frac
                            else f"{v:.0f}{'+' if r['limit_at_cap'] == 'True' else ''}")
                    ax.text(j, i, text, ha="center", va="center", fontsize=8,
                            color="black")
        fig.colorbar(im, ax=ax, shrink=0.6)
    fig.suptitle("Robustness: one condition changed at a time from the defaults",
                 fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return str(path)


def write_outputs(result: dict, out_dir: str | Path, *, force: float) -> dict:
    out_dir = Path(out_dir)
    files = {"table": result["results"]}
    if result["rows"]:
        files["heat_map"] = heat_map(result["rows"], out_dir / "robustness.png", force=force)
    (out_dir / "robustness.json").write_text(json.dumps(result["rows"], indent=2) + "\n")
    files["json"] = str(out_dir / "robustness.json")
    return files
