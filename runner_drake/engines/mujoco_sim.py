"""One scenario on MuJoCo: the same fused controller, MuJoCo's plant.

The controller is systems.fused.FusedController, unchanged: the same core
blocks, the same compiled tick, built from the same controller model of
the robot (the URDF's, parsed by Drake, as on the Drake engine). Only its
inputs come from MuJoCo, at the same times as the Drake diagram gives them:

* onboard sensing: MuJoCo's ``accelerometer`` and ``gyro`` at the torso
  origin (specific force and body rate in the torso frame, as Drake's
  Accelerometer and Gyroscope), through the IMU chain of
  :mod:`.imu_chain` (noise, bias, sample-and-hold, latency); the encoders'
  shafts are MuJoCo's joint positions, quantised and differenced by the tick;
* truth sensing: MuJoCo's state and generalized acceleration, converted to
  Drake's layout (:func:`drake_state`); the paper planner's Eq. 15 ZMP
  reads the bodies' spatial accelerations that Drake's kinematics give for
  that state and acceleration.

The loop, for each plant step k (t = k h): the logs and the fall check
read the state at t (as Drake's publish events and the FallMonitor's check
do); the plant step from t reads the targets the controller held before
its tick at t (Drake updates both from the same context); the controller
ticks; MuJoCo steps to t + h (``mujoco.substeps`` steps of its own) with
the PD targets and the push. The push
acts on the steps from ``start + h`` to ``start + duration`` (the steps
Drake's LateralPush covers), at the same point of the torso.

The run's result is the Drake engine's: a RunResult whose logs carry the
same names (``plant_state`` in Drake's state layout), whose summary is
metrics.summarize's, and whose ``built`` is a RunnerDiagram with no
diagram (``built.systems["mujoco"]`` holds the MuJoCo model and data).
"""

from __future__ import annotations

import copy
import math
import time

import numpy as np

from ..core.compiled import compile_side_by_side, needs_compiling
from .mujoco_model import build_mujoco_robot, import_mujoco
from .mujoco_tick import (actuate, drake_acceleration_into, drake_state_into, mujoco_tick,
                          push_wrench)

_NONE = np.zeros(1)

#: Whether this process has checked that run_steps on onboard sensing needs
#: no compiling (or had its ticks compiled side by side first).
_LOOP_CHECKED = False


class _NoChannel:
    """An empty IMU channel: what the compiled step takes on truth sensing."""
    times = np.zeros(1)
    values = np.zeros((1, 3))
    counter = np.zeros(2, dtype=np.int64)
    noise = np.zeros((0, 3))
    bias = delay = 0.0
    period = 1.0


_NO_CHANNEL = _NoChannel()


#: MuJoCo's C mj_step, loaded once a process (_mj_step_entry).
_MJ_STEP = []


def _mj_step_c():
    if not _MJ_STEP:
        _MJ_STEP.append(_mj_step_entry())
    return _MJ_STEP[0]


def _mj_step_entry():
    """MuJoCo's C mj_step(const mjModel*, mjData*), for the compiled loop:
    the library the Python bindings load (ctypes finds the same one)."""
    import ctypes
    import glob
    import os
    mujoco = import_mujoco()
    (path,) = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__),
                                            "libmujoco.so*")))[-1:]
    fn = ctypes.CDLL(path).mj_step
    fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    fn.restype = None
    return fn


def quat_to_matrix(q) -> np.ndarray:
    """Rotation matrix of the unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def drake_state(robot, qpos, qvel, out=None) -> np.ndarray:
    """MuJoCo's (qpos, qvel) as Drake's state [q; v] (mujoco_tick.drake_state_into)."""
    x = np.empty(robot.nq + robot.nv) if out is None else out
    drake_state_into(qpos, qvel, robot.free_q, robot.free_v, robot.drake_iq, robot.drake_iv,
                     robot.nq, robot.q_rows, robot.drake_q, robot.v_rows, robot.drake_v, x)
    return x


def drake_acceleration(robot, qpos, qacc) -> np.ndarray:
    """MuJoCo's qacc as Drake's generalized acceleration
    (mujoco_tick.drake_acceleration_into)."""
    vd = np.empty(robot.nv)
    drake_acceleration_into(qpos, qacc, robot.free_q, robot.free_v, robot.drake_iv,
                            robot.v_rows, robot.drake_v, vd)
    return vd


def set_mujoco_state(robot, data, x) -> None:
    """Sets MuJoCo's (qpos, qvel) from Drake's state ``x``."""
    nq = robot.nq
    fq, fv, iq, iv = robot.free_q, robot.free_v, robot.drake_iq, robot.drake_iv
    data.qpos[fq:fq + 3] = x[iq + 4:iq + 7]
    data.qpos[fq + 3:fq + 7] = x[iq:iq + 4]
    data.qpos[robot.q_rows] = x[robot.drake_q]
    R = quat_to_matrix(x[iq:iq + 4])
    data.qvel[fv:fv + 3] = x[nq + iv + 3:nq + iv + 6]
    data.qvel[fv + 3:fv + 6] = R.T @ x[nq + iv:nq + iv + 3]
    data.qvel[robot.v_rows] = x[nq + robot.drake_v]


class MujocoRun:
    """A scenario's closed loop on MuJoCo, steppable and copyable (a run
    continued from a copy taken before the push is the same run: the
    prefix reuse of runner_drake.simulate)."""

    def __init__(self, scenario, *, acc_threshold=None, progress=None):
        from pydrake.multibody.plant import ContactResults
        from pydrake.systems.framework import DiagramBuilder
        from ..systems.diagram import INTERNAL, RunnerDiagram
        from ..systems.fused import FusedController, memory_name
        from ..systems.model import controller_model, make_runner, start_pose
        from ..systems.push import LateralPush
        mujoco = import_mujoco()
        self.mujoco = mujoco
        self.scenario = scenario
        self.progress = progress
        # The Drake world plant: its state layout is the logs', its
        # actuators the MuJoCo model's; it is never simulated.
        builder = DiagramBuilder()
        plant, scene_graph, model, geometry, index = make_runner(builder, scenario)
        known = controller_model(scenario, plant, model, geometry, index)
        self._builder = builder
        leaf = FusedController(scenario, known.plant, known.model, known.geometry,
                               known.index, acc_threshold=acc_threshold)
        self.leaf = leaf
        self.built = RunnerDiagram(
            diagram=None, plant=plant, scene_graph=scene_graph, model=model,
            geometry=geometry, index=index, scenario=scenario,
            systems={"fused_controller": leaf, "mujoco": self},
            blocks={"hopf_network": leaf.network, "joint_mapping": leaf.mapping,
                    **leaf.blocks},
            controller_model=known)
        self.robot = build_mujoco_robot(scenario, plant, model)
        m = self.robot.model
        self.data = mujoco.MjData(m)
        self.h = scenario.plant_config.time_step
        self.substeps = scenario.mujoco.substeps

        # The start: Drake's default joint positions, the torso standing.
        context = plant.CreateDefaultContext()
        plant.SetFreeBodyPose(context, plant.GetBodyByName("torso", model),
                              start_pose(scenario, geometry))
        set_mujoco_state(self.robot, self.data, plant.GetPositionsAndVelocities(context))
        mujoco.mj_forward(m, self.data)

        # The IMU at the torso origin.
        self.onboard = scenario.sensing.mode == "onboard"
        if self.onboard:
            from .imu_chain import ImuChain
            samples = int(math.ceil(scenario.simulation.sim_time / scenario.sensing.imu_period))
            self.imu = ImuChain(scenario.sensing, capacity=samples + 2)
        self._accel = slice(*_sensor_span(m, mujoco, "imu_accelerometer"))
        self._gyro = slice(*_sensor_span(m, mujoco, "imu_gyro"))
        self._accel_adr, self._gyro_adr = self._accel.start, self._gyro.start
        self._mj_step = mujoco.mj_step

        # The controller's context: its inputs are fixed from MuJoCo each tick.
        self.ctx = leaf.CreateDefaultContext()
        leaf.contact_port.FixValue(self.ctx, ContactResults())
        from ..core.planner.paper import PaperPlanner
        self._paper_zmp = (not self.onboard and isinstance(
            leaf.blocks.get("lateral_step_planner"), PaperPlanner))
        if not self.onboard:
            from pydrake.multibody.math import SpatialAcceleration
            leaf.body_acc_port.FixValue(self.ctx, [SpatialAcceleration()])
            self._pctx = plant.CreateDefaultContext()
        # The encoders' shafts: MuJoCo's qpos address of each joint in
        # systems.sensors.joint_rows order.
        from ..systems.sensors import joint_rows
        mujoco_q = dict(zip(self.robot.drake_q, self.robot.q_rows))
        self._shaft_qpos = np.array([mujoco_q[row] for row in joint_rows(plant, model)[0]],
                                    dtype=np.int64)
        self._discrete = leaf.AllocateDiscreteVariables()
        self._fix_inputs(0.0, self._inputs(0.0))
        self._discrete.set_value(0, self.ctx.get_discrete_state(0).get_value())
        leaf._initialise(self.ctx, self._discrete)
        #: The controller's state (FusedController.layout), after its tick
        #: of the last step.
        self.x = self._discrete.get_vector(0).get_value().copy()
        self._desired_start = leaf.layout.desired_state.start
        self._na = leaf.mapping.na
        self._ratio = self.robot.kd_over_kp[self.robot.actuator_of]
        self._badqacc = int(mujoco.mjtWarning.mjWARN_BADQACC)
        self._nonfinite = None

        # The push, as Drake's LateralPush places and times it.
        push = LateralPush(plant, scenario.push, scene_graph)
        self.push = push
        self.push_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, scenario.push.body)
        self.set_push_force(push.force_W)
        k0, k1 = (int(round(t / self.h)) for t in push.switch_times)
        self.push_steps = (k0, k1) if scenario.push.enabled else (0, -1)

        # Logs and fall checks, at the times the Drake diagram has them: a
        # log at every log period from 0 to sim_time, a check every
        # fall-check period before sim_time (the monitor's update at the
        # end time is not run), each observed at the first step at or after
        # its time (log_steps, check_steps).
        sim = scenario.simulation
        self.log_dt = sim.log_period or self.h
        self.check_dt = sim.fall_check_period
        self.log_times = np.arange(int(math.floor(sim.sim_time / self.log_dt + 1e-9)) + 1) \
            * self.log_dt
        n_checks = int(math.ceil(sim.sim_time / self.check_dt - 1e-9))
        self.check_times = np.arange(n_checks) * self.check_dt
        self.log_steps = np.array([self._step_of(t) for t in self.log_times], dtype=np.int64)
        self.check_steps = np.array([self._step_of(t) for t in self.check_times],
                                    dtype=np.int64)
        #: [step k, next log, next check].
        self._counters = np.zeros(3, dtype=np.int64)
        self.end_time = 0.0
        internal = INTERNAL | {memory_name(name) for name in leaf.blocks}
        self.state_slices = {name: leaf.layout[name] for name in leaf.layout.names
                             if name not in internal}
        self.everything = sim.log_signals == "all"
        from ..systems.fused import PLANT_SIGNALS, REFLEX_PLANT_SIGNALS
        self.python_signals = ({**PLANT_SIGNALS, **(REFLEX_PLANT_SIGNALS if leaf.reflex_on
                                                     else {})} if self.everything else {})
        rows = len(self.log_times)
        self._states = np.zeros((rows, self.robot.nq + self.robot.nv))
        self._controller = np.zeros((rows, len(self.x)))
        self._forces = np.zeros((rows, 3))
        self._signals = {name: [] for name in self.python_signals}
        #: [fall time (s), reason code (0: none)], as the FallMonitor's state.
        self._fall_record = np.array([math.nan, 0.0])
        from ..metrics import fall_reasons
        self._reasons = fall_reasons(sim.fall_angle_deg)
        self._half_size = np.ascontiguousarray(geometry.torso_size / 2.0, dtype=float)
        # MuJoCo's reset of the state at a non-finite acceleration is off:
        # the run reports the divergence instead.
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        self._compiled_args = None
        #: Whether run_until may use the compiled loop (tests compare the two).
        self.compiled_loop = True

    @property
    def k(self) -> int:
        """The current plant step (t = k h)."""
        return int(self._counters[0])

    @k.setter
    def k(self, value: int) -> None:
        self._counters[0] = value

    @property
    def fall(self) -> dict:
        """{"time": s or None, "reason": str or None}, as FallMonitor.fall."""
        t, code = self._fall_record
        if not code:
            return {"time": None, "reason": None}
        return {"time": float(t), "reason": self._reasons[int(code) - 1]}

    # ------------------------------------------------------------------
    def state(self) -> np.ndarray:
        """The plant's state now, in Drake's layout."""
        return drake_state(self.robot, self.data.qpos, self.data.qvel)

    def _inputs(self, t: float) -> tuple:
        """The controller's inputs at ``t`` from MuJoCo's data (the state at
        t, the sensors of the step that led to it): (shafts, specific force,
        body rate) on onboard sensing, (state, acceleration) on truth."""
        if self.onboard:
            f_B, w_B = self.imu.read(t)
            return self._shafts(), f_B, w_B
        data = self.data
        return self.state(), drake_acceleration(self.robot, data.qpos, data.qacc)

    def _fix_inputs(self, t: float, inputs) -> None:
        """The inputs on the controller's Context, for its Python tick and
        the signals computed in Python (the compiled tick takes arrays)."""
        leaf, ctx = self.leaf, self.ctx
        ctx.SetTime(t)
        if self.onboard:
            for port, value in zip((leaf.shaft_port, leaf.force_port, leaf.rate_port), inputs):
                port.FixValue(ctx, value)
            return
        x, vd = inputs
        leaf.state_port.FixValue(ctx, x)
        leaf.acc_port.FixValue(ctx, vd)
        if self._paper_zmp:
            # Eq. 15 reads every body's spatial acceleration: Drake's
            # kinematics of MuJoCo's state and acceleration.
            plant = self.built.plant
            plant.SetPositionsAndVelocities(self._pctx, x)
            leaf.body_acc_port.FixValue(
                ctx, list(plant.CalcSpatialAccelerationsFromVdot(self._pctx, vd)))

    def _shafts(self) -> np.ndarray:
        """Every joint's exact position in the encoders' order (Drake's
        systems.sensors.joint_rows: the Drake plant's joint order)."""
        return self.data.qpos[self._shaft_qpos]

    def _log(self, j: int, x: np.ndarray, controller: np.ndarray, force) -> None:
        """Log row ``j`` (of log_times): the plant's and the controller's
        state and the push force at the current step."""
        t = self.log_times[j]
        self._states[j] = x
        self._controller[j] = controller
        self._forces[j] = force
        if self.python_signals:
            from ..systems.fused import _Signals
            self._fix_inputs(t, self._inputs(t))
            signals = _Signals(self.leaf, self.ctx, controller)
            for name in self.python_signals:
                if name == "cop_lateral":
                    value = np.array([self.centre_of_pressure()])
                else:
                    value = np.asarray(signals.get(name), dtype=float).reshape(-1)
                self._signals[name].append(value.copy())

    def centre_of_pressure(self) -> float:
        """The measured lateral CoP (paper x, m): the contacts' normal forces
        at their points (NaN with no contact)."""
        from ..frames import LATERAL_AXIS
        mujoco, m, d = self.mujoco, self.robot.model, self.data
        force = np.zeros(6)
        moment = total = 0.0
        for i in range(d.ncon):
            mujoco.mj_contactForce(m, d, i, force)
            fz = abs(force[0])      # the contact frame's normal
            moment += fz * (LATERAL_AXIS @ d.contact[i].pos)
            total += fz
        return moment / total if total > 1e-9 else math.nan

    def _check_fall(self, t: float, x: np.ndarray) -> bool:
        """The fall check at ``t`` on the state ``x`` (metrics.fall_code, as
        the FallMonitor's), recording the first fall."""
        from ..metrics import fall_code
        iq = self.robot.drake_iq
        sim = self.scenario.simulation
        code = fall_code(np.ascontiguousarray(x[iq:iq + 4]),
                         np.ascontiguousarray(x[iq + 4:iq + 7]), self._half_size,
                         float(sim.fall_angle_deg), float(sim.fall_torso_clearance))
        if code and not self._fall_record[1]:
            self._fall_record[:] = (t, code)
        return bool(code)

    def set_push_force(self, force_W) -> None:
        """The timed push's force (N, world), for a copy taken before the
        push, and its point (the side face it enters, for a side push)."""
        self.push_force = np.asarray(force_W, dtype=float).copy()
        self._push_point = np.asarray(self.push.point(self.push_force), dtype=float).copy()

    def step(self) -> None:
        """One plant step from t = k h: the PD targets the controller held
        before its tick, the push, the controller's tick at t (one compiled
        call, engines/mujoco_tick.py; the FusedController's own update on
        its Context on the paper planner's pendulum ticks and with a Python
        tick), then MuJoCo to t + h."""
        d, leaf = self.data, self.leaf
        k = self.k
        t = k * self.h
        old = self.x
        new = old.copy()
        k0, k1 = self.push_steps
        push_on = k0 < k <= k1
        sample_now = self.onboard and k % leaf.sense_ratio == 0
        if self.onboard and k % 128 == 0:
            self.imu.reserve(128)
        if leaf._tick_args is not None and (leaf._paper_ticks is None
                                            or not leaf._needs_pendulum(old)):
            x, vd = (_NONE, _NONE) if self.onboard else self._inputs(t)
            a, g = (self.imu.accel, self.imu.gyro) if self.onboard else (_NO_CHANNEL,) * 2
            mujoco_tick(k, t, old, new, self.onboard, sample_now, d.qpos, self._shaft_qpos,
                        d.sensordata, self._accel_adr, self._gyro_adr, a.times, a.values,
                        a.counter, a.noise, a.bias, g.times, g.values, g.counter, g.noise,
                        a.delay, a.period, x, vd, d.ctrl, self.robot.actuator_of, self._ratio,
                        self._desired_start, self._na, d.xfrc_applied, d.xpos, d.xmat,
                        d.xipos, self.push_body, push_on, self.push_force, self._push_point,
                        _NONE, *leaf._tick_args)
        else:
            actuate(old, self._desired_start, self._na, self._ratio, self.robot.actuator_of,
                    d.ctrl)
            push_wrench(d.xfrc_applied, d.xpos, d.xmat, d.xipos, self.push_body, push_on,
                        self.push_force, self._push_point)
            self._fix_inputs(t, self._inputs(t))
            self.ctx.SetDiscreteState(0, old)
            self._discrete.set_value(0, old)
            leaf._update(self.ctx, self._discrete)
            new = self._discrete.get_vector(0).get_value().copy()
            if sample_now:
                self.imu.sample(t, d.sensordata[self._accel], d.sensordata[self._gyro])
        for _ in range(self.substeps):
            self._mj_step(self.robot.model, d)
        self.x[:] = new
        self.k = k + 1

    def run_until(self, k_stop: int) -> int:
        """Observes and steps up to step ``k_stop`` (observed, not stepped
        from): the compiled loop (mujoco_tick.run_steps) where it can run,
        else :meth:`observe` and :meth:`step` in Python (the Python-logged
        signals, a Python tick). Returns run_steps' outcome code."""
        from .mujoco_tick import FELL, NON_FINITE, PYTHON_TICK, REACHED, run_steps
        leaf = self.leaf
        if self.compiled_loop and leaf._tick_args is not None and not self.python_signals:
            global _LOOP_CHECKED
            if self.onboard and not _LOOP_CHECKED:
                # Once a process: on a cold cache the loop's two ticks first,
                # side by side (the check takes about 1 ms).
                if needs_compiling(run_steps, (k_stop, self._counters, *self._loop_args())):
                    compile_side_by_side(self._tick_calls())
                _LOOP_CHECKED = True
            while True:
                if self.onboard:
                    self.imu.reserve(k_stop - self.k + 2)
                code = run_steps(k_stop, self._counters, *self._loop_args())
                if code == PYTHON_TICK:
                    self.step()
                    continue
                self.end_time = (float(self._fall_record[0]) if code == FELL
                                 else self.k * self.h)
                if code == NON_FINITE:
                    self._nonfinite = "non-finite plant state"
                if self.progress is not None and self._counters[2]:
                    self.progress(float(self.check_times[self._counters[2] - 1]))
                return code
        while True:
            if self.observe():
                return NON_FINITE if self._nonfinite else FELL
            if self.k >= k_stop:
                return REACHED
            self.step()
            if self.diverged():
                return NON_FINITE

    def _tick_calls(self) -> list:
        """The compiled ticks run_steps calls on onboard sensing (through
        mujoco_tick), each with arguments of the types it passes them:
        [(sensing_tick, args), (control_tick, args)]."""
        from ..systems.fused_tick import control_tick, sensing_tick
        loop = self._loop_args()
        x, scratch = loop[1], loop[2]
        index, F, f_table, J, j_table, q_kin, out = self.leaf._tick_args
        return [(sensing_tick, (x, scratch, 0, np.empty(self._shaft_qpos.shape[0]), np.empty(3),
                                np.empty(3), index, F, f_table, J, j_table, q_kin)),
                (control_tick, (x, scratch, 0.0, 0, _NONE, _NONE, index, F, f_table, J,
                                j_table, out))]

    def _loop_args(self) -> tuple:
        """run_steps' arguments after (k_stop, counters)."""
        if self._compiled_args is None:
            leaf, d, r = self.leaf, self.data, self.robot
            a, g = (self.imu.accel, self.imu.gyro) if self.onboard else (_NO_CHANNEL,) * 2
            L = leaf.layout
            rows = (np.array([r.free_q, r.free_v, r.drake_iq, r.drake_iv, r.nq], dtype=np.int64),
                    r.q_rows, r.drake_q, r.v_rows, r.drake_v)
            paper = leaf._paper_ticks is not None
            memory = L[f"lateral_step_planner.memory"] if paper else slice(0, 0)
            sim = self.scenario.simulation
            k0, k1 = self.push_steps
            self._compiled_args = (
                self.h, self.x, np.empty_like(self.x), self.onboard,
                leaf.sense_ratio if self.onboard else 1, d.qpos, d.qvel, d.qacc,
                self._shaft_qpos, d.sensordata, self._accel_adr, self._gyro_adr, a.times,
                a.values, a.counter, a.noise, a.bias, g.times, g.values, g.counter, g.noise,
                a.delay, a.period, rows, np.zeros(r.nq + r.nv), np.zeros(r.nv), d.ctrl,
                r.actuator_of, self._ratio, self._desired_start, self._na, d.xfrc_applied,
                d.xpos, d.xmat, d.xipos, self.push_body, k0, k1, self.push_force,
                self._push_point, _NONE, *leaf._tick_args, self.log_steps, self._states,
                self._controller, self._forces, self.check_steps, self.check_times,
                self._fall_record, self._half_size, float(sim.fall_angle_deg),
                float(sim.fall_torso_clearance), bool(sim.stop_on_fall), paper,
                L.reflex_state.start if paper else 0,
                np.array([memory.start, memory.stop], dtype=np.int64),
                np.array([L.cpg_x.start, L.cpg_x.stop], dtype=np.int64) if paper
                else np.zeros(2, dtype=np.int64),
                _mj_step_c(), r.model._address, d._address, self.substeps)
            self._bound_noise = (a.noise, g.noise)
        if self.onboard and (self.imu.accel.noise is not self._bound_noise[0]
                             or self.imu.gyro.noise is not self._bound_noise[1]):
            self._compiled_args = None           # the noise was drawn on: rebind
            return self._loop_args()
        return self._compiled_args

    def diverged(self) -> str | None:
        """Why the run has diverged, or None: MuJoCo's warning of a
        non-finite acceleration (after which it resets the state), checked
        at every step, or a non-finite state, checked at the observations."""
        if self.data.warning[self._badqacc].number > 0:
            return "MuJoCo: non-finite acceleration (mjWARN_BADQACC)"
        return self._nonfinite

    def observe(self) -> bool:
        """The logs and fall checks due at the current step (log_steps,
        check_steps): True when the run ends here, at a fall (with
        stop_on_fall) or a non-finite state."""
        c, k = self._counters, self.k
        x = None
        while c[1] < len(self.log_steps) and self.log_steps[c[1]] == k:
            x = self.state() if x is None else x
            k0, k1 = self.push_steps
            self._log(int(c[1]), x, self.x, self.push_force if k0 < k <= k1 else np.zeros(3))
            c[1] += 1
        while c[2] < len(self.check_steps) and self.check_steps[c[2]] == k:
            t = float(self.check_times[c[2]])
            c[2] += 1
            if not (np.isfinite(self.data.qpos).all() and np.isfinite(self.data.qvel).all()):
                self._nonfinite = "non-finite plant state"
                self.end_time = k * self.h
                return True
            x = self.state() if x is None else x
            fell = self._check_fall(t, x)
            if self.progress is not None:
                self.progress(t)
            if fell and self.scenario.simulation.stop_on_fall:
                self.end_time = t
                return True
        self.end_time = k * self.h
        return False

    def _step_of(self, t: float) -> int:
        """The first step k with t <= k h (the step that observes time t)."""
        return int(math.ceil(t / self.h - 1e-9))

    def logs(self) -> dict:
        """name -> (times, data[n, samples]) of the run so far, under the
        Drake diagram's names (RunnerDiagram.logs)."""
        n = int(self._counters[1])
        t = self.log_times[:n].copy()
        controller = self._controller[:n].T
        out = {"plant_state": (t, self._states[:n].T.copy()),
               "push_force": (t.copy(), self._forces[:n].T.copy())}
        for name, rows in self.state_slices.items():
            out[name] = (t.copy(), controller[rows].copy())
        for name, values in self._signals.items():
            out[name] = (t.copy(), np.array(values).T)
        return self.built.name_attitude(out)

    def copy(self) -> "MujocoRun":
        """An independent copy of the run as it is now."""
        other = copy.copy(self)
        other.data = copy.copy(self.data)
        other.ctx = self.ctx.Clone()
        other._discrete = self._discrete.Clone()
        for name in ("x", "_counters", "_fall_record", "_states", "_controller", "_forces"):
            setattr(other, name, getattr(self, name).copy())
        other.imu = copy.deepcopy(self.imu) if self.onboard else None
        other._signals = {k: list(v) for k, v in self._signals.items()}
        other.push_force = self.push_force.copy()
        other._push_point = self._push_point.copy()
        other._compiled_args = None
        other.built = copy.copy(self.built)
        other.built.systems = dict(self.built.systems, mujoco=other)
        return other


def _sensor_span(m, mujoco, name) -> tuple:
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, name)
    start = m.sensor_adr[sid]
    return start, start + m.sensor_dim[sid]


def run_to_end(run: MujocoRun, *, check_times=()) -> tuple:
    """Runs ``run`` to its scenario's sim_time, or to its outcome at one of
    ``check_times`` (stop_on_outcome), as runner_drake.simulate._advance
    does on Drake: (stopped_on, diverged)."""
    from ..metrics import recovery_verdict_at
    from .mujoco_tick import FELL, NON_FINITE
    K = int(round(run.scenario.simulation.sim_time / run.h))
    checks = [k for k in (int(round(t / run.h)) for t in check_times) if k >= run.k]
    while True:
        stop = checks[0] if checks else K
        code = run.run_until(stop)
        if code == NON_FINITE or run.diverged():
            return None, run.diverged() or "non-finite plant state"
        if code == FELL:
            # Drake's run ends at the fall inside its AdvanceTo of a check
            # time: "fell" then, as the check after it would say.
            return ("fell" if checks else None), None
        if not checks:
            return None, None
        checks.pop(0)
        if run.fall["time"] is not None:
            return "fell", None
        if recovery_verdict_at(run.built, run.logs(), run.end_time)[0] is True:
            return "recovered", None


#: Runs simulated up to their push (simulate's ``reuse_prefix``): prefix
#: key -> MujocoRun, most recent last.
_PREFIXES: dict = {}


def _prefix_run(scenario, acc_threshold):
    """A copy of ``scenario``'s run taken at its push's first step, made
    once per prefix key (runner_drake.runs.prefix_key)."""
    from ..runs import PREFIX_CACHE_SIZE, prefix_key
    key = prefix_key(scenario)
    if key not in _PREFIXES:
        run = MujocoRun(scenario, acc_threshold=acc_threshold)
        if run.run_until(run.push_steps[0]) or run.diverged():
            return None
        _PREFIXES[key] = run
        while len(_PREFIXES) > PREFIX_CACHE_SIZE:
            _PREFIXES.pop(next(iter(_PREFIXES)))
    else:
        _PREFIXES[key] = _PREFIXES.pop(key)
    return _PREFIXES[key].copy()


def draw_logged_run(run: MujocoRun, meshcat) -> None:
    """Draws the run in ``meshcat`` from its logged plant state (Drake's
    geometry of the robot, posed at every log sample at its time: a
    recording, when meshcat records)."""
    from pydrake.geometry import MeshcatVisualizer
    builder = run._builder
    built = run.built
    visualizer = MeshcatVisualizer.AddToBuilder(builder, built.scene_graph, meshcat)
    diagram = builder.Build()
    run._builder = None
    context = diagram.CreateDefaultContext()
    plant_context = built.plant.GetMyMutableContextFromRoot(context)
    vis_context = visualizer.GetMyContextFromRoot(context)
    t, x = run.logs()["plant_state"]
    for k in range(len(t)):
        context.SetTime(float(t[k]))
        built.plant.SetPositionsAndVelocities(plant_context, x[:, k])
        visualizer.ForcedPublish(vis_context)


def simulate_mujoco(scenario, *, acc_threshold=None, progress=None,
                    reuse_prefix: bool = False, meshcat=None):
    """runner_drake.simulate.simulate on MuJoCo: the RunResult of
    ``scenario``. ``reuse_prefix``: continue a copy of the run taken at the
    push's first step (the same run: tests/test_mujoco.py). ``meshcat``:
    the run drawn there after it ends, from its logs (draw_logged_run)."""
    from ..core.compiled import compile_seconds
    from ..metrics import summarize
    from ..runs import RunResult, outcome_check_times
    from ..systems.push import push_direction_world
    run = None
    start = 0.0
    if reuse_prefix and progress is None and scenario.push.enabled:
        run = _prefix_run(scenario, acc_threshold)
        if run is not None:
            run.scenario = scenario
            run.built.scenario = scenario
            run.set_push_force(scenario.push.magnitude
                               * push_direction_world(scenario.push.direction_deg))
            start = run.k * run.h
    if run is None:
        run = MujocoRun(scenario, acc_threshold=acc_threshold, progress=progress)
    wall0 = time.perf_counter()
    compile0 = compile_seconds()
    stopped, diverged = run_to_end(run, check_times=outcome_check_times(scenario))
    wall = time.perf_counter() - wall0
    if meshcat is not None:
        draw_logged_run(run, meshcat)
    logs = run.logs()
    summary = summarize(run.built, logs, wall_time=wall, end_time=run.end_time,
                        fall=run.fall, diverged=diverged, stopped_on=stopped,
                        compile_time=compile_seconds() - compile0, start_time=start)
    return RunResult(summary=summary, logs=logs, built=run.built)
