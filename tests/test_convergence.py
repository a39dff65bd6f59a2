"""The convergence study's agreement rule, on hand-made rows."""

import copy

from runner_drake.config import Scenario
from runner_drake.experiments.convergence import (PROBES, ROLL_TOLERANCE_DEG, Setting, compare,
                                                 settings)


def probe(fell=False, recovered=True, roll=10.0, on=2.506, off=3.0):
    return dict(fell=fell, recovered=recovered, diverged=False, error=None,
                max_abs_roll_deg=roll, reflex_on_time=on, reflex_off_time=off,
                real_time_factor=1.0, wall_time=1.0)


def row(**changes):
    r = {"probes": {name: probe() for name in PROBES}, "limit": 195.0}
    for name, fields in changes.items():
        if name == "limit":
            r["limit"] = fields
        else:
            r["probes"][name].update(fields)
    return r


def test_identical_rows_agree():
    assert compare(row(), row(), 0.002) == {"agrees": True, "reasons": []}


def test_each_criterion_can_fail():
    ref = row()
    cases = {
        "fell": row(push_150N=dict(fell=True)),
        "roll": row(push_150N=dict(max_abs_roll_deg=11.2)),
        "off_time": row(push_120N_left=dict(reflex_off_time=3.0 + 0.0021)),
        "limit": row(limit=189.0),
    }
    for what, r in cases.items():
        out = compare(ref, r, 0.002)
        assert not out["agrees"], what
    # Within tolerance: roll 0.9 deg, times one period, limit 5 N.
    near = row(push_150N=dict(max_abs_roll_deg=10.9),
               push_120N_left=dict(reflex_off_time=3.002), limit=190.0)
    assert compare(ref, near, 0.002)["agrees"]


def test_fallen_runs_are_not_compared_on_roll():
    ref = row(push_220N=dict(fell=True, recovered=False, max_abs_roll_deg=60.4,
                             reflex_off_time=None))
    other = copy.deepcopy(ref)
    other["probes"]["push_220N"]["max_abs_roll_deg"] = 62.7
    assert compare(ref, other, 0.002)["agrees"]


def test_settings_grid():
    grid = settings((0.0005, 0.002), ("sap", "lagged"), (0.0, 0.01))
    assert len(grid) == 8 and Setting(0.002, "sap", 0.01) in grid
    s = Setting(0.002, "lagged", 0.01).apply(Scenario())
    assert s.plant_config.time_step == 0.002
    assert s.plant_config.discrete_contact_approximation == "lagged"
    assert s.robot.foot_mesh_resolution == 0.01


import pytest

from runner_drake.experiments import convergence


@pytest.mark.parametrize("probe_name,field,value", [
    ("push_220N", "fell", True),
    ("push_150N", "recovered", False),
    ("push_150N", "recovered", None),
    ("trot", "diverged", True),
    ("push_120N_left", "reflex_on_time", None),
    ("push_120N_left", "reflex_on_time", 2.506 + 0.0021),
    ("push_220N", "reflex_off_time", None),
    ("push_220N", "reflex_off_time", 3.0 - 0.0021),
    ("push_220N_no_reflex", "max_abs_roll_deg", 8.9),
])
def test_every_outcome_field_alone_breaks_the_agreement(probe_name, field, value):
    out = compare(row(), row(**{probe_name: {field: value}}), 0.002)
    assert not out["agrees"]
    assert len(out["reasons"]) == 1 and out["reasons"][0].startswith(probe_name)


def _stub_summary(scenario):
    """A summary that depends on the setting as a real study's might: the
    5 ms step fires the 150 N push's reflex a tick late, and the
    similar approximation lets the 220 N push overturn the robot."""
    dt = scenario.plant_config.time_step
    approx = scenario.plant_config.discrete_contact_approximation
    pushed = scenario.push.enabled
    force = scenario.push.magnitude if pushed else 0.0
    reflex = scenario.reflex.enabled
    fell = pushed and force == 220.0 and (not reflex or approx == "similar")
    on = None
    if pushed and reflex:
        on = 2.506 + (0.004 if dt == 0.005 and force == 150.0 else 0.0)
    return dict(fell=fell, recovered=(not fell) if pushed else None, diverged=False,
                error=None, roll_deg=[-3.0, 70.0 if fell else 9.0 + dt * 100],
                reflex_on_time=on, reflex_off_time=(on + 0.8 if on and not fell else None),
                real_time_factor=dt * 250.0, wall_time=1.0)


def test_the_study_and_its_table_on_stubbed_runs(monkeypatch):
    calls = []

    def run_many(scenarios, **kw):
        calls.extend(scenarios)
        return [_stub_summary(s) for s in scenarios]

    monkeypatch.setattr(convergence, "run_many", run_many)
    monkeypatch.setattr(convergence, "make_pool", lambda jobs: None)
    import runner_drake.experiments.limit as limit
    monkeypatch.setattr(limit, "robust_limit", lambda s, jobs: {
        "max_force": 270.0 if s.plant_config.time_step < 0.004 else 255.0, "simulations": 9})
    grid = settings((0.0005, 0.002, 0.005), ("sap", "similar"))
    limits = [Setting(0.0005, "sap", 0.0), Setting(0.005, "sap", 0.0)]
    study = convergence.run_study(Scenario(), grid, jobs=1, limit_settings=limits)
    assert len(calls) == len(grid) * len(PROBES)
    rows = study["rows"]
    assert study["finest"] == "0.5ms/sap/mesh=urdf"
    assert rows["2ms/sap/mesh=urdf"]["agreement"] == {"agrees": True, "reasons": []}
    late = rows["5ms/sap/mesh=urdf"]["agreement"]
    assert not late["agrees"]
    assert "push_150N: reflex_on_time differs by 4 ms" in late["reasons"]
    assert "limit differs by 15 N" in late["reasons"]
    similar = rows["2ms/similar/mesh=urdf"]["agreement"]["reasons"]
    assert "push_220N: fell True (finest: False)" in similar
    assert "push_220N: recovered False (finest: True)" in similar
    # The fastest that agrees: 2 ms SAP (5 ms disagrees), at 0.5x.
    assert study["fastest_agreeing"] == "2ms/sap/mesh=urdf"
    assert rows["2ms/sap/mesh=urdf"]["real_time_factor"] == pytest.approx(0.5)
    assert rows["0.5ms/sap/mesh=urdf"]["limit"] == 270.0
    text = convergence.table(study).splitlines()
    assert len(text) == 2 + len(grid)
    line = next(ln for ln in text if ln.startswith("| 2ms/similar/"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[1] == "0.50"
    assert cells[3] == "fell, 70.0 deg, 2.506- s"
    assert cells[5] == "recovered, 9.2 deg, 2.506-3.306 s"
    assert cells[8].startswith("no: push_220N: fell True")
    finest = next(ln for ln in text if ln.startswith("| 0.5ms/sap/"))
    assert finest.rstrip("| ").endswith("finest") and "| 270.0 |" in finest


def test_the_tolerances_are_inclusive_and_one_fall_skips_the_roll():
    ref = row()
    at_edge = row(push_150N=dict(max_abs_roll_deg=10.0 + ROLL_TOLERANCE_DEG),
                  push_220N=dict(reflex_on_time=2.506 + 0.002))
    assert compare(ref, at_edge, 0.002)["agrees"]
    one_fell = row(push_150N=dict(fell=True, recovered=False, max_abs_roll_deg=60.0))
    reasons = compare(ref, one_fell, 0.002)["reasons"]
    assert reasons == ["push_150N: fell True (finest: False)",
                       "push_150N: recovered False (finest: True)"]
    late = compare(ref, row(push_220N=dict(reflex_on_time=2.506 + 0.004)), 0.002)
    assert late["reasons"] == ["push_220N: reflex_on_time differs by 4 ms"]
