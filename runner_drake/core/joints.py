"""The joint map: oscillator outputs to the plant's desired joint state
(Eqs. 1, 10, 14), the LM joints' tracking rules and the crouch's inverse
kinematics."""

from __future__ import annotations

import math

import numpy as np

from ..frames import LEGS
from .amplitudes import hip_amplitude
from .block import Block, Output
from .compiled import compiled

#: The LM force limit that means "unlimited" (N).
UNLIMITED = 1e9


def lateral_offset(kind, height, offset, q):
    """The foot's lateral displacement (m, positive left) for the lateral
    joint's position q: q itself for a prismatic slide (kind 0, Runner's LM
    joint), and for a hip abduction (kind 1) turning by q (rad) about the
    forward axis, the foot centre ``height`` below and ``offset`` beside
    (y, m) the axis at q = 0:

        dy = height sin q - offset (1 - cos q)

    (the leg length times the sine of the angle, and the hip's side offset
    turning with it)."""
    if kind == 0.0:
        return q
    return height * math.sin(q) - offset * (1.0 - math.cos(q))


lateral_offset = compiled(lateral_offset)


def lateral_offsets(kind, height, offset, q):
    """lateral_offset of every value of the float array ``q`` (a new array
    of its shape: the logs' series)."""
    flat = q.ravel()
    out = np.empty(flat.shape[0])
    for i in range(flat.shape[0]):
        out[i] = lateral_offset(kind, height, offset, flat[i])
    return out.reshape(q.shape)


lateral_offsets = compiled(lateral_offsets)


def lateral_rate(kind, height, offset, q):
    """d(lateral_offset)/dq at q (m per m or per rad): 1 for a slide,
    height cos q - offset sin q for an abduction."""
    if kind == 0.0:
        return 1.0
    return height * math.cos(q) - offset * math.sin(q)


lateral_rate = compiled(lateral_rate)


def lateral_position(kind, height, offset, dy):
    """The lateral joint's position giving the foot displacement dy (m):
    the inverse of lateral_offset. For an abduction, with R = hypot(height,
    offset) and b = atan2(offset, height), height sin q + offset cos q =
    R sin(q + b) = offset + dy, so q = asin((offset + dy) / R) - b (the
    argument held within [-1, 1])."""
    if kind == 0.0:
        return dy
    r = math.hypot(height, offset)
    s = min(max((offset + dy) / r, -1.0), 1.0)
    return math.asin(s) - math.atan2(offset, height)


lateral_position = compiled(lateral_position)


def limit_pd_force(q_d, v_d, q, v, kp, kd, limit):
    """Targets whose PD force kp (q_d - q) + kd (v_d - v) stays within +-limit.

    Where the force would exceed the limit, the target becomes
    q_d' = q + F' / kp, v_d' = v with F' the force clipped to the limit
    (the rule the joint map's kernel applies to each LM joint).
    """
    force = kp * (q_d - q) + kd * (v_d - v)
    over = np.abs(force) > limit
    clipped = np.clip(force, -limit, limit)
    return (np.where(over, q + clipped / kp, q_d), np.where(over, v, v_d))


#: The constants of each leg, one row per leg (legs 1 LF, 2 RF, 3 RH, 4 LH)
#: of the joint map's LEG_TABLE, by column: where each joint sits in the
#: desired state, the knee sign of Eq. 14, the linkage ratio of Eq. 1, the
#: lateral joint's range as foot offset (m) and in-plant PD gains per metre
#: of foot offset (N/m, N s/m), the leg's two-link geometry (m, rad) for the
#: crouch, and the lateral joint's kind (0 slide, 1 abduction) with its
#: foot height and side offset (lateral_offset). One 2-D array crosses into
#: the compiled kernel cheaply; the kernel reads it by these column names.
LEG_COLUMNS = ("i_hip", "i_knee", "i_lm", "knee_sign", "ratio", "lm_lo", "lm_hi", "lm_kp",
               "lm_kd", "thigh_length", "shank_length", "hip_to_foot", "rest_thigh_angle",
               "rest_shank_angle", "lateral_kind", "lateral_height", "lateral_offset",
               "lm_damping_exponent")
(I_HIP, I_KNEE, I_LM, KNEE_SIGN_COL, RATIO, LM_LO, LM_HI, LM_KP, LM_KD, THIGH, SHANK,
 HIP_TO_FOOT, REST_THETA, REST_GAMMA, LAT_KIND, LAT_HEIGHT, LAT_OFFSET, LM_DAMP_EXP) = \
    range(len(LEG_COLUMNS))


def crouch_offsets(l_h, l_k, d, rest_theta, rest_gamma, knee_sign, drop):
    """(hip, knee) offsets (rad) that lower the hip by ``drop`` (m) with the
    foot kept under it: two-link inverse kinematics of the leg (thigh l_h,
    shank l_k, hip-foot distance d).

    With h = d - drop the thigh's angle from the hip-foot line becomes
    theta' = acos((l_h^2 + h^2 - l_k^2) / (2 l_h h)), the shank's gamma' =
    acos((l_k^2 + h^2 - l_h^2) / (2 l_k h)); both fold further by dt = theta'
    - theta and ds = gamma' - gamma (theta, gamma: the same formulas at
    drop = 0, so no drop gives exactly 0). The hip turns by -sign dt and the
    knee by -sign (dt + ds), sign = the leg's knee sign (robots/; Runner: +1 elbow fore legs, -1 knee
    hind legs), so that drop > 0 flexes every leg the way its swing does.
    """
    h = d - drop
    theta = math.acos((l_h * l_h + h * h - l_k * l_k) / (2.0 * l_h * h))
    gamma = math.acos((l_k * l_k + h * h - l_h * l_h) / (2.0 * l_k * h))
    dt = theta - rest_theta
    ds = gamma - rest_gamma
    return -knee_sign * dt, -knee_sign * (dt + ds)


crouch_offsets = compiled(crouch_offsets)


def joint_targets(P, hip_scale, unit, x, y, dx, dy, mu, knee_amplitude,
                  lm_slide_amplitude, lm_foot_offset, leg_hold, lm_gain, lm_force_limit,
                  lm_joint_state, drop, out):
    """[q_d; v_d] into ``out`` (2 na) for the leg table P (rows: legs;
    columns: LEG_COLUMNS): the equations of the JointMap docstring, leg by
    leg."""
    na = out.shape[0] // 2
    for k in range(2 * na):
        out[k] = 0.0
    n8 = x.shape[0] == 8
    for i in range(4):
        i_hip, i_knee, i_lm = int(P[i, I_HIP]), int(P[i, I_KNEE]), int(P[i, I_LM])
        keep = 1.0 - min(max(leg_hold[i], 0.0), 1.0)
        # Hip, Eq. 10 scaling.
        q_hip = hip_scale * x[i] * keep
        v_hip = hip_scale * dx[i] * keep
        # Knee, Eq. 14 (second case read as 0 for y > 0, stance).
        gain = P[i, KNEE_SIGN_COL] * knee_amplitude[i] / math.sqrt(mu[i]) * keep
        swing = y[i] <= 0.0
        q_knee = gain * y[i] if swing else 0.0
        v_knee = gain * dy[i] if swing else 0.0
        if drop != 0.0:
            hip_off, knee_off = crouch_offsets(
                P[i, THIGH], P[i, SHANK], P[i, HIP_TO_FOOT],
                P[i, REST_THETA], P[i, REST_GAMMA], P[i, KNEE_SIGN_COL], drop)
            q_hip = q_hip + hip_off
            q_knee = q_knee + knee_off
        # LM, Eq. 1: foot = ratio x_L, x_L = X_L x_{4+i} / sqrt(mu0).
        foot = lm_foot_offset[i]
        foot_rate = 0.0
        if n8:
            amp = lm_slide_amplitude[i] * P[i, RATIO] * unit
            foot = foot + amp * x[4 + i]
            foot_rate = amp * dx[4 + i]
        lo, hi = P[i, LM_LO], P[i, LM_HI]
        q_lm = min(max(-foot, lo), hi)
        v_lm = -foot_rate if lo < -foot < hi else 0.0
        # The rule runs in foot offset (m): the joint's state converted.
        kind, height, side = P[i, LAT_KIND], P[i, LAT_HEIGHT], P[i, LAT_OFFSET]
        q_joint = lm_joint_state[i]
        q_meas = lateral_offset(kind, height, side, q_joint)
        v_meas = lm_joint_state[4 + i] * lateral_rate(kind, height, side, q_joint)
        q_lm = q_meas + lm_gain[i] * (q_lm - q_meas)
        v_lm = v_meas + lm_gain[i] ** P[i, LM_DAMP_EXP] * (v_lm - v_meas)
        # limit_pd_force, one joint.
        limit = lm_force_limit[i]
        force = P[i, LM_KP] * (q_lm - q_meas) + P[i, LM_KD] * (v_lm - v_meas)
        if abs(force) > limit:
            q_lm = q_meas + min(max(force, -limit), limit) / P[i, LM_KP]
            v_lm = v_meas
        if kind != 0.0:
            q_lm = lateral_position(kind, height, side, q_lm)
            v_lm = v_lm / lateral_rate(kind, height, side, q_lm)
        out[i_hip] = q_hip
        out[na + i_hip] = v_hip
        out[i_knee] = q_knee
        out[na + i_knee] = v_knee
        out[i_lm] = q_lm
        out[na + i_lm] = v_lm
    return out


joint_targets = compiled(joint_targets)


def _rest_angles(leg):
    l_h, l_k, d = leg.thigh_length, leg.shank_length, leg.hip_to_foot
    return (math.acos((l_h * l_h + d * d - l_k * l_k) / (2.0 * l_h * d)),
            math.acos((l_k * l_k + d * d - l_h * l_h) / (2.0 * l_k * d)))


def crouch_angles(leg, knee_sign: float, drop: float):
    """crouch_offsets for one leg's geometry (a RunnerGeometry leg)."""
    theta, gamma = _rest_angles(leg)
    return crouch_offsets(leg.thigh_length, leg.shank_length, leg.hip_to_foot, theta,
                          gamma, knee_sign, drop)


def _lateral_lever(leg) -> float:
    """Foot offset per unit of the lateral joint at joint zero (1 for a
    slide; the foot's height below the axis for an abduction): the in-plant
    PD's gains per metre of foot offset are its own over this squared."""
    return lateral_rate(leg.lateral_code, leg.lateral_height, leg.lateral_offset, 0.0)


def _f(v):
    return np.ascontiguousarray(v, dtype=float)


class JointMap(Block):
    """Maps the CPG outputs to joint targets [q_d; v_d] for the in-plant PD
    (a stateless block).

    Per leg i (1 LF, 2 RF, 3 RH, 4 LH):

    * hip (Eq. 10): q_hip = s_h x_i with s_h = A_h0 / sqrt(mu0) rad per
      oscillator unit, A_h0 = arctan((s/2)/d), s = v T / 2. An adapted mu
      (Eq. 10) scales the hip amplitude to A_h = s_h sqrt(mu).
    * knee (Eq. 14, misprint read): q_knee = sign (A_k / A_h) s_h y_i for
      y_i <= 0 (swing) and 0 for y_i > 0 (stance); sign = +1 for the elbow
      fore legs, -1 for the knee hind legs. With y scaled like x this is
      sign A_k y_i / sqrt(mu_i).
    * LM (Eq. 1): slide x_L = X_L x_{4+i} / sqrt(mu0), where X_L is the slide
      amplitude commanded for the leg; the foot moves laterally by
      foot = ratio x_L (ratio 5.5 fore, 6.08 hind). The prismatic joint that
      models the linkage moves the leg by the foot displacement itself:
      q_lm = -(foot + offset) (positive foot = the paper's +lateral, the
      robot's right; the joint's positive axis is the robot's left), limited
      to the joint's travel. With X_L > 0 a swing foot moves to the right, in
      phase with its hip (x rises in swing). The ratio is the robot's
      (robots/: 1 on the Go1, whose lateral joint is a hip abduction: the
      rules below run in foot offset and the target becomes the angle
      lateral_position at the end).
    * LM tracking: q_d <- q + G (q_d - q), v_d <- v + G^e (v_d - v): the
      in-plant PD acts G times stiffer and G^e times more damped
      (lm_damping_exponent e: 1 scales both alike, so the damping ratio
      grows sqrt(G) times; 0.5 keeps the in-plant PD's damping ratio,
      reflex.widen.lm_damping), then the PD force kp (q_d - q) + kd (v_d -
      v) is kept within the force limit (limit_pd_force).
    * crouch: body_drop lowers the hips with the feet under them
      (crouch_offsets), added to every leg's hip and knee, held legs too.
    * hold: leg_hold h in [0, 1] scales the leg's hip and knee swing by 1 - h.

    Inputs (None takes the default in brackets):
        cpg_x (n), cpg_y (n), state_derivative (2n, 1/s): the Hopf network's.
        mu (n) [mu0]; knee_amplitude (4, rad) [gait.knee_amplitude];
        lm_slide_amplitude (4, m) [0]; lm_foot_offset (4, m, positive right)
        [0]; leg_hold (4) [0]; lm_gain (4) [1]; lm_force_limit (4, N)
        [unlimited]; lm_joint_state (8: q_lm (m), v_lm (m/s)) [0];
        body_drop (1, m) [0].

    Output:
        desired_state (2 na): [q_d; v_d] in the plant's actuator order
        (rad, rad/s; m, m/s for the LM joints).
    """

    kind = "stateless"
    name = "joint_mapping"

    def __init__(self, cpg, gait, geometry, index, num_oscillators: int = 8, *,
                 lm_damping_exponent: float = 1.0):
        if not 0.0 <= lm_damping_exponent <= 1.0:
            raise ValueError(f"lm_damping_exponent = {lm_damping_exponent!r} is outside [0, 1]")
        n = self.n = num_oscillators
        self.mu0 = cpg.mu0
        self.hip_amplitude0 = hip_amplitude(
            gait.forward_speed, cpg.gait_period, geometry.hip_to_foot)
        self.hip_scale = self.hip_amplitude0 / math.sqrt(cpg.mu0)
        self.unit = 1.0 / math.sqrt(self.mu0)
        self.knee_amplitude0 = gait.knee_amplitude
        self.na = na = index.num_actuators
        legs = [geometry.legs[leg] for leg in LEGS]
        rest = [_rest_angles(leg) for leg in legs]

        columns = {
            "i_hip": [index.actuator[(leg, "hip")] for leg in LEGS],
            "i_knee": [index.actuator[(leg, "knee")] for leg in LEGS],
            "i_lm": [index.actuator[(leg, "lm")] for leg in LEGS],
            "knee_sign": [g.knee_sign for g in legs],
            "ratio": [g.linkage_ratio for g in legs],
            "lm_lo": [g.lm_limits[0] for g in legs],
            "lm_hi": [g.lm_limits[1] for g in legs],
            "lm_kp": [index.gains[(leg, "lm")][0] / _lateral_lever(g) ** 2
                      for leg, g in zip(LEGS, legs)],
            "lm_kd": [index.gains[(leg, "lm")][1] / _lateral_lever(g) ** 2
                      for leg, g in zip(LEGS, legs)],
            "thigh_length": [g.thigh_length for g in legs],
            "shank_length": [g.shank_length for g in legs],
            "hip_to_foot": [g.hip_to_foot for g in legs],
            "rest_thigh_angle": [r[0] for r in rest],
            "rest_shank_angle": [r[1] for r in rest],
            "lateral_kind": [g.lateral_code for g in legs],
            "lateral_height": [g.lateral_height for g in legs],
            "lateral_offset": [g.lateral_offset for g in legs],
            "lm_damping_exponent": [float(lm_damping_exponent)] * 4}
        #: LEG_TABLE[leg, column]: the kernel's constants (LEG_COLUMNS).
        self.leg_table = np.ascontiguousarray(
            np.array([columns[name] for name in LEG_COLUMNS], dtype=float).T)
        self.defaults = {
            "mu": np.full(n, self.mu0), "knee_amplitude": np.full(4, gait.knee_amplitude),
            "lm_slide_amplitude": np.zeros(4), "lm_foot_offset": np.zeros(4),
            "leg_hold": np.zeros(4), "lm_gain": np.ones(4),
            "lm_force_limit": np.full(4, UNLIMITED), "lm_joint_state": np.zeros(8),
            "body_drop": np.zeros(1)}
        self.inputs = {"cpg_x": n, "cpg_y": n, "state_derivative": 2 * n,
                       **{k: len(v) for k, v in self.defaults.items()}}
        self.outputs = {"desired_state": Output(2 * na, self._desired,
                                                "[q_d; v_d] (rad, rad/s; m, m/s)")}
        self._out = np.empty(2 * na)

    def _desired(self, inputs):
        n = self.n
        d = inputs.get("state_derivative")

        def value(name):
            v = inputs.get(name)
            return self.defaults[name] if v is None else v

        return self.targets(
            _f(inputs.get("cpg_x")), _f(inputs.get("cpg_y")), _f(d[:n]), _f(d[n:]),
            *(_f(value(name)) for name in self.MAPPED), float(value("body_drop")[0])).copy()

    #: The inputs ``targets`` takes after x, y, dx, dy, in its order.
    MAPPED = ("mu", "knee_amplitude", "lm_slide_amplitude", "lm_foot_offset", "leg_hold",
              "lm_gain", "lm_force_limit", "lm_joint_state")

    def targets(self, x, y, dx, dy, mu, knee_amplitude, lm_slide_amplitude,
                lm_foot_offset, leg_hold, lm_gain, lm_force_limit, lm_joint_state,
                body_drop: float):
        """[q_d; v_d] (joint_targets) into a buffer the next call reuses.
        The arrays must be contiguous float64 (the fused controller's state
        slices are); body_drop is a float (m)."""
        return joint_targets(
            self.leg_table, self.hip_scale, self.unit, x, y, dx, dy, mu, knee_amplitude,
            lm_slide_amplitude, lm_foot_offset, leg_hold, lm_gain, lm_force_limit,
            lm_joint_state, body_drop, self._out)
