"""Amplitude relations of the paper (Eqs. 9-13): plain functions, and the
blocks HipAmplitude and KneeAmplitude that apply them while stepping.
"""

from __future__ import annotations

import math

import numpy as np

from ..frames import LEGS, SIDE
from .block import ALL, MEMORY, Block, Output
from .compiled import compiled
from .layout import Layout


def hip_amplitude(forward_speed: float, gait_period: float, hip_to_foot: float) -> float:
    """Eq. 10: A_h = arctan((s / 2) / d) with stride s = v T / 2 (rad).

    forward_speed v (m/s), gait_period T (s), hip_to_foot d (m).
    """
    s = forward_speed * gait_period / 2.0
    return math.atan((s / 2.0) / hip_to_foot)


def speed_from_hip_amplitude(amplitude: float, gait_period: float,
                             hip_to_foot: float) -> float:
    """Inverse of Eq. 10: v = 4 d tan(A_h) / T (m/s)."""
    return 4.0 * hip_to_foot * math.tan(amplitude) / gait_period


def adapted_mu(mu0: float, hip_amplitude0: float, min_hip_amplitude: float) -> float:
    """Eq. 10 (mu adaptation): mu = mu0 (A_hmin / A_h0)^2 if A_h0 < A_hmin, else mu0."""
    if hip_amplitude0 < min_hip_amplitude:
        return mu0 * (min_hip_amplitude / hip_amplitude0) ** 2
    return mu0


def knee_lift_drop(roll_acceleration: float, swing_time: float,
                   distance_to_support_line: float) -> float:
    """Eq. 11: h_c = 1/2 alpha t_sw^2 l_c (m).

    alpha is the measured roll angular acceleration (rad/s^2; the paper
    misprints it as beta), t_sw the swing time (s), l_c the swing foot's
    distance from the support line (m). Only a roll *towards* the swing foot
    makes it drop, so the caller passes alpha with that sign convention and a
    negative result is clipped to 0 by :func:`min_knee_amplitude`.
    """
    return 0.5 * roll_acceleration * swing_time ** 2 * distance_to_support_line


knee_lift_drop = compiled(knee_lift_drop)


def min_knee_amplitude(hip_to_foot: float, hip_amp: float, thigh_length: float,
                       thigh_angle: float, shank_length: float, shank_angle: float,
                       lift: float) -> float:
    """Eq. 13: A_kmin = arccos((d cos A_h - l_h cos theta - h_c) / l_k) - gamma (rad)."""
    c = (hip_to_foot * math.cos(hip_amp) - thigh_length * math.cos(thigh_angle)
         - max(lift, 0.0)) / shank_length
    c = min(1.0, max(-1.0, c))
    return math.acos(c) - shank_angle


min_knee_amplitude = compiled(min_knee_amplitude)


#: HipAmplitude's memory: mu of the 8 oscillators and the hip x at the last update.
HIP_LAYOUT = Layout(mu=8, prev_hip_x=4)
_HIP_X = HIP_LAYOUT.prev_hip_x.start


def hip_update(memory, active, x_hip, mu0, mu_stepping):
    """HipAmplitude's rule, one update: (new memory (HIP_LAYOUT), whether mu
    changed). Idle with every hip at mu0: only the x memory moves. Otherwise
    a hip's mu becomes the target (mu_stepping while active, else mu0) where
    its x changed sign. A zero x keeps the memory."""
    s = memory.copy()
    idle = not active
    for i in range(4):
        if s[i] != mu0:
            idle = False
    changed = False
    if not idle:
        target = mu_stepping if active else mu0
        for i in range(4):
            if np.sign(x_hip[i]) != np.sign(s[_HIP_X + i]) and s[i] != target:
                s[i] = target
                changed = True
    for i in range(4):
        if x_hip[i] != 0.0:
            s[_HIP_X + i] = x_hip[i]
    return s, changed


hip_update = compiled(hip_update)


KNEE_IDLE, KNEE_DONE, KNEE_LIFT = 0, 1, 2


#: KneeAmplitude's memory: A_k (rad), the hip y at the last update, h_c (m).
KNEE_LAYOUT = Layout(knee_amplitude=4, prev_hip_y=4, knee_lift=4)
_KNEE_Y = KNEE_LAYOUT.prev_hip_y.start
_KNEE_LIFT = KNEE_LAYOUT.knee_lift.start


def foot_lifts(previous_y, y):
    """A foot lifts in this update: its hip oscillator's y crosses from
    stance (> 0) to swing (<= 0)."""
    return previous_y > 0.0 and y <= 0.0


foot_lifts = compiled(foot_lifts)


def knee_update(memory, active, y_hip, a_k0):
    """KneeAmplitude's rule without the Eqs. 11-13 part, one update: (new
    memory (KNEE_LAYOUT), what): KNEE_IDLE (idle, nothing to undo: only the
    y memory moves), KNEE_DONE (feet that lift while idle get A_k0 back and
    h_c 0), or KNEE_LIFT (a foot lifts while stepping: the caller applies
    Eqs. 11-13 to those legs)."""
    s = memory.copy()
    idle = not active
    for i in range(4):
        if s[i] != a_k0 or s[_KNEE_LIFT + i] != 0.0:
            idle = False
    what = KNEE_IDLE if idle else KNEE_DONE
    if not idle:
        for i in range(4):
            if foot_lifts(s[_KNEE_Y + i], y_hip[i]):
                if active:
                    what = KNEE_LIFT
                else:
                    s[i] = a_k0
                    s[_KNEE_LIFT + i] = 0.0
    for i in range(4):
        s[_KNEE_Y + i] = y_hip[i]
    return s, what


knee_update = compiled(knee_update)


# ----------------------------------------------------------------------------
# The blocks.

class HipAmplitude(Block):
    """Eqs. 9-10: the hip amplitude while stepping laterally.

    The paper (Section III-B): the hip amplitude must not fall below A_hmin
    = 0.174 rad while stepping, so the legs do not collide. While the reflex
    is active every hip oscillator's mu becomes mu0 (A_hmin / A_h0)^2 when
    the trot's hip amplitude A_h0 is below A_hmin; otherwise, and when the
    reflex is idle, mu0. A new mu takes effect only when that hip's
    oscillator x (and so its joint angle) crosses zero (Section IV-B). LM
    oscillators keep mu0.

    Inputs: reflex_state (4), cpg_x (8).
    Memory: HIP_LAYOUT.
    Output: mu (8, unitless) to the Hopf network and the joint map.
    """

    name = "hip_amplitude"
    inputs = {"reflex_state": 4, "cpg_x": 8}
    layout = HIP_LAYOUT

    def __init__(self, mu0: float, hip_amplitude0: float, min_hip_amplitude: float,
                 period: float):
        self.mu0 = mu0
        self.mu_stepping = adapted_mu(mu0, hip_amplitude0, min_hip_amplitude)
        self.period = period
        self.memory0 = HIP_LAYOUT.pack(mu=mu0)
        self.outputs = {"mu": Output(8, lambda m: m[HIP_LAYOUT.mu], "mu per oscillator")}

    def step(self, memory, t: float, inputs):
        s, changed = hip_update(
            np.ascontiguousarray(memory, dtype=float),
            inputs.get("reflex_state")[0] > 0.5,
            np.ascontiguousarray(inputs.get("cpg_x")[:4], dtype=float),
            self.mu0, self.mu_stepping)
        return s, ALL if changed else MEMORY


class KneeAmplitude(Block):
    """Eqs. 11-13: lift the swing foot enough while the body rolls.

    When a foot is about to lift (its hip oscillator's y crosses from stance,
    > 0, to swing) during stepping, the block recomputes for that leg

        h_c = 1/2 alpha t_sw^2 l_c                                 (Eq. 11)
        A_kmin = arccos((d cos A_h - l_h cos theta - h_c) / l_k) - gamma (Eq. 13)
        A_k = max(A_kmin, A_k0)

    with alpha the measured roll angular acceleration (the paper misprints it
    as beta) counted positive when the roll moves this foot down (the body
    rolls about the support diagonal: one swing foot drops, the other rises),
    l_c the foot's horizontal distance from the support line through the two
    stance feet, A_h the current hip amplitude, and d, l_h, l_k, theta, gamma
    the leg's geometry. A_k is limited to the knee joint's range; with
    ``max_lift`` > 0 (the improved strategies) h_c is capped there. The knee
    signal is zero in stance, so the change is continuous. While idle A_k = A_k0.

    Inputs: reflex_state (4), cpg_y (8), roll_acc (1, rad/s^2), mu (8),
        feet_position (12, m: the four feet's world positions, leg by leg;
        read only when a foot lifts while stepping).
    Memory: KNEE_LAYOUT.
    Outputs: knee_amplitude (4, rad); knee_lift (4, m): the last h_c.
    """

    name = "knee_amplitude"
    inputs = {"reflex_state": 4, "cpg_y": 8, "roll_acc": 1, "mu": 8, "feet_position": 12}
    layout = KNEE_LAYOUT

    def __init__(self, geometry, knee_amplitude0: float, hip_scale: float,
                 swing_time: float, period: float, max_lift: float = 0.0):
        self.max_lift = max_lift
        self.legs = [geometry.legs[leg] for leg in LEGS]
        self.a_k0 = knee_amplitude0
        self.hip_scale = hip_scale
        self.swing_time = swing_time
        self.period = period
        # Roll is positive right side down: it drops the right feet.
        self.right = np.array([-SIDE[leg] for leg in LEGS])
        self.memory0 = KNEE_LAYOUT.pack(knee_amplitude=knee_amplitude0)
        #: KNEE_COLUMNS per leg: the constants of Eqs. 11-13.
        self.table = np.array([[self.right[i], g.hip_to_foot, g.thigh_length, g.thigh_angle,
                                g.shank_length, g.shank_angle,
                                min(abs(g.knee_limits[0]), abs(g.knee_limits[1]))]
                               for i, g in enumerate(self.legs)], dtype=float)
        L = KNEE_LAYOUT
        self.outputs = {
            "knee_amplitude": Output(4, lambda m: m[L.knee_amplitude], "A_k (rad)"),
            "knee_lift": Output(4, lambda m: m[L.knee_lift], "h_c (m)"),
        }

    def amplitude_for(self, leg: int, roll_acc: float, l_c: float, mu: float):
        """(A_k (rad), h_c (m)) of Eqs. 11-13 for leg index ``leg``."""
        return knee_amplitude_for(self.table[leg], roll_acc, l_c, mu, self.a_k0,
                                  self.swing_time, self.hip_scale, self.max_lift)

    def step(self, memory, t: float, inputs):
        active = inputs.get("reflex_state")[0] > 0.5
        y = np.ascontiguousarray(inputs.get("cpg_y")[:4], dtype=float)
        memory = np.ascontiguousarray(memory, dtype=float)
        s, what = knee_update(memory, active, y, self.a_k0)
        if what == KNEE_LIFT:
            knee_lift_amplitudes(
                s, memory, y, float(inputs.get("roll_acc")[0]),
                np.ascontiguousarray(inputs.get("mu"), dtype=float),
                np.ascontiguousarray(inputs.get("feet_position"), dtype=float).reshape(4, 3),
                self.table, self.a_k0, self.swing_time, self.hip_scale, self.max_lift)
        return s, MEMORY if what == KNEE_IDLE else ALL


#: The per-leg constants of knee_amplitude_for, by column (KneeAmplitude.table).
KNEE_COLUMNS = ("right", "hip_to_foot", "thigh_length", "thigh_angle", "shank_length",
                "shank_angle", "knee_limit")


def knee_amplitude_for(leg, roll_acc, l_c, mu, a_k0, swing_time, hip_scale, max_lift):
    """(A_k (rad), h_c (m)) of Eqs. 11-13 for one leg (a KNEE_COLUMNS row):
    alpha = roll_acc counted positive when it drops this foot, h_c of Eq. 11
    (capped at max_lift when > 0), A_kmin of Eq. 13 at A_h = s_h sqrt(mu),
    A_k = max(A_kmin, A_k0) within the knee's range."""
    alpha = max(0.0, roll_acc * leg[0])
    h_c = knee_lift_drop(alpha, swing_time, l_c)
    if max_lift > 0.0:
        h_c = min(h_c, max_lift)
    a_h = hip_scale * math.sqrt(mu)
    a_kmin = min_knee_amplitude(leg[1], a_h, leg[2], leg[3], leg[4], leg[5], h_c)
    return min(max(a_kmin, a_k0), leg[6]), h_c


knee_amplitude_for = compiled(knee_amplitude_for)


def knee_lift_amplitudes(s, memory, y_hip, roll_acc, mu, feet, table, a_k0, swing_time,
                         hip_scale, max_lift):
    """Eqs. 11-13 for every leg whose foot lifts in this update (its hip y
    crossed from > 0 in ``memory`` to <= 0), into the new memory ``s``."""
    l_c = support_line_distances(feet)
    for i in range(4):
        if foot_lifts(memory[_KNEE_Y + i], y_hip[i]):
            s[i], s[_KNEE_LIFT + i] = knee_amplitude_for(
                table[i], roll_acc, l_c[i], mu[i], a_k0, swing_time, hip_scale, max_lift)


knee_lift_amplitudes = compiled(knee_lift_amplitudes)


def support_line_distances(feet):
    """Horizontal distance (m) of each foot from the line through the feet
    of the other diagonal (legs 1-3 and 2-4 pair up); ``feet`` is (4, >= 2)
    foot positions in world, legs 1 LF, 2 RF, 3 RH, 4 LH."""
    dist = np.zeros(4)
    for i in range(4):
        a, b = (1, 3) if i % 2 == 0 else (0, 2)
        u0, u1 = feet[b, 0] - feet[a, 0], feet[b, 1] - feet[a, 1]
        w0, w1 = feet[i, 0] - feet[a, 0], feet[i, 1] - feet[a, 1]
        dist[i] = abs(u0 * w1 - u1 * w0) / max(math.sqrt(u0 * u0 + u1 * u1), 1e-9)
    return dist


support_line_distances = compiled(support_line_distances)
