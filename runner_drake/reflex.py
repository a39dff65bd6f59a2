"""ReflexTrigger: the lateral stepping reflex as a discrete event system."""

from __future__ import annotations

import math

import numba
import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from .config import ReflexConfig
from .state_ports import ALL, MEMORY, PortInputs, StateOutputs

# Discrete state layout.
ACTIVE, DIRECTION, T_ON, T_OFF, FIRINGS, RAW_TIME, PREV_Y = 0, 1, 2, 3, 4, 5, 6
STATE_SIZE = PREV_Y + 4


class ReflexTrigger(LeafSystem):
    """Fires the lateral stepping when the filtered lateral acceleration
    exceeds the threshold (paper Section V-C: 2500 mm/s^2).

    Periodic discrete update at the controller period (witness functions do
    not fire on a discrete plant's outputs, NOTES pitfall 2):

    * idle -> active when |lateral_acc_filtered| > acc_threshold (the
      paper), or, with ``trigger: fast`` (the improvement), |lateral CoM
      speed| > speed_threshold (when > 0) or |unfiltered lateral
      acceleration| > raw_acc_threshold (when > 0) for raw_acc_time with
      one sign (a foot impact's spike does not fire it), these two not
      within ``refractory_time`` of a release. The
      stepping direction is latched as the sign of the signal that fired
      (condition i: step in the direction of the push).
    * active -> idle when |lateral_acc_filtered| <= acc_threshold (and, with
      the fast trigger, |lateral speed| <= release_speed and |roll| <=
      release_roll_deg), at least
      ``min_active_time`` has passed, and the current step has finished: a
      hip oscillator's y crossed from swing (<= 0) to stance (> 0) in this
      update, i.e. a foot touched down.

    Inputs:
        lateral_acc_filtered (1, m/s^2, positive right).
        lateral_velocity (1, m/s, positive right): CoM lateral speed.
        lateral_acc (1, m/s^2, optional): unfiltered, for raw_acc_threshold.
        roll (1, rad, optional): torso roll, for release_roll_deg.
        hip_y (4): y of hip oscillators 1-4 (step boundaries).

    State (discrete, 10): [active, direction, t_on, t_off, firings,
        raw_time (signed time the unfiltered acceleration has been over its
        threshold), y_prev(4)];
        t_on / t_off are the last firing / release times (NaN before).

    Outputs:
        lm_enable (1): 1 while stepping (HopfNetwork's lm_enable).
        step_direction (1): +1 right, -1 left, 0 while idle.
        reflex_state (4): [active, direction, t_on, t_off].
    """

    def __init__(self, config: ReflexConfig, period: float):
        super().__init__()
        self.config = config
        self.period = period
        self.fast = config.trigger == "fast"
        self.uses_raw = self.fast and config.raw_acc_threshold > 0
        #: trigger_update's thresholds, in its argument order.
        self.params = (config.acc_threshold, config.speed_threshold,
                       config.raw_acc_threshold, config.raw_acc_time,
                       config.refractory_time, config.release_speed,
                       config.release_roll_deg, config.min_active_time, period)
        self.acc_port = self.DeclareVectorInputPort("lateral_acc_filtered", 1)
        self.vel_port = self.DeclareVectorInputPort("lateral_velocity", 1)
        self.hip_y_port = self.DeclareVectorInputPort("hip_y", 4)
        self.raw_port = self.DeclareVectorInputPort("lateral_acc", 1)
        self.roll_port = self.DeclareVectorInputPort("roll", 1)
        x0 = np.zeros(STATE_SIZE)
        x0[T_ON] = x0[T_OFF] = np.nan
        self.state_index = self.DeclareDiscreteState(BasicVector(x0))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.outputs = StateOutputs(self, self.state_index, {
            "lm_enable": (1, lambda x: x[ACTIVE]),
            "step_direction": (1, lambda x: x[DIRECTION] * x[ACTIVE]),
            "reflex_state": (4, lambda x: x[:4]),
        }, x0)

    def _x(self, context):
        return context.get_discrete_state(self.state_index).get_value()

    def _update(self, context, discrete_state):
        memory, what = self.step(self._x(context), context.get_time(),
                                 PortInputs(self, context))
        self.outputs.apply(discrete_state, memory, what)

    def step(self, memory, t: float, inputs):
        """One update: (new memory, MEMORY or ALL: ALL when an output
        changed) from the memory vector, the time (s) and ``inputs``
        (a ``get(name)`` reader by this system's input names:
        state_ports.PortInputs). The
        LeafSystem and the fused controller both run this; the rules are
        :func:`trigger_update`."""
        vel = inputs.get("lateral_velocity")
        raw = inputs.get("lateral_acc") if self.uses_raw else None
        roll = inputs.get("roll") if self.fast else None
        x, changed = _trigger_update_jit(
            np.ascontiguousarray(memory, dtype=float), t,
            float(inputs.get("lateral_acc_filtered")[0]),
            float(vel[0]) if vel is not None else 0.0,
            float(raw[0]) if raw is not None else 0.0, raw is not None,
            float(roll[0]) if roll is not None else 0.0, roll is not None,
            np.ascontiguousarray(inputs.get("hip_y"), dtype=float), self.fast, *self.params)
        return x, ALL if changed else MEMORY


def trigger_update(memory, t, acc, vel, raw, has_raw, roll, has_roll, hip_y, fast,
                   acc_threshold, speed_threshold, raw_acc_threshold, raw_acc_time,
                   refractory_time, release_speed, release_roll_deg, min_active_time,
                   period):
    """The trigger's rules (ReflexTrigger's docstring), one update:
    (new memory, whether [active, direction, t_on, t_off] changed).

    acc: filtered lateral acceleration (m/s^2); vel: CoM lateral speed (m/s,
    0 when not measured); raw: unfiltered lateral acceleration (m/s^2) when
    has_raw; roll (rad) when has_roll; hip_y: y of the 4 hip oscillators;
    fast: ``trigger: fast``. Plain scalar code, compiled by numba
    (``_trigger_update_jit``) because it runs at every controller tick.
    """
    x = memory.copy()
    touchdown = False
    for i in range(4):
        if x[PREV_Y + i] <= 0.0 < hip_y[i]:
            touchdown = True
    t_off = x[T_OFF]
    rested = t_off != t_off or t - t_off >= refractory_time    # NaN: never released
    quick = fast and rested
    if x[ACTIVE] < 0.5:
        fire_acc = abs(acc) > acc_threshold
        fire_vel = quick and speed_threshold > 0.0 and abs(vel) > speed_threshold
        use_raw = quick and raw_acc_threshold > 0.0 and has_raw
        raw_time = x[RAW_TIME]
        if use_raw and abs(raw) > raw_acc_threshold:
            sign = 1.0 if raw > 0.0 else -1.0
            same = raw_time == 0.0 or (raw_time > 0.0) == (sign > 0.0)
            raw_time = (raw_time if same else 0.0) + sign * period
        else:
            raw_time = 0.0
        x[RAW_TIME] = raw_time
        fire_raw = use_raw and abs(raw_time) >= raw_acc_time - 1e-12
        if fire_acc or fire_vel or fire_raw:
            signal = acc if fire_acc else raw_time if fire_raw else vel
            x[ACTIVE] = 1.0
            x[DIRECTION] = math.copysign(1.0, signal) if signal != 0.0 else 0.0
            x[T_ON] = t
            x[T_OFF] = math.nan
            x[FIRINGS] += 1.0
            x[RAW_TIME] = 0.0
    else:
        calm = abs(acc) <= acc_threshold
        if fast:
            calm = calm and abs(vel) <= release_speed
            if calm and has_roll:
                calm = abs(math.degrees(roll)) <= release_roll_deg
        long_enough = t - x[T_ON] >= min_active_time
        if calm and long_enough and touchdown:
            x[ACTIVE] = 0.0
            x[T_OFF] = t
    for i in range(4):
        x[PREV_Y + i] = hip_y[i]
    changed = False
    for i in range(4):
        a, b = x[i], memory[i]
        if a != b and not (a != a and b != b):              # NaN == NaN here
            changed = True
    return x, changed


_trigger_update_jit = numba.njit(cache=True)(trigger_update)
