"""The convergence study's agreement rule, on hand-made rows."""

import copy

from runner_drake.config import Scenario
from runner_drake.experiments.convergence import PROBES, Setting, compare, settings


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
