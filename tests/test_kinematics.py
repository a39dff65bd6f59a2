"""The compiled kinematics (core/kinematics.py, systems/kinematics.py)
against the plant's own, at random states."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import DiagramBuilder

from runner_drake.config import Scenario
from runner_drake.core.kinematics import axis_rotation, quaternion_rotation
from runner_drake.frames import LEGS
from runner_drake.systems.kinematics import RobotKinematics
from runner_drake.systems.model import make_runner
from runner_drake.systems.sensors import joint_rows


@pytest.fixture(scope="module")
def robot():
    builder = DiagramBuilder()
    plant, _, model, _, _ = make_runner(builder, Scenario())
    return plant, model, RobotKinematics(plant, model)


def _random_state(plant, model, rng):
    context = plant.CreateDefaultContext()
    torso = plant.GetBodyByName("torso", model)
    plant.SetFreeBodyPose(context, torso, RigidTransform(
        RollPitchYaw(*rng.uniform(-0.6, 0.6, 3)), rng.uniform(-1, 1, 3)))
    q_rows, _, _ = joint_rows(plant, model)
    q = plant.GetPositions(context)
    q[q_rows] = rng.uniform(-0.8, 0.8, len(q_rows))
    plant.SetPositions(context, q)
    plant.SetVelocities(context, rng.uniform(-2, 2, plant.num_velocities()))
    return context


def test_rotations_by_hand():
    assert np.allclose(quaternion_rotation(np.array([1.0, 0, 0, 0])), np.eye(3))
    # 90 deg about z, and an unnormalised quaternion gives the same rotation.
    Rz = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    assert np.allclose(quaternion_rotation(np.array([1.0, 0, 0, 1.0])), Rz)
    assert np.allclose(axis_rotation(np.array([0.0, 0, 1]), np.pi / 2), Rz)
    # About -y by a: x turns towards +z.
    a = 0.3
    R = axis_rotation(np.array([0.0, -1, 0]), a)
    assert np.allclose(R @ [1, 0, 0], [np.cos(a), 0, np.sin(a)])


@pytest.mark.parametrize("seed", range(5))
def test_the_whole_body_signals_match_the_plant(robot, seed):
    plant, model, kin = robot
    context = _random_state(plant, model, np.random.default_rng(seed))
    x = plant.GetPositionsAndVelocities(context)
    com, vcom, feet = kin.whole_body(x)
    assert np.allclose(com, plant.CalcCenterOfMassPositionInWorld(context, [model]),
                       atol=1e-12)
    assert np.allclose(vcom, plant.CalcCenterOfMassTranslationalVelocityInWorld(
        context, [model]), atol=1e-12)
    for i, leg in enumerate(LEGS):
        foot = plant.GetBodyByName(f"{leg}_foot", model)
        assert np.allclose(feet[i], foot.EvalPoseInWorld(context).translation(), atol=1e-12)
    for index, (R, p) in kin.poses(x).items():
        X = plant.get_body(type(foot.index())(index)).EvalPoseInWorld(context)
        assert np.allclose(R, X.rotation().matrix(), atol=1e-12)
        assert np.allclose(p, X.translation(), atol=1e-12)


def test_the_feet_in_the_torso_frame(robot):
    plant, model, kin = robot
    context = _random_state(plant, model, np.random.default_rng(7))
    torso = plant.GetBodyByName("torso", model)
    q_rows, _, _ = joint_rows(plant, model)
    X_WT = torso.EvalPoseInWorld(context)
    feet = kin.feet_in_torso(q_rows, plant.GetPositions(context)[q_rows])
    for i, leg in enumerate(LEGS):
        p_W = plant.GetBodyByName(f"{leg}_foot", model).EvalPoseInWorld(context).translation()
        assert np.allclose(feet[i], X_WT.inverse().multiply(p_W), atol=1e-12)


def test_a_joint_the_tree_cannot_move_is_refused():
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import BallRpyJoint, SpatialInertia
    plant = MultibodyPlant(0.0)
    inertia = SpatialInertia.SolidSphereWithDensity(1000.0, 0.1)
    torso = plant.AddRigidBody("torso", inertia)
    leg = plant.AddRigidBody("leg", inertia)
    plant.AddJoint(BallRpyJoint("ball", torso.body_frame(), leg.body_frame(), 0.0))
    plant.Finalize()
    with pytest.raises(ValueError, match="'ball'.*ball_rpy"):
        RobotKinematics(plant, torso.model_instance())
