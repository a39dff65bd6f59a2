"""Sensing: the Butterworth filter, the torso IMU and the CoM."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialAcceleration
from pydrake.systems.framework import DiagramBuilder

from runner_drake.config import PlantConfig
from runner_drake.model import make_runner
from runner_drake.sensing import (
    CenterOfMass,
    TorsoImu,
    butterworth_lowpass,
    butterworth_state_space,
)


def discrete_gain(system, f_hz, dt):
    """|H(e^{j w dt})| of a discrete LinearSystem."""
    A, B, C, D = system.A(), system.B(), system.C(), system.D()
    z = np.exp(1j * 2 * math.pi * f_hz * dt)
    H = C @ np.linalg.solve(z * np.eye(A.shape[0]) - A, B) + D
    return abs(H[0, 0])


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_butterworth_minus_3db_at_cutoff(order):
    dt = 1e-3
    f = butterworth_lowpass(1.67, order, dt)
    assert discrete_gain(f, 1e-4, dt) == pytest.approx(1.0, abs=1e-6)
    assert 20 * math.log10(discrete_gain(f, 1.67, dt)) == pytest.approx(-3.01, abs=0.05)
    # Roll-off of 20 n dB per decade well above cut-off.
    g = discrete_gain(f, 16.7, dt)
    assert 20 * math.log10(g) == pytest.approx(-20 * order, abs=1.0)


def test_butterworth_order_2_matches_notes_formula():
    A, B, C, D = butterworth_state_space(1.67, 2)
    wc = 2 * math.pi * 1.67
    np.testing.assert_allclose(A, [[0, 1], [-wc ** 2, -math.sqrt(2) * wc]])
    np.testing.assert_allclose(C, [[wc ** 2, 0]])


@pytest.fixture(scope="module")
def plant_parts():
    builder = DiagramBuilder()
    plant, sg, model, geo, index = make_runner(builder, PlantConfig())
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


def test_center_of_mass_standing(plant_parts):
    plant, model, geo = plant_parts
    com = CenterOfMass(plant, model)
    ctx = com.CreateDefaultContext()
    pctx = plant.CreateDefaultContext()
    plant.SetFreeBodyPose(pctx, plant.GetBodyByName("torso", model),
                          RigidTransform([0.1, -0.2, geo.standing_height]))
    com.GetInputPort("state").FixValue(ctx, plant.GetPositionsAndVelocities(pctx))
    np.testing.assert_allclose(com.GetOutputPort("com").Eval(ctx),
                               [0.1, -0.2, geo.standing_com_height], atol=1e-9)
    np.testing.assert_allclose(com.GetOutputPort("com_velocity").Eval(ctx), 0, atol=1e-12)
