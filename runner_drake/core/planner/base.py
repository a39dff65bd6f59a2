"""What every step planner shares: its ports, its memory layout and the
outer rule of a tick (zero-crossing memory, rest), so each strategy writes
only its own plan."""

from __future__ import annotations

import math

import numpy as np

from ...frames import GRAVITY, LEGS, SIDE
from ..block import ALL, MEMORY, UNCHANGED, Block, Output
from ..compiled import compiled
from ..joints import UNLIMITED
from ..layout import Layout
from ..lipm import foot_reach, lipm_frequency

#: The planner's memory: per leg the LM slide amplitude X_L (m), the static
#: foot offset (m, positive right), the LM oscillator's x at the last
#: update, the leg hold (0..1) and the LM force limit (N); the plan
#: [capture offset (m), step A (m), steps planned]; the crouch's body drop
#: (m); and, for the paper strategy's stance hold, per leg the planned
#: foothold offset (m, positive right), the foot offset a leg holds or left
#: from (m), the swing progress its move started at, and the hip
#: oscillator's y at the last update.
PLANNER_LAYOUT = Layout(slide_amplitude=4, foot_offset=4, prev_lm_x=4, leg_hold=4,
                        lm_force_limit=4, plan=3, body_drop=1, lm_step=4, lm_held=4,
                        lm_progress0=4, prev_hip_y=4)
L = PLANNER_LAYOUT
#: Parts of ``plan``.
PLAN_OFFSET, PLAN_STEP, PLAN_STEPS = (L.plan.start + k for k in range(3))
BODY_DROP = L.index("body_drop")


_SLIDE, _OFFSET = L.slide_amplitude.start, L.foot_offset.start
_HOLD, _LIMIT = L.leg_hold.start, L.lm_force_limit.start
_STEP, _HELD = L.lm_step.start, L.lm_held.start


def lm_moving(s) -> bool:
    """Some leg still has an LM amplitude, a planned step or a held offset
    in the planner memory ``s`` (the LM oscillators must run on)."""
    for i in range(4):
        if (s[_SLIDE + i] != 0.0 or s[_OFFSET + i] != 0.0 or s[_STEP + i] != 0.0
                or s[_HELD + i] != 0.0):
            return True
    return False


lm_moving = compiled(lm_moving)


def at_rest(s) -> bool:
    """No step, offset, hold, force limit, plan or crouch left from stepping
    in the planner memory ``s``."""
    if s[PLAN_STEPS] != 0.0 or s[BODY_DROP] != 0.0 or lm_moving(s):
        return False
    for i in range(4):
        if s[_HOLD + i] != 0.0 or s[_LIMIT + i] != UNLIMITED:
            return False
    return True


at_rest = compiled(at_rest)


_PREV_X = L.prev_lm_x.start


def keep_lm_x(s, x) -> None:
    """Keeps the LM oscillators' x (``x[4:8]``) in the planner memory ``s``
    for the next zero-crossing test (a zero keeps the last sign)."""
    for i in range(4):
        if x[4 + i] != 0.0:
            s[_PREV_X + i] = x[4 + i]


keep_lm_x = compiled(keep_lm_x)


class StepPlanner(Block):
    """Chooses the lateral footholds and turns them into LM commands.

    A discrete block at the controller period. Each tick: with the reflex
    idle and nothing left from stepping, only the LM oscillators' zero
    crossing memory moves; otherwise the strategy's ``plan`` writes the new
    memory. A subclass sets ``strategy`` and implements ``plan``.

    Inputs:
        com_lateral (1, m), com_lateral_velocity (1, m/s), zmp_lateral (1, m):
            lateral coordinates (world, positive right).
        reflex_state (4): the trigger's [active, direction, t_on, t_off].
        cpg_x (8), cpg_y (8): the oscillators' outputs.
        feet_lateral (4, m): the feet's lateral positions.
        com (3, m), com_velocity (3, m/s), zmp_forward (1, m), feet_position
            (12, m): world CoM, its velocity, the forward ZMP and the feet
            (the paper strategy's diagonal pendulum only).

    Memory: PLANNER_LAYOUT.

    Outputs:
        lm_slide_amplitude (4, m): X_L per leg (the joint map's).
        lm_foot_offset (4, m): static lateral foot offset per leg, positive right.
        leg_hold (4): 0..1 per leg.
        lm_force_limit (4, N): LM force limit per leg; 1e9 when unlimited.
        lm_gain (4): LM tracking gain factor per leg (reflex.lm_drive): with
            the lead screw ``paper.lead_screw_gain`` always; compliant,
            ``widen.lm_gain_boost`` while stepping (``stepping``), else 1.
        plan (3): [capture offset xd/q (m), last step A (m), steps planned].
        body_drop (1, m): how far the crouch lowers the body.
        lm_keep_running (1): 1 while the LM oscillators must run on after
            the reflex ends (the paper strategy's zero-crossing release).
    """

    name = "lateral_step_planner"
    strategy = ""
    inputs = {"com_lateral": 1, "com_lateral_velocity": 1, "zmp_lateral": 1,
              "reflex_state": 4, "cpg_x": 8, "cpg_y": 8, "feet_lateral": 4,
              "com": 3, "com_velocity": 3, "zmp_forward": 1, "feet_position": 12}
    layout = PLANNER_LAYOUT
    #: Idle with nothing to undo, the whole memory stays as it is (the
    #: improved strategies keep no zero-crossing memory while idle).
    idle_unchanged = False
    #: Whether the LM oscillators run on until every amplitude is back at 0.
    keep_running = False

    def __init__(self, config, geometry, swing_time: float, period: float,
                 mu0: float = 1.0):
        self.config = config
        z = config.com_height or geometry.standing_com_height
        self.weight = geometry.total_mass * GRAVITY
        self.com_height = z
        self.q = lipm_frequency(z)
        self.swing_time = swing_time
        self.w_sw = math.pi / swing_time
        self.period = period
        self.unit = 1.0 / math.sqrt(mu0)
        self.ratio = np.array([geometry.legs[leg].linkage_ratio for leg in LEGS])
        self.reach = np.array([foot_reach(geometry, leg, config.slide_travel)
                               for leg in LEGS])
        # +1 for legs on the robot's right (the paper's +x side).
        self.right = np.array([-SIDE[leg] for leg in LEGS])
        self.memory0 = PLANNER_LAYOUT.pack(lm_force_limit=UNLIMITED)
        #: The LM gain factor (reflex.lm_drive) at rest and while stepping.
        if config.lm_drive_rule == "lead_screw":
            self.gain_idle = self.gain_stepping = float(config.paper_rules.lead_screw_gain)
        else:
            self.gain_idle, self.gain_stepping = 1.0, float(config.widen.lm_gain_boost)
        idle, stepping = self.gain_idle, self.gain_stepping
        self.outputs = {
            "lm_slide_amplitude": Output(4, lambda m: m[L.slide_amplitude], "X_L (m)"),
            "lm_foot_offset": Output(4, lambda m: m[L.foot_offset], "m, positive right"),
            "leg_hold": Output(4, lambda m: m[L.leg_hold], "0..1"),
            "lm_force_limit": Output(4, lambda m: m[L.lm_force_limit], "N"),
            "plan": Output(3, lambda m: m[L.plan], "[offset (m), step (m), steps]"),
            "lm_gain": Output(4, lambda m: np.full(4, stepping if self.stepping(m) else idle),
                              "LM gain factor"),
            "body_drop": Output(1, lambda m: m[L.body_drop], "m"),
            "lm_keep_running": Output(
                1, (lambda m: np.array([1.0 if lm_moving(m) else 0.0])) if self.keep_running
                else (lambda m: np.zeros(1)), "1 while the LM oscillators run on"),
        }

    @staticmethod
    def stepping(m) -> bool:
        """Whether the memory ``m`` is stepping (for the LM gain): a plan
        made (the improved strategies keep one while the reflex is active)."""
        return m[PLAN_STEPS] > 0

    def step(self, memory, t: float, inputs):
        active, direction = inputs.get("reflex_state")[:2].tolist()
        active = active > 0.5
        rest = not active and at_rest(np.ascontiguousarray(memory, dtype=float))
        if rest and self.idle_unchanged:
            return memory, UNCHANGED
        s = np.array(memory, dtype=float)
        x = np.ascontiguousarray(inputs.get("cpg_x"), dtype=float)
        y = inputs.get("cpg_y")
        if rest:
            keep_lm_x(s, x)
            return s, MEMORY
        self.plan(s, inputs, active, direction, x, y)
        keep_lm_x(s, x)
        return s, ALL

    def plan(self, s, inputs, active: bool, direction: float, x, y) -> None:
        """Writes this tick's plan into the memory ``s`` (in place)."""
        raise NotImplementedError
