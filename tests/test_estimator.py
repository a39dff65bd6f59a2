"""The onboard state estimator's rules (core/estimator.py), on hand-built
signals: each checked against what it must give in closed form."""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix

from runner_drake.core.block import Inputs
from runner_drake.core.estimator import (ESTIMATOR_LAYOUT, GRAVITY, StateEstimator,
                                         attitude_step, leg_odometry, level_quaternion,
                                         loaded_feet, quaternion_matrix, velocity_step)

DT = 0.002
UP = np.array([0.0, 0.0, GRAVITY])


def rotation(roll, pitch, yaw=0.0):
    return RotationMatrix(RollPitchYaw(roll, pitch, yaw)).matrix()


def rpy_of(q):
    return RollPitchYaw(RotationMatrix(quaternion_matrix(q))).vector()


def test_quaternion_matrix_is_drakes():
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        from pydrake.common.eigen_geometry import Quaternion
        assert np.allclose(quaternion_matrix(q), RotationMatrix(Quaternion(q)).matrix(),
                           atol=1e-12)


def test_the_gyro_alone_integrates_a_constant_body_rate_exactly():
    """Gain 0: q(t) = q0 exp(w t), here a roll of 0.5 rad/s for 1 s after a
    pitch of 0.2 rad (so the body rate is not a world axis)."""
    q0 = np.array([math.cos(0.1), 0.0, math.sin(0.1), 0.0])     # pitch 0.2
    q = q0.copy()
    for _ in range(500):
        q = attitude_step(q, np.array([0.5, 0.0, 0.0]), UP, DT, 0.0, 1.0)
    want = rotation(0.0, 0.2) @ rotation(0.5, 0.0)
    assert np.allclose(quaternion_matrix(q), want, atol=1e-9)


def test_the_accelerometer_pulls_the_attitude_to_gravity_at_the_gain():
    """Held still at roll 10 deg, pitch -6 deg, started level: the angle
    between the estimated and the true "up" decays as exp(-gain t) (a
    first-order pull about the horizontal axis between them)."""
    R = rotation(math.radians(10), math.radians(-6))
    f_B = R.T @ UP
    up_true = f_B / GRAVITY
    gain = 0.5

    def error(q):
        return math.acos(min(1.0, float(quaternion_matrix(q)[2] @ up_true)))

    q = np.array([1.0, 0.0, 0.0, 0.0])
    e0 = error(q)
    for _ in range(int(2.0 / DT)):                   # one time constant: 1 / gain
        q = attitude_step(q, np.zeros(3), f_B, DT, gain, 1.0)
    assert error(q) == pytest.approx(e0 * math.exp(-1), rel=0.02)
    for _ in range(int(20.0 / DT)):
        q = attitude_step(q, np.zeros(3), f_B, DT, gain, 1.0)
    assert error(q) < 1e-5


def test_a_push_sized_sideways_force_does_not_tilt_the_estimate():
    """Level, with 1 g sideways (a 220 N push on 22 kg): over the 0.8 g gate
    the accelerometer is ignored; under it, it is read as gravity."""
    f_push = np.array([0.0, GRAVITY, GRAVITY])
    q = np.array([1.0, 0.0, 0.0, 0.0])
    for _ in range(100):
        q = attitude_step(q, np.zeros(3), f_push, DT, 0.5, 0.8)
    assert np.allclose(q, [1.0, 0.0, 0.0, 0.0])
    for _ in range(100):
        q = attitude_step(q, np.zeros(3), f_push, DT, 0.5, 1.5)
    assert rpy_of(q)[0] == pytest.approx(0.5 * 0.2 * math.sin(math.pi / 4), rel=0.05)


def test_level_quaternion_reads_roll_and_pitch_from_gravity():
    R = rotation(0.3, -0.2)
    assert np.allclose(rpy_of(level_quaternion(R.T @ UP)), [0.3, -0.2, 0.0], atol=1e-12)


def test_loaded_feet_are_those_within_the_margin_of_the_lowest():
    feet = np.array([[0.3, 0.2, -0.350], [0.3, -0.2, -0.305], [-0.3, -0.2, -0.342],
                     [-0.3, 0.2, -0.300]])
    assert list(loaded_feet(feet, 0.01)) == [1.0, 0.0, 1.0, 0.0]
    assert list(loaded_feet(feet, 0.06)) == [1.0, 1.0, 1.0, 1.0]


def test_leg_odometry_gives_the_torso_motion_that_keeps_the_loaded_feet_still():
    """Two feet fixed in world, the torso translating at v and turning at w:
    the feet relative to the torso (world axes) move at -(v + w x r); the
    odometry returns v. Feet in the air do not count."""
    v, w = np.array([0.2, -0.5, 0.05]), np.array([0.1, -0.3, 0.2])
    r = np.array([[0.3, 0.2, -0.35], [0.3, -0.2, -0.35], [-0.3, -0.2, -0.35],
                  [-0.3, 0.2, -0.35]])
    rate = -(v + np.cross(w, r))
    rate[1] = rate[3] = [5.0, 5.0, 5.0]                  # swinging feet
    got, ok = leg_odometry(w, r, rate, np.array([1.0, 0.0, 1.0, 0.0]))
    assert ok and np.allclose(got, v)
    assert not leg_odometry(w, r, rate, np.zeros(4))[1]


def test_the_velocity_filter_blends_imu_and_odometry_and_refuses_a_slip():
    """Predict: v + a dt, P + s_a^2 dt. Update: the Kalman gain P / (P + s_l^2).
    An innovation beyond the gate is refused (P keeps growing)."""
    v, P = np.zeros(3), np.full(3, 1e-3)
    a = np.array([1.0, 0.0, 0.0])
    v1, P1, ok = velocity_step(v, P, a, np.array([0.01, 0.0, 0.0]), True, DT, 1.0, 0.05, 3.0)
    Pp = 1e-3 + DT
    K = Pp / (Pp + 0.05 ** 2)
    assert ok
    assert v1[0] == pytest.approx(DT + K * (0.01 - DT))
    assert np.allclose(P1, (1 - K) * Pp)
    slip = np.array([1.0, 0.0, 0.0])                     # 1 m/s off: refused
    v2, P2, ok = velocity_step(v, P, a, slip, True, DT, 1.0, 0.05, 3.0)
    assert not ok and np.allclose(v2, a * DT) and np.allclose(P2, Pp)
    v3, P3, ok = velocity_step(v, P, a, slip, False, DT, 1.0, 0.05, 3.0)
    assert not ok and np.allclose(v3, v2)


def _estimator(**over):
    kw = dict(attitude_gain=0.2, accel_gate=0.8, process_noise=1.0,
              measurement_noise=0.05, innovation_gate=3.0, contact_margin=0.01,
              foot_height=0.02, position0=[0.0, 0.0, 0.37],
              initial_quaternion=[1.0, 0.0, 0.0, 0.0])
    kw.update(over)
    return StateEstimator(DT, **kw)


FEET = np.array([[0.3, 0.22, -0.35], [0.3, -0.22, -0.35], [-0.3, -0.22, -0.35],
                 [-0.3, 0.22, -0.35]])


def test_the_estimator_block_at_rest_stays_put_at_the_kinematic_height():
    block = _estimator()
    L = ESTIMATOR_LAYOUT
    m = block.memory0
    for k in range(200):
        m, _ = block.step(m, k * DT, Inputs(specific_force=UP, body_rate=np.zeros(3),
                                            feet_in_torso=FEET.reshape(-1)))
    out = {name: spec.fn(m) for name, spec in block.outputs.items()}
    assert np.allclose(out["quaternion"], [1, 0, 0, 0])
    assert np.allclose(out["velocity"], 0.0, atol=1e-12)
    assert np.allclose(out["acceleration"], 0.0, atol=1e-12)
    assert out["position"][2] == pytest.approx(0.02 + 0.35)
    assert list(out["loaded"]) == [1.0] * 4
    assert m[L.odometry_used][0] == 1.0


def test_the_estimator_block_tracks_a_torso_moving_over_planted_feet():
    """The torso moves sideways at 0.3 m/s over four planted feet (each step
    the feet, seen from the torso, shift by -v dt): the velocity converges to
    0.3 m/s and the position integrates it."""
    block = _estimator()
    L = ESTIMATOR_LAYOUT
    v = np.array([0.0, -0.3, 0.0])
    m = block.memory0
    feet = FEET.copy()
    for k in range(250):                                 # 0.5 s
        feet = feet - v * DT
        m, _ = block.step(m, k * DT, Inputs(specific_force=UP, body_rate=np.zeros(3),
                                            feet_in_torso=feet.reshape(-1)))
    assert np.allclose(m[L.velocity], v, atol=0.01)
    assert m[L.position][1] == pytest.approx(-0.3 * 0.5, abs=0.02)
    assert m[L.odometry_used][0] == 1.0


def test_the_estimator_ignores_gravity_while_odometry_is_refused():
    """After a refused odometry sample (a slip: the body accelerates in a way
    nothing else measures) the accelerometer does not pull the attitude; the
    gyro alone moves it. And a tick with a zero specific force (a moment of
    free fall) still integrates the gyro."""
    block = _estimator(attitude_gain=5.0)
    L = ESTIMATOR_LAYOUT
    tilted = rotation(0.2, 0.0).T @ UP                   # says: rolled 0.2 rad
    m = block.memory0.copy()
    m[L.started] = 1.0
    m[L.feet_previous] = FEET.reshape(-1)
    m[L.odometry_used] = 0.0
    m2, _ = block.step(m, 0.0, Inputs(specific_force=tilted, body_rate=np.zeros(3),
                                      feet_in_torso=FEET.reshape(-1)))
    assert np.allclose(m2[L.quaternion], [1.0, 0.0, 0.0, 0.0])
    m[L.odometry_used] = 1.0
    m3, _ = block.step(m, 0.0, Inputs(specific_force=tilted, body_rate=np.zeros(3),
                                      feet_in_torso=FEET.reshape(-1)))
    assert rpy_of(m3[L.quaternion])[0] > 0.0
    m4, _ = block.step(m, 0.0, Inputs(specific_force=np.zeros(3),
                                      body_rate=np.array([1.0, 0.0, 0.0]),
                                      feet_in_torso=FEET.reshape(-1)))
    assert rpy_of(m4[L.quaternion])[0] == pytest.approx(DT)
