"""Diagram-level: the paper's push experiment (Section V) on this model."""

import numpy as np
import pytest

from runner_drake.config import Scenario, with_overrides
from runner_drake.experiments.limit import push_timings
from runner_drake.experiments.runs import push_scenario
from runner_drake.simulate import simulate

PERIOD = Scenario().cpg.gait_period


def paper_push(**over):
    s = with_overrides(Scenario(), **{"push.enabled": True, "simulation.sim_time": 8.0})
    return with_overrides(s, **over) if over else s


def test_220N_without_the_reflex_overturns_the_robot():
    s = simulate(paper_push(**{"reflex.enabled": False,
                               "simulation.sim_time": 4.0})).summary
    assert s["fell"] is True
    assert 2.5 < s["fall_time"] < 3.5
    assert s["recovered"] is False


@pytest.mark.parametrize("direction", [0.0, 180.0])
def test_220N_with_the_reflex_recovers_from_either_side(direction):
    """The paper's push, 220 N x 0.2 s at t = 2.5 s: with the default reflex
    the robot recovers, stepping ends within two gait cycles of firing
    (paper: 2.5 -> 3.6 s), roll within +-15 deg (paper: -11.0 .. 9.8), and
    the trot is back in its bands by the end ('recovered'). Both sides."""
    result = simulate(paper_push(**{"push.direction_deg": direction}))
    s = result.summary
    assert not s["fell"], s
    assert s["recovered"], s
    assert 2.5 <= s["reflex_on_time"] <= 2.55
    assert s["reflex_off_time"] - s["reflex_on_time"] <= 2 * PERIOD
    lo, hi = s["roll_deg"]
    assert -15.0 <= lo and hi <= 15.0
    # The comparison of the paper: the same push without the reflex falls.
    assert simulate(paper_push(**{"push.direction_deg": direction,
                                  "reflex.enabled": False,
                                  "simulation.sim_time": 4.0})).summary["fell"]


def test_220N_with_the_paper_controller_as_written_falls():
    """The faithful strategy and trigger (docs/PAPER.md) do not save it."""
    s = simulate(paper_push(**{"reflex.strategy": "paper", "reflex.trigger": "paper",
                               "simulation.sim_time": 4.0})).summary
    assert s["fell"] is True


@pytest.mark.parametrize("direction", [0.0, 180.0])
def test_reflex_recovers_from_a_120N_push_from_either_side(direction):
    result = simulate(paper_push(**{"push.magnitude": 120.0,
                                    "push.direction_deg": direction}))
    s = result.summary
    assert not s["fell"]
    assert s["recovered"], s
    assert 2.5 <= s["reflex_on_time"] <= 2.55
    # Stepping ends within two gait cycles of firing (paper: 2.5 -> 3.6 s).
    assert s["reflex_off_time"] - s["reflex_on_time"] <= 2 * PERIOD
    lo, hi = s["roll_deg"]
    assert -15.0 <= lo and hi <= 15.0
    # The body goes the push's way: over the push the torso moves to the
    # robot's right (world -y) for a push to the right.
    t, x = result.logs["plant_state"]
    iq = result.built.plant.GetBodyByName("torso").floating_positions_start()
    during = (t >= 2.5) & (t <= 2.7)
    moved_right = -(x[iq + 5, during][-1] - x[iq + 5, during][0])
    assert abs(moved_right) > 0.01
    assert (moved_right > 0) == (direction == 0.0)


def test_do_no_harm_where_the_robot_stands_without_the_reflex():
    """160 N is withstood without the reflex at every timing (the robust
    limit is 165 N, docs/RESULTS.md); with the default reflex it must be too."""
    base = Scenario()
    for t in push_timings(base):
        s = simulate(push_scenario(base, magnitude=160.0, start=t, after=1.5)).summary
        assert not s["fell"], t


def test_a_push_scenario_may_start_after_the_base_scenarios_end():
    """The push and the run's end change in one validated step: a push at
    12 s on a 10 s base scenario runs to 2.5 s after the push."""
    s = push_scenario(Scenario(), magnitude=100.0, start=12.0)
    assert (s.push.start, s.push.duration) == (12.0, 0.2)
    assert s.simulation.sim_time == pytest.approx(14.7)


@pytest.mark.parametrize("over,cause", [
    ({}, "raw acceleration"),
    ({"reflex.trigger": "paper"}, "filtered acceleration"),
    ({"reflex.fast.raw_acc_threshold": 0.0}, "CoM speed"),
])
def test_the_summary_says_what_fired_the_reflex(over, cause):
    """The 220 N push fires the fast trigger on its lasting unfiltered
    acceleration; without that condition on the CoM speed, later; the paper's
    trigger on the filtered acceleration, later still."""
    s = simulate(with_overrides(Scenario(), **{
        "push.enabled": True, "simulation.sim_time": 2.7, **over})).summary
    assert s["reflex_fired_by"] == cause
    assert s["reflex_on_time"] >= 2.5
