"""Metrics: fall detection and zero crossings."""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix

from runner_drake.metrics import fall_check, torso_lowest_point, upward_zero_crossings

HALF = np.array([0.28, 0.14, 0.06])


def quat(roll=0.0, pitch=0.0):
    return RotationMatrix(RollPitchYaw(roll, pitch, 0.0)).ToQuaternion().wxyz()


def test_upright_is_not_a_fall():
    assert fall_check(quat(), [0, 0, 0.34], HALF, 60, 0.005) is None


def test_roll_pitch_and_torso_contact_are_falls():
    assert "roll" in fall_check(quat(roll=math.radians(61)), [0, 0, 0.34], HALF, 60, 0.005)
    assert "pitch" in fall_check(quat(pitch=math.radians(-61)), [0, 0, 0.34], HALF, 60, 0.005)
    assert "torso" in fall_check(quat(), [0, 0, 0.05], HALF, 60, 0.005)
    assert "non-finite" in fall_check([np.nan, 0, 0, 0], [0, 0, 0.3], HALF, 60, 0.005)


def test_torso_lowest_point_when_rolled():
    r = math.radians(30)
    z = torso_lowest_point(quat(roll=r), [0, 0, 0.3], HALF)
    assert z == pytest.approx(0.3 - 0.14 * math.sin(r) - 0.06 * math.cos(r))


def test_upward_zero_crossings_of_a_sine():
    t = np.linspace(0, 3, 3001)
    tc = upward_zero_crossings(t, np.sin(2 * math.pi * 1.67 * t + 0.3))
    assert np.mean(np.diff(tc)) == pytest.approx(1 / 1.67, rel=1e-4)


def test_torso_lowest_point_matches_drake_rotation_for_any_attitude():
    from pydrake.common.eigen_geometry import Quaternion
    from pydrake.math import RollPitchYaw, RotationMatrix
    rng = np.random.default_rng(3)
    half = np.array([0.2, 0.14, 0.06])
    for _ in range(20):
        q = rng.normal(size=4) * 2.0            # not normalised on purpose
        R = RotationMatrix(Quaternion(q / np.linalg.norm(q))).matrix()
        expected = 0.3 - np.abs(R[2, :]) @ half
        assert torso_lowest_point(q, [0, 0, 0.3], half) == pytest.approx(expected, abs=1e-12)
        rpy = RollPitchYaw(RotationMatrix(Quaternion(q / np.linalg.norm(q)))).vector()
        angle = math.degrees(max(abs(rpy[0]), abs(rpy[1])))
        reason = fall_check(q, [0, 0, 0.3], [0, 0, 0], angle - 1e-6, -1.0)
        assert reason is not None and ("roll" in reason or "pitch" in reason)
