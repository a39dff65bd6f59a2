"""Summaries from logs: falls, gait frequency, speed, attitude bands."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RollPitchYaw, RotationMatrix

from .amplitudes import speed_from_hip_amplitude


def torso_lowest_point(quat_wxyz, position, half_size) -> float:
    """Height (m) of the torso box's lowest corner."""
    R = RotationMatrix(Quaternion(np.asarray(quat_wxyz) / np.linalg.norm(quat_wxyz))).matrix()
    return float(position[2] - np.abs(R[2, :]) @ half_size)


def fall_check(quat_wxyz, position, half_size, angle_deg, clearance):
    """The reason the robot counts as fallen, or None.

    "Fell" means |roll| or |pitch| over ``angle_deg`` or the torso touching
    the ground (lowest corner below ``clearance``).
    """
    q = np.asarray(quat_wxyz)
    if not np.all(np.isfinite(q)) or not np.all(np.isfinite(position)):
        return "non-finite state"
    rpy = RollPitchYaw(RotationMatrix(Quaternion(q / np.linalg.norm(q)))).vector()
    lim = math.radians(angle_deg)
    if abs(rpy[0]) > lim:
        return f"|roll| over {angle_deg:g} deg"
    if abs(rpy[1]) > lim:
        return f"|pitch| over {angle_deg:g} deg"
    if torso_lowest_point(q, position, half_size) < clearance:
        return "torso touched the ground"
    return None


def upward_zero_crossings(t, s):
    """Times where s crosses zero upwards (linear interpolation)."""
    s = np.asarray(s)
    i = np.where((s[:-1] < 0.0) & (s[1:] >= 0.0))[0]
    return t[i] - s[i] * (t[i + 1] - t[i]) / (s[i + 1] - s[i])


def _band(values_deg):
    if len(values_deg) == 0:
        return [None, None]
    return [float(np.min(values_deg)), float(np.max(values_deg))]


def summarize(built, logs, *, wall_time, end_time, fall, diverged) -> dict:
    """The run's JSON summary (see the README for every key)."""
    scenario = built.scenario
    sim = scenario.simulation
    t, x = logs["plant_state"]
    plant = built.plant
    torso = plant.GetBodyByName("torso", built.model)
    iq = torso.floating_positions_start()
    tr, rpy = logs["rpy"]
    tf, acc_f = logs["lateral_acc_filtered"]
    steady = t >= sim.settle_time
    steady_r = tr >= sim.settle_time
    steady_f = tf >= sim.settle_time

    # Gait frequency from the measured LF hip joint angle.
    hip = x[built.index.position[("lf", "hip")], :]
    crossings = upward_zero_crossings(t[steady], hip[steady])
    gait_frequency = (float((len(crossings) - 1) / (crossings[-1] - crossings[0]))
                      if len(crossings) >= 3 else None)

    # Forward speed of the torso along its initial heading after the transient.
    forward_speed = None
    if steady.sum() > 10:
        p = x[iq + 4:iq + 7, :][:, steady]
        ts = t[steady]
        yaw0 = rpy[2, steady_r][0]
        heading = np.array([math.cos(yaw0), math.sin(yaw0)])
        forward_speed = float(heading @ (p[:2, -1] - p[:2, 0]) / (ts[-1] - ts[0]))

    mapping = built.systems["joint_mapping"]
    expected_speed = speed_from_hip_amplitude(
        mapping.hip_amplitude0, scenario.cpg.gait_period, built.geometry.hip_to_foot)
    yaw = np.unwrap(rpy[2])
    sim_time = float(end_time)
    summary = dict(
        fell=fall["time"] is not None,
        fall_time=fall["time"],
        fall_reason=fall["reason"],
        diverged=diverged is not None,
        diverged_reason=diverged,
        sim_time=sim_time,
        requested_sim_time=sim.sim_time,
        wall_time=float(wall_time),
        real_time_factor=float(sim_time / wall_time) if wall_time > 0 else None,
        gait_frequency_hz=gait_frequency,
        configured_gait_frequency_hz=1.0 / scenario.cpg.gait_period,
        forward_speed=forward_speed,
        expected_forward_speed=float(expected_speed),
        hip_amplitude_rad=float(mapping.hip_amplitude0),
        max_filtered_lateral_acc=(float(np.max(np.abs(acc_f[0, steady_f])))
                                  if steady_f.any() else None),
        roll_deg=_band(np.degrees(rpy[0, steady_r])),
        pitch_deg=_band(np.degrees(rpy[1, steady_r])),
        yaw_drift_deg=float(np.degrees(yaw[-1] - yaw[0])) if yaw.size else None,
        settle_time=sim.settle_time,
        time_step=scenario.plant.time_step,
        contact_approximation=scenario.plant.discrete_contact_approximation,
    )
    return summary
