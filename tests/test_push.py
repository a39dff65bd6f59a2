"""LateralPush: an externally applied force in a time window."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from runner_drake.config import PushConfig
from runner_drake.systems.model import make_runner
from runner_drake.systems.push import LateralPush, push_direction_world


@pytest.fixture(scope="module")
def plant():
    return make_runner(DiagramBuilder())[0]


def force(push, t):
    """The outputs after simulating the push system alone up to time t."""
    sim = Simulator(push)
    sim.AdvanceTo(t)
    ctx = sim.get_context()
    (f,) = push.GetOutputPort("spatial_forces").Eval(ctx)
    return f, push.GetOutputPort("force").Eval(ctx)


def test_force_in_the_window_only(plant):
    push = LateralPush(plant, PushConfig(enabled=True, magnitude=220.0, start=2.5,
                                         duration=0.2))
    # An event at exactly the end of AdvanceTo runs at the start of the next
    # step: look just after each edge.
    for t, expected in ((2.49, 0.0), (2.5001, 220.0), (2.69, 220.0), (2.7001, 0.0)):
        f, vec = force(push, t)
        assert np.linalg.norm(f.F_Bq_W.translational()) == pytest.approx(expected)
        np.testing.assert_allclose(vec, f.F_Bq_W.translational())
        np.testing.assert_allclose(f.F_Bq_W.rotational(), 0.0)


def test_directions(plant):
    np.testing.assert_allclose(push_direction_world(0.0), [0, -1, 0], atol=1e-12)    # right
    np.testing.assert_allclose(push_direction_world(180.0), [0, 1, 0], atol=1e-12)   # left
    np.testing.assert_allclose(push_direction_world(90.0), [1, 0, 0], atol=1e-12)    # forward
    push = LateralPush(plant, PushConfig(enabled=True, magnitude=100.0, direction_deg=180.0))
    _, vec = force(push, 2.6)
    np.testing.assert_allclose(vec, [0, 100.0, 0], atol=1e-9)


def test_applied_at_the_torso_com_plus_offset(plant):
    torso = plant.GetBodyByName("torso")
    push = LateralPush(plant, PushConfig(enabled=True, point="body_com",
                                         offset=[0.0, 0.0, 0.05]))
    f, _ = force(push, 2.6)
    assert f.body_index == torso.index()
    np.testing.assert_allclose(f.p_BoBq_B, torso.default_com() + [0, 0, 0.05])


def test_applied_at_the_robots_cog_by_default(plant):
    """The paper pushes "on the CoG point": the whole robot's CoM at the
    standing posture, here below the torso's centre by the legs' share."""
    torso = plant.GetBodyByName("torso")
    push = LateralPush(plant, PushConfig(enabled=True, offset=[0.01, 0.0, 0.0]))
    f, _ = force(push, 2.6)
    ctx = plant.CreateDefaultContext()
    legs = [b for b in (plant.get_body(i) for i in plant.GetBodyIndices(torso.model_instance()))
            if b.name() != "torso"]
    m_legs = sum(b.default_mass() for b in legs)
    z_legs = sum(b.default_mass() * b.EvalPoseInWorld(ctx).multiply(b.default_com())[2]
                 for b in legs)
    m_torso = torso.default_mass()
    expected_z = z_legs / (m_legs + m_torso)        # the torso's CoM is its origin
    np.testing.assert_allclose(f.p_BoBq_B, [0.01, 0.0, expected_z], atol=1e-12)
    assert -0.06 < expected_z < -0.02


def test_switches_only_at_the_window_edges(plant):
    """The force is state switched by timed events: over a 2 ms plant's 325
    steps the push runs Python only at 0.2 and 0.4 s."""
    calls = []

    class Counted(LateralPush):
        def _switch(self, context, state):
            calls.append(context.get_time())
            super()._switch(context, state)

    builder = DiagramBuilder()
    plant2, _, _, _, _ = make_runner(builder)
    push = builder.AddSystem(Counted(plant2, PushConfig(enabled=True, start=0.2,
                                                       duration=0.2)))
    builder.Connect(push.GetOutputPort("spatial_forces"),
                    plant2.get_applied_spatial_force_input_port())
    sim = Simulator(builder.Build())
    sim.AdvanceTo(0.65)
    np.testing.assert_allclose(calls, [0.2, 0.4])


def test_disabled_push_is_zero(plant):
    push = LateralPush(plant, PushConfig(enabled=False))
    _, vec = force(push, 2.6)
    np.testing.assert_allclose(vec, 0.0)


def test_the_plant_feels_the_force_for_duration_from_one_step_after_start():
    """The plant's step and the switch are unrestricted updates of one
    context: the step from ``start`` does not feel the force, the step from
    ``start + h`` does, the one from ``start + duration`` still does, the
    next does not. Seen as the jumps of the torso's lateral acceleration
    (about 220 N over the 14 kg torso and what the legs take)."""
    from runner_drake.config import Scenario, with_overrides
    from runner_drake.simulate import simulate
    s = with_overrides(Scenario(), **{
        "push.enabled": True, "push.start": 0.6, "push.duration": 0.1,
        "reflex.enabled": False, "sensing.mode": "truth",
        "simulation.log_period": 0.0, "simulation.sim_time": 0.75})
    run = simulate(s)
    h = s.plant_config.time_step
    t, x = run.logs["plant_state"]
    torso = run.built.plant.GetBodyByName("torso", run.built.model)
    vy = x[run.built.plant.num_positions() + torso.floating_velocities_start_in_v() + 4]
    step_acc = np.diff(vy) / h                    # of the step from t[k]
    k = {round(tk / h): i for i, tk in enumerate(t[:-1])}
    start, end = round(s.push.start / h), round((s.push.start + s.push.duration) / h)
    jump = step_acc[k[start + 1]] - step_acc[k[start]]
    assert jump < -8.0                             # pushed to the right (world -y)
    assert abs(step_acc[k[start]] - step_acc[k[start - 1]]) < 2.0
    assert step_acc[k[end + 1]] - step_acc[k[end]] > 8.0
    assert abs(step_acc[k[end]] - step_acc[k[end - 1]]) < 2.0


# A push on the torso's side (push.point: side), the limit protocols.

from runner_drake.config import ConfigError, Scenario, with_overrides
from runner_drake.experiments.limit import PROTOCOLS, protocol_scenario, side_top_height
from runner_drake.frames import LATERAL_AXIS
from runner_drake.systems.push import cog_in_body


@pytest.fixture(scope="module")
def runner():
    builder = DiagramBuilder()
    plant, sg, *_ = make_runner(builder)
    return plant, sg


@pytest.mark.parametrize("direction, face", [(0.0, 1.0), (180.0, -1.0), (30.0, 1.0),
                                             (150.0, -1.0)])
def test_a_side_push_lands_on_the_face_it_enters(runner, direction, face):
    """A push towards the robot's right enters the torso's left face (+y,
    the box's half width 0.21 m), one to its left the right face; at the
    CoG's x and push.height above its z."""
    plant, sg = runner
    torso = plant.GetBodyByName("torso")
    push = LateralPush(plant, PushConfig(enabled=True, point="side", height=0.05,
                                         direction_deg=direction), sg)
    f, _ = force(push, 2.6)
    cog = cog_in_body(plant, torso)
    np.testing.assert_allclose(f.p_BoBq_B, [cog[0], face * 0.21, cog[2] + 0.05], atol=1e-12)
    assert np.sign(LATERAL_AXIS @ f.F_Bq_W.translational()) == face


def test_a_side_push_off_the_face_or_a_height_without_it_is_an_error(runner):
    plant, sg = runner
    top = 0.06 - cog_in_body(plant, plant.GetBodyByName("torso"))[2]
    with pytest.raises(ConfigError, match=r"push\.height = 0\.2 m puts the push off"):
        LateralPush(plant, PushConfig(enabled=True, point="side", height=0.2), sg)
    LateralPush(plant, PushConfig(enabled=True, point="side", height=top), sg)
    with pytest.raises(ConfigError, match=r"push\.height = 0\.1 m cannot take effect"):
        with_overrides(Scenario(), **{"push.height": 0.1})


def test_the_kick_protocol_pushes_0_1_s_at_the_top_edge_and_the_paper_s_at_the_cog(runner):
    plant, _ = runner
    cog_z = cog_in_body(plant, plant.GetBodyByName("torso"))[2]
    assert -0.06 < cog_z < -0.02                     # the legs pull the CoG down
    kick = protocol_scenario(Scenario(), "kick")
    assert (kick.push.point, kick.push.duration) == ("side", 0.1)
    assert kick.push.height == pytest.approx(0.06 - cog_z, abs=1e-12)   # the box's top
    assert side_top_height(Scenario()) == kick.push.height
    paper = protocol_scenario(kick, "paper")
    assert (paper.push.point, paper.push.duration, paper.push.height) == ("cog", 0.2, 0.0)
    assert PROTOCOLS["kick"].max_force > PROTOCOLS["paper"].max_force


def _roll_after_push(plant_builder_scenario, point, height, direction):
    """Torso roll (rad) 0.1 s after a 0.1 s, 200 N push on the standing
    robot (joint PD at the standing posture)."""
    from pydrake.systems.primitives import ConstantVectorSource
    from runner_drake.systems.model import start_pose
    scenario = Scenario()
    builder = DiagramBuilder()
    plant, sg, model, geo, index = make_runner(builder, scenario)
    src = builder.AddSystem(ConstantVectorSource(np.zeros(2 * index.num_actuators)))
    builder.Connect(src.get_output_port(), plant.get_desired_state_input_port(model))
    push = builder.AddSystem(LateralPush(plant, PushConfig(
        enabled=True, magnitude=200.0, start=0.3, duration=0.1, point=point, height=height,
        direction_deg=direction), sg))
    builder.Connect(push.GetOutputPort("spatial_forces"),
                    plant.get_applied_spatial_force_input_port())
    sim = Simulator(builder.Build())
    pctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    plant.SetFreeBodyPose(pctx, plant.GetBodyByName("torso"), start_pose(scenario, geo))
    sim.AdvanceTo(0.5)
    R = plant.EvalBodyPoseInWorld(pctx, plant.GetBodyByName("torso")).rotation()
    return R.ToRollPitchYaw().roll_angle()


@pytest.mark.parametrize("direction, sign", [(0.0, 1.0), (180.0, -1.0)])
def test_a_push_at_the_top_rolls_the_body_more_than_at_the_cog(direction, sign):
    """The moment arm: the same impulse at the torso's top edge rolls the
    robot towards the push (roll positive: right side down) more than at the
    CoG, to either side."""
    top = side_top_height(Scenario())
    at_cog = _roll_after_push(None, "cog", 0.0, direction)
    at_top = _roll_after_push(None, "side", top, direction)
    assert sign * at_cog > 0.0
    assert sign * at_top > 1.5 * sign * at_cog
