"""Amplitude relations of the paper (Eqs. 9-13) as plain functions.

The LeafSystems that apply them during lateral stepping (HipAmplitude,
KneeAmplitude) build on these; the functions test in microseconds.
"""

from __future__ import annotations

import math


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


def min_knee_amplitude(hip_to_foot: float, hip_amp: float, thigh_length: float,
                       thigh_angle: float, shank_length: float, shank_angle: float,
                       lift: float) -> float:
    """Eq. 13: A_kmin = arccos((d cos A_h - l_h cos theta - h_c) / l_k) - gamma (rad)."""
    c = (hip_to_foot * math.cos(hip_amp) - thigh_length * math.cos(thigh_angle)
         - max(lift, 0.0)) / shank_length
    c = min(1.0, max(-1.0, c))
    return math.acos(c) - shank_angle
