"""Body sensing (the state estimation module): a torso IMU, the centre of
mass and the feet, from the plant's state (the feet and the centre of mass
by the compiled kinematics of systems/kinematics.py)."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.math import SpatialAcceleration
from pydrake.systems.framework import LeafSystem

from ..core.compiled import compiled
from ..core.trigger import heading_lateral
from ..frames import LATERAL_AXIS, LEGS
from .kinematics import RobotKinematics


class TorsoImu(LeafSystem):
    """What an attitude-estimating IMU on the torso reports.

    ``lateral_acc`` is the torso origin's acceleration, gravity removed (the
    IMU's specific force plus the gravity its attitude estimate predicts),
    along the heading frame's lateral axis: horizontal, positive to the
    robot's right (the paper's +x). Using the heading frame keeps the body's
    roll from leaking g sin(roll) into the signal. Attitude is
    roll/pitch/yaw of the torso (frames.py); ``roll_acc`` is the angular
    acceleration about the heading frame's forward axis (the paper's alpha of
    Eq. 11).

    Inputs:
        state (nq + nv): the plant's state.
        body_spatial_accelerations (abstract list of SpatialAcceleration):
            the plant's output of that name (one step old: Drake's sampled
            output ports describe the last plant step).

    Outputs:
        lateral_acc (1, m/s^2), rpy (3, rad), angular_velocity (3, rad/s,
        world), roll_acc (1, rad/s^2).
    """

    def __init__(self, plant, torso_body):
        super().__init__()
        self.nq, self.nv = plant.num_positions(), plant.num_velocities()
        self.iq = torso_body.floating_positions_start()
        self.iv = torso_body.floating_velocities_start_in_v()
        self.ibody = int(torso_body.index())
        self.state_port = self.DeclareVectorInputPort("state", self.nq + self.nv)
        self.acc_port = self.DeclareAbstractInputPort(
            "body_spatial_accelerations", Value([SpatialAcceleration()]))
        self.DeclareVectorOutputPort("lateral_acc", 1, self._calc_lateral)
        self.DeclareVectorOutputPort(
            "rpy", 3, self._calc_rpy,
            prerequisites_of_calc={self.input_port_ticket(self.state_port.get_index())})
        self.DeclareVectorOutputPort(
            "angular_velocity", 3, self._calc_w,
            prerequisites_of_calc={self.input_port_ticket(self.state_port.get_index())})
        self.DeclareVectorOutputPort("roll_acc", 1, self._calc_roll_acc)

    def _rpy(self, context):
        x = self.state_port.Eval(context)
        return rpy_from_quaternion(*x[self.iq:self.iq + 4])

    def _acc(self, context):
        accs = self.acc_port.Eval(context)
        return accs[self.ibody]

    def _calc_rpy(self, context, output):
        output.SetFromVector(self._rpy(context))

    def _calc_w(self, context, output):
        x = self.state_port.Eval(context)
        output.SetFromVector(x[self.nq + self.iv:self.nq + self.iv + 3])

    def _signals(self, context):
        x = self.state_port.Eval(context)
        acc = self._acc(context)
        return imu_signals(x[self.iq:self.iq + 4], acc.rotational(), acc.translational())

    def _calc_lateral(self, context, output):
        output.SetAtIndex(0, self._signals(context)[0])

    def _calc_roll_acc(self, context, output):
        output.SetAtIndex(0, self._signals(context)[1])


def imu_signals(quaternion, alpha_W, a_W):
    """TorsoImu's (lateral_acc (m/s^2), roll_acc (rad/s^2), rpy (3, rad))
    from the torso quaternion (w, x, y, z) and its spatial acceleration in
    world: angular alpha_W and translational a_W of the torso origin (the
    floating joint's generalized acceleration is exactly this). The heading
    frame's lateral and forward axes are R_WH @ LATERAL_AXIS = (sin yaw,
    -cos yaw, 0) and R_WH @ FORWARD_AXIS = (cos yaw, sin yaw, 0) (frames.py);
    their products with the accelerations are written out. Compiled by numba
    (the fused controller runs it at every tick)."""
    lateral, roll_acc, roll, pitch, yaw = _imu_jit(
        np.ascontiguousarray(quaternion, dtype=float),
        np.ascontiguousarray(alpha_W, dtype=float), np.ascontiguousarray(a_W, dtype=float))
    return lateral, roll_acc, np.array([roll, pitch, yaw])


def _rpy_tuple(w, x, y, z):
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


_rpy_jit = compiled(_rpy_tuple)


def _imu_jit(q, alpha_W, a_W):
    roll, pitch, yaw = _rpy_jit(q[0], q[1], q[2], q[3])
    c, s = math.cos(yaw), math.sin(yaw)
    return (s * a_W[0] - c * a_W[1], c * alpha_W[0] + s * alpha_W[1], roll, pitch, yaw)


_imu_jit = compiled(_imu_jit)


def _rpy_series(q):
    """rpy (3, n) of the quaternions q (4, n), each by _rpy_tuple."""
    n = q.shape[1]
    out = np.empty((3, n))
    for k in range(n):
        out[0, k], out[1, k], out[2, k] = _rpy_jit(q[0, k], q[1, k], q[2, k], q[3, k])
    return out


_rpy_series = compiled(_rpy_series)


def rpy_series(quaternions) -> np.ndarray:
    """rpy (3, n, rad) of a log of quaternions (4, n; w, x, y, z), as
    :func:`rpy_from_quaternion` gives each, in one compiled call."""
    q = np.ascontiguousarray(quaternions, dtype=float).reshape(4, -1)
    return _rpy_series(q)


def rpy_from_quaternion(w, x, y, z) -> np.ndarray:
    """Drake's RollPitchYaw (R = Rz(yaw) Ry(pitch) Rx(roll)) of a unit
    quaternion, by the closed form (cheaper than building a RotationMatrix;
    tests/test_sensing.py checks it against Drake away from pitch = +-90 deg)."""
    return np.array(_rpy_tuple(float(w), float(x), float(y), float(z)))


class CenterOfMass(LeafSystem):
    """Whole-robot centre of mass from the plant state.

    Input: state (nq + nv).
    Outputs: com (3, m, world), com_velocity (3, m/s, world), com_lateral and
    com_lateral_velocity (1 each, m and m/s: the paper's lateral x, positive
    to the robot's right, world-fixed), heading_lateral_velocity (1, m/s:
    along the torso heading's lateral axis, core.trigger.heading_lateral).
    """

    def __init__(self, plant, model):
        super().__init__()
        self.kinematics = RobotKinematics(plant, model)
        n = plant.num_positions() + plant.num_velocities()
        self.state_port = self.DeclareVectorInputPort("state", n)
        self.DeclareVectorOutputPort("com", 3, self._calc_com)
        self.DeclareVectorOutputPort("com_velocity", 3, self._calc_vel)
        self.DeclareVectorOutputPort(
            "com_lateral", 1, lambda c, o: o.SetAtIndex(
                0, LATERAL_AXIS @ self._com(c)))
        self.DeclareVectorOutputPort(
            "com_lateral_velocity", 1, lambda c, o: o.SetAtIndex(
                0, LATERAL_AXIS @ self._com_velocity(c)))
        iq = plant.GetBodyByName("torso", model).floating_positions_start()
        self.DeclareVectorOutputPort(
            "heading_lateral_velocity", 1, lambda c, o: o.SetAtIndex(0, heading_lateral(
                self._com_velocity(c), _rpy_jit(*self.state_port.Eval(c)[iq:iq + 4])[2])))

    def _com(self, context):
        return self.kinematics.whole_body(self.state_port.Eval(context))[0]

    def _com_velocity(self, context):
        return self.kinematics.whole_body(self.state_port.Eval(context))[1]

    def _calc_com(self, context, output):
        output.SetFromVector(self._com(context))

    def _calc_vel(self, context, output):
        output.SetFromVector(self._com_velocity(context))


class FootKinematics(LeafSystem):
    """Foot positions from the plant state.

    Input: state (nq + nv).
    Outputs:
        feet_position (12, m): the four foot centres in world, [x, y, z] leg
            by leg (legs 1 LF, 2 RF, 3 RH, 4 LH).
        feet_lateral (4, m): each foot centre's lateral position (world,
            positive right).
    """

    def __init__(self, plant, model):
        super().__init__()
        self.kinematics = RobotKinematics(plant, model)
        n = plant.num_positions() + plant.num_velocities()
        self.state_port = self.DeclareVectorInputPort("state", n)
        self.DeclareVectorOutputPort("feet_position", 12, self._calc_position)
        self.DeclareVectorOutputPort("feet_lateral", 4, self._calc_lateral)

    def _feet(self, context):
        return self.kinematics.whole_body(self.state_port.Eval(context))[2]

    def _calc_position(self, context, output):
        output.SetFromVector(self._feet(context).reshape(-1))

    def _calc_lateral(self, context, output):
        output.SetFromVector(self._feet(context) @ LATERAL_AXIS)


def lm_state_rows(plant, index) -> np.ndarray:
    """Where [q_lm (4, m, positive left); v_lm (4, m/s)] of legs 1-4 sit in
    the plant state: the joint map's lm_joint_state."""
    nq = plant.num_positions()
    return np.array([index.position[(leg, "lm")] for leg in LEGS]
                    + [nq + index.velocity[(leg, "lm")] for leg in LEGS])


def lm_joint_state_selector(plant, index):
    """A compiled MatrixGain picking lm_state_rows out of the plant state
    (no Python per read)."""
    from pydrake.systems.primitives import MatrixGain
    n = plant.num_positions() + plant.num_velocities()
    return MatrixGain(np.eye(n)[lm_state_rows(plant, index)])
