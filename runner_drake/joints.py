"""JointMapping: oscillator outputs to the plant's desired joint state (Eqs. 1, 10, 14)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from .amplitudes import hip_amplitude
from .config import CpgConfig, GaitConfig
from .frames import IS_FORE, KNEE_SIGN, LEGS
from .model import JointIndex, RunnerGeometry

#: Eq. 1: lateral foot displacement per unit slide travel x_L.
FORE_LINKAGE_RATIO = 5.5
HIND_LINKAGE_RATIO = 6.08


def linkage_ratio(leg: str) -> float:
    """Eq. 1: foot = 5.5 x_L (fore legs), 6.08 x_L (hind legs)."""
    return FORE_LINKAGE_RATIO if IS_FORE[leg] else HIND_LINKAGE_RATIO


def limit_pd_force(q_d, v_d, q, v, kp, kd, limit):
    """Targets whose PD force kp (q_d - q) + kd (v_d - v) stays within +-limit.

    Where the force would exceed the limit, the target becomes
    q_d' = q + F' / kp, v_d' = v with F' the force clipped to the limit.
    """
    force = kp * (q_d - q) + kd * (v_d - v)
    over = np.abs(force) > limit
    clipped = np.clip(force, -limit, limit)
    return (np.where(over, q + clipped / kp, q_d), np.where(over, v, v_d))


class JointMapping(LeafSystem):
    """Maps the CPG outputs to joint targets [q_d; v_d] for the in-plant PD.

    Per leg i (1 LF, 2 RF, 3 RH, 4 LH):

    * hip (Eq. 10): q_hip = s_h x_i with s_h = A_h0 / sqrt(mu0) rad per
      oscillator unit, A_h0 = arctan((s/2)/d), s = v T / 2. An adapted mu
      (Eq. 10) scales the hip amplitude to A_h = s_h sqrt(mu).
    * knee (Eq. 14, misprint fixed): q_knee = sign (A_k / A_h) s_h y_i for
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
      phase with its hip (x rises in swing).

    Inputs:
        x (n), y (n), state_derivative (2n): from HopfNetwork (unitless, 1/s).
        mu (n, optional): current amplitude parameters; default mu0.
        knee_amplitude (4, rad, optional): A_k per leg; default gait.knee_amplitude.
        lm_slide_amplitude (4, m, optional): X_L per leg (signed); default 0.
        lm_foot_offset (4, m, optional): static lateral foot offset per leg
            (positive right), for strategies that widen the stance; default 0.
        leg_hold (4, optional): 0..1 per leg; 1 stops the leg's hip and knee
            at zero (foot down under the hip), for the 'brace' strategy;
            default 0.
        lm_force_limit (4, N, optional): largest lateral force the in-plant PD
            of each LM joint may exert; the target is moved towards the
            measured state so that kp (q_d - q) + kd (v_d - v) stays within
            it (compliant "yield"); default unlimited.
        lm_gain (4, optional): factor G per leg on the LM tracking error: the
            target becomes q + G (q_d - q), v + G (v_d - v), i.e. the in-plant
            PD acts G times stiffer (the trot keeps compliant lateral legs,
            the reflex asks for stiff ones); default 1.
        lm_joint_state (8, optional): measured LM positions (m) and
            velocities (m/s); needed with lm_force_limit and lm_gain.

    Output:
        desired_state (24): [q_d; v_d] in the plant's actuator order (rad, rad/s).
    """

    def __init__(self, cpg: CpgConfig, gait: GaitConfig,
                 geometry: RunnerGeometry, index: JointIndex,
                 num_oscillators: int = 8):
        super().__init__()
        n = self.n = num_oscillators
        self.mu0 = cpg.mu0
        self.hip_amplitude0 = hip_amplitude(
            gait.forward_speed, cpg.gait_period, geometry.hip_to_foot)
        self.hip_scale = self.hip_amplitude0 / np.sqrt(cpg.mu0)
        self.knee_amplitude0 = gait.knee_amplitude
        self.knee_sign = np.array([KNEE_SIGN[leg] for leg in LEGS])
        self.ratio = np.array([linkage_ratio(leg) for leg in LEGS])
        lm_lo = np.array([geometry.legs[leg].lm_limits[0] for leg in LEGS])
        lm_hi = np.array([geometry.legs[leg].lm_limits[1] for leg in LEGS])
        self.lm_limits = (lm_lo, lm_hi)
        na = index.num_actuators
        self.na = na
        self.i_lm = np.array([index.actuator[(leg, "lm")] for leg in LEGS])
        self.i_hip = np.array([index.actuator[(leg, "hip")] for leg in LEGS])
        self.i_knee = np.array([index.actuator[(leg, "knee")] for leg in LEGS])

        self.x_port = self.DeclareVectorInputPort("x", n)
        self.y_port = self.DeclareVectorInputPort("y", n)
        self.xdot_port = self.DeclareVectorInputPort("state_derivative", 2 * n)
        self.mu_port = self.DeclareVectorInputPort("mu", n)
        self.knee_port = self.DeclareVectorInputPort("knee_amplitude", 4)
        self.lm_amp_port = self.DeclareVectorInputPort("lm_slide_amplitude", 4)
        self.lm_offset_port = self.DeclareVectorInputPort("lm_foot_offset", 4)
        self.hold_port = self.DeclareVectorInputPort("leg_hold", 4)
        self.force_limit_port = self.DeclareVectorInputPort("lm_force_limit", 4)
        self.lm_gain_port = self.DeclareVectorInputPort("lm_gain", 4)
        self.lm_state_port = self.DeclareVectorInputPort("lm_joint_state", 8)
        self.lm_kp = np.array([index.gains[(leg, "lm")][0] for leg in LEGS])
        self.lm_kd = np.array([index.gains[(leg, "lm")][1] for leg in LEGS])
        self.DeclareVectorOutputPort("desired_state", 2 * na, self._calc)

    @staticmethod
    def _optional(port, context, default):
        return port.Eval(context) if port.HasValue(context) else default

    def _calc(self, context, output: BasicVector):
        n = self.n
        x = self.x_port.Eval(context)
        y = self.y_port.Eval(context)
        dxy = self.xdot_port.Eval(context)
        dx, dy = dxy[:n], dxy[n:]
        mu = self._optional(self.mu_port, context, np.full(n, self.mu0))
        a_k = self._optional(self.knee_port, context,
                             np.full(4, self.knee_amplitude0))
        q = np.zeros(self.na)
        v = np.zeros(self.na)
        # Hip, Eq. 10 scaling.
        q[self.i_hip] = self.hip_scale * x[:4]
        v[self.i_hip] = self.hip_scale * dx[:4]
        # Knee, Eq. 14 (second case fixed: 0 for y > 0, stance).
        swing = y[:4] <= 0.0
        gain = self.knee_sign * a_k / np.sqrt(mu[:4])
        q[self.i_knee] = np.where(swing, gain * y[:4], 0.0)
        v[self.i_knee] = np.where(swing, gain * dy[:4], 0.0)
        if self.hold_port.HasValue(context):
            keep = 1.0 - np.clip(self.hold_port.Eval(context), 0.0, 1.0)
            for idx in (self.i_hip, self.i_knee):
                q[idx] *= keep
                v[idx] *= keep
        # LM, Eq. 1.
        offset = self._optional(self.lm_offset_port, context, np.zeros(4))
        if n == 8:
            amp = self._optional(self.lm_amp_port, context, np.zeros(4))
            unit = 1.0 / np.sqrt(self.mu0)
            slide = amp * x[4:] * unit
            slide_rate = amp * dx[4:] * unit
        else:
            slide = np.zeros(4)
            slide_rate = np.zeros(4)
        foot = self.ratio * slide + offset
        foot_rate = self.ratio * slide_rate
        q_lm = -foot
        inside = (q_lm > self.lm_limits[0]) & (q_lm < self.lm_limits[1])
        q_lm = np.clip(q_lm, *self.lm_limits)
        v_lm = np.where(inside, -foot_rate, 0.0)
        if self.lm_gain_port.HasValue(context):
            gain = self.lm_gain_port.Eval(context)
            meas = self.lm_state_port.Eval(context)
            q_lm = meas[:4] + gain * (q_lm - meas[:4])
            v_lm = meas[4:] + gain * (v_lm - meas[4:])
        if self.force_limit_port.HasValue(context):
            limit = self.force_limit_port.Eval(context)
            meas = self.lm_state_port.Eval(context)
            q_lm, v_lm = limit_pd_force(q_lm, v_lm, meas[:4], meas[4:],
                                        self.lm_kp, self.lm_kd, limit)
        q[self.i_lm] = q_lm
        v[self.i_lm] = v_lm
        output.SetFromVector(np.concatenate([q, v]))
