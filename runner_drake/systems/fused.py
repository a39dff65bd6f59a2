"""The whole controller as one discrete LeafSystem (``implementation: fused``).

The block diagram (systems.diagram with ``implementation: diagram``) runs
each core block in a LeafSystem of its own, wired as the paper's Simulink
modules. ``FusedController`` runs the *same* block objects
(core.blocks) inside one periodic discrete update, with no integrator
bookkeeping.

Semantics are the block diagram's, exactly:

* at a tick every block reads the other blocks' outputs as they were
  before the tick (Drake updates simultaneous discrete events from the
  same pre-update context), and the plant signals of this tick;
* the Hopf state is integrated over the next plant step by explicit RK2
  (Heun: k1 = f(s), k2 = f(s + h k1), s += h (k1 + k2) / 2, as Drake's
  RungeKutta2Integrator; steps of ``simulator_config.max_step_size`` when
  that is shorter than the plant step) with the mu and lm_enable of
  *after* the tick, as the continuous state is in the block diagram;
* desired_state at a plant step is the joint map of the Hopf state then,
  its derivative, the block outputs and the measured LM joints.

The tick computes the joint targets of the coming plant step and keeps
them in the state, so nothing runs in Python at the plant's steps: the
joint map of the new state with the LM joints that step will read. On
onboard sensing (the default) those are the estimate the tick has just
made: the tick also runs the robot's sensing, each part from its value
before the tick as the block diagram's systems update (the encoders'
sample, core/encoders.py; their alignment delay, a DiscreteTimeDelay's
buffer; the estimator, systems/estimator.py's OnboardEstimate). On truth
sensing they are the plant's: the tick at t reads the plant after its step
at t, the state the step at t + h starts from. With widen, brace or no
reflex the tick is compiled (systems/fused_tick.py: the sensing tick, then
the control tick); with the
paper strategy the compiled ticks run on every tick but those where its
planner plans a step (the reflex active and an LM oscillator crossing
zero), where the blocks run in Python (the plan needs Eq. 15's ZMP).

tests/test_controller.py checks the two shells give the same run,
tests/test_fused_tick.py the compiled and the Python tick. The fused system
updates at the plant step (or, when the controller period or the IMU
period is not a multiple of it, at the largest step dividing them); the
discrete blocks at the controller period, the sensing at the IMU period.

Inputs, onboard sensing:
    specific_force (3, m/s^2, torso frame), body_rate (3, rad/s, torso
        frame): the IMU (systems/sensors.py), sampled and delayed.
    joint_positions (nj; rad, m): the encoders' shafts, the joints' exact
        positions (sensors.add_encoder_shafts), which the tick quantises.
    contact_results (abstract): for the cop_lateral log only (empty).
Inputs, truth sensing:
    state (nq + nv): the plant's state.
    generalized_acceleration (nv): the plant's output (one step old); the
        torso floating joint's entries are its spatial acceleration in
        world, the IMU's signal.
    body_spatial_accelerations (abstract): for the Eq. 15 ZMP (read by the
        paper strategy's planner and the zmp_lateral log only).
    contact_results (abstract): for the cop_lateral log only.

State (discrete, one vector so a tick reads and writes it once;
    ``FusedController.layout``, a core Layout): the Hopf state x, y and its
    derivative, then each discrete block's memory (``<block>.memory``)
    followed by its outputs; on onboard sensing then the encoders' sample,
    the alignment buffer, the estimator's memory, the estimated state and
    acceleration; then desired_state.

``fused_controller`` wraps it in the diagram "controller": a compiled
Demultiplexer splits the state into the named signals, so reading them (the
plant, the logs) runs no Python.

Outputs (of the diagram): the block diagram's, by the same names and units:
    desired_state (2 na), cpg_x, cpg_y (n), lateral_acc_filtered (1, m/s^2);
    with the reflex reflex_state (4), mu (8), knee_amplitude (4, rad),
    knee_lift (4, m), lm_slide_amplitude, lm_foot_offset (4, m), leg_hold
    (4), lm_force_limit (4, N), plan (3), body_drop (1, m); on onboard
    sensing estimator_memory; computed in Python when read (logged with
    log_signals: all): lateral_acc (1), rpy (3), roll_acc (1), com,
    com_velocity (3), com_lateral, com_lateral_velocity,
    heading_lateral_velocity (1), and with the
    reflex zmp_lateral, cop_lateral (1), feet_lateral (4).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.math import SpatialAcceleration
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer

from ..config import Scenario, common_step
from ..core.block import ALL, UNCHANGED, Inputs
from ..core.blocks import controller_period, lateral_filter, reflex_blocks, trot_blocks
from ..core.layout import Layout
from ..core.planner.paper import PaperPlanner, lm_crossed
from ..core.trigger import heading_lateral
from ..frames import LATERAL_AXIS
from ..core.encoders import encoder_sample, quantise
from ..core.compiled import compile_side_by_side
from .fused_tick import control_tick, sensing_tick
from .kinematics import RobotKinematics
from .sensing import imu_signals, lm_state_rows
from .zmp import ZmpEstimator, centre_of_pressure

_MISSING = object()


def memory_name(block: str) -> str:
    """The layout name of a block's memory."""
    return f"{block}.memory"


#: Signals computed in Python from the plant's outputs when read (logs).
PLANT_SIGNALS = {"lateral_acc": 1, "rpy": 3, "roll_acc": 1, "com": 3,
                 "com_velocity": 3, "com_lateral": 1, "com_lateral_velocity": 1,
                 "heading_lateral_velocity": 1}
REFLEX_PLANT_SIGNALS = {"zmp_lateral": 1, "zmp_forward": 1, "cop_lateral": 1,
                        "feet_lateral": 4}
_NONE = np.zeros(1)

#: State parts the diagram does not export.
INTERNAL = {"cpg_derivative", "lm_enable", "lm_keep_running", "step_direction", "lm_gain",
            "encoders", "aligned_encoders", "estimated_state", "estimated_acceleration"}


def heun_substeps(tick: float, max_step: float) -> np.ndarray:
    """The RK2 step lengths (s) that cover one tick with steps of at most
    ``max_step``, as Drake's fixed-step integrator takes them."""
    steps = []
    left = tick
    while left > 1e-12:
        steps.append(min(max_step, left))
        left -= steps[-1]
    return np.array(steps)


class FusedController(LeafSystem):
    __doc__ = __doc__

    def __init__(self, scenario: Scenario, plant, model, geometry, index, *,
                 acc_threshold=None, python_tick: bool = False):
        super().__init__()
        self.scenario = scenario
        self.reflex_on = scenario.reflex.enabled
        self.plant, self.model = plant, model
        self._pctx = plant.CreateDefaultContext()
        self.nq, nv = plant.num_positions(), plant.num_velocities()
        torso = plant.GetBodyByName("torso", model)
        self.iq = torso.floating_positions_start()
        self.iv = torso.floating_velocities_start_in_v()

        # Ticks: the plant step, or the largest step that divides both it and
        # the controller period (Scenario.check has refused a pair without
        # one); the discrete blocks every `ratio` ticks.
        period = controller_period(scenario)
        self.onboard = scenario.sensing.mode == "onboard"
        self.h = common_step(scenario.plant_config.time_step, period)
        if self.onboard:
            self.h = common_step(self.h, scenario.sensing.imu_period)
        self.ratio = int(round(period / self.h))
        self._steps = heun_substeps(self.h, scenario.simulator_config.max_step_size)

        # The blocks (core.blocks): this system runs their rules.
        trot = trot_blocks(scenario, geometry, index)
        self.network = trot["hopf_network"]
        self.mapping = trot["joint_mapping"]
        self.blocks = {"lateral_acc_filter": lateral_filter(scenario)}
        if self.reflex_on:
            self.blocks.update(reflex_blocks(scenario, geometry, self.mapping,
                                             acc_threshold))
        self.zmp = ZmpEstimator(plant, model) if self.reflex_on else None
        self._lm_rows = lm_state_rows(plant, index)
        if self.onboard:
            # The robot's sensing in the tick: the encoders' rule, the
            # alignment delay and the estimator (systems/estimator.py).
            from .estimator import encoder_lag, onboard_estimate
            from .sensors import encoder_resolutions
            self.estimate = onboard_estimate(scenario, plant, model, geometry)
            self.nj = self.estimate.nj
            self.sense_ratio = int(round(scenario.sensing.imu_period / self.h))
            self.imu_period = scenario.sensing.imu_period
            self.resolution = encoder_resolutions(plant, model, scenario.sensing)
            self.lag = encoder_lag(scenario.sensing)
        # The robot's kinematics (the estimator's, on onboard sensing).
        self.kinematics = (self.estimate.kinematics if self.onboard
                           else RobotKinematics(plant, model))

        # The state vector.
        n = self.network.n
        s0 = self.network.state0
        parts = {"cpg_x": s0[:n], "cpg_y": s0[n:],
                 "cpg_derivative": self.network.derivatives(s0, Inputs())}
        for name, block in self.blocks.items():
            parts[memory_name(name)] = block.memory0
            parts.update(block.initial_outputs())
        if self.onboard:
            est = self.estimate
            q0 = est.x0[est.q_rows]
            parts["encoders"] = np.concatenate([q0, np.zeros(self.nj)])
            if self.lag:
                parts["aligned_encoders"] = np.zeros((self.lag + 1) * 2 * self.nj)
            parts["estimator_memory"] = est.memory0
            parts["estimated_state"] = est.x0
            parts["estimated_acceleration"] = est.vd0
        parts["desired_state"] = np.zeros(2 * self.mapping.na)
        self.layout = Layout(**{k: len(v) for k, v in parts.items()})
        x0 = np.concatenate(list(parts.values()))
        L = self.layout
        self._cpg = slice(L.cpg_x.start, L.cpg_y.stop)
        self._derivative = L.cpg_derivative
        # block -> memory slice, [(output slice, fn)]
        self._slots = [(block, L[memory_name(name)],
                        [(L[out], spec.fn) for out, spec in block.outputs.items()])
                       for name, block in self.blocks.items()]
        # The joint map's inputs (JointMap.MAPPED, then the drop): a state
        # slice, the plant's LM joints (with the reflex), or the map's default.
        self._mapping_inputs = [
            L[name] if name in L else self.mapping.defaults[name]
            for name in self.mapping.MAPPED]
        self._lm_input = self.mapping.MAPPED.index("lm_joint_state")
        self._drop = L.body_drop.start if "body_drop" in L else None
        # The targets for the first step: the joint map of the initial state
        # (on truth sensing with the plant's LM joints, set at Initialize).
        x0[L.desired_state] = self._targets(
            x0, x0[L.estimated_state] if self.onboard else np.zeros(self.nq + nv))
        #: The compiled ticks' constant arguments (index, F, f_table, J,
        #: j_table, q_kin, out: fused_tick.py), or None when ``python_tick``
        #: asks for the Python tick.
        self._tick_args = None if python_tick else self._compiled_tick_args()
        #: Whether a compiled tick ran (the first compiles both ticks side by
        #: side when the kernel cache holds neither).
        self._ticked = False
        #: With the paper's planner the compiled tick runs on the ticks whose
        #: plan needs no pendulum (fused_tick.py): where it reads that (the
        #: trigger's active flag, the planner's memory, the oscillators' x);
        #: else None.
        self._paper_ticks = None
        if self._tick_args is not None and isinstance(
                self.blocks.get("lateral_step_planner"), PaperPlanner):
            self._paper_ticks = (L.reflex_state.start, L[memory_name("lateral_step_planner")],
                                 L.cpg_x)

        # Ports.
        if self.onboard:
            self.force_port = self.DeclareVectorInputPort("specific_force", 3)
            self.rate_port = self.DeclareVectorInputPort("body_rate", 3)
            self.shaft_port = self.DeclareVectorInputPort("joint_positions", self.nj)
        else:
            self.state_port = self.DeclareVectorInputPort("state", self.nq + nv)
            self.acc_port = self.DeclareVectorInputPort("generalized_acceleration", nv)
            self.body_acc_port = self.DeclareAbstractInputPort(
                "body_spatial_accelerations", Value([SpatialAcceleration()]))
        self.contact_port = self.DeclareAbstractInputPort(
            "contact_results", Value(ContactResults()))
        self.DeclareStateOutputPort("controller_state",
                                    self.DeclareDiscreteState(BasicVector(x0)))
        self.DeclarePeriodicDiscreteUpdateEvent(self.h, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialise)
        signals = dict(PLANT_SIGNALS)
        if self.reflex_on:
            signals.update(REFLEX_PLANT_SIGNALS)
        for name, size in signals.items():
            self.DeclareVectorOutputPort(
                name, size, self._signal_calc(name),
                prerequisites_of_calc={self.all_input_ports_ticket()})

    # ------------------------------------------------------------------
    def _drive(self, state):
        """(mu, LM oscillators enabled) in a state vector."""
        if not self.reflex_on:
            return self.network.mu0, False
        return state[self.layout.mu], (state[self.layout.lm_enable][0] > 0.5
                                       or state[self.layout.lm_keep_running][0] > 0.5)

    def _compiled_tick_args(self):
        """fused_tick's arguments after (old, new, t, tick, shaft, f_B, w_B)."""
        from .fused_tick import FLOATS, INTS, TICK_INDEX, TICK_SCALARS, pack
        planner = self.blocks.get("lateral_step_planner")
        paper = isinstance(planner, PaperPlanner)
        L, net, jm = self.layout, self.network, self.mapping
        filt = self.blocks["lateral_acc_filter"]
        nv = self.plant.num_velocities()

        def start(name):
            return L[name].start if name in L else -1

        values = {name: start(name) for name in TICK_INDEX}
        values.update(
            n=net.n, reflex=int(self.reflex_on), onboard=int(self.onboard),
            nj=self.nj if self.onboard else 0, lag=self.lag if self.onboard else 0,
            iq=self.iq, iv=self.iv, nq=self.nq, nx=self.nq + nv, nv=nv,
            filter_memory=start(memory_name("lateral_acc_filter")),
            filter_order=len(filt.B), trigger_memory=start(memory_name("reflex_trigger")),
            planner_memory=start(memory_name("lateral_step_planner")),
            hip_memory=start(memory_name("hip_amplitude")),
            knee_memory=start(memory_name("knee_amplitude")),
            sense_ratio=self.sense_ratio if self.onboard else 1, ratio=self.ratio,
            paper_planner=int(paper))
        index = np.array([values[name] for name in TICK_INDEX], dtype=np.int64)
        a, b, tau, w_st, w_sw = net.rates_args
        scalars = dict(imu_period=self.imu_period if self.onboard else 0.0,
                       mu0=float(net.config.mu0), a=a, b=b,
                       tau=tau, w_st=w_st, w_sw=w_sw, lm_rest_rate=net.config.lm_rest_rate,
                       unit=jm.unit, hip_scale=jm.hip_scale, fast_trigger=0.0,
                       raw_trigger=0.0, mu_stepping=0.0, a_k0=0.0, swing_time=0.0,
                       max_lift=0.0, gain_idle=1.0, gain_stepping=1.0)
        empty = np.zeros(1)
        trigger_params, planner_params, knee_table = None, empty, np.zeros((4, 7))
        if self.reflex_on:
            trigger, hip, knee = (self.blocks[k] for k in (
                "reflex_trigger", "hip_amplitude", "knee_amplitude"))
            scalars.update(fast_trigger=float(trigger.fast), raw_trigger=float(trigger.uses_raw),
                           mu_stepping=hip.mu_stepping, a_k0=knee.a_k0,
                           swing_time=knee.swing_time, max_lift=knee.max_lift,
                           gain_idle=planner.gain_idle,
                           gain_stepping=planner.gain_stepping)
            assert knee.hip_scale == jm.hip_scale and hip.mu0 == net.config.mu0
            trigger_params, planner_params, knee_table = (trigger.params, planner.params,
                                                          knee.table)
        else:
            from ..core.trigger import TriggerParams
            trigger_params = TriggerParams(*([0.0] * len(TriggerParams._fields)))
        d = jm.defaults
        defaults = np.concatenate([d["mu"], d["knee_amplitude"], d["lm_gain"],
                                   d["lm_force_limit"]])
        kin = self.kinematics
        if self.onboard:
            est = self.estimate
            sensing = (self.resolution, est.rows, est.block.params)
        else:
            sensing = (empty, np.zeros(1, dtype=np.int64), empty)
        floats, f_table = pack(dict(
            scalars=np.array([float(scalars[name]) for name in TICK_SCALARS]),
            resolution=sensing[0], R_PF=kin.R_PF, p_PF=kin.p_PF, axis=kin.axis,
            R_MB=kin.R_MB, p_MB=kin.p_MB, mass=kin.mass, com_B=kin.com_B,
            est_params=sensing[2], filter_A=filt.A, filter_B=filt.B, filter_C=filt.C,
            trigger=np.array(trigger_params, dtype=float), planner=planner_params,
            knee_table=knee_table, K=net.K, heun_steps=self._steps, mu0=net.mu0,
            leg_table=jm.leg_table, defaults=defaults, lateral_axis=LATERAL_AXIS),
            FLOATS, np.float64)
        ints, j_table = pack(dict(est_rows=sensing[1], kin_ints=kin.ints, feet=kin.feet,
                                  lm_rows=self._lm_rows), INTS, np.int64)
        return (index, floats, f_table, ints, j_table, np.zeros(self.nq),
                np.empty(2 * jm.na))

    def _update(self, context, discrete_state):
        t = context.get_time()
        old = context.get_discrete_state(0).get_value()
        if self._tick_args is not None and (self._paper_ticks is None
                                            or not self._needs_pendulum(old)):
            # In place on the new state (Drake hands it over holding the old
            # values).
            new = discrete_state.get_mutable_value(0)
            tick = round(t / self.h)
            index, F, f_table, J, j_table, q_kin, out = self._tick_args
            if self.onboard:
                sensing = (old, new, tick, self.shaft_port.Eval(context),
                           self.force_port.Eval(context), self.rate_port.Eval(context),
                           index, F, f_table, J, j_table, q_kin)
                control = (old, new, t, tick, _NONE, _NONE, index, F, f_table, J, j_table, out)
                if not self._ticked:
                    compile_side_by_side([(sensing_tick, sensing), (control_tick, control)])
                sensing_tick(*sensing)
            else:
                control = (old, new, t, tick, self.state_port.Eval(context),
                           self.acc_port.Eval(context), index, F, f_table, J, j_table, out)
            self._ticked = True
            control_tick(*control)
            return
        new = old.copy()
        tick = round(t / self.h)
        if self.onboard and tick % self.sense_ratio == 0:
            self._sense(context, t, old, new)
        if tick % self.ratio == 0:
            signals = _Signals(self, context, old)
            for block, memory_slice, outputs in self._slots:
                memory, what = block.step(old[memory_slice], t, signals)
                if what == UNCHANGED:
                    continue
                new[memory_slice] = memory
                if what == ALL:
                    for out, fn in outputs:
                        new[out] = fn(memory)
        # The Hopf state over the next plant step, driven by the new mu and
        # lm_enable (Heun's RK2, as the block diagram's integrator).
        mu, enabled = self._drive(new)
        old_mu, old_enabled = self._drive(old)
        same = enabled == old_enabled and mu.tobytes() == old_mu.tobytes()
        s = old[self._cpg]
        k1 = old[self._derivative] if same else self.network.derivatives(
            s, Inputs(mu=mu, lm_enable=1.0 if enabled else 0.0))
        s, derivative = self.network.heun(s, k1, mu, enabled, self._steps)
        new[self._cpg] = s
        new[self._derivative] = derivative
        # The targets of the coming plant step, kept in state: the joint map
        # of the new state and the LM joints that step will read (the new
        # estimate, or the plant's state, which the tick already reads as
        # the step will).
        new[self.layout.desired_state] = self._targets(
            new, new[self.layout.estimated_state] if self.onboard
            else self.state_port.Eval(context))
        discrete_state.set_value(0, new)

    def _needs_pendulum(self, x) -> bool:
        """The paper planner plans a step from the state ``x``: the reflex
        active and some LM oscillator crossing zero (PaperPlanner.plan)."""
        active, memory, cpg_x = self._paper_ticks
        return x[active] > 0.5 and lm_crossed(x[memory], x[cpg_x])

    def _sense(self, context, t, old, new):
        """One IMU period of the robot's sensing, each part from its value
        before the tick (as the sensors and the estimator update, in the
        block diagram, from the same pre-update context): the encoders
        sample their shafts, the alignment delay shifts in the encoders'
        previous sample, and the estimator takes the IMU's sample with the
        encoders' previous and aligned samples."""
        L, nj = self.layout, self.nj
        encoders = old[L.encoders]
        new[L.encoders] = encoder_sample(
            encoders, np.ascontiguousarray(self.shaft_port.Eval(context)), self.resolution,
            self.imu_period)
        if self.lag:
            buffer = old[L.aligned_encoders]
            aligned = buffer[:2 * nj]
            new[L.aligned_encoders] = np.concatenate([buffer[2 * nj:], encoders])
        else:
            aligned = encoders
        # In place on the new state's parts (views of it).
        self.estimate.sample_into(
            new[L.estimator_memory], new[L.estimated_state], new[L.estimated_acceleration],
            self.force_port.Eval(context), self.rate_port.Eval(context), encoders,
            aligned[:nj])

    def _initialise(self, context, discrete_state):
        """At Initialize: the encoders' first sample (as JointEncoders'), or
        on truth sensing the first step's targets with the plant's LM joints."""
        x = context.get_discrete_state(0).get_value().copy()
        if self.onboard:
            q = np.ascontiguousarray(self.shaft_port.Eval(context))
            x[self.layout.encoders] = np.concatenate([quantise(q, self.resolution),
                                                      np.zeros(self.nj)])
        else:
            x[self.layout.desired_state] = self._targets(x, self.state_port.Eval(context))
        discrete_state.set_value(0, x)

    def _targets(self, x, measured):
        """[q_d; v_d]: the joint map of the controller state ``x`` with the LM
        joints of the state ``measured`` (the plant's or the estimate)."""
        n = self.network.n
        s, ds = x[self._cpg], x[self._derivative]
        args = [x[a] if isinstance(a, slice) else a for a in self._mapping_inputs]
        if self.reflex_on:
            args[self._lm_input] = np.ascontiguousarray(measured[self._lm_rows])
        drop = float(x[self._drop]) if self._drop is not None else 0.0
        return self.mapping.targets(s[:n], s[n:], ds[:n], ds[n:], *args, drop).copy()

    # The signals the blocks read of the robot: the plant's (sensing.mode:
    # truth) or the estimate in the state (onboard).
    def measured_state(self, context, x):
        return x[self.layout.estimated_state] if self.onboard else self.state_port.Eval(context)

    def measured_acceleration(self, context, x):
        return (x[self.layout.estimated_acceleration] if self.onboard
                else self.acc_port.Eval(context))

    def body_accelerations(self, context, x):
        if self.onboard:
            L = self.layout
            return self.estimate.body_accelerations(x[L.estimated_state],
                                                    x[L.estimated_acceleration])
        return self.body_acc_port.Eval(context)

    def _signal_calc(self, name):
        def calc(context, output):
            signals = _Signals(self, context, context.get_discrete_state(0).get_value())
            output.SetFromVector(signals.get(name))
        return calc


def fused_controller(scenario: Scenario, plant, model, geometry, index, *,
                     leaf_class=None, acc_threshold=None):
    """The diagram "controller": FusedController (or ``leaf_class``, a
    subclass) and a compiled Demultiplexer that serves its state as the
    named signals. Returns (diagram, the FusedController, names of the
    exported signals). ``acc_threshold``: the trigger threshold measured on
    the trot (reflex.paper.threshold: auto)."""
    builder = DiagramBuilder()
    leaf = builder.AddNamedSystem("fused_controller", (leaf_class or FusedController)(
        scenario, plant, model, geometry, index, acc_threshold=acc_threshold))
    for i in range(leaf.num_input_ports()):
        port = leaf.get_input_port(i)
        builder.ExportInput(port, port.get_name())
    builder.ExportOutput(leaf.GetOutputPort("controller_state"), "controller_state")
    names = leaf.layout.names
    demux = builder.AddNamedSystem("signals", Demultiplexer(
        [leaf.layout.width(k) for k in names]))
    builder.Connect(leaf.GetOutputPort("controller_state"), demux.get_input_port())
    internal = INTERNAL | {memory_name(name) for name in leaf.blocks}
    exported = []
    for i, name in enumerate(names):
        if name not in internal:
            builder.ExportOutput(demux.get_output_port(i), name)
            exported.append(name)
    for name in {**PLANT_SIGNALS, **(REFLEX_PLANT_SIGNALS if leaf.reflex_on else {})}:
        builder.ExportOutput(leaf.GetOutputPort(name), name)
        exported.append(name)
    diagram = builder.Build()
    diagram.set_name("controller")
    return diagram, leaf, exported


class _Signals:
    """The plant and controller signals of one tick, by the block ports'
    names, each computed on first use: the ``get(name)`` reader the blocks'
    ``step`` functions take (adapter.PortInputs is the LeafSystems' one).
    Controller signals are the values before the tick (``old``: the state
    vector then)."""

    __slots__ = ("_c", "_context", "_old", "_values", "_kinematics")

    def __init__(self, controller: FusedController, context, old):
        self._c = controller
        self._context = context
        self._old = old
        self._values = {}
        self._kinematics = False

    def get(self, name):
        value = self._values.get(name, _MISSING)
        if value is _MISSING:
            part = self._c.layout.slices.get(name)
            value = self._old[part] if part is not None else getattr(self, "_" + name)()
            self._values[name] = value
        return value

    # --- plant -----------------------------------------------------------
    def _state(self):
        return self._c.measured_state(self._context, self._old)

    def _plant_context(self):
        c = self._c
        if not self._kinematics:
            c.plant.SetPositionsAndVelocities(c._pctx, self.get("state"))
            self._kinematics = True
        return c._pctx

    def _imu(self):
        c = self._c
        x = self.get("state")
        vd = c.measured_acceleration(self._context, self._old)
        return imu_signals(x[c.iq:c.iq + 4], vd[c.iv:c.iv + 3], vd[c.iv + 3:c.iv + 6])

    def _lateral_acc(self):
        return np.array([self.get("imu")[0]])

    def _roll_acc(self):
        return np.array([self.get("imu")[1]])

    def _rpy(self):
        return self.get("imu")[2]

    def _roll(self):
        return self.get("rpy")[:1]

    def _whole_body(self):
        return self._c.kinematics.whole_body(self.get("state"))

    def _com(self):
        return self.get("whole_body")[0]

    def _com_velocity(self):
        return self.get("whole_body")[1]

    def _com_lateral(self):
        return np.array([LATERAL_AXIS @ self.get("com")])

    def _com_lateral_velocity(self):
        return np.array([LATERAL_AXIS @ self.get("com_velocity")])

    def _heading_lateral_velocity(self):
        return np.array([heading_lateral(self.get("com_velocity"), self.get("rpy")[2])])

    def _feet(self):
        return self.get("whole_body")[2]

    def _feet_position(self):
        return self.get("feet").reshape(-1)

    def _feet_lateral(self):
        return self.get("feet") @ LATERAL_AXIS

    def _zmp(self):
        c = self._c
        return c.zmp.horizontal_zmp(self._plant_context(),
                                    c.body_accelerations(self._context, self._old))

    def _zmp_lateral(self):
        return self.get("zmp")[:1]

    def _zmp_forward(self):
        return self.get("zmp")[1:]

    def _cop_lateral(self):
        c = self._c
        if not c.contact_port.HasValue(self._context):
            return np.array([math.nan])
        return np.array([centre_of_pressure(c.contact_port.Eval(self._context))[0]])

    # --- controller (before the tick; the rest are layout slices) ----------
    def _hip_y(self):
        return self.get("cpg_y")[:4]
