"""The robustness matrix (experiments/robustness.py): its conditions, its
table (rows, resume, provenance) on stubbed runs, and the command."""

import csv
import re
import subprocess
import sys

import pytest

from runner_drake.config import ConfigError, Scenario, flat_raw, to_raw, validate, with_overrides
from runner_drake.experiments import robustness as R


def test_each_condition_changes_only_what_it_names():
    base = Scenario()
    before = flat_raw(to_raw(base))
    for c in R.CONDITIONS:
        s = c.scenario(base, 22.0)
        validate(s)
        after = flat_raw(to_raw(s))
        changed = {k for k in before if before[k] != after[k]}
        over = c.overrides(base, 22.0) if callable(c.overrides) else c.overrides
        assert changed <= set(over), (c.name, changed)
    assert R.BY_NAME["payload_20pct"].scenario(base, 22.0).robot.payload_mass == \
        pytest.approx(4.4)
    assert R.BY_NAME["noise_x3"].scenario(base, 22.0).sensing.accel_noise == \
        pytest.approx(3 * base.sensing.accel_noise)
    assert R.BY_NAME["latency_10ms"].scenario(base, 22.0).sensing.latency == 0.01


def test_conditions_are_chosen_by_name_or_group():
    assert [c.name for c in R.select("latency_10ms")] == ["latency_10ms"]
    assert [c.name for c in R.select("slope")] == ["slope_3deg", "slope_6deg"]
    assert len(R.select(None)) == len(R.CONDITIONS)
    with pytest.raises(ConfigError, match="neither a condition nor a group"):
        R.select("latency_7ms")


def test_controllers_set_the_reflex():
    s = Scenario()
    assert not R.controller_scenario(s, "none").reflex.enabled
    assert R.controller_scenario(s, "paper").reflex.strategy == "paper"
    assert R.controller_scenario(s, "default") == s


@pytest.fixture
def stubbed(monkeypatch):
    """Runs that 'fall' above 200 N without a reflex and are recovered
    otherwise; limits from the same rule; every scenario recorded."""
    seen = []

    def run_many(scenarios, jobs=1, pool=None, progress=None):
        out = []
        for s in scenarios:
            seen.append(s)
            falls = not s.reflex.enabled and s.push.magnitude > 200
            out.append({"fell": falls, "recovered": not falls, "diverged": False})
        return out

    def robust_limit(scenario, **kw):
        seen.append(scenario)
        top = 400.0 if scenario.reflex.enabled else 200.0
        return {"max_force": top, "grid_limit": top, "simulations": 7}

    monkeypatch.setattr(R, "run_many", run_many)
    monkeypatch.setattr(R, "robust_limit", robust_limit)
    monkeypatch.setattr(R, "robot_mass", lambda base: 22.0)
    return seen


def test_the_table_has_a_row_per_condition_and_controller_and_resumes(tmp_path, stubbed):
    base = Scenario()
    conditions = R.select("defaults,slope_3deg")
    out = R.run_robustness(base, tmp_path, conditions=conditions[:1],
                           controllers=("default", "none"), max_force=400.0)
    assert [(r["condition"], r["controller"]) for r in out["rows"]] == [
        ("defaults", "default"), ("defaults", "none")]
    default, none = out["rows"]
    assert (default["outcomes"], default["recovered"], default["fell"]) == ("RRRRRR", "6", "0")
    assert (none["outcomes"], none["fell"], none["robust_limit_n"]) == ("FFFFFF", "6", "200.0")
    assert default["limit_at_cap"] == "True" and none["limit_at_cap"] == "False"
    assert default["simulations"] == str(6 + 7)
    pushes = [s for s in stubbed if s.push.enabled]
    assert {round(s.push.start, 6) for s in pushes} == {2.5, 2.6, 2.7, 2.8, 2.9, 3.0}
    assert all(s.push.magnitude == 220.0 and s.simulation.sim_time ==
               pytest.approx(s.push.start + 0.2 + 5.5) for s in pushes[:6])
    # A second call needs --resume, runs only the new rows and keeps the old.
    with pytest.raises(ConfigError, match="--resume"):
        R.run_robustness(base, tmp_path, conditions=conditions)
    n = len(stubbed)
    out = R.run_robustness(base, tmp_path, conditions=conditions,
                           controllers=("default", "none"), resume=True)
    assert out["skipped"] == 2 and out["new_rows"] == 2 and len(out["rows"]) == 4
    assert all(s.ground.slope_deg == 3.0 for s in stubbed[n:])
    # Another base scenario is refused, naming the field.
    other = with_overrides(base, **{"cpg.coupling_lambda": 5.0})
    with pytest.raises(ConfigError, match="coupling_lambda"):
        R.run_robustness(other, tmp_path, conditions=conditions, resume=True)
    files = R.write_outputs(out, tmp_path, force=220.0)
    assert (tmp_path / "robustness.png").stat().st_size > 0
    with open(files["table"], newline="") as f:
        assert list(csv.DictReader(f))[-1]["condition"] == "slope_3deg"


def test_the_command_runs_one_condition(tmp_path):
    """Through the installed command: one condition, no reflex, one timing."""
    r = subprocess.run(
        [sys.executable, "-m", "runner_drake.cli", "robustness", "--conditions", "defaults",
         "--controllers", "none", "--no-limits", "--timings", "1", "--quiet",
         "--out", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "defaults   none" in r.stdout and " F " in r.stdout
    assert re.search(r"^\d+ simulations in [\d.]+ s \(\d+ runs a minute\)$", r.stdout, re.M)
    bad = subprocess.run(
        [sys.executable, "-m", "runner_drake.cli", "robustness", "--controllers", "brace"],
        capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "--controllers" in bad.stderr
