"""Sweeps: a grid of push experiments, one results row per run, appended as
each run finishes.

The grid (``SweepConfig``) is the product of push magnitudes, directions,
start phases within the gait cycle, durations, reflex on/off and strategies,
``replicas`` times. Every run has a stable ``run_id`` made of its
parameters, so ``resume`` skips the runs already in the table: an
interrupted sweep loses at most the runs in flight, and rerunning it never
duplicates a row. A run that raises or diverges is a row too (``status``
error / diverged) and the sweep goes on.

Engines: in-process (``jobs=1``), local processes (``jobs > 1``), or a Dask
distributed cluster (``scheduler`` = its address, e.g. ``tcp://host:8786``):
the same function runs each grid point, so the rows are the same whichever
engine ran them (only the timing columns differ).

Provenance: every row carries the ``scenario_id`` of the scenario it ran
(:func:`scenario_id`: every field but the grid's lists), and the table's
folder keeps that scenario as ``scenario.yaml`` and its id with the package
and Drake versions as ``provenance.json``. A resume under another
scenario is refused, naming the fields that differ, so a table never mixes
results of two scenarios; extending the grid (more forces, phases, ...)
keeps the scenario and resumes.
"""

from __future__ import annotations

import csv
import hashlib
import itertools
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import (ConfigError, Scenario, dump_scenario, flat_raw, load_scenario,
                      parse_scalar, to_raw, with_overrides)
from ..metrics import outcome
from .runs import make_pool, prefix_affinity, push_scenario, summary_of

RESULTS_FILE = "results.csv"

#: Columns that describe a run (its grid point, and the scenario it ran in).
PARAM_COLUMNS = ["run_id", "scenario_id", "force", "direction_deg", "phase", "start",
                 "duration", "reflex", "strategy", "replica"]
#: Summary columns; the last three are timings (they differ run to run).
METRIC_COLUMNS = ["status", "error", "fell", "fall_time", "recovered",
                  "max_abs_roll_deg", "roll_min_deg", "roll_max_deg",
                  "pitch_min_deg", "pitch_max_deg", "peak_filtered_lateral_acc",
                  "reflex_on_time", "reflex_off_time", "reflex_firings",
                  "lateral_steps", "sim_time"]
TIMING_COLUMNS = ["wall_time", "real_time_factor", "engine"]
COLUMNS = PARAM_COLUMNS + METRIC_COLUMNS + TIMING_COLUMNS


@dataclass(frozen=True)
class RunSpec:
    """One grid point."""
    force: float
    direction_deg: float
    phase: float
    duration: float
    reflex: bool
    strategy: str
    replica: int

    @property
    def run_id(self) -> str:
        strategy = self.strategy if self.reflex else "none"
        return (f"F{self.force:g}_dir{self.direction_deg:g}_ph{self.phase:g}_"
                f"d{self.duration:g}_{strategy}_r{self.replica}")

    def scenario(self, base: Scenario, after: float, noise: float = 0.0) -> Scenario:
        start = base.push.start + self.phase * base.cpg.gait_period
        s = push_scenario(base, magnitude=self.force, start=start, duration=self.duration,
                          direction_deg=self.direction_deg, reflex=self.reflex,
                          strategy=self.strategy if self.reflex else None, after=after)
        if self.replica > 0 and noise > 0.0:
            rng = np.random.default_rng(self.replica)
            x0 = np.asarray(s.cpg.initial_state) + rng.normal(scale=noise, size=8)
            s = with_overrides(s, **{"cpg.initial_state": [float(v) for v in x0]})
        return s


#: The sweep fields that only choose grid points: changing them changes which
#: runs a table holds, not what any run is.
GRID_FIELDS = ("forces", "directions_deg", "phases", "durations", "reflex", "strategies",
               "replicas")


def provenance_fields(scenario: Scenario) -> dict:
    """dotted name -> value of every field that shapes a run (all but the
    grid's lists)."""
    fields = flat_raw(to_raw(scenario))
    for name in GRID_FIELDS:
        fields.pop(f"sweep.{name}")
    return fields


def scenario_id(scenario: Scenario) -> str:
    """A short digest of :func:`provenance_fields` ("s" and 12 hex digits,
    never read back as a number): equal for two scenarios whose runs are the
    same."""
    text = repr(sorted(provenance_fields(scenario).items()))
    return "s" + hashlib.sha256(text.encode()).hexdigest()[:12]


def grid(scenario: Scenario) -> list[RunSpec]:
    """The runs of ``scenario.sweep``, in a fixed order."""
    sw = scenario.sweep
    strategies = sw.strategies or [scenario.reflex.strategy]
    specs = []
    for force, direction, phase, duration, reflex, replica in itertools.product(
            sw.forces, sw.directions_deg, sw.phases, sw.durations, sw.reflex,
            range(sw.replicas)):
        for strategy in (strategies if reflex else [scenario.reflex.strategy]):
            specs.append(RunSpec(float(force), float(direction), float(phase),
                                 float(duration), bool(reflex), strategy, replica))
    return specs


def run_row(base: Scenario, spec: RunSpec, engine: str = "local") -> dict:
    """Simulates one grid point and returns its results row."""
    sw = base.sweep
    scenario = spec.scenario(base, sw.after, sw.replica_noise)
    summary = summary_of(scenario)
    row = dict(run_id=spec.run_id, scenario_id=scenario_id(base), force=spec.force,
               direction_deg=spec.direction_deg, phase=spec.phase,
               start=scenario.push.start, duration=spec.duration,
               reflex=spec.reflex, strategy=spec.strategy if spec.reflex else "",
               replica=spec.replica, engine=engine)
    if summary.get("error"):
        row.update(status="error", error=summary["error"])
        return row
    roll = summary.get("roll_deg") or [math.nan, math.nan]
    pitch = summary.get("pitch_deg") or [math.nan, math.nan]
    row.update(
        status=outcome(summary), error=summary.get("diverged_reason") or "",
        fell=summary.get("fell"), fall_time=summary.get("fall_time"),
        recovered=summary.get("recovered"),
        max_abs_roll_deg=max(abs(roll[0]), abs(roll[1])),
        roll_min_deg=roll[0], roll_max_deg=roll[1],
        pitch_min_deg=pitch[0], pitch_max_deg=pitch[1],
        peak_filtered_lateral_acc=summary.get("peak_filtered_lateral_acc"),
        reflex_on_time=summary.get("reflex_on_time"),
        reflex_off_time=summary.get("reflex_off_time"),
        reflex_firings=summary.get("reflex_firings"),
        lateral_steps=summary.get("lateral_steps"),
        sim_time=summary.get("sim_time"),
        wall_time=summary.get("wall_time"),
        real_time_factor=summary.get("real_time_factor"))
    return row


class ResultsTable:
    """The CSV results table: one row per run, appended and flushed as each
    run finishes."""

    def __init__(self, path: str | Path):
        self.path = Path(path)

    def read(self) -> list[dict]:
        """The complete rows (a torn last line from a killed writer is dropped)."""
        if not self.path.is_file():
            return []
        with open(self.path, newline="") as f:
            reader = csv.DictReader(f)
            if reader.fieldnames != COLUMNS:
                raise ConfigError(
                    f"{self.path}: not a results table of this version (columns "
                    f"{reader.fieldnames}); use another --out directory")
            rows, seen = [], set()
            for row in reader:
                if None in row or any(v is None for v in row.values()) or not row["run_id"]:
                    continue                       # torn line
                if row["run_id"] in seen:
                    continue
                seen.add(row["run_id"])
                rows.append(row)
        return rows

    def rewrite(self, rows: list[dict]) -> None:
        tmp = self.path.with_suffix(".tmp")
        with open(tmp, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=COLUMNS)
            writer.writeheader()
            writer.writerows(rows)
        os.replace(tmp, self.path)

    def append(self, row: dict) -> None:
        new = not self.path.is_file() or self.path.stat().st_size == 0
        with open(self.path, "a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=COLUMNS)
            if new:
                writer.writeheader()
            writer.writerow({k: _cell(row.get(k)) for k in COLUMNS})
            f.flush()
            os.fsync(f.fileno())


def _cell(value):
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return value


def run_sweep(base: Scenario, out_dir: str | Path, *, resume: bool = False,
              jobs: int = 1, scheduler: str | None = None, progress=None,
              limit: int | None = None) -> dict:
    """Runs the grid of ``base.sweep`` into ``out_dir/results.csv``.

    ``resume`` keeps the rows already there and runs only the missing grid
    points; without it an existing table is an error (nothing is
    overwritten by accident). ``limit`` stops after that many new runs (for
    tests of interruption). ``progress(done, total)`` is called as rows land.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    table = ResultsTable(out_dir / RESULTS_FILE)
    existing = open_table(base, table.path, table.read, table.rewrite, resume)
    scenario_file = out_dir / "scenario.yaml"
    done = {r["run_id"] for r in existing}
    specs = [s for s in grid(base) if s.run_id not in done]
    total = len(done) + len(specs)
    if limit is not None:
        specs = specs[:limit]
    if progress:
        progress(len(done), total)
    count = len(done)
    scenario_file.write_text(SCENARIO_HEADER + dump_scenario(base))
    _write_provenance(out_dir, base)
    wall0 = time.perf_counter()
    for row in _execute(base, specs, jobs=jobs, scheduler=scheduler):
        table.append(row)
        count += 1
        if progress:
            progress(count, total)
    outcomes = {}
    for row in table.read():
        outcomes[row["status"]] = outcomes.get(row["status"], 0) + 1
    wall = time.perf_counter() - wall0
    return dict(results=str(table.path), total=total, done=count,
                new_runs=len(specs), skipped=len(done), outcomes=outcomes,
                wall_time=wall, runs_per_minute=(60.0 * len(specs) / wall if specs else None),
                scenario=str(scenario_file))


def open_table(base: Scenario, path: Path, read, rewrite, resume: bool) -> list[dict]:
    """The rows already in the table at ``path`` (``read()``), checked: rows
    without ``resume`` are an error (nothing is overwritten by accident),
    rows of another scenario are refused (naming the fields that differ,
    from the folder's scenario.yaml); on resume the table is rewritten
    (``rewrite(rows)``) without a torn last line."""
    existing = read() if path.is_file() else []
    if existing and not resume:
        raise ConfigError(f"{path} already has {len(existing)} rows: pass "
                          "--resume to complete it, or choose another --out")
    if existing:
        _check_same_scenario(base, existing, path.parent / "scenario.yaml")
    if resume and path.is_file():
        rewrite(existing)
    return existing


PROVENANCE_FILE = "provenance.json"
#: The comment that opens a table's scenario.yaml.
SCENARIO_HEADER = (
    "# The base scenario of this sweep table. Each run takes it and sets, from its\n"
    "# grid point (the run_id): push.enabled (true), push.magnitude, push.duration,\n"
    "# push.direction_deg, push.start (push.start + phase x the gait period),\n"
    "# reflex.enabled and reflex.strategy, and simulation.sim_time (sweep.after\n"
    "# seconds past the push).\n")


def provenance(base: Scenario) -> dict:
    """What made a table: the scenario's id and the versions of this
    package and of Drake."""
    from importlib import metadata
    import pydrake

    def version(name):
        try:
            return metadata.version(name)
        except metadata.PackageNotFoundError:
            return None

    return dict(scenario_id=scenario_id(base), scenario_file="scenario.yaml",
                runner_drake=version("runner-drake"),
                drake=version("drake") or getattr(pydrake, "__version__", None))


def _write_provenance(out_dir: Path, base: Scenario) -> None:
    (out_dir / PROVENANCE_FILE).write_text(json.dumps(provenance(base), indent=2) + "\n")


def _check_same_scenario(base: Scenario, rows: list[dict], scenario_file: Path) -> None:
    """Refuses to add runs of ``base`` to a table made under another
    scenario, naming the fields that differ (from the folder's
    scenario.yaml)."""
    here = scenario_id(base)
    others = {r["scenario_id"] for r in rows} - {here}
    if not others:
        return
    differ = []
    if scenario_file.is_file():
        then = provenance_fields(load_scenario(scenario_file))
        now = provenance_fields(base)
        differ = [f"{k} = {then.get(k)!r} there, {now.get(k)!r} now"
                  for k in sorted(set(then) | set(now)) if then.get(k) != now.get(k)]
    detail = "; ".join(differ[:6]) + (" ..." if len(differ) > 6 else "")
    raise ConfigError(
        f"{scenario_file.parent / RESULTS_FILE} holds rows of another scenario"
        + (f" ({detail})" if detail else "")
        + ": results of two scenarios are never mixed; choose another --out")


def _execute(base, specs, *, jobs, scheduler):
    """Yields result rows as runs finish, on the chosen engine."""
    if not specs:
        return
    if scheduler:
        from distributed import Client, as_completed as dask_completed
        with Client(scheduler) as client:
            futures = [client.submit(run_row, base, s, "dask", pure=False) for s in specs]
            for f in dask_completed(futures):
                yield f.result()
        return
    if jobs <= 1:
        for s in specs:
            yield run_row(base, s, "local")
        return
    pool = make_pool(jobs)
    sw = base.sweep
    try:
        for _, row in pool.map_unordered(
                _local_row, [(base, s) for s in specs],
                affinity=lambda task: prefix_affinity(
                    task[1].scenario(task[0], sw.after, sw.replica_noise))):
            yield row
    finally:
        pool.shutdown(cancel_futures=True)


def _local_row(task) -> dict:
    """run_row of a (base, spec) pair on a local worker."""
    base, spec = task
    return run_row(base, spec, "local")


def parse_values(text: str, *, integer: bool = False) -> list[float]:
    """``start:stop:count`` (inclusive, evenly spaced) or a comma list."""
    text = text.strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
            if count < 1:
                raise ValueError
            values = list(np.linspace(start, stop, count))
        else:
            values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ConfigError(f"{text!r} is not a list of values: use start:stop:count "
                          "(e.g. 50:340:11) or a comma list (e.g. 100,150)") from None
    if not values or not all(math.isfinite(v) for v in values):
        raise ConfigError(f"{text!r}: values must be finite numbers")
    return [round(float(v), 9) for v in values]


def parse_phases(text: str) -> list[float]:
    """A count N (N phases k/N over one gait cycle) or values in [0, 1)."""
    text = text.strip()
    if text.isdigit():
        n = int(text)
        if n < 1:
            raise ConfigError("--phases must be a positive count or values in [0, 1)")
        return [k / n for k in range(n)]
    return parse_values(text)


def load_rows(path: str | Path) -> list[dict]:
    """The results table as typed rows (numbers, booleans, None)."""
    rows = ResultsTable(path).read()
    return [{k: _typed(v) for k, v in r.items()} for r in rows]


def _typed(v: str):
    """A CSV cell back to its value: empty is None, else as parse_scalar."""
    return None if v == "" else parse_scalar(v)
