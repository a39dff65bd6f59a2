"""The onboard state estimator: what the robot knows of its torso from an IMU
and its joint encoders (``sensing.mode: onboard``).

Three rules, each a function, and the block that runs them at the IMU rate:

* **Attitude** (:func:`attitude_step`): a complementary filter in Mahony's
  form. The gyro's body rate is integrated on the unit quaternion q_WB; the
  accelerometer's specific force f_B, which at rest points along the body's
  "up" R_WB^T e_z, pulls the estimate towards it with the rate correction
      w_c = k_p (f_B / |f_B|) x (R_WB^T e_z),
  applied only while the horizontal part of R_WB f_B is under gate g (a
  push's acceleration is not gravity; the trot's footfalls reach 0.6 g
  sideways, a 220 N push 1 g) and the last leg-odometry sample was
  accepted (a slipping foot: the body accelerates unmeasured). Roll and pitch are observable this way; yaw
  is the integrated gyro.
* **Foot contact** (:func:`loaded_feet`): a foot is loaded when, in the
  gravity-aligned torso frame (the estimated R_WB applied to the encoders'
  foot positions), it is within ``margin`` of the lowest foot.
* **Torso velocity** (:func:`velocity_step`): a linear Kalman filter per
  world axis. The prediction integrates the IMU's acceleration
      a_W = R_WB f_B + g_W,      v <- v + a_W dt,   P <- P + s_a^2 dt;
  the measurement is leg odometry: a loaded foot stays put, so the torso
  moves at
      v_leg = -mean_i (w_W x r_i + R_WB d(p_i^B)/dt),   r_i = R_WB p_i^B
  over the loaded feet i (p_i^B: the foot in the torso frame, from the
  encoders), with variance s_l^2:
      K = P / (P + s_l^2),   v <- v + K (v_leg - v),   P <- (1 - K) P,
  refused when the innovation is more than ``gate`` standard deviations
  (a slipping foot: a push above the feet's friction slides them, and
  odometry then reads the legs' motion as the torso's).
  The position integrates v; its height is the loaded feet's depth below
  the torso (plus ``foot_height``, the foot origin's height on flat ground),
  since an IMU alone cannot hold it.

The torso's horizontal position drifts (nothing onboard observes it), which
matters to no controller rule: each uses positions relative to the feet,
taken from the same estimate.

Inputs (the sensors' signals, nothing from the simulator's state):
    specific_force (3, m/s^2, torso frame): the accelerometer.
    body_rate (3, rad/s, torso frame): the gyroscope.
    feet_in_torso (12, m): the four foot origins in the torso frame, from the
        encoders' joint angles (the shell's kinematics), leg by leg.

Memory (``ESTIMATOR_LAYOUT``): see the layout's names.

Outputs: quaternion (4, w x y z, R_WB), angular_velocity (3, rad/s, world),
velocity (3, m/s, world), position (3, m, world), acceleration (3, m/s^2,
world, gravity removed), angular_acceleration (3, rad/s^2, world; the
differenced rate through a first-order low-pass of ``alpha_time_constant``),
loaded (4, 1 = loaded).
"""

from __future__ import annotations

import math

import numpy as np

from .block import ALL, Block, Output
from .compiled import compiled
from .kinematics import quaternion_matrix
from .layout import Layout

GRAVITY = 9.81

ESTIMATOR_LAYOUT = Layout(
    quaternion=4,            # q_WB (w, x, y, z)
    angular_velocity=3,      # w_WB in world (rad/s)
    velocity=3,              # v_WB in world (m/s)
    velocity_variance=3,     # the Kalman filter's P, per axis ((m/s)^2)
    position=3,              # p_WB (m)
    acceleration=3,          # a_WB in world, gravity removed (m/s^2)
    angular_acceleration=3,  # filtered d(w_WB)/dt (rad/s^2)
    feet_previous=12,        # last sample's feet_in_torso (m)
    loaded=4,                # 1 = the foot is estimated loaded
    odometry_used=1,         # 1 = the last leg-odometry sample was accepted
    started=1,               # 0 until the first sample has set the attitude
)


# Each rule is one function, compiled by numba (the estimator runs at every IMU
# sample) and callable from Python as it is.


def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


_cross = compiled(_cross)


def quaternion_multiply(a, b):
    """The Hamilton product a b of quaternions (w, x, y, z)."""
    return np.array([a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                     a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                     a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                     a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]])


quaternion_multiply = compiled(quaternion_multiply)


def rotation_quaternion(w_B, dt):
    """The quaternion of a rotation by the body rate ``w_B`` held for ``dt``."""
    angle = math.sqrt(w_B[0] ** 2 + w_B[1] ** 2 + w_B[2] ** 2) * dt
    if angle < 1e-12:
        return np.array([1.0, 0.5 * w_B[0] * dt, 0.5 * w_B[1] * dt, 0.5 * w_B[2] * dt])
    k = math.sin(angle / 2) * dt / angle
    return np.array([math.cos(angle / 2), k * w_B[0], k * w_B[1], k * w_B[2]])


rotation_quaternion = compiled(rotation_quaternion)


def level_quaternion(f_B):
    """The yaw-free attitude whose "up" is the specific force ``f_B`` (an
    accelerometer at rest)."""
    roll = math.atan2(f_B[1], f_B[2])
    pitch = math.atan2(-f_B[0], math.hypot(f_B[1], f_B[2]))
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    return np.array([cp * cr, cp * sr, sp * cr, -sp * sr])


level_quaternion = compiled(level_quaternion)


def attitude_step(q, w_B, f_B, dt, gain, gate):
    """The complementary filter's step: q_WB after ``dt`` (module docstring).
    The accelerometer corrects only while the horizontal part of the
    specific force (in the estimated world frame) is under ``gate`` g."""
    rate = w_B.copy()
    norm = math.sqrt(f_B[0] ** 2 + f_B[1] ** 2 + f_B[2] ** 2)
    if gain > 0 and norm > 0:
        R = quaternion_matrix(q)
        f_W = R @ f_B
        if math.hypot(f_W[0], f_W[1]) <= gate * GRAVITY:
            rate += gain * _cross(f_B / norm, R[2].copy())      # R[2] = R^T e_z
    q = quaternion_multiply(q, rotation_quaternion(rate, dt))
    return q / math.sqrt(np.sum(q * q))


attitude_step = compiled(attitude_step)


def loaded_feet(feet_W, margin):
    """1 for each foot (rows of ``feet_W``, gravity-aligned, relative to the
    torso) within ``margin`` (m) of the lowest, else 0."""
    z = feet_W[:, 2]
    return (z <= z.min() + margin).astype(np.float64)


loaded_feet = compiled(loaded_feet)


def leg_odometry(w_W, feet_W, feet_rate_W, loaded):
    """(the torso velocity (world) that keeps the loaded feet still: the mean
    of -(w_W x r_i + dr_i) over them, whether any foot is loaded)."""
    v = np.zeros(3)
    n = 0
    for i in range(feet_W.shape[0]):
        if loaded[i] > 0.5:
            v -= _cross(w_W, feet_W[i].copy()) + feet_rate_W[i]
            n += 1
    if n == 0:
        return v, False
    return v / n, True


leg_odometry = compiled(leg_odometry)


def velocity_step(v, P, a_W, v_leg, have_leg, dt, process_noise, measurement_noise, gate):
    """One predict (IMU) and update (leg odometry, if ``have_leg``) of the
    per-axis velocity Kalman filter: (v, P, accepted). The odometry is
    refused (a foot slipping, a leg moving a sliding foot) when its
    innovation's normalised size sqrt(sum (v_leg - v)^2 / (P + s_l^2))
    exceeds ``gate``."""
    v = v + a_W * dt
    P = P + process_noise ** 2 * dt
    if not have_leg:
        return v, P, False
    S = P + measurement_noise ** 2
    innovation = v_leg - v
    if np.sum(innovation ** 2 / S) > gate ** 2:
        return v, P, False
    K = P / S
    return v + K * innovation, (1.0 - K) * P, True


velocity_step = compiled(velocity_step)


class StateEstimator(Block):
    """The onboard estimator block (module docstring): a discrete block at
    the IMU period."""

    name = "state_estimator"
    kind = "discrete"
    inputs = {"specific_force": 3, "body_rate": 3, "feet_in_torso": 12}

    def __init__(self, period: float, *, attitude_gain: float, accel_gate: float,
                 process_noise: float, measurement_noise: float, innovation_gate: float,
                 contact_margin: float,
                 foot_height: float, position0, initial_quaternion=None,
                 alpha_time_constant: float = 0.02):
        self.period = period
        self.attitude_gain, self.accel_gate = attitude_gain, accel_gate
        self.initial_quaternion = initial_quaternion
        self.process_noise, self.measurement_noise = process_noise, measurement_noise
        self.innovation_gate = innovation_gate
        self.contact_margin, self.foot_height = contact_margin, foot_height
        self.alpha_blend = period / (alpha_time_constant + period)
        self.layout = ESTIMATOR_LAYOUT
        m = np.zeros(self.layout.size)
        m[self.layout.quaternion] = (initial_quaternion if initial_quaternion is not None
                                     else [1.0, 0.0, 0.0, 0.0])
        m[self.layout.position] = position0
        m[self.layout.velocity_variance] = measurement_noise ** 2
        self.memory0 = m
        L = self.layout
        self.outputs = {name: Output(L.width(name), lambda mem, s=L[name]: mem[s], doc)
                        for name, doc in (
                            ("quaternion", "q_WB (w, x, y, z)"),
                            ("angular_velocity", "w_WB in world (rad/s)"),
                            ("velocity", "v_WB in world (m/s)"),
                            ("position", "p_WB (m)"),
                            ("acceleration", "a_WB in world, gravity removed (m/s^2)"),
                            ("angular_acceleration", "filtered dw_WB/dt (rad/s^2)"),
                            ("loaded", "1 = the foot is estimated loaded"))}

        #: The constants of estimator_sample, in ESTIMATOR_PARAMS order.
        self.params = np.array([period, attitude_gain, accel_gate, process_noise,
                                measurement_noise, innovation_gate, contact_margin,
                                foot_height, self.alpha_blend,
                                1.0 if initial_quaternion is None else 0.0])

    def step(self, memory, t, inputs):
        m = np.array(memory, dtype=float)
        estimator_sample(
            m, np.ascontiguousarray(inputs.get("specific_force"), dtype=float),
            np.ascontiguousarray(inputs.get("body_rate"), dtype=float),
            np.ascontiguousarray(inputs.get("feet_in_torso"), dtype=float).reshape(4, 3),
            self.params)
        return m, ALL


#: The order of StateEstimator.params.
ESTIMATOR_PARAMS = ("period", "attitude_gain", "accel_gate", "process_noise",
                    "measurement_noise", "innovation_gate", "contact_margin", "foot_height",
                    "alpha_blend", "level_start")


_L = ESTIMATOR_LAYOUT
_Q, _W, _V, _P = (_L[k].start for k in ("quaternion", "angular_velocity", "velocity",
                                         "velocity_variance"))
_POS, _ACC, _ALPHA, _FEET = (_L[k].start for k in ("position", "acceleration",
                                                    "angular_acceleration", "feet_previous"))
_LOADED, _USED, _STARTED = (_L[k].start for k in ("loaded", "odometry_used", "started"))


def estimator_step(m, f_B, w_B, feet_B, dt, attitude_gain, accel_gate, process_noise,
                   measurement_noise, innovation_gate, contact_margin, foot_height,
                   alpha_blend):
    """One sample of the estimator (module docstring) on the memory ``m``
    (ESTIMATOR_LAYOUT), in place."""
    # While leg odometry is refused (a foot slipping: the body accelerates in
    # a way nothing else measures) the accelerometer is not read as gravity.
    gain = attitude_gain if m[_USED] > 0.5 else 0.0
    q = attitude_step(m[_Q:_Q + 4].copy(), w_B, f_B, dt, gain, accel_gate)
    R = quaternion_matrix(q)
    w_W = R @ w_B
    a_W = R @ f_B
    a_W[2] -= GRAVITY
    feet_W = feet_B @ R.T
    feet_rate_W = (feet_B - m[_FEET:_FEET + 12].copy().reshape(4, 3)) @ R.T / dt
    loaded = loaded_feet(feet_W, contact_margin)
    v_leg, have_leg = leg_odometry(w_W, feet_W, feet_rate_W, loaded)
    v, P, accepted = velocity_step(m[_V:_V + 3].copy(), m[_P:_P + 3].copy(), a_W, v_leg,
                                   have_leg, dt, process_noise, measurement_noise,
                                   innovation_gate)
    depth = 0.0
    n = 0
    for i in range(4):
        if loaded[i] > 0.5:
            depth += feet_W[i, 2]
            n += 1
    m[_POS:_POS + 3] += v * dt
    m[_POS + 2] = foot_height - depth / n
    alpha = (w_W - m[_W:_W + 3]) / dt
    m[_ALPHA:_ALPHA + 3] += alpha_blend * (alpha - m[_ALPHA:_ALPHA + 3])
    m[_Q:_Q + 4] = q
    m[_W:_W + 3] = w_W
    m[_V:_V + 3] = v
    m[_P:_P + 3] = P
    m[_ACC:_ACC + 3] = a_W
    m[_FEET:_FEET + 12] = feet_B.reshape(-1)
    m[_LOADED:_LOADED + 4] = loaded
    m[_USED] = 1.0 if accepted else 0.0


estimator_step = compiled(estimator_step)


def estimator_sample(m, f_B, w_B, feet_B, params):
    """One sample on the memory ``m``, in place: the first sets the feet's
    previous positions (and, with level_start, the attitude from the
    specific force: level_quaternion), then estimator_step. ``params``:
    StateEstimator.params (ESTIMATOR_PARAMS)."""
    if m[_STARTED] < 0.5:
        if params[9] > 0.5:
            m[_Q:_Q + 4] = level_quaternion(f_B)
        m[_FEET:_FEET + 12] = feet_B.reshape(-1)
        m[_STARTED] = 1.0
    estimator_step(m, f_B, w_B, feet_B, params[0], params[1], params[2], params[3],
                   params[4], params[5], params[6], params[7], params[8])


estimator_sample = compiled(estimator_sample)
