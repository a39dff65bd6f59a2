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
    """The force is state switched by timed events: over a 1 ms plant's
    800 steps the push runs Python only at 0.2, 0.4 and 0.6 s."""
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
    np.testing.assert_allclose(calls, [0.2, 0.4, 0.6])


def test_disabled_push_is_zero(plant):
    push = LateralPush(plant, PushConfig(enabled=False))
    _, vec = force(push, 2.6)
    np.testing.assert_allclose(vec, 0.0)
