"""The reflex trigger: when the lateral stepping starts and stops.

The paper (Section V-C): "When the robot detects a lateral acceleration
greater than 2500 mm/s^2 after filtering, the LM joints start to step
laterally." ``trigger: paper`` is that rule alone; ``trigger: fast``
(reflex.fast.*) adds two faster conditions and a calmer release.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from ..frames import LEGS, SIDE
from .block import ALL, MEMORY, Block, Output
from .compiled import compiled
from .layout import Layout

#: The trigger's memory: the reflex state (its first four parts, the
#: ``reflex_state`` output), how many times it fired, the signed time the
#: unfiltered acceleration has been over its threshold (s), what fired it
#: last (CAUSES), the hip oscillators' y at the last update, and the
#: ground's roll the stance feet give, low-pass filtered (rad; the fast
#: trigger's release band is about it).
TRIGGER_LAYOUT = Layout(active=1, direction=1, t_on=1, t_off=1, firings=1, raw_time=1,
                        cause=1, prev_hip_y=4, ground_roll=1)
_ACTIVE = TRIGGER_LAYOUT.index("active")
_DIRECTION = TRIGGER_LAYOUT.index("direction")
_T_ON = TRIGGER_LAYOUT.index("t_on")
_T_OFF = TRIGGER_LAYOUT.index("t_off")
_FIRINGS = TRIGGER_LAYOUT.index("firings")
_RAW_TIME = TRIGGER_LAYOUT.index("raw_time")
_CAUSE = TRIGGER_LAYOUT.index("cause")
_PREV_Y = TRIGGER_LAYOUT.prev_hip_y.start
_GROUND = TRIGGER_LAYOUT.index("ground_roll")
#: Which legs stand on the robot's left (frames.SIDE), in LEGS order.
_LEFT = np.array([SIDE[leg] > 0 for leg in LEGS])
#: The stance feet must be this far apart sideways (m) to give a ground roll.
MIN_STANCE_WIDTH = 0.05
#: reflex_state = [active, direction, t_on, t_off].
REFLEX_STATE_SIZE = _T_OFF + 1
#: What fired the reflex, by the code the ``reflex_cause`` output holds.
CAUSES = {0: None, 1: "filtered acceleration", 2: "CoM speed", 3: "raw acceleration"}

#: The trigger's thresholds (ReflexConfig and its ``fast`` section) and the
#: update period (s).
TriggerParams = namedtuple("TriggerParams", (
    "acc_threshold", "speed_threshold", "raw_acc_threshold", "raw_acc_time",
    "refractory_time", "release_speed", "release_roll_deg", "min_active_time", "period",
    "arm_time", "ground_tilt_time"))


def heading_lateral(v, yaw):
    """The component (positive to the robot's right) of the world vector
    ``v`` (3) along the heading frame's lateral axis, Rz(yaw) LATERAL_AXIS =
    (sin yaw, -cos yaw, 0): the robot's own sideways direction, as the
    IMU's lateral acceleration is (systems/sensing.py)."""
    return math.sin(yaw) * v[0] - math.cos(yaw) * v[1]


heading_lateral = compiled(heading_lateral)


def stance_roll(feet, hip_y):
    """The ground's roll (rad, about the walking direction, positive with
    the left side up: the torso roll's sense) that the stance feet give:
    the slope of the line from the mean of the right-side stance feet
    (hip oscillator y > 0) to the mean of the left-side ones, height over
    their distance along world y (the ground's roll about world x: with the
    heading turned by yaw on a slope the torso stands at the smaller roll
    atan(tan(slope) cos(yaw)), 1.1 deg less at 6 deg and 36 deg of yaw, well
    inside the release band). NaN without a stance foot on each side, or with
    them closer than MIN_STANCE_WIDTH sideways. ``feet`` (4, 3): world
    positions (m; Drake's frame, y left)."""
    yl = zl = yr = zr = 0.0
    nl = nr = 0
    for i in range(4):
        if hip_y[i] > 0.0:
            if _LEFT[i]:
                yl += feet[i, 1]
                zl += feet[i, 2]
                nl += 1
            else:
                yr += feet[i, 1]
                zr += feet[i, 2]
                nr += 1
    if nl == 0 or nr == 0:
        return math.nan
    width = yl / nl - yr / nr
    if width < MIN_STANCE_WIDTH:
        return math.nan
    return math.atan2(zl / nl - zr / nr, width)


stance_roll = compiled(stance_roll)


def trigger_update(memory, t, acc, vel, raw, has_raw, roll, has_roll, hip_y, fast, p, feet):
    """The trigger's rules (ReflexTrigger's docstring), one update: (new
    memory, whether reflex_state changed).

    acc: filtered lateral acceleration (m/s^2); vel: the CoM's heading-frame
    lateral velocity (m/s); raw: unfiltered lateral acceleration (m/s^2), read when has_raw;
    roll (rad), read when has_roll; hip_y: y of the 4 hip oscillators; fast:
    ``trigger: fast``; p: TriggerParams; feet (4, 3): the feet's world
    positions (m), read by the fast trigger for the ground's roll.
    """
    x = memory.copy()
    if fast and x[_ACTIVE] < 0.5 and p.ground_tilt_time > 0.0:
        # The ground under the trot, low-pass filtered over ground_tilt_time
        # and held while the reflex is active (a push rolls the body and
        # lifts feet; the ground does not change).
        ground = stance_roll(feet, hip_y)
        if ground == ground:
            x[_GROUND] += min(p.period / p.ground_tilt_time, 1.0) * (ground - x[_GROUND])
    touchdown = False
    for i in range(4):
        if x[_PREV_Y + i] <= 0.0 < hip_y[i]:
            touchdown = True
    t_off = x[_T_OFF]
    rested = t_off != t_off or t - t_off >= p.refractory_time   # NaN: never released
    quick = fast and rested
    if x[_ACTIVE] < 0.5 and t < p.arm_time:
        pass
    elif x[_ACTIVE] < 0.5:
        fire_acc = abs(acc) > p.acc_threshold
        fire_vel = quick and p.speed_threshold > 0.0 and abs(vel) > p.speed_threshold
        use_raw = quick and p.raw_acc_threshold > 0.0 and has_raw
        raw_time = x[_RAW_TIME]
        if use_raw and abs(raw) > p.raw_acc_threshold:
            sign = 1.0 if raw > 0.0 else -1.0
            same = raw_time == 0.0 or (raw_time > 0.0) == (sign > 0.0)
            raw_time = (raw_time if same else 0.0) + sign * p.period
        else:
            raw_time = 0.0
        x[_RAW_TIME] = raw_time
        fire_raw = use_raw and abs(raw_time) >= p.raw_acc_time - 1e-12
        if fire_acc or fire_vel or fire_raw:
            signal = acc if fire_acc else raw_time if fire_raw else vel
            x[_CAUSE] = 1.0 if fire_acc else 3.0 if fire_raw else 2.0
            x[_ACTIVE] = 1.0
            x[_DIRECTION] = math.copysign(1.0, signal) if signal != 0.0 else 0.0
            x[_T_ON] = t
            x[_T_OFF] = math.nan
            x[_FIRINGS] += 1.0
            x[_RAW_TIME] = 0.0
    else:
        calm = abs(acc) <= p.acc_threshold
        if fast:
            calm = calm and abs(vel) <= p.release_speed
            if calm and has_roll:
                calm = abs(math.degrees(roll - x[_GROUND])) <= p.release_roll_deg
        long_enough = t - x[_T_ON] >= p.min_active_time
        if calm and long_enough and touchdown:
            x[_ACTIVE] = 0.0
            x[_T_OFF] = t
    for i in range(4):
        x[_PREV_Y + i] = hip_y[i]
    changed = False
    for i in range(REFLEX_STATE_SIZE):
        a, b = x[i], memory[i]
        if a != b and not (a != a and b != b):              # NaN == NaN here
            changed = True
    return x, changed


trigger_update = compiled(trigger_update)


class ReflexTrigger(Block):
    """Fires the lateral stepping and ends it (a discrete block at the
    controller period: threshold crossings of a discrete plant's signals are
    found by periodic updates, not witness functions).

    * idle -> active, from ``arm_time`` on (reflex.arm_time, or
      simulation.settle_time if later when the threshold is measured on the
      trot: reflex.paper.threshold),
      when |lateral_acc_filtered| > acc_threshold (the paper), or, with ``trigger: fast``, |heading_lateral_velocity| >
      fast.speed_threshold (when > 0) or |lateral_acc| (unfiltered) >
      fast.raw_acc_threshold (when > 0) for fast.raw_acc_time with one sign
      (a foot impact's spike does not fire it); these two rest for
      fast.refractory_time after a release. The stepping direction is
      latched as the sign of the signal that fired (the paper's condition i:
      step in the direction of the push).
    * active -> idle when |lateral_acc_filtered| <= acc_threshold (and, with
      the fast trigger, |heading_lateral_velocity| <= fast.release_speed and
      |roll - ground roll| <= fast.release_roll_deg), at least
      ``min_active_time`` after firing, at a touchdown: a hip oscillator's y
      crossed from swing (<= 0) to stance (> 0) in this update. The ground
      roll is the tilt of the line between the left and the right stance
      feet (stance_roll), low-pass filtered over fast.ground_tilt_time while
      the reflex is idle and held while it is active: on a slope the torso
      stands rolled with the ground, and that is calm.

    Inputs:
        lateral_acc_filtered (1, m/s^2, positive right).
        heading_lateral_velocity (1, m/s): the CoM's velocity along the
            robot's heading-frame lateral axis, positive right
            (heading_lateral): a robot turned on a slope, walking forward,
            does not read its walking as a sideways speed.
        lateral_acc (1, m/s^2): unfiltered (fast trigger only).
        roll (1, rad): torso roll (fast trigger only).
        hip_y (4): y of hip oscillators 1-4.
        feet_position (12, m): the feet's world positions, foot by foot
            (fast trigger only: the ground's roll).

    Memory: TRIGGER_LAYOUT; t_on / t_off are the last firing / release times
        (NaN before).

    Outputs:
        lm_enable (1): 1 while stepping (HopfNetwork's lm_enable).
        step_direction (1): +1 right, -1 left, 0 while idle.
        reflex_state (4): [active, direction, t_on (s), t_off (s)].
    """

    name = "reflex_trigger"
    inputs = {"lateral_acc_filtered": 1, "heading_lateral_velocity": 1, "lateral_acc": 1,
              "roll": 1, "hip_y": 4, "feet_position": 12}
    layout = TRIGGER_LAYOUT

    def __init__(self, config, period: float, acc_threshold: float | None = None,
                 arm_time: float = 0.0):
        self.config = config
        self.period = period
        self.fast = config.trigger_rule == "fast"
        fast = config.fast
        self.uses_raw = self.fast and fast.raw_acc_threshold > 0
        #: The filtered-acceleration threshold in use (m/s^2).
        self.acc_threshold = float(config.acc_threshold if acc_threshold is None
                                   else acc_threshold)
        self.arm_time = float(arm_time)
        self.params = TriggerParams(
            self.acc_threshold, float(fast.speed_threshold),
            float(fast.raw_acc_threshold), float(fast.raw_acc_time),
            float(fast.refractory_time), float(fast.release_speed),
            float(fast.release_roll_deg), float(config.min_active_time), float(period),
            self.arm_time, float(fast.ground_tilt_time))
        self.memory0 = TRIGGER_LAYOUT.pack(t_on=np.nan, t_off=np.nan)
        L = TRIGGER_LAYOUT
        self.outputs = {
            "lm_enable": Output(1, lambda m: m[L.active], "1 while stepping"),
            "step_direction": Output(1, lambda m: m[L.direction] * m[L.active],
                                     "+1 right, -1 left, 0 idle"),
            "reflex_state": Output(REFLEX_STATE_SIZE, lambda m: m[:REFLEX_STATE_SIZE],
                                   "[active, direction, t_on (s), t_off (s)]"),
            "reflex_cause": Output(1, lambda m: m[L.cause],
                                   "what fired the reflex last (CAUSES code)"),
        }

    def step(self, memory, t: float, inputs):
        vel = inputs.get("heading_lateral_velocity")
        raw = inputs.get("lateral_acc") if self.uses_raw else None
        roll = inputs.get("roll") if self.fast else None
        feet = inputs.get("feet_position") if self.fast else None
        # Without the feet (not wired, or the paper's trigger) no ground roll.
        feet = (np.full((4, 3), math.nan) if feet is None
                else np.ascontiguousarray(feet, dtype=float).reshape(4, 3))
        x, changed = trigger_update(
            np.ascontiguousarray(memory, dtype=float), t,
            float(inputs.get("lateral_acc_filtered")[0]),
            float(vel[0]) if vel is not None else 0.0,
            float(raw[0]) if raw is not None else 0.0, raw is not None,
            float(roll[0]) if roll is not None else 0.0, roll is not None,
            np.ascontiguousarray(inputs.get("hip_y"), dtype=float), self.fast, self.params,
            feet)
        return x, ALL if changed else MEMORY
