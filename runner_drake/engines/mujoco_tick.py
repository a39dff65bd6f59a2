"""The MuJoCo loop's work between two of MuJoCo's steps, compiled: one call
a step (engines/mujoco_sim.MujocoRun.step).

* :func:`actuate`: the PD targets the controller holds as MuJoCo's position
  actuators' controls, q_d + (kd / kp) v_d (engines/mujoco_model);
* :func:`push_wrench`: the push's force at its point of the body, as
  MuJoCo's ``xfrc_applied`` (force, and its moment about the body's CoM);
* :func:`mujoco_tick`: both, then the controller's tick (the fused
  controller's compiled ticks, systems/fused_tick.py) on the inputs MuJoCo's
  data give: on onboard sensing the encoders' shafts (the joints' qpos)
  and the IMU chain's output (engines/imu_chain.py), which then takes the
  step's accelerometer and gyro sample; on truth sensing the state and
  acceleration in Drake's layout, converted by the caller.
"""

from __future__ import annotations

import numpy as np

from ..core.compiled import compiled
from ..core.planner.paper import lm_crossed
from ..metrics import fall_code
from ..systems.fused_tick import control_tick, sensing_tick
from .imu_chain import channel_read, channel_sample


def drake_state_into(qpos, qvel, free_q, free_v, iq, iv, nq, q_rows, drake_q, v_rows,
                     drake_v, x):
    """MuJoCo's (qpos, qvel) as Drake's state [q; v] in ``x``: the free
    body's [quaternion (w, x, y, z); position] and [angular velocity in
    world; velocity of the torso origin in world] (MuJoCo keeps [position;
    quaternion] and the angular velocity in the body frame), then each
    joint at its Drake row."""
    w, a, b, c = qpos[free_q + 3], qpos[free_q + 4], qpos[free_q + 5], qpos[free_q + 6]
    x[iq], x[iq + 1], x[iq + 2], x[iq + 3] = w, a, b, c
    for i in range(3):
        x[iq + 4 + i] = qpos[free_q + i]
        x[nq + iv + 3 + i] = qvel[free_v + i]
    for i in range(q_rows.shape[0]):
        x[drake_q[i]] = qpos[q_rows[i]]
    for i in range(v_rows.shape[0]):
        x[nq + drake_v[i]] = qvel[v_rows[i]]
    wx, wy, wz = qvel[free_v + 3], qvel[free_v + 4], qvel[free_v + 5]
    x[nq + iv] = ((1 - 2 * (b * b + c * c)) * wx + 2 * (a * b - w * c) * wy
                  + 2 * (a * c + w * b) * wz)
    x[nq + iv + 1] = (2 * (a * b + w * c) * wx + (1 - 2 * (a * a + c * c)) * wy
                      + 2 * (b * c - w * a) * wz)
    x[nq + iv + 2] = (2 * (a * c - w * b) * wx + 2 * (b * c + w * a) * wy
                      + (1 - 2 * (a * a + b * b)) * wz)


drake_state_into = compiled(drake_state_into)


def actuate(old, desired_start, na, ratio, actuators, ctrl):
    """ctrl[actuators[i]] = q_d[i] + ratio[i] v_d[i] for the targets in the
    controller state ``old`` (desired_state at ``desired_start``: [q_d (na);
    v_d (na)], Drake's actuation order)."""
    for i in range(na):
        ctrl[actuators[i]] = old[desired_start + i] + ratio[i] * old[desired_start + na + i]


actuate = compiled(actuate)


def push_wrench(xfrc, xpos, xmat, xipos, body, on, force_W, p_B):
    """The push on ``body`` (force ``force_W`` (N, world) at ``p_B`` (m, body
    frame)) as MuJoCo's applied wrench at the body's CoM [force; moment],
    or none when not ``on``."""
    if not on:
        for i in range(6):
            xfrc[body, i] = 0.0
        return
    r = np.empty(3)
    for i in range(3):
        p = xpos[body, i]
        for j in range(3):
            p += xmat[body, 3 * i + j] * p_B[j]
        r[i] = p - xipos[body, i]
    for i in range(3):
        xfrc[body, i] = force_W[i]
    xfrc[body, 3] = r[1] * force_W[2] - r[2] * force_W[1]
    xfrc[body, 4] = r[2] * force_W[0] - r[0] * force_W[2]
    xfrc[body, 5] = r[0] * force_W[1] - r[1] * force_W[0]


push_wrench = compiled(push_wrench)


def mujoco_tick(k, t, old, new, onboard, sample_now, qpos, shaft_rows, sensordata,
                accel_adr, gyro_adr, a_times, a_values, a_counter, a_noise, a_bias,
                g_times, g_values, g_counter, g_noise, delay, period, x_plant, vd_plant,
                ctrl, actuators, ratio, desired_start, na, xfrc, xpos, xmat, xipos,
                push_body, push_on, force_W, p_B, none, index, F, f_table, J, j_table, q_kin,
                out):
    """The step from ``t`` = ``k`` h: actuation from ``old``, the push, the
    controller's tick into ``new`` (holding ``old``'s values on entry) and,
    on onboard sensing at a sample time (``sample_now``), the IMU chain's
    sample of the step that led to ``t``."""
    actuate(old, desired_start, na, ratio, actuators, ctrl)
    push_wrench(xfrc, xpos, xmat, xipos, push_body, push_on, force_W, p_B)
    if onboard:
        shafts = np.empty(shaft_rows.shape[0])
        for i in range(shaft_rows.shape[0]):
            shafts[i] = qpos[shaft_rows[i]]
        f_B = np.empty(3)
        w_B = np.empty(3)
        channel_read(a_times, a_values, a_counter, t, delay, period, f_B)
        channel_read(g_times, g_values, g_counter, t, delay, period, w_B)
        sensing_tick(old, new, k, shafts, f_B, w_B, index, F, f_table, J, j_table, q_kin)
        control_tick(old, new, t, k, none, none, index, F, f_table, J, j_table, out)
        if sample_now:
            channel_sample(a_times, a_values, a_counter, a_noise, a_bias, t,
                           sensordata[accel_adr:accel_adr + 3])
            channel_sample(g_times, g_values, g_counter, g_noise, 0.0, t,
                           sensordata[gyro_adr:gyro_adr + 3])
    else:
        control_tick(old, new, t, k, x_plant, vd_plant, index, F, f_table, J, j_table, out)


mujoco_tick = compiled(mujoco_tick)


def drake_acceleration_into(qpos, qacc, free_q, free_v, iv, v_rows, drake_v, vd):
    """MuJoCo's qacc as Drake's generalized acceleration in ``vd``: the free
    body's [angular acceleration in world (d/dt (R w_B) = R dw_B/dt);
    acceleration of the torso origin in world], then each joint's."""
    w, a, b, c = qpos[free_q + 3], qpos[free_q + 4], qpos[free_q + 5], qpos[free_q + 6]
    ax, ay, az = qacc[free_v + 3], qacc[free_v + 4], qacc[free_v + 5]
    vd[iv] = (1 - 2 * (b * b + c * c)) * ax + 2 * (a * b - w * c) * ay + 2 * (a * c + w * b) * az
    vd[iv + 1] = (2 * (a * b + w * c) * ax + (1 - 2 * (a * a + c * c)) * ay
                  + 2 * (b * c - w * a) * az)
    vd[iv + 2] = (2 * (a * c - w * b) * ax + 2 * (b * c + w * a) * ay
                  + (1 - 2 * (a * a + b * b)) * az)
    for i in range(3):
        vd[iv + 3 + i] = qacc[free_v + i]
    for i in range(v_rows.shape[0]):
        vd[drake_v[i]] = qacc[v_rows[i]]


drake_acceleration_into = compiled(drake_acceleration_into)

#: run_steps' outcomes.
REACHED, FELL, NON_FINITE, PYTHON_TICK = 0, 1, 2, 3


def run_steps(k_stop, counters, h, x, scratch, onboard, sense_ratio, qpos, qvel, qacc,
              shaft_rows, sensordata, accel_adr, gyro_adr, a_times, a_values, a_counter,
              a_noise, a_bias, g_times, g_values, g_counter, g_noise, delay, period,
              layout_rows, x_plant, vd_plant, ctrl, actuators, ratio, desired_start, na, xfrc,
              xpos, xmat, xipos, push_body, push_k0, push_k1, force_W, p_B, none, index, F,
              f_table, J, j_table, q_kin, out, log_steps, log_states, log_x,
              log_forces, check_steps, check_times, fall_record, half_size, fall_angle,
              clearance, stop_on_fall, paper, active_row, planner_memory, cpg_x,
              mj_step, m_ptr, d_ptr, substeps):
    """The closed loop from step ``counters[0]`` up to ``k_stop``, all in
    compiled code (MuJoCo's mj_step called through its C entry point): at
    each step k the logs and fall checks due there (log_steps,
    check_steps: the first step observing each log time and check time),
    then, unless k = k_stop, mujoco_tick and ``substeps`` of MuJoCo's
    steps (the plant step's). ``counters``:
    [k, next log, next check]; ``layout_rows``: the state layout's [free q,
    free v, iq, iv, nq] and the MuJoCo/Drake rows of the joints (for the
    state conversion). Returns REACHED at k_stop, FELL at a fall with
    ``stop_on_fall``, NON_FINITE at a non-finite state at a check, or
    PYTHON_TICK at a step the paper planner plans in Python (``paper`` and
    its pendulum needed: the caller steps it)."""
    free_q, free_v, iq, iv, nq = (layout_rows[0][0], layout_rows[0][1], layout_rows[0][2],
                                  layout_rows[0][3], layout_rows[0][4])
    q_rows, drake_q, v_rows, drake_v = (layout_rows[1], layout_rows[2], layout_rows[3],
                                        layout_rows[4])
    state = np.empty(log_states.shape[1])
    while True:
        k = counters[0]
        # The logs and checks due at k, from the state at k.
        observed = False
        while counters[1] < log_steps.shape[0] and log_steps[counters[1]] == k:
            if not observed:
                drake_state_into(qpos, qvel, free_q, free_v, iq, iv, nq, q_rows, drake_q,
                                 v_rows, drake_v, state)
                observed = True
            j = counters[1]
            log_states[j, :] = state
            log_x[j, :] = x
            on = push_k0 < k <= push_k1
            for i in range(3):
                log_forces[j, i] = force_W[i] if on else 0.0
            counters[1] += 1
        while counters[2] < check_steps.shape[0] and check_steps[counters[2]] == k:
            t_check = check_times[counters[2]]
            counters[2] += 1
            for i in range(qpos.shape[0]):
                if not np.isfinite(qpos[i]):
                    return NON_FINITE
            for i in range(qvel.shape[0]):
                if not np.isfinite(qvel[i]):
                    return NON_FINITE
            if not observed:
                drake_state_into(qpos, qvel, free_q, free_v, iq, iv, nq, q_rows, drake_q,
                                 v_rows, drake_v, state)
                observed = True
            code = fall_code(state[iq:iq + 4], state[iq + 4:iq + 7], half_size, fall_angle,
                             clearance)
            if code and fall_record[1] == 0.0:
                fall_record[0] = t_check
                fall_record[1] = code
            if code and stop_on_fall:
                return FELL
        if k >= k_stop:
            return REACHED
        if paper and x[active_row] > 0.5 and lm_crossed(x[planner_memory[0]:planner_memory[1]],
                                                          x[cpg_x[0]:cpg_x[1]]):
            return PYTHON_TICK
        t = k * h
        for i in range(x.shape[0]):
            scratch[i] = x[i]
        if not onboard:
            drake_state_into(qpos, qvel, free_q, free_v, iq, iv, nq, q_rows, drake_q, v_rows,
                             drake_v, x_plant)
            drake_acceleration_into(qpos, qacc, free_q, free_v, iv, v_rows, drake_v, vd_plant)
        sample_now = onboard and k % sense_ratio == 0
        push_on = push_k0 < k <= push_k1
        mujoco_tick(k, t, x, scratch, onboard, sample_now, qpos,
                    shaft_rows, sensordata, accel_adr, gyro_adr, a_times, a_values, a_counter,
                    a_noise, a_bias, g_times, g_values, g_counter, g_noise, delay, period,
                    x_plant, vd_plant, ctrl, actuators, ratio, desired_start, na, xfrc, xpos,
                    xmat, xipos, push_body, push_on, force_W, p_B, none, index,
                    F, f_table, J, j_table, q_kin, out)
        for _ in range(substeps):
            mj_step(m_ptr, d_ptr)
        for i in range(x.shape[0]):
            x[i] = scratch[i]
        counters[0] = k + 1


run_steps = compiled(run_steps)
