"""Sensing: the torso IMU, the CoM and the feet."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialAcceleration
from pydrake.systems.framework import DiagramBuilder

from runner_drake.frames import LATERAL_AXIS, LEGS
from runner_drake.systems.model import make_runner
from runner_drake.systems.sensing import CenterOfMass, FootKinematics, TorsoImu


@pytest.fixture(scope="module")
def plant_parts():
    builder = DiagramBuilder()
    plant, sg, model, geo, index = make_runner(builder)
    return plant, model, geo


def _imu_context(plant, model, rpy, accel_world, alpha_world=(0, 0, 0)):
    imu = TorsoImu(plant, plant.GetBodyByName("torso", model))
    ctx = imu.CreateDefaultContext()
    pctx = plant.CreateDefaultContext()
    plant.SetFreeBodyPose(pctx, plant.GetBodyByName("torso", model),
                          RigidTransform(RollPitchYaw(rpy), [0, 0, 0.3]))
    imu.GetInputPort("state").FixValue(ctx, plant.GetPositionsAndVelocities(pctx))
    accs = [SpatialAcceleration()] * plant.num_bodies()
    accs[int(plant.GetBodyByName("torso", model).index())] = SpatialAcceleration(
        np.array(alpha_world, float), np.array(accel_world, float))
    imu.GetInputPort("body_spatial_accelerations").FixValue(ctx, accs)
    return imu, ctx


def test_lateral_acc_is_positive_to_the_right_in_the_heading_frame(plant_parts):
    plant, model, _ = plant_parts
    # Heading straight: world -y is the robot's right.
    imu, ctx = _imu_context(plant, model, [0, 0, 0], [0, -2.0, 0])
    assert imu.GetOutputPort("lateral_acc").Eval(ctx)[0] == pytest.approx(2.0)
    # Yawed 90 deg left: the robot's right is world +x.
    imu, ctx = _imu_context(plant, model, [0, 0, math.pi / 2], [3.0, 0, 0])
    assert imu.GetOutputPort("lateral_acc").Eval(ctx)[0] == pytest.approx(3.0)
    # Rolled 10 deg, at rest: no gravity leaks into the signal.
    imu, ctx = _imu_context(plant, model, [math.radians(10), 0, 0], [0, 0, 0])
    assert imu.GetOutputPort("lateral_acc").Eval(ctx)[0] == pytest.approx(0.0)
    np.testing.assert_allclose(imu.GetOutputPort("rpy").Eval(ctx),
                               [math.radians(10), 0, 0], atol=1e-12)


def test_roll_acc_about_forward_axis(plant_parts):
    plant, model, _ = plant_parts
    imu, ctx = _imu_context(plant, model, [0, 0, 0], [0, 0, 0], alpha_world=[4.0, 1.0, 0])
    assert imu.GetOutputPort("roll_acc").Eval(ctx)[0] == pytest.approx(4.0)


def _standing_at(system, plant, model, geo, x, y):
    """(system context, plant context) with the robot standing with its torso
    at (x, y) and the system's state input fixed to that state."""
    ctx = system.CreateDefaultContext()
    pctx = plant.CreateDefaultContext()
    plant.SetFreeBodyPose(pctx, plant.GetBodyByName("torso", model),
                          RigidTransform([x, y, geo.standing_height]))
    system.GetInputPort("state").FixValue(ctx, plant.GetPositionsAndVelocities(pctx))
    return ctx, pctx


def test_center_of_mass_standing(plant_parts):
    plant, model, geo = plant_parts
    com = CenterOfMass(plant, model)
    ctx, _ = _standing_at(com, plant, model, geo, 0.1, -0.2)
    np.testing.assert_allclose(com.GetOutputPort("com").Eval(ctx),
                               [0.1, -0.2, geo.standing_com_height], atol=1e-9)
    np.testing.assert_allclose(com.GetOutputPort("com_velocity").Eval(ctx), 0, atol=1e-12)


def test_foot_kinematics_positions_and_lateral(plant_parts):
    plant, model, geo = plant_parts
    feet = FootKinematics(plant, model)
    ctx, pctx = _standing_at(feet, plant, model, geo, 0.3, 0.1)
    p = feet.GetOutputPort("feet_position").Eval(ctx).reshape(4, 3)
    for i, leg in enumerate(LEGS):
        want = plant.GetBodyByName(f"{leg}_foot", model).EvalPoseInWorld(pctx).translation()
        np.testing.assert_allclose(p[i], want, atol=1e-12)
    np.testing.assert_allclose(feet.GetOutputPort("feet_lateral").Eval(ctx), p @ LATERAL_AXIS)
    # Left feet (1 LF, 4 LH) are left of the body: negative lateral.
    lateral = p @ LATERAL_AXIS + 0.1
    assert lateral[0] < 0 < lateral[1] and lateral[3] < 0 < lateral[2]


def test_closed_form_roll_pitch_yaw_is_drakes_at_random_attitudes():
    """rpy_from_quaternion (the IMU's, the fall check's) against Drake's
    RollPitchYaw of the same rotation, away from pitch = +-90 deg."""
    from pydrake.math import RotationMatrix
    from runner_drake.systems.sensing import rpy_from_quaternion
    rng = np.random.default_rng(11)
    for _ in range(200):
        want = rng.uniform([-math.pi, -1.4, -math.pi], [math.pi, 1.4, math.pi])
        q = RotationMatrix(RollPitchYaw(want)).ToQuaternion()
        for sign in (1.0, -1.0):                    # q and -q are one rotation
            got = rpy_from_quaternion(*(sign * q.wxyz()))
            np.testing.assert_allclose(got, want, atol=1e-9)
        # An unnormalised quaternion gives the same angles.
        np.testing.assert_allclose(rpy_from_quaternion(*(3.0 * q.wxyz())), want, atol=1e-9)


def test_imu_signals_at_a_yaw_by_hand():
    """Lateral = a . (sin yaw, -cos yaw, 0), roll acceleration = alpha . (cos
    yaw, sin yaw, 0) (the heading frame's lateral and forward axes), and the
    attitude is Drake's RollPitchYaw, at an attitude with every angle set."""
    from pydrake.math import RollPitchYaw, RotationMatrix
    from runner_drake.systems.sensing import imu_signals
    rpy = RollPitchYaw(0.1, -0.2, 0.7)
    q = RotationMatrix(rpy).ToQuaternion()
    quat = np.array([q.w(), q.x(), q.y(), q.z()])
    alpha = np.array([1.5, -2.5, 0.3])
    a = np.array([0.8, 1.9, -9.0])
    lateral, roll_acc, angles = imu_signals(quat, alpha, a)
    yaw = 0.7
    assert lateral == pytest.approx(a[0] * math.sin(yaw) - a[1] * math.cos(yaw))
    assert roll_acc == pytest.approx(alpha[0] * math.cos(yaw) + alpha[1] * math.sin(yaw))
    np.testing.assert_allclose(angles, [0.1, -0.2, 0.7], atol=1e-12)
