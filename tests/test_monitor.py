"""FallMonitor: a fall ends the run at a check; checks run every period."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from runner_drake.config import PlantConfig
from runner_drake.model import make_runner
from runner_drake.monitor import FallMonitor


def run(roll_deg, height, sim_time=0.1, stop=True):
    builder = DiagramBuilder()
    plant, _, model, geometry, _ = make_runner(builder, PlantConfig())
    torso = plant.GetBodyByName("torso", model)
    times = []
    mon = builder.AddSystem(FallMonitor(plant, torso, geometry.torso_size / 2, 60.0, 0.005,
                                        0.01, stop=stop, progress=times.append))
    builder.Connect(plant.get_state_output_port(), mon.get_input_port())
    sim = Simulator(builder.Build())
    ctx = sim.get_mutable_context()
    plant.SetFreeBodyPose(plant.GetMyMutableContextFromRoot(ctx), torso, RigidTransform(
        RollPitchYaw(math.radians(roll_deg), 0, 0), [0, 0, height]))
    status = sim.AdvanceTo(sim_time)
    return mon, status, ctx.get_time(), times


def test_upright_robot_is_not_a_fall_and_checks_every_period():
    mon, status, t, times = run(0.0, 0.35)
    assert mon.fall_time is None and t == pytest.approx(0.1)
    np.testing.assert_allclose(times, np.arange(0.0, 0.1001, 0.01), atol=1e-9)


def test_tilted_robot_stops_the_run_at_the_first_check():
    mon, status, t, _ = run(70.0, 0.5)
    assert mon.fall_time == pytest.approx(0.0) and "roll" in mon.fall_reason
    assert t == pytest.approx(0.0)
    assert "roll" in status.FormatMessage()


def test_without_stop_the_fall_is_recorded_and_the_run_goes_on():
    mon, status, t, _ = run(0.0, 0.003, stop=False)     # torso on the ground
    assert "torso" in mon.fall_reason
    assert t == pytest.approx(0.1)
