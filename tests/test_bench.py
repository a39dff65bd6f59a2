"""The benchmark's reference runs (experiments/bench.py) reproduce the
closed loop they stand for: the plant-alone replay and the idle controller
drive the plant with the closed loop's own targets (timing itself is not
tested)."""

import numpy as np
import pytest
from pydrake.trajectories import PiecewisePolynomial

from runner_drake.config import Scenario, with_overrides
from runner_drake.experiments import bench


@pytest.mark.parametrize("mode", ["onboard", "truth"])
def test_the_idle_controller_replays_the_closed_loop(mode):
    """Its plant runs as the closed loop's did (the targets replayed at
    every plant step), through a 220 N push, on either sensing mode."""
    scenario = with_overrides(Scenario(), **{
        "sensing.mode": mode, "push.enabled": True, "push.start": 0.5,
        "simulation.sim_time": 1.2})
    loop = bench.simulate(with_overrides(scenario, **{"simulation.log_period": 0.0}))
    t, data = loop.logs["desired_state"]

    class Replay(bench.IdleController):
        trajectory = PiecewisePolynomial.FirstOrderHold(t, data)

    idle = bench.idle_replay(with_overrides(scenario, **{"simulation.log_period": 0.0}),
                             Replay)
    np.testing.assert_allclose(idle.logs["plant_state"][1], loop.logs["plant_state"][1],
                               atol=1e-9)


@pytest.mark.parametrize("sensors", [False, True])
def test_the_served_targets_drive_the_plant_as_the_compiled_source(sensors):
    """The callback floor's TargetReplay gives the plant, at every step,
    the targets the TrajectorySource gives: the same run (through a push)."""
    scenario = with_overrides(Scenario(), **{
        "push.enabled": True, "push.start": 0.5, "simulation.sim_time": 1.2,
        "simulation.log_period": 0.0})
    desired = bench.simulate(scenario).logs["desired_state"]
    _, compiled = bench.replay(scenario, desired, sensors=sensors)
    _, served = bench.replay(scenario, desired, sensors=sensors, served=True)
    # The torso has trotted and been pushed from x = y = 0 (q: [quaternion;
    # x, y, z; joints]): 0.22 m in this run.
    assert np.hypot(compiled[4], compiled[5]) > 0.1
    np.testing.assert_allclose(served, compiled, rtol=0.0, atol=1e-12)


def test_an_idle_replay_that_falls_is_refused():
    scenario = with_overrides(Scenario(), **{"simulation.sim_time": 1.0})

    class Still(bench.IdleController):
        def _update(self, context, discrete_state):   # every joint held at 0.5
            discrete_state.get_mutable_value(0)[self.layout.desired_state] = 0.5

    with pytest.raises(RuntimeError, match="did not run to its end"):
        bench.idle_replay(scenario, Still)


def test_the_idle_floor_of_a_push_that_falls_replays_the_fall():
    """A push the robot does not withstand: the closed loop ends at its fall
    and the idle controller replays it up to there, through the same fall,
    instead of refusing (the bench of a falling push still has a floor)."""
    scenario = with_overrides(Scenario(), **{
        "reflex.enabled": False, "push.enabled": True, "push.start": 0.5,
        "push.magnitude": 400.0, "simulation.sim_time": 2.0, "simulation.log_period": 0.0})
    loop = bench.simulate(scenario)
    assert loop.summary["fell"]
    desired = loop.logs["desired_state"]
    assert bench.idle_controller_wall_time(scenario, desired, fell=True) > 0.0
