"""The widen strategy: the push-side feet land wide."""

from __future__ import annotations

import numpy as np

from ..block import ALL, MEMORY, UNCHANGED
from ..compiled import compiled
from ..joints import UNLIMITED
from .base import (BODY_DROP, PLAN_OFFSET, PLAN_STEP, PLAN_STEPS, PLANNER_LAYOUT as L,
                   StepPlanner, at_rest, keep_lm_x)
from .crouch import crouch_drop

_SLIDE, _OFFSET = L.slide_amplitude.start, L.foot_offset.start
_HOLD, _LIMIT = L.leg_hold.start, L.lm_force_limit.start

#: The constants of the improved planners' rules (widen_plan, brace_hold,
#: improved_planner_step), by name, in WidenPlanner.params; then the legs'
#: ``right`` (4: +1 right side) and ``reach`` (4, m).
IMPROVED_PARAMS = ("period", "lipm_q", "weight", "com_height", "spread_speed",
                   "return_speed", "fraction", "brace", "yield_gain", "hold_stance",
                   "hold_all", "stiff_when_wide", "hold_reach", "hold_time", "crouch_depth",
                   "crouch_speed", "crouch_rise_speed")
(_PERIOD, _Q, _WEIGHT, _Z, _SPREAD, _RETURN, _FRACTION, _BRACE, _YIELD, _HOLD_STANCE,
 _HOLD_ALL, _STIFF, _HOLD_REACH, _HOLD_TIME, _DEPTH, _SPEED, _RISE) = range(len(IMPROVED_PARAMS))
_RIGHT = len(IMPROVED_PARAMS)
_REACH = _RIGHT + 4

#: What a compiled planner step changed, by its code (the block interface's
#: UNCHANGED, MEMORY, ALL): improved_planner_step's and paper_idle_step's.
WHAT = (UNCHANGED, MEMORY, ALL)


def brace_hold(s, active, direction, swinging, push_side, feet_lateral, com_lateral, P):
    """The brace strategy's leg holds (into ``s``, in place) and its LM force
    limits (4, N) of this tick (BracePlanner's docstring)."""
    limit = np.full(4, UNLIMITED)
    if P[_BRACE] < 0.5:
        return limit
    rate = P[_PERIOD] / P[_HOLD_TIME] if P[_HOLD_TIME] > 0 else 1.0
    reach_hold = P[_HOLD_REACH] * P[_FRACTION]
    for i in range(4):
        far_enough = abs(s[_OFFSET + i]) >= reach_hold * P[_REACH + i]
        down = (swinging[i] and far_enough) or s[_HOLD + i] > 0.0
        if P[_HOLD_STANCE] > 0.5:
            down = down or not swinging[i]
        target = 1.0 if (push_side[i] and active and down) else 0.0
        if P[_HOLD_ALL] > 0.5 and active and not push_side[i]:
            target = 1.0
        s[_HOLD + i] += min(max(target - s[_HOLD + i], -rate), rate)
    if not active:
        return limit
    loaded = np.empty(4, dtype=np.bool_)
    r = 0.0
    n = 0
    for i in range(4):
        loaded[i] = (not swinging[i]) or s[_HOLD + i] >= 1.0
        if loaded[i]:
            n += 1
            if push_side[i]:
                r = max(r, direction * (feet_lateral[i] - com_lateral))
    f_max = P[_YIELD] * P[_WEIGHT] * r / P[_Z]
    share = f_max / max(1, n)
    wide_at = 0.9 * P[_FRACTION]
    for i in range(4):
        limit[i] = share if loaded[i] else UNLIMITED
        if P[_STIFF] > 0.5 and push_side[i] and s[_HOLD + i] >= 1.0 and \
                abs(s[_OFFSET + i]) >= wide_at * P[_REACH + i]:
            limit[i] = UNLIMITED
    return limit


brace_hold = compiled(brace_hold)


def widen_plan(s, active, direction, y_hip, feet_lateral, com_lateral, com_lateral_velocity,
               P):
    """One tick of the widen plan (WidenPlanner's docstring) and, with P's
    ``brace`` flag, the brace holds and limits, into the memory ``s``."""
    push_side = np.empty(4, dtype=np.bool_)
    swinging = np.empty(4, dtype=np.bool_)
    spread = direction * P[_FRACTION]
    for i in range(4):
        push_side[i] = P[_RIGHT + i] == direction
        swinging[i] = y_hip[i] < 0.0
        out = push_side[i] and active and (swinging[i] or s[_HOLD + i] > 0.0)
        target = spread * P[_REACH + i] if out else 0.0
        if out:
            rate = P[_SPREAD] * P[_PERIOD]
        elif swinging[i]:
            rate = P[_RETURN] * P[_PERIOD]
        else:
            rate = 0.0
        s[_OFFSET + i] += min(max(target - s[_OFFSET + i], -rate), rate)
    limit = brace_hold(s, active, direction, swinging, push_side, feet_lateral, com_lateral,
                       P)
    for i in range(4):
        s[_LIMIT + i] = limit[i]
    s[BODY_DROP] = crouch_drop(s[BODY_DROP], active, P[_DEPTH], P[_SPEED], P[_RISE],
                               P[_PERIOD])
    if active and s[PLAN_STEPS] == 0.0:
        # The capture point xi = x + xd / q (lipm.capture_point).
        s[PLAN_OFFSET] = com_lateral + com_lateral_velocity / P[_Q] - com_lateral
        reach = P[_REACH]
        for i in range(1, 4):
            reach = max(reach, P[_REACH + i])
        s[PLAN_STEP] = spread * reach
        s[PLAN_STEPS] = 1.0
    if not active:
        s[PLAN_STEPS] = 0.0


widen_plan = compiled(widen_plan)


def improved_planner_step(s, active, direction, x, y, feet_lateral, com_lateral,
                          com_lateral_velocity, P):
    """StepPlanner.step for widen and brace on the memory ``s``, in place:
    0 (unchanged: idle with nothing left from stepping) or 2 (a plan: every
    output may change); WHAT maps the code to the block interface's word."""
    rest = (not active) and at_rest(s)
    if rest:
        return 0
    widen_plan(s, active, direction, y[:4], feet_lateral, com_lateral, com_lateral_velocity,
               P)
    keep_lm_x(s, x)
    return 2


improved_planner_step = compiled(improved_planner_step)


def improved_params(planner, config, brace: bool) -> np.ndarray:
    """The constants of the improved planners' rules (IMPROVED_PARAMS, then
    the legs' ``right`` and ``reach``) for ``planner`` (a StepPlanner) and
    the reflex section ``config``; ``brace``: the brace holds and limits on."""
    b = config.brace
    return np.concatenate([np.array([
        planner.period, planner.q, planner.weight, planner.com_height,
        config.widen.spread_speed, config.widen.return_speed, config.widen.fraction,
        1.0 if brace else 0.0, b.yield_gain, float(b.hold_stance), float(b.hold_all),
        float(b.stiff_when_wide), b.hold_reach, b.hold_time, config.crouch.depth,
        config.crouch.speed, config.crouch.rise_speed], dtype=float),
        planner.right.astype(float), planner.reach.astype(float)])


class WidenPlanner(StepPlanner):
    """No LM oscillation: each push-side foot (the side the push drives the
    body towards) moves outward at ``widen.spread_speed`` to
    ``widen.fraction`` of its reach while it swings, so it lands wide. A
    loaded foot is not moved: moving it would push the body sideways at
    ground level and roll it towards the push. The far-side feet stay where
    they are (moving them inward would narrow the support). When the reflex
    ends the feet return at ``widen.return_speed``, each only while it
    swings. The body crouches while stepping (crouch.py); the LM joints
    track ``widen.lm_gain_boost`` times stiffer (reflex.lm_drive: compliant).
    """

    strategy = "widen"
    idle_unchanged = True

    def __init__(self, config, geometry, swing_time: float, period: float,
                 mu0: float = 1.0):
        super().__init__(config, geometry, swing_time, period, mu0)
        self.params = improved_params(self, config, brace=self.strategy == "brace")

    def step(self, memory, t: float, inputs):
        active, direction = inputs.get("reflex_state")[:2].tolist()
        active = active > 0.5
        s = np.array(memory, dtype=float)
        if active:
            feet = np.ascontiguousarray(inputs.get("feet_lateral"), dtype=float)
            com = float(inputs.get("com_lateral")[0])
            vel = float(inputs.get("com_lateral_velocity")[0])
        else:           # read only while stepping
            feet, com, vel = np.zeros(4), 0.0, 0.0
        what = improved_planner_step(
            s, active, float(direction), np.ascontiguousarray(inputs.get("cpg_x"), dtype=float),
            np.ascontiguousarray(inputs.get("cpg_y"), dtype=float), feet, com, vel,
            self.params)
        return (memory if what == 0 else s), WHAT[what]
