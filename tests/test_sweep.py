"""Sweeps: the grid, the results table, resume after a kill, and the Dask
engine against the local one."""

import os
import signal
import subprocess
import sys

import pytest

from runner_drake.config import ConfigError, Scenario, with_overrides
from runner_drake.experiments.sweep import (COLUMNS, TIMING_COLUMNS, ResultsTable,
                                            grid, load_rows, parse_phases,
                                            parse_values, run_sweep)

# Short runs: the push comes at 0.5 s and the run ends 0.3 s after it.
SHORT = ["--set", "push.start=0.5", "--set", "sweep.after=0.3"]


def short_base(**over):
    return with_overrides(Scenario(), **{"push.start": 0.5, "sweep.after": 0.3, **over})


def test_value_parsing():
    assert parse_values("50:340:11") == [50.0 + 29.0 * k for k in range(11)]
    assert parse_values("100, 150") == [100.0, 150.0]
    assert parse_phases("4") == [0.0, 0.25, 0.5, 0.75]
    for bad in ("50:340", "a,b", "1:2:0", "nan"):
        with pytest.raises(ConfigError):
            parse_values(bad)


def test_grid_is_the_product_with_stable_ids():
    s = with_overrides(Scenario(), **{
        "sweep.forces": [100.0, 200.0], "sweep.phases": [0.0, 0.5],
        "sweep.reflex": [True, False], "sweep.strategies": ["paper", "brace"]})
    specs = grid(s)
    # 2 forces x 2 phases x (2 strategies with the reflex + 1 without).
    assert len(specs) == 2 * 2 * 3
    ids = [r.run_id for r in specs]
    assert len(set(ids)) == len(ids)
    assert ids == [r.run_id for r in grid(s)]
    half = [r for r in specs if r.phase == 0.5][0]
    scen = half.scenario(s, after=1.0)
    assert scen.push.start == pytest.approx(2.5 + 0.5 * s.cpg.gait_period)
    assert scen.simulation.sim_time == pytest.approx(scen.push.start + 0.2 + 1.0)


def test_existing_table_needs_resume(tmp_path):
    base = short_base(**{"sweep.forces": [60.0], "sweep.reflex": [False]})
    run_sweep(base, tmp_path)
    with pytest.raises(ConfigError, match="--resume"):
        run_sweep(base, tmp_path)
    out = run_sweep(base, tmp_path, resume=True)
    assert out["new_runs"] == 0 and out["done"] == 1
    assert sum(out["outcomes"].values()) == 1                 # counts of the statuses
    assert set(out["outcomes"]) <= {"recovered", "upright", "fell", "diverged", "error"}


def test_a_failing_run_is_a_row_and_the_sweep_goes_on(tmp_path, monkeypatch):
    import runner_drake.experiments.sweep as sweep

    real = sweep.summary_of

    def flaky(scenario):
        if scenario.push.magnitude == 70.0:
            return {"error": "RuntimeError: injected", "fell": None}
        return real(scenario)

    monkeypatch.setattr(sweep, "summary_of", flaky)
    base = short_base(**{"sweep.forces": [60.0, 70.0], "sweep.reflex": [False]})
    run_sweep(base, tmp_path)
    rows = {r["force"]: r for r in load_rows(tmp_path / "results.csv")}
    assert rows[70.0]["status"] == "error" and "injected" in rows[70.0]["error"]
    assert rows[60.0]["status"] in ("upright", "recovered", "fell")


def test_torn_last_line_is_dropped_on_resume(tmp_path):
    base = short_base(**{"sweep.forces": [60.0, 65.0], "sweep.reflex": [False]})
    run_sweep(base, tmp_path, limit=1)
    path = tmp_path / "results.csv"
    with open(path, "a") as f:
        f.write("F65_dir0_ph0_d0.2_none_r0,65.0,0.0")     # a killed writer's half row
    run_sweep(base, tmp_path, resume=True)
    rows = load_rows(path)
    assert sorted(r["force"] for r in rows) == [60.0, 65.0]
    assert all(r["status"] for r in rows)


def _cli(*args):
    return [sys.executable, "-m", "runner_drake.cli", "sweep", *args]


# A sweep that SIGKILLs itself the moment its third row is on disk: the kill
# lands mid-sweep, at a known row, whatever the machine's speed.
KILLED_AFTER_3_ROWS = """
import os, signal, sys
from runner_drake.experiments import sweep
append = sweep.ResultsTable.append
def append_then_die(self, row):
    append(self, row)
    if len(self.read()) == 3:
        os.kill(os.getpid(), signal.SIGKILL)
sweep.ResultsTable.append = append_then_die
from runner_drake.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_fig24_grid_killed_midway_then_resumed(tmp_path):
    """runner-drake sweep --forces 50:340:11: 11 rows per reflex setting;
    SIGKILL after the third row, --resume completes it, nothing lost or
    doubled."""
    out = tmp_path / "fig24"
    args = ["--forces", "50:340:11", "--out", str(out), "--quiet", *SHORT]
    # One process, so rows land one at a time.
    killed = subprocess.run([sys.executable, "-c", KILLED_AFTER_3_ROWS, "sweep", *args,
                             "--jobs", "1"], capture_output=True, text=True, timeout=600)
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    path = out / "results.csv"
    before = {r["run_id"]: r for r in ResultsTable(path).read()}
    assert len(before) == 3
    done = subprocess.run(_cli(*args, "--jobs", "2", "--resume"), capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    rows = ResultsTable(path).read()
    ids = [r["run_id"] for r in rows]
    assert len(ids) == len(set(ids)) == 22
    for reflex in ("True", "False"):
        forces = sorted(float(r["force"]) for r in rows if r["reflex"] == reflex)
        assert forces == [50.0 + 29.0 * k for k in range(11)]
    for run_id, row in before.items():           # rows written before the kill kept
        assert next(r for r in rows if r["run_id"] == run_id) == row
    with open(path) as f:
        assert f.readline().strip().split(",") == COLUMNS


def test_dask_cluster_gives_the_local_rows(tmp_path):
    distributed = pytest.importorskip("distributed")
    base = short_base(**{"sweep.forces": [60.0, 160.0], "sweep.reflex": [True, False]})
    run_sweep(base, tmp_path / "local", jobs=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        run_sweep(base, tmp_path / "dask", scheduler=cluster.scheduler_address)

    def rows(d):
        out = {}
        for r in load_rows(tmp_path / d / "results.csv"):
            out[r["run_id"]] = {k: v for k, v in r.items() if k not in TIMING_COLUMNS}
        return out

    local, dask = rows("local"), rows("dask")
    assert len(local) == 4
    assert dask == local


def test_a_resume_under_another_scenario_is_refused_naming_the_fields(tmp_path):
    """Rows carry the scenario they ran; a table never mixes two scenarios,
    and extending the grid of the same scenario resumes."""
    from runner_drake.experiments.sweep import scenario_id
    base = short_base(**{"sweep.forces": [60.0], "sweep.reflex": [False]})
    run_sweep(base, tmp_path)
    rows = load_rows(tmp_path / "results.csv")
    assert [r["scenario_id"] for r in rows] == [scenario_id(base)]
    import json
    from importlib import metadata
    stored = json.loads((tmp_path / "provenance.json").read_text())
    assert stored["scenario_id"] == scenario_id(base)
    assert stored["drake"] == metadata.version("drake")
    assert stored["runner_drake"] == metadata.version("runner-drake")
    other = with_overrides(base, **{"ground.friction": 0.3, "cpg.coupling_lambda": 5.0})
    with pytest.raises(ConfigError, match=r"another scenario.*cpg\.coupling_lambda = 4\.0 "
                                          r"there, 5\.0 now.*ground\.friction"):
        run_sweep(other, tmp_path, resume=True)
    assert len(load_rows(tmp_path / "results.csv")) == 1        # nothing was added
    wider = with_overrides(base, **{"sweep.forces": [60.0, 70.0]})
    assert scenario_id(wider) == scenario_id(base)
    out = run_sweep(wider, tmp_path, resume=True)
    assert (out["skipped"], out["new_runs"]) == (1, 1)


def test_the_cli_refuses_a_resume_under_another_scenario(tmp_path):
    cmd = [sys.executable, "-m", "runner_drake.cli", "sweep", "--out", str(tmp_path),
           "--forces", "60", "--reflex", "off", "--quiet", *SHORT]
    assert subprocess.run(cmd, capture_output=True, text=True).returncode == 0
    done = subprocess.run([*cmd, "--resume", "--set", "ground.friction=0.3"],
                          capture_output=True, text=True)
    assert done.returncode == 2
    assert "another scenario" in done.stderr and "ground.friction" in done.stderr
    assert "Traceback" not in done.stderr


def test_the_saved_scenario_says_what_each_run_sets_and_loads_back(tmp_path):
    from runner_drake.config import load_scenario
    base = short_base(**{"sweep.forces": [60.0], "sweep.reflex": [False]})
    run_sweep(base, tmp_path)
    text = (tmp_path / "scenario.yaml").read_text()
    assert text.startswith("# The base scenario of this sweep table")
    assert "push.enabled (true)" in text
    assert load_scenario(tmp_path / "scenario.yaml") == base
