"""The fused controller's tick as two compiled calls.

FusedController's Python tick runs each core block's ``step`` in turn;
this module's :func:`sensing_tick` and :func:`control_tick` run the same
rules (the compiled functions the blocks' ``step`` methods call:
encoder_sample and onboard_sample; filter_step, trigger_update,
improved_planner_step, hip_update, knee_update and knee_lift_amplitudes,
heun_hopf_steps and joint_targets) on the same state vector in the same
order, with the block outputs written as each block's ``outputs`` define
them, so that a tick costs one Python callback and, on onboard sensing,
two compiled calls (the encoders and the estimator, then the blocks; on
truth sensing only the second, with the plant's state and accelerations
as inputs). They cover the blocks that have compiled rules throughout:
the trot without the reflex, and the reflex with the widen or brace
strategy. The paper strategy's planner is Python where it plans a step
(the pendulum needs Eq. 15's ZMP from the bodies' accelerations): with it
the controller runs these ticks on every tick that needs no pendulum (the
reflex idle, or active with no LM zero crossing: core/planner/paper.py's
paper_idle_step) and the Python tick on the others.
tests/test_fused_tick.py checks that the two ticks give the same run.

Where the ticks read and write the state is one int vector (``index``,
built by FusedController), by the names of :data:`TICK_INDEX`; their
scalars are one float vector (``scalars``), by the names of
:data:`TICK_SCALARS`.
"""

from __future__ import annotations

import numpy as np

from ..core.amplitudes import (HIP_LAYOUT, KNEE_IDLE, KNEE_LAYOUT, KNEE_LIFT, hip_update,
                               knee_lift_amplitudes, knee_update)
from ..core.estimator import ESTIMATOR_LAYOUT
from ..core.compiled import compiled
from ..core.cpg import _hopf_rates_jit, heun_hopf_steps
from ..core.encoders import encoder_sample
from ..core.filter import filter_step
from ..core.joints import joint_targets
from ..core.planner.base import PLAN_STEPS, PLANNER_LAYOUT, lm_moving
from ..core.planner.paper import PAPER_PARAMS, paper_idle_step
from ..core.planner.widen import improved_planner_step
from ..core.trigger import TRIGGER_LAYOUT, TriggerParams, heading_lateral, trigger_update
from .estimator import onboard_sample
from .kinematics import whole_body
from .sensing import _imu_jit

#: The starts (and sizes) of the state's parts the tick reads and writes, in
#: ``index`` by these names (-1: the part does not exist).
TICK_INDEX = (
    "n", "cpg_x", "cpg_y", "cpg_derivative", "reflex", "onboard",
    "encoders", "nj", "lag", "aligned_encoders", "estimator_memory", "estimated_state",
    "estimated_acceleration", "desired_state", "iq", "iv", "nq",
    "filter_memory", "filter_order", "lateral_acc_filtered",
    "trigger_memory", "lm_enable", "step_direction", "reflex_state", "reflex_cause",
    "planner_memory", "lm_slide_amplitude", "lm_foot_offset", "leg_hold",
    "lm_force_limit", "plan", "lm_gain", "body_drop", "lm_keep_running",
    "hip_memory", "mu", "knee_memory", "knee_amplitude", "knee_lift",
    "sense_ratio", "ratio", "nx", "nv", "paper_planner")
(_N, _CPG_X, _CPG_Y, _DERIV, _REFLEX, _ONBOARD, _ENC, _NJ, _LAG, _ALIGNED, _EST_M, _EST_X, _EST_VD,
 _DESIRED, _IQ, _IV, _NQ, _F_MEM, _F_ORDER, _F_OUT, _T_MEM, _LM_ENABLE, _STEP_DIR,
 _REFLEX_STATE, _REFLEX_CAUSE, _P_MEM, _SLIDE, _OFFSET, _HOLD, _LIMIT, _PLAN, _LM_GAIN,
 _DROP, _KEEP, _H_MEM, _MU, _K_MEM, _KNEE_A, _KNEE_LIFT, _SENSE_RATIO, _RATIO, _NX,
 _NV, _PAPER) = range(len(TICK_INDEX))

#: The tick's scalars, in ``scalars`` by these names.
TICK_SCALARS = ("imu_period", "fast_trigger", "raw_trigger", "mu0", "mu_stepping", "a_k0",
                "swing_time", "hip_scale", "max_lift", "gain_idle", "gain_stepping", "a", "b",
                "tau", "w_st", "w_sw", "lm_rest_rate", "unit")
(_IMU_PERIOD, _FAST, _RAW, _MU0, _MU_STEP, _A_K0, _SWING, _HIP_SCALE, _MAX_LIFT, _GAIN_IDLE,
 _GAIN_STEP, _A, _B, _TAU, _W_ST, _W_SW, _REST_RATE, _UNIT) = range(len(TICK_SCALARS))

_T_SIZE, _H_SIZE, _K_SIZE = TRIGGER_LAYOUT.size, HIP_LAYOUT.size, KNEE_LAYOUT.size
_E_SIZE = ESTIMATOR_LAYOUT.size
_T_ACTIVE = TRIGGER_LAYOUT.index("active")
_T_DIRECTION = TRIGGER_LAYOUT.index("direction")
_T_CAUSE = TRIGGER_LAYOUT.index("cause")
_PL = PLANNER_LAYOUT
_P_SLIDE, _P_OFFSET, _P_HOLD = _PL.slide_amplitude.start, _PL.foot_offset.start, _PL.leg_hold.start
_P_LIMIT, _P_PLAN, _P_DROP = _PL.lm_force_limit.start, _PL.plan.start, _PL.body_drop.start
_P_SIZE = _PL.size
_PAPER_KEEP = PAPER_PARAMS.index("keep_running")


def _copy(src, a, dst, b, n):
    for k in range(n):
        dst[b + k] = src[a + k]


_copy = compiled(_copy)


#: The tick's constant arrays, packed into one float vector (FLOATS) and one
#: int vector (INTS) so that a call passes a few arguments instead of some
#: forty (numba's dispatch checks each): name -> number of dimensions.
FLOATS = (("scalars", 1), ("resolution", 1), ("R_PF", 3), ("p_PF", 2), ("axis", 2),
          ("R_MB", 3), ("p_MB", 2), ("mass", 1), ("com_B", 2), ("est_params", 1),
          ("filter_A", 2), ("filter_B", 1), ("filter_C", 1), ("trigger", 1),
          ("planner", 1), ("knee_table", 2), ("K", 2), ("heun_steps", 1), ("mu0", 1),
          ("leg_table", 2), ("defaults", 1), ("lateral_axis", 1))
INTS = (("est_rows", 1), ("kin_ints", 2), ("feet", 1), ("lm_rows", 1))
(_F_SCALARS, _F_RES, _F_RPF, _F_PPF, _F_AXIS, _F_RMB, _F_PMB, _F_MASS, _F_COMB, _F_EST,
 _F_FA, _F_FB, _F_FC, _F_TRIG, _F_PLAN, _F_KNEE, _F_K, _F_STEPS, _F_MU0, _F_LEGS,
 _F_DEFAULTS, _F_LAT) = range(len(FLOATS))
_J_ROWS, _J_INTS, _J_FEET, _J_LM = range(len(INTS))


def pack(parts, dims, dtype):
    """(the parts' concatenation, their (start, shape[3]) rows) for
    fused_tick: ``parts`` maps each name of ``dims`` to its array."""
    flat, table, start = [], [], 0
    for name, ndim in dims:
        a = np.ascontiguousarray(parts[name], dtype=dtype)
        if a.ndim != ndim:
            raise ValueError(f"{name}: {a.ndim} dimensions, expected {ndim}")
        shape = list(a.shape) + [1] * (3 - a.ndim)
        table.append([start] + shape)
        flat.append(a.reshape(-1))
        start += a.size
    return np.concatenate(flat).astype(dtype), np.array(table, dtype=np.int64)


def _v1(X, o):
    return X[o[0]:o[0] + o[1]]


_v1 = compiled(_v1)


def _v2(X, o):
    return X[o[0]:o[0] + o[1] * o[2]].reshape((o[1], o[2]))


_v2 = compiled(_v2)


def _v3(X, o):
    return X[o[0]:o[0] + o[1] * o[2] * o[3]].reshape((o[1], o[2], o[3]))


_v3 = compiled(_v3)


def sensing_tick(old, new, tick, shaft, f_B, w_B, index, F, f_table, J, j_table, q_kin):
    """The robot's sensing in one tick of FusedController on onboard
    sensing (FusedController._sense), once an IMU period (nothing on the
    other ticks): the encoders' sample of the shafts ``shaft`` (rad, m),
    their lag line, and the onboard estimate (onboard_sample) from the IMU's
    specific force ``f_B`` (m/s^2) and body rate ``w_B`` (rad/s), written
    into ``new`` (a copy of ``old``, the state before the tick). The
    constant arrays come packed in F and J (:func:`pack`, by the names of
    FLOATS and INTS); ``q_kin``: scratch positions for the kinematics.

    A call of its own, before :func:`control_tick`'s, rather than a part of
    it: numba links every callee's code into its caller and optimises the
    whole again, so the estimator inside the control tick would be
    optimised twice; apart, each compiles once, and a first run can compile
    the two in two processes (core/compiled.compile_side_by_side)."""
    scalars = _v1(F, f_table[_F_SCALARS])
    resolution = _v1(F, f_table[_F_RES])
    est_rows = _v1(J, j_table[_J_ROWS])
    kin_ints = _v2(J, j_table[_J_INTS])
    kin_R_PF = _v3(F, f_table[_F_RPF])
    kin_p_PF = _v2(F, f_table[_F_PPF])
    kin_axis = _v2(F, f_table[_F_AXIS])
    kin_R_MB = _v3(F, f_table[_F_RMB])
    kin_p_MB = _v2(F, f_table[_F_PMB])
    kin_feet = _v1(J, j_table[_J_FEET])
    est_params = _v1(F, f_table[_F_EST])
    I = index
    # --- the robot's sensing, once an IMU period (FusedController._sense).
    if I[_ONBOARD] > 0 and tick % I[_SENSE_RATIO] == 0:
        nj = I[_NJ]
        encoders = old[I[_ENC]:I[_ENC] + 2 * nj]
        new[I[_ENC]:I[_ENC] + 2 * nj] = encoder_sample(encoders, shaft, resolution,
                                                        scalars[_IMU_PERIOD])
        if I[_LAG] > 0:
            a0 = I[_ALIGNED]
            size = (I[_LAG] + 1) * 2 * nj
            aligned = old[a0:a0 + nj]
            _copy(old, a0 + 2 * nj, new, a0, size - 2 * nj)
            _copy(old, I[_ENC], new, a0 + size - 2 * nj, 2 * nj)
        else:
            aligned = encoders[:nj]
        onboard_sample(new[I[_EST_M]:I[_EST_M] + _E_SIZE], new[I[_EST_X]:I[_EST_X] + I[_NX]],
                       new[I[_EST_VD]:I[_EST_VD] + I[_NV]], f_B, w_B, encoders, aligned,
                       est_rows, kin_ints, kin_R_PF, kin_p_PF, kin_axis, kin_R_MB, kin_p_MB,
                       kin_feet, q_kin, est_params)


sensing_tick = compiled(sensing_tick)


def control_tick(old, new, t, tick, x_plant, vd_plant, index, F, f_table, J, j_table, out):
    """The controller's blocks in one tick of FusedController, after
    :func:`sensing_tick` on onboard sensing: ``new`` (a copy of ``old``, the
    state before the tick, with the tick's sensing written) becomes the
    state after it. ``tick``: the tick's number (t / its step). On truth
    sensing ``x_plant`` and ``vd_plant`` are the plant's state and
    generalized acceleration (on onboard sensing: any array). The constant
    arrays come packed in F and J (:func:`pack`, by the names of FLOATS and
    INTS); among them ``defaults``, the joint map's inputs without the
    reflex, [mu (n); knee_amplitude (4); lm_gain (4); lm_force_limit (4)].
    ``out``: a 2 na buffer."""
    scalars = _v1(F, f_table[_F_SCALARS])
    kin_ints = _v2(J, j_table[_J_INTS])
    kin_R_PF = _v3(F, f_table[_F_RPF])
    kin_p_PF = _v2(F, f_table[_F_PPF])
    kin_axis = _v2(F, f_table[_F_AXIS])
    kin_R_MB = _v3(F, f_table[_F_RMB])
    kin_p_MB = _v2(F, f_table[_F_PMB])
    kin_mass = _v1(F, f_table[_F_MASS])
    kin_com_B = _v2(F, f_table[_F_COMB])
    kin_feet = _v1(J, j_table[_J_FEET])
    filter_A = _v2(F, f_table[_F_FA])
    filter_B = _v1(F, f_table[_F_FB])
    filter_C = _v1(F, f_table[_F_FC])
    tp = _v1(F, f_table[_F_TRIG])
    trigger_params = TriggerParams(tp[0], tp[1], tp[2], tp[3], tp[4], tp[5], tp[6], tp[7],
                                   tp[8], tp[9], tp[10])
    planner_params = _v1(F, f_table[_F_PLAN])
    knee_table = _v2(F, f_table[_F_KNEE])
    K = _v2(F, f_table[_F_K])
    heun_steps = _v1(F, f_table[_F_STEPS])
    mu0 = _v1(F, f_table[_F_MU0])
    leg_table = _v2(F, f_table[_F_LEGS])
    lm_rows = _v1(J, j_table[_J_LM])
    defaults = _v1(F, f_table[_F_DEFAULTS])
    lateral_axis = _v1(F, f_table[_F_LAT])
    I = index
    n = I[_N]
    reflex = I[_REFLEX] > 0
    onboard = I[_ONBOARD] > 0
    # --- the blocks, every controller period, on the signals before the tick.
    if tick % I[_RATIO] == 0:
        nq = I[_NQ]
        if onboard:
            x_e = old[I[_EST_X]:I[_EST_X] + I[_NX]]
            vd = old[I[_EST_VD]:I[_EST_VD] + I[_NV]]
        else:
            x_e = x_plant[:I[_NX]]
            vd = vd_plant[:I[_NV]]
        iq, iv = I[_IQ], I[_IV]
        lateral_acc, roll_acc, roll, _, yaw = _imu_jit(
            x_e[iq:iq + 4], vd[iv:iv + 3], vd[iv + 3:iv + 6])
        # The lateral filter.
        order = I[_F_ORDER]
        f0 = I[_F_MEM]
        y = filter_step(filter_A, filter_B, filter_C, old[f0:f0 + order], lateral_acc,
                        new[f0:f0 + order])
        new[f0 + order] = y
        new[I[_F_OUT]] = y
        if reflex:
            com, com_velocity, feet = whole_body(
                kin_ints, kin_R_PF, kin_p_PF, kin_axis, kin_R_MB, kin_p_MB, kin_mass,
                kin_com_B, kin_feet, iq, iv, nq, x_e)
            ax = lateral_axis
            com_lateral = ax[0] * com[0] + ax[1] * com[1] + ax[2] * com[2]
            com_lateral_velocity = (ax[0] * com_velocity[0] + ax[1] * com_velocity[1]
                                    + ax[2] * com_velocity[2])
            feet_lateral = np.empty(4)
            for i in range(4):
                feet_lateral[i] = ax[0] * feet[i, 0] + ax[1] * feet[i, 1] + ax[2] * feet[i, 2]
            x_old = old[I[_CPG_X]:I[_CPG_X] + n]
            y_old = old[I[_CPG_Y]:I[_CPG_Y] + n]
            rs = I[_REFLEX_STATE]
            active = old[rs] > 0.5
            direction = old[rs + 1]
            # The trigger.
            t0 = I[_T_MEM]
            size = _T_SIZE
            memory, changed = trigger_update(
                old[t0:t0 + size], t, old[I[_F_OUT]], heading_lateral(com_velocity, yaw),
                lateral_acc, scalars[_RAW] > 0.5, roll, scalars[_FAST] > 0.5,
                y_old[:4], scalars[_FAST] > 0.5, trigger_params, feet)
            new[t0:t0 + size] = memory
            if changed:
                new[I[_LM_ENABLE]] = memory[_T_ACTIVE]
                new[I[_STEP_DIR]] = memory[_T_DIRECTION] * memory[_T_ACTIVE]
                _copy(memory, 0, new, rs, 4)
                new[I[_REFLEX_CAUSE]] = memory[_T_CAUSE]
            # The step planner, in place on the new memory (which holds the
            # old one): widen and brace, their step (unchanged when at rest);
            # the paper's, its step on the ticks that need no pendulum (the
            # reflex idle, or active with no LM zero crossing).
            p0 = I[_P_MEM]
            s = new[p0:p0 + _P_SIZE]
            if I[_PAPER] > 0:
                what = paper_idle_step(s, active, direction, x_old, y_old, feet_lateral,
                                       com_lateral, planner_params)
            else:
                what = improved_planner_step(s, active, direction, x_old, y_old,
                                             feet_lateral, com_lateral, com_lateral_velocity,
                                             planner_params)
            if what == 2:                # widen.WHAT: every output may change
                _copy(s, _P_SLIDE, new, I[_SLIDE], 4)
                _copy(s, _P_OFFSET, new, I[_OFFSET], 4)
                _copy(s, _P_HOLD, new, I[_HOLD], 4)
                _copy(s, _P_LIMIT, new, I[_LIMIT], 4)
                _copy(s, _P_PLAN, new, I[_PLAN], 3)
                # The LM drive (StepPlanner.stepping); the zero-crossing release.
                if I[_PAPER] > 0:
                    stepping = lm_moving(s)
                    keep = 1.0 if (planner_params[_PAPER_KEEP] > 0.5 and stepping) else 0.0
                else:
                    stepping = s[PLAN_STEPS] > 0
                    keep = 0.0
                gain = scalars[_GAIN_STEP] if stepping else scalars[_GAIN_IDLE]
                for i in range(4):
                    new[I[_LM_GAIN] + i] = gain
                new[I[_DROP]] = s[_P_DROP]
                new[I[_KEEP]] = keep
            # The hip amplitude.
            h0 = I[_H_MEM]
            hs, changed = hip_update(old[h0:h0 + _H_SIZE], active, x_old[:4],
                                     scalars[_MU0], scalars[_MU_STEP])
            new[h0:h0 + _H_SIZE] = hs
            if changed:
                _copy(hs, 0, new, I[_MU], 8)
            # The knee amplitude.
            k0 = I[_K_MEM]
            knee_memory = old[k0:k0 + _K_SIZE]
            ks, kwhat = knee_update(knee_memory, active, y_old[:4], scalars[_A_K0])
            if kwhat == KNEE_LIFT:
                knee_lift_amplitudes(ks, knee_memory, y_old[:4], roll_acc,
                                     old[I[_MU]:I[_MU] + 8], feet, knee_table,
                                     scalars[_A_K0], scalars[_SWING], scalars[_HIP_SCALE],
                                     scalars[_MAX_LIFT])
            new[k0:k0 + _K_SIZE] = ks
            if kwhat != KNEE_IDLE:
                _copy(ks, 0, new, I[_KNEE_A], 4)
                _copy(ks, 8, new, I[_KNEE_LIFT], 4)
    # --- the Hopf state over the next plant step (Heun), with the new drive.
    if reflex:
        mu = new[I[_MU]:I[_MU] + n]
        lm_on = 1.0 if (new[I[_LM_ENABLE]] > 0.5 or new[I[_KEEP]] > 0.5) else 0.0
    else:
        mu = mu0
        lm_on = 0.0
    c0 = I[_CPG_X]
    s_cpg = new[c0:c0 + 2 * n].copy()
    k1 = _hopf_rates_jit(s_cpg[:n], s_cpg[n:], mu, K, scalars[_A],
                         scalars[_B], scalars[_TAU], scalars[_W_ST], scalars[_W_SW], lm_on,
                         scalars[_REST_RATE], np.empty(2 * n))
    s_cpg, derivative = heun_hopf_steps(s_cpg, k1, mu, K, scalars[_A], scalars[_B],
                                        scalars[_TAU], scalars[_W_ST], scalars[_W_SW], lm_on,
                                        scalars[_REST_RATE], heun_steps)
    new[c0:c0 + 2 * n] = s_cpg
    new[I[_DERIV]:I[_DERIV] + 2 * n] = derivative
    # --- the targets of the coming plant step (the joint map).
    # The LM joints the coming plant step reads: the new estimate, or the
    # plant's state (which the tick reads as that step will).
    if onboard:
        x_est = new[I[_EST_X]:I[_EST_X] + I[_NX]]
    else:
        x_est = x_plant[:I[_NX]]
    if reflex:
        lm_state = np.empty(8)
        for i in range(8):
            lm_state[i] = x_est[lm_rows[i]]
        joint_targets(leg_table, scalars[_HIP_SCALE], scalars[_UNIT], s_cpg[:n], s_cpg[n:],
                      derivative[:n], derivative[n:], mu, new[I[_KNEE_A]:I[_KNEE_A] + 4],
                      new[I[_SLIDE]:I[_SLIDE] + 4], new[I[_OFFSET]:I[_OFFSET] + 4],
                      new[I[_HOLD]:I[_HOLD] + 4], new[I[_LM_GAIN]:I[_LM_GAIN] + 4],
                      new[I[_LIMIT]:I[_LIMIT] + 4], lm_state, new[I[_DROP]], out)
    else:
        joint_targets(leg_table, scalars[_HIP_SCALE], scalars[_UNIT], s_cpg[:n], s_cpg[n:],
                      derivative[:n], derivative[n:], defaults[:n], defaults[n:n + 4],
                      np.zeros(4), np.zeros(4), np.zeros(4), defaults[n + 4:n + 8],
                      defaults[n + 8:n + 12], np.zeros(8), 0.0, out)
    new[I[_DESIRED]:I[_DESIRED] + out.shape[0]] = out


control_tick = compiled(control_tick)
