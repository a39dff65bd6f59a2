"""The whole controller as one discrete LeafSystem (``implementation: fused``).

The block diagram (diagram.py) is the controller as the paper draws it:
about a dozen LeafSystems, each with its ports. Simulating it costs about
ten Python callbacks at every 2 ms tick (one per block update and per
Python output the others read), a symbolic evaluation of the Hopf network
and the joint map at each RK2 stage, and the integrator's bookkeeping for
the continuous CPG state; together about twice the plant's own cost
(``benchmarks/``). ``FusedController`` runs the *same* rules inside one
periodic discrete update and one output, so a tick costs two Python
callbacks. The rules that run at every tick are scalar functions compiled
by numba, each the one home of its block's logic and run by that block's
LeafSystem too: the filter step (the discretised LinearSystem's matrices),
reflex.trigger_update, amplitudes.hip_update and knee_update (here in one
compiled call, ``_logic_kernel``), sensing.imu_signals, cpg.hopf_rates and
heun_hopf_steps, and joints._targets_source; the planner's step and the
knee's Eqs. 11-13 (KneeAmplitude.lift) run as Python, as in their blocks.

Semantics are the block diagram's, exactly:

* at a tick every block reads the other blocks' outputs as they were
  before the tick (Drake updates simultaneous discrete events from the
  same pre-update context), and the plant signals of this tick;
* the Hopf state is integrated over the next plant step by explicit RK2
  (Heun: k1 = f(s), k2 = f(s + h k1), s += h (k1 + k2) / 2, as Drake's
  RungeKutta2Integrator; steps of ``simulation.cpg_max_step`` when that
  is shorter than the plant step; cpg.heun_hopf_steps, compiled by numba
  from cpg.hopf_rates) with the mu and lm_enable of *after* the tick, as
  the continuous state is in the block diagram;
* desired_state at a plant step is the joint map of the Hopf state then,
  its derivative, the block outputs and the measured LM joints.

``tests/test_controller.py`` checks the two implementations give the same
run. The fused system updates at the plant step (or, when the controller
period is not a multiple of it, at the largest step dividing both); the
estimator, trigger, planner and amplitudes at the controller period.

Inputs:
    state (nq + nv): the plant's state.
    generalized_acceleration (nv): the plant's output (one step old,
        NOTES pitfall 4); the torso floating joint's entries are its spatial
        acceleration in world, TorsoImu's signal.
    body_spatial_accelerations (abstract, optional): for the Eq. 15 ZMP
        (read by the paper strategy's planner and the zmp_lateral log only).
    contact_results (abstract, optional): for the cop_lateral log only.

State (discrete, one vector so a tick reads and writes it once): the
    Hopf state [x; y] (2n) and its derivative, the filter state and output,
    and with the reflex each block's memory followed by its outputs
    (``FusedController.layout``: name -> slice).

``fused_controller`` wraps it in the diagram "controller": a compiled
Demultiplexer splits the state into the named signals, so reading them (the
plant, the logs) runs no Python.

Outputs (of the diagram): the block controller's, by the same names and units:
    desired_state (2 na: rad, rad/s, m, m/s), cpg_x, cpg_y (n),
    lateral_acc_filtered (1, m/s^2); with the reflex reflex_state (4),
    lm_enable (1), step_direction (1), mu (8), knee_amplitude (4, rad),
    knee_lift (4, m), lm_slide_amplitude, lm_foot_offset (4, m), leg_hold (4),
    lm_force_limit (4, N), lm_gain (4), plan (3), body_drop (1, m); computed
    in Python when read (logged with log_signals: all): lateral_acc (1),
    rpy (3), roll_acc (1), com, com_velocity (3), com_lateral,
    com_lateral_velocity (1), and with the reflex zmp_lateral, cop_lateral
    (1), feet_lateral (4).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.math import SpatialAcceleration
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer

from .blocks import controller_period, lateral_filter, reflex_blocks
from .config import ConfigError, Scenario
from .cpg import (coupling_matrix, heun_hopf_steps, initial_oscillator_state,
                  network_derivatives)
from .frames import LATERAL_AXIS, LEGS
from .joints import JointMapping, _targets_float, joint_targets
from .sensing import foot_positions, imu_signals
from .state_ports import ALL, UNCHANGED
from .amplitudes import KNEE_IDLE, KNEE_LIFT, _hip_update_jit, _knee_update_jit
from .reflex import _trigger_update_jit
from .zmp import ZmpEstimator, centre_of_pressure

_BLOCKS = ("reflex_trigger", "lateral_step_planner", "hip_amplitude", "knee_amplitude")

def _common_step(a: float, b: float) -> float:
    """The largest step (s) that divides both a and b (to 1 us)."""
    from fractions import Fraction
    fa, fb = (Fraction(x).limit_denominator(10 ** 6) for x in (a, b))
    return float(Fraction(math.gcd(fa.numerator * fb.denominator,
                                   fb.numerator * fa.denominator),
                          fa.denominator * fb.denominator))


_MISSING = object()


def _memory(block: str) -> str:
    """The layout name of a block's memory."""
    return f"{block}.memory"


#: Signals computed in Python from the plant's outputs when read (logs).
_PLANT_SIGNALS = {"lateral_acc": 1, "rpy": 3, "roll_acc": 1, "com": 3,
                  "com_velocity": 3, "com_lateral": 1, "com_lateral_velocity": 1}
_REFLEX_PLANT_SIGNALS = {"zmp_lateral": 1, "cop_lateral": 1, "feet_lateral": 4}


class FusedController(LeafSystem):
    __doc__ = __doc__

    def __init__(self, scenario: Scenario, plant, model, geometry, index):
        super().__init__()
        self.scenario = scenario
        cfg = scenario.cpg
        self.reflex_on = scenario.reflex.enabled
        n = self.n = 8 if self.reflex_on else 4
        self.plant, self.model = plant, model
        self._pctx = plant.CreateDefaultContext()
        self.nq, nv = plant.num_positions(), plant.num_velocities()
        torso = plant.GetBodyByName("torso", model)
        self.iq = torso.floating_positions_start()
        self.iv = torso.floating_velocities_start_in_v()
        self.feet = [plant.GetBodyByName(f"{leg}_foot", model) for leg in LEGS]

        # Ticks: the plant step, or the largest step that divides both it and
        # the controller period; the logic every `ratio` ticks.
        step = scenario.plant.time_step
        period = controller_period(scenario)
        self.h = _common_step(step, period)
        if self.h < 1e-4 - 1e-12:
            raise ConfigError(
                f"simulation.controller_period = {period:g} s and plant.time_step = "
                f"{step:g} s have no common step of at least 0.1 ms: make the controller "
                "period a multiple of the plant step")
        self.ratio = int(round(period / self.h))
        max_step = scenario.simulation.cpg_max_step or self.h
        substeps = []
        left = self.h
        while left > 1e-12:
            substeps.append(min(max_step, left))
            left -= substeps[-1]
        self._steps = np.array(substeps)

        # The blocks (objects only: this system runs their functions).
        self.cpg_config = cfg
        self.K = coupling_matrix(cfg.coupling_trot, cfg.coupling_lambda, n)
        self._hopf_args = (cfg.a, cfg.b, cfg.tau, cfg.stance_frequency,
                           cfg.swing_frequency)
        self.mapping = JointMapping(cfg, scenario.gait, geometry, index, n)
        filt = lateral_filter(scenario)
        self.f_A, self.f_B, self.f_C = filt.A(), filt.B()[:, 0], filt.C()[0]
        if np.any(filt.D() != 0.0):
            raise ConfigError("the lateral filter must be strictly proper (D = 0)")
        self.blocks = (reflex_blocks(scenario, plant, model, geometry, self.mapping)
                       if self.reflex_on else {})
        self.zmp = ZmpEstimator(plant, model) if self.reflex_on else None
        self._mu0 = np.full(n, cfg.mu0)
        self._out = np.empty(2 * self.mapping.na)
        self._lm_rows = np.array(
            [index.position[(leg, "lm")] for leg in LEGS]
            + [self.nq + index.velocity[(leg, "lm")] for leg in LEGS])

        # The state vector: name -> slice, in order.
        s0 = initial_oscillator_state(cfg, n)
        order = len(self.f_B)
        parts = [("cpg_x", s0[:n]), ("cpg_y", s0[n:]),
                 ("cpg_derivative", self._f(s0, self._mu0, False)),
                 ("filter", np.zeros(order)), ("lateral_acc_filtered", np.zeros(1))]
        for name in _BLOCKS if self.reflex_on else ():
            spec = self.blocks[name].outputs
            parts.append((_memory(name), spec.memory0))
            for out, (size, fn) in spec.spec.items():
                parts.append((out, np.asarray(fn(spec.memory0), float).reshape(size)))
        self.layout = {}
        start = 0
        assert len({name for name, _ in parts}) == len(parts), "layout names collide"
        for name, value in parts:
            self.layout[name] = slice(start, start + len(value))
            start += len(value)
        x0 = np.concatenate([v for _, v in parts])
        L = self.layout
        self._cpg = slice(L["cpg_x"].start, L["cpg_y"].stop)
        self._mu = L.get("mu")
        self._enable = L.get("lm_enable")
        self._derivative = L["cpg_derivative"]
        # The block outputs the joint map reads, in _targets_source's order.
        self._mapping_inputs = tuple(L[k] for k in (
            "mu", "knee_amplitude", "lm_slide_amplitude", "lm_foot_offset", "leg_hold",
            "lm_gain", "lm_force_limit")) if self.reflex_on else ()
        self._body_drop = L["body_drop"].start if self.reflex_on else None
        # block -> (block, memory slice, [(output slice, fn)])
        self._slots = {name: (block, L[_memory(name)],
                              [(L[out], fn) for out, (_, fn) in block.outputs.spec.items()])
                       for name, block in self.blocks.items()}
        self._filter_at = np.array([L["filter"].start, L["filter"].stop - L["filter"].start,
                                    L["lateral_acc_filtered"].start])
        self._hip_y = slice(L["cpg_y"].start, L["cpg_y"].start + 4)
        if self.reflex_on:
            def at(name):
                return [L[name].start, L[name].stop - L[name].start]
            self._offsets = np.array(
                at("filter") + [L["lateral_acc_filtered"].start]
                + at(_memory("reflex_trigger")) + [L["cpg_y"].start]
                + at(_memory("hip_amplitude")) + [L["reflex_state"].start, L["cpg_x"].start]
                + at(_memory("knee_amplitude")))
            trigger = self.blocks["reflex_trigger"]
            self._trigger_params = np.array(trigger.params)
            hip = self.blocks["hip_amplitude"]
            self._hip_params = (hip.mu0, hip.mu_stepping)
            self._knee_a_k0 = self.blocks["knee_amplitude"].a_k0

        # Ports.
        self.state_port = self.DeclareVectorInputPort("state", self.nq + nv)
        self.acc_port = self.DeclareVectorInputPort("generalized_acceleration", nv)
        self.body_acc_port = self.DeclareAbstractInputPort(
            "body_spatial_accelerations", Value([SpatialAcceleration()]))
        self.contact_port = self.DeclareAbstractInputPort(
            "contact_results", Value(ContactResults()))
        self.DeclareStateOutputPort("controller_state",
                                    self.DeclareDiscreteState(BasicVector(x0)))
        self.DeclarePeriodicDiscreteUpdateEvent(self.h, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "desired_state", 2 * self.mapping.na, self._calc_desired,
            prerequisites_of_calc={self.xd_ticket(),
                                   self.input_port_ticket(self.state_port.get_index())})
        signals = dict(_PLANT_SIGNALS)
        if self.reflex_on:
            signals.update(_REFLEX_PLANT_SIGNALS)
        for name, size in signals.items():
            self.DeclareVectorOutputPort(
                name, size, self._signal_calc(name),
                prerequisites_of_calc={self.all_input_ports_ticket()})

    # ------------------------------------------------------------------
    def _f(self, s, mu, enabled):
        n = self.n
        return network_derivatives(s[:n], s[n:], mu, bool(enabled), self.cpg_config, self.K)

    def _update(self, context, discrete_state):
        t = context.get_time()
        old = context.get_discrete_state(0).get_value()
        new = old.copy()
        if round(t / self.h) % self.ratio == 0:
            signals = _Signals(self, context, old)
            if self.reflex_on:
                self._logic(t, old, new, signals)
            else:
                _filter_step(self.f_A, self.f_B, self.f_C, old, new, self._filter_at,
                             signals.get("lateral_acc")[0])
        # The Hopf state over the next plant step, driven by the new mu and
        # lm_enable (Heun's RK2, as the block diagram's integrator).
        s = old[self._cpg]
        if self.reflex_on:
            mu, enabled = new[self._mu], new[self._enable][0] > 0.5
            same = (enabled == (old[self._enable][0] > 0.5)
                    and mu.tobytes() == old[self._mu].tobytes())
        else:
            mu, enabled, same = self._mu0, False, True
        k1 = old[self._derivative] if same else self._f(s, mu, enabled)
        s, derivative = heun_hopf_steps(
            s, k1, np.ascontiguousarray(mu), self.K, *self._hopf_args,
            1.0 if enabled else 0.0, self.cpg_config.lm_rest_rate, self._steps)
        new[self._cpg] = s
        new[self._derivative] = derivative
        discrete_state.set_value(0, new)

    def _logic(self, t, old, new, signals):
        """The filter and the four blocks at a controller tick. The filter,
        trigger, hip and knee rules run in one compiled call (the same
        kernels their LeafSystems' steps run); the Eqs. 11-13 part of the
        knee and the planner in Python, as in their steps."""
        trigger = self.blocks["reflex_trigger"]
        vel = signals.get("lateral_velocity")[0]
        lateral_acc = signals.get("lateral_acc")[0]
        roll = signals.get("roll")[0]
        trigger_changed, hip_changed, knee_what = _logic_kernel(
            old, new, self._offsets, self.f_A, self.f_B, self.f_C, t, lateral_acc, vel,
            lateral_acc if trigger.uses_raw else 0.0, trigger.uses_raw,
            roll if trigger.fast else 0.0, trigger.fast, trigger.fast,
            self._trigger_params, self._hip_params[0], self._hip_params[1],
            self._knee_a_k0)
        for name, changed in (("reflex_trigger", trigger_changed),
                              ("hip_amplitude", hip_changed),
                              ("knee_amplitude", knee_what != KNEE_IDLE)):
            if changed:
                block, memory_slice, outputs = self._slots[name]
                memory = new[memory_slice]
                if name == "knee_amplitude" and knee_what == KNEE_LIFT:
                    block.lift(memory, old[memory_slice], old[self._hip_y], signals,
                               lambda: signals.get("feet_position"))
                for out, fn in outputs:
                    new[out] = fn(memory)
        planner, memory_slice, outputs = self._slots["lateral_step_planner"]
        memory, what = planner.step(old[memory_slice], t, signals)
        if what != UNCHANGED:
            new[memory_slice] = memory
            if what == ALL:
                for out, fn in outputs:
                    new[out] = fn(memory)

    def _calc_desired(self, context, output):
        # joints.joint_targets' compiled kernel, called directly: every
        # argument is already a float64 view of the state vector.
        n, m = self.n, self.mapping
        x = context.get_discrete_state(0).get_value()
        s, ds = x[self._cpg], x[self._derivative]
        if self.reflex_on:
            plant_state = self.state_port.Eval(context)
            blocks = [x[sl] for sl in self._mapping_inputs]
            out = _targets_float(
                m.kernel_constants, m.hip_scale, m.unit, s[:n], s[n:], ds[:n], ds[n:],
                *blocks, plant_state[self._lm_rows], float(x[self._body_drop]), True, True,
                True, True, False, self._out)
        else:
            out = joint_targets(m, s[:n], s[n:], ds[:n], ds[n:], m._mu0, m._a_k0,
                                m._zero4, m._zero4, None, None, None, np.zeros(8))
        output.SetFromVector(out)

    def _signal_calc(self, name):
        def calc(context, output):
            signals = _Signals(self, context, context.get_discrete_state(0).get_value())
            output.SetFromVector(signals.get(name))
        return calc


@numba.njit(cache=True)
def _filter_step(A, B, C, old, new, at, u):
    """The lateral filter's ZOH step x+ = A x + B u and its output C x+, in
    the state vector (``at``: filter start, order, output index)."""
    start, order, out = at[0], at[1], at[2]
    y = 0.0
    for i in range(order):
        v = 0.0
        for j in range(order):
            v += A[i, j] * old[start + j]
        new[start + i] = v + B[i] * u          # numpy's order: A @ x + B u
    for i in range(order):
        y += C[i] * new[start + i]
    new[out] = y


@numba.njit(cache=True)
def _logic_kernel(old, new, off, A, B, C, t, lateral_acc, vel, raw, has_raw, roll,
                  has_roll, fast, trigger_params, mu0, mu_stepping, a_k0):
    """The filter, trigger, hip and knee rules of one tick, reading the state
    before it (``old``) and writing their memories into ``new`` (``off``:
    offsets in the layout). Returns (trigger outputs changed, hip mu
    changed, knee result): the caller writes the changed blocks' outputs."""
    laf, trig, n_trig, cpg_y = off[2], off[3], off[4], off[5]
    hip, n_hip, reflex, cpg_x, knee, n_knee = off[6], off[7], off[8], off[9], off[10], off[11]
    _filter_step(A, B, C, old, new, off[:3], lateral_acc)
    p = trigger_params
    x, trigger_changed = _trigger_update_jit(
        old[trig:trig + n_trig], t, old[laf], vel, raw, has_raw, roll, has_roll,
        old[cpg_y:cpg_y + 4], fast, p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8])
    new[trig:trig + n_trig] = x
    active = old[reflex] > 0.5
    s, hip_changed = _hip_update_jit(old[hip:hip + n_hip], active, old[cpg_x:cpg_x + 4],
                                     mu0, mu_stepping)
    new[hip:hip + n_hip] = s
    k, knee_what = _knee_update_jit(old[knee:knee + n_knee], active, old[cpg_y:cpg_y + 4],
                                    a_k0)
    new[knee:knee + n_knee] = k
    return trigger_changed, hip_changed, knee_what


def fused_controller(scenario: Scenario, plant, model, geometry, index):
    """The diagram "controller": FusedController and a compiled
    Demultiplexer that serves its state as the named signals. Returns
    (diagram, the FusedController, names of the exported signals)."""
    builder = DiagramBuilder()
    leaf = builder.AddNamedSystem("fused_controller",
                                  FusedController(scenario, plant, model, geometry, index))
    for i in range(leaf.num_input_ports()):
        port = leaf.get_input_port(i)
        builder.ExportInput(port, port.get_name())
    builder.ExportOutput(leaf.GetOutputPort("desired_state"), "desired_state")
    builder.ExportOutput(leaf.GetOutputPort("controller_state"), "controller_state")
    names = list(leaf.layout)
    demux = builder.AddNamedSystem("signals", Demultiplexer(
        [leaf.layout[k].stop - leaf.layout[k].start for k in names]))
    builder.Connect(leaf.GetOutputPort("controller_state"), demux.get_input_port())
    internal = {"cpg_derivative", "filter", "lm_enable", "step_direction", "lm_gain",
                *map(_memory, _BLOCKS)}
    exported = []
    for i, name in enumerate(names):
        if name not in internal:
            builder.ExportOutput(demux.get_output_port(i), name)
            exported.append(name)
    for name in {**_PLANT_SIGNALS, **(_REFLEX_PLANT_SIGNALS if leaf.reflex_on else {})}:
        builder.ExportOutput(leaf.GetOutputPort(name), name)
        exported.append(name)
    diagram = builder.Build()
    diagram.set_name("controller")
    return diagram, leaf, exported


class _Signals:
    """The plant and controller signals of one tick, by the block ports'
    names, each computed on first use: the ``get(name)`` reader the blocks'
    ``step`` functions take (state_ports.PortInputs is the LeafSystems' one). Controller signals are the values
    before the tick (``old``: the state vector then)."""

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
            sl = self._c.layout.get(name)
            value = self._old[sl] if sl is not None else getattr(self, "_" + name)()
            self._values[name] = value
        return value

    # --- plant -----------------------------------------------------------
    def _state(self):
        return self._c.state_port.Eval(self._context)

    def _plant_context(self):
        c = self._c
        if not self._kinematics:
            c.plant.SetPositionsAndVelocities(c._pctx, self.get("state"))
            self._kinematics = True
        return c._pctx

    def _imu(self):
        c = self._c
        x = self.get("state")
        vd = c.acc_port.Eval(self._context)
        return imu_signals(x[c.iq:c.iq + 4], vd[c.iv:c.iv + 3], vd[c.iv + 3:c.iv + 6])

    def _lateral_acc(self):
        return np.array([self.get("imu")[0]])

    def _roll_acc(self):
        return np.array([self.get("imu")[1]])

    def _rpy(self):
        return self.get("imu")[2]

    def _roll(self):
        return self.get("rpy")[:1]

    def _com(self):
        c = self._c
        return c.plant.CalcCenterOfMassPositionInWorld(self._plant_context(), [c.model])

    def _com_velocity(self):
        c = self._c
        return c.plant.CalcCenterOfMassTranslationalVelocityInWorld(
            self._plant_context(), [c.model])

    def _com_lateral(self):
        return np.array([LATERAL_AXIS @ self.get("com")])

    def _com_lateral_velocity(self):
        return np.array([LATERAL_AXIS @ self.get("com_velocity")])

    def _lateral_velocity(self):
        return self.get("com_lateral_velocity")

    def _feet_position(self):
        return foot_positions(self._plant_context(), self._c.feet)

    def _feet_lateral(self):
        return self.get("feet_position") @ LATERAL_AXIS

    def _zmp_lateral(self):
        c = self._c
        accs = c.body_acc_port.Eval(self._context)
        return np.array([c.zmp.lateral_zmp(self._plant_context(), accs)])

    def _cop_lateral(self):
        c = self._c
        if not c.contact_port.HasValue(self._context):
            return np.array([math.nan])
        return np.array([centre_of_pressure(c.contact_port.Eval(self._context))[0]])

    # --- controller (before the tick; the rest are layout slices) ----------
    def _hip_y(self):
        return self.get("cpg_y")[:4]
