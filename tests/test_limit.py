"""The robust-limit search, on stubbed outcomes (no simulation)."""

import pytest

import runner_drake.experiments.limit as limit
from runner_drake.config import Scenario, with_overrides


def stub(monkeypatch, fails):
    """Outcome: fell iff fails(magnitude, start)."""
    calls = []

    def fake_run_many(scenarios, jobs=1, progress=None, pool=None):
        out = []
        for s in scenarios:
            calls.append((s.push.magnitude, s.push.start))
            out.append({"fell": bool(fails(s.push.magnitude, s.push.start))})
        return out
    monkeypatch.setattr(limit, "run_many", fake_run_many)
    monkeypatch.setattr(limit, "make_pool", lambda jobs: None)
    return calls


def test_timings_span_one_gait_cycle():
    t = limit.push_timings(Scenario(), 6)
    assert t[0] == 2.5 and len(t) == 6
    assert t[1] - t[0] == pytest.approx(0.1)
    assert t[-1] - t[0] + 0.1 == pytest.approx(Scenario().cpg.gait_period)


def test_limit_is_the_weakest_timing_with_5_newton_resolution(monkeypatch):
    thresholds = {2.5: 127, 2.6: 200, 2.7: 162, 2.8: 300, 2.9: 150, 3.0: 140}
    calls = stub(monkeypatch, lambda m, t: m > thresholds[round(t, 3)])
    r = limit.robust_limit(Scenario())
    assert r["grid_limit"] == 120.0
    assert r["max_force"] == 125.0            # 125 passes everywhere, 130 fails at 2.5 s
    assert r["per_timing_limits"]["2.5000"] == 125.0
    assert r["per_timing_limits"]["2.6000"] == 200.0
    assert r["per_timing_limits"]["2.7000"] == 160.0
    assert r["simulations"] == len(set(calls))


def test_a_lucky_island_does_not_count(monkeypatch):
    # Falls at 60 N only, at one timing: everything above is discarded.
    stub(monkeypatch, lambda m, t: m == 60.0 and round(t, 3) == 2.7 or m > 200)
    r = limit.robust_limit(Scenario())
    assert r["grid_limit"] == 50.0
    assert r["max_force"] == 55.0


def test_nothing_withstood(monkeypatch):
    stub(monkeypatch, lambda m, t: True)
    r = limit.robust_limit(Scenario())
    assert r["max_force"] == 0.0


def test_searches_sharing_their_runs_report_as_alone_and_run_each_push_once(monkeypatch):
    thresholds = {2.5: 127, 2.6: 200, 2.7: 162, 2.8: 300, 2.9: 150, 3.0: 140}

    def fails(m, t):
        return m > thresholds[round(t, 3)]
    alone_calls = stub(monkeypatch, fails)
    alone = limit.robust_limit(Scenario())
    calls = stub(monkeypatch, fails)
    runs = {}
    first = limit.robust_limit(Scenario(), timings=[2.5], results=runs)
    n_first = len(calls)
    shared = limit.robust_limit(Scenario(), results=runs)
    assert first["max_force"] == 125.0 and n_first == first["simulations"]
    for key in ("max_force", "grid_limit", "per_timing_limits", "simulations", "outcomes"):
        assert shared[key] == alone[key], key
    # The second search ran only what the first had not.
    assert len(calls) == len(set(calls)) == len(runs) < n_first + len(alone_calls)


@pytest.mark.parametrize("over,timings,grid", [
    ({"reflex.enabled": False}, [2.5, 2.8], 60.0),
    ({"reflex.strategy": "paper"}, [2.6], 60.0),
])
def test_runs_that_stop_at_their_outcome_find_the_same_limit(over, timings, grid):
    """simulation.stop_on_outcome (on for the batch commands) ends a run at
    its fall or once it meets the recovery criteria: the search finds the
    same limit from the same outcomes, with some runs shorter."""
    base = with_overrides(Scenario(), **over)
    full = limit.robust_limit(base, timings=timings, grid=grid, max_force=400.0)
    early = limit.robust_limit(with_overrides(base, **{"simulation.stop_on_outcome": True}),
                               timings=timings, grid=grid, max_force=400.0)
    assert early["max_force"] == full["max_force"]
    assert early["per_timing_limits"] == full["per_timing_limits"]
    outcomes = {(o["force"], o["start"]): o["withstood"] for o in full["outcomes"]}
    assert {(o["force"], o["start"]): o["withstood"] for o in early["outcomes"]} == outcomes
    assert any(o["withstood"] for o in early["outcomes"])
    stopped = [o for o in early["outcomes"] if o.get("stopped_on_outcome") == "recovered"]
    assert stopped and all(o["sim_time"] < o["start"] + base.push.duration + 2.0
                           for o in stopped)


def test_the_limit_reports_the_fastest_joint_of_the_runs_it_stands_on(monkeypatch):
    """peak_joint_speed_ratio: the largest over the withstood runs at or
    below the limit; a faster run above the limit, or a fall, does not count."""
    thresholds = {2.5: 127, 2.6: 200, 2.7: 162, 2.8: 300, 2.9: 150, 3.0: 140}

    def fake_run_many(scenarios, jobs=1, progress=None, pool=None):
        out = []
        for s in scenarios:
            m, t = s.push.magnitude, round(s.push.start, 3)
            # Faster with the force; the 2.6 s timing fastest of all.
            ratio = m / 100.0 * (2.0 if t == 2.6 else 1.0)
            out.append({"fell": m > thresholds[t], "peak_joint_speed_ratio": ratio,
                        "peak_joint_speed_joint": f"joint at {t}"})
        return out
    monkeypatch.setattr(limit, "run_many", fake_run_many)
    monkeypatch.setattr(limit, "make_pool", lambda jobs: None)
    r = limit.robust_limit(Scenario())
    assert r["max_force"] == 125.0
    # 2.6 s withstands up to 200 N, but the limit stands on its runs to 125 N.
    assert r["peak_joint_speed_ratio"] == pytest.approx(1.25 * 2.0)
    assert r["peak_joint_speed_joint"] == "joint at 2.6"
    assert all("peak_joint_speed_ratio" in o for o in r["outcomes"])
