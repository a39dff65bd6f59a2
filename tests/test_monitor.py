"""FallMonitor: a fall ends the run at a check; checks run every period;
the record lives in the Context."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from runner_drake.systems.model import make_runner
from runner_drake.systems.monitor import FallMonitor


def run(roll_deg, height, sim_time=0.1, stop=True):
    builder = DiagramBuilder()
    plant, _, model, geometry, _ = make_runner(builder)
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
    return mon, status, ctx, times


def test_upright_robot_is_not_a_fall_and_checks_every_period():
    mon, status, ctx, times = run(0.0, 0.35)
    assert mon.fall(ctx) == {"time": None, "reason": None}
    assert ctx.get_time() == pytest.approx(0.1)
    # Discrete updates run at the start of a step: the check at the end time
    # would belong to the step after it.
    np.testing.assert_allclose(times, np.arange(0.0, 0.0901, 0.01), atol=1e-9)


def test_the_record_is_in_the_context_so_a_second_run_starts_clean():
    """One built diagram, two simulations from the same initial state: the
    second reports what the first did (the fall is not kept on the object)."""
    builder = DiagramBuilder()
    plant, _, model, geometry, _ = make_runner(builder)
    torso = plant.GetBodyByName("torso", model)
    mon = builder.AddSystem(FallMonitor(plant, torso, geometry.torso_size / 2, 60.0, 0.005,
                                        0.01))
    builder.Connect(plant.get_state_output_port(), mon.get_input_port())
    diagram = builder.Build()
    falls = []
    for _ in range(2):
        sim = Simulator(diagram)
        ctx = sim.get_mutable_context()
        plant.SetFreeBodyPose(plant.GetMyMutableContextFromRoot(ctx), torso, RigidTransform(
            RollPitchYaw(math.radians(70), 0, 0), [0, 0, 0.5]))
        sim.AdvanceTo(0.05)
        falls.append(mon.fall(ctx))
    assert falls[0] == falls[1] and falls[0]["reason"] == "|roll| over 60 deg"


def test_tilted_robot_stops_the_run_at_the_first_check():
    mon, status, ctx, _ = run(70.0, 0.5)
    fall = mon.fall(ctx)
    assert fall["time"] == pytest.approx(0.0) and fall["reason"] == "|roll| over 60 deg"
    assert ctx.get_time() == pytest.approx(0.0)
    assert "roll" in status.FormatMessage()


def test_without_stop_the_fall_is_recorded_and_the_run_goes_on():
    mon, status, ctx, _ = run(0.0, 0.003, stop=False)     # torso on the ground
    fall = mon.fall(ctx)
    assert fall["reason"] == "torso touched the ground"
    assert fall["time"] == pytest.approx(0.0)             # the first fall is kept
    assert ctx.get_time() == pytest.approx(0.1)
