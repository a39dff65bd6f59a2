"""The widen strategy: the push-side feet land wide."""

from __future__ import annotations

import numpy as np

from ..joints import UNLIMITED
from ..lipm import capture_point
from .base import BODY_DROP, PLAN_OFFSET, PLAN_STEP, PLAN_STEPS, PLANNER_LAYOUT as L
from .base import StepPlanner, clip
from .crouch import crouch_step

_UNLIMITED4 = np.full(4, UNLIMITED)
_UNLIMITED4.flags.writeable = False


class WidenPlanner(StepPlanner):
    """No LM oscillation: each push-side foot (the side the push drives the
    body towards) moves outward at ``widen.spread_speed`` to
    ``widen.fraction`` of its reach while it swings, so it lands wide. A
    loaded foot is not moved: moving it would push the body sideways at
    ground level and roll it towards the push. The far-side feet stay where
    they are (moving them inward would narrow the support). When the reflex
    ends the feet return at ``widen.return_speed``, each only while it
    swings. The body crouches while stepping (crouch.py); the LM joints
    track ``widen.lm_gain_boost`` times stiffer.
    """

    strategy = "widen"
    idle_unchanged = True

    def __init__(self, config, geometry, swing_time: float, period: float,
                 mu0: float = 1.0):
        self.gain_boost = config.widen.lm_gain_boost
        super().__init__(config, geometry, swing_time, period, mu0)

    def plan(self, s, inputs, active, direction, x, y) -> None:
        widen = self.config.widen
        y_hip = y[:4]
        push_side = self.right == direction
        swinging = y_hip < 0.0
        offset = s[L.foot_offset]
        hold = s[L.leg_hold]
        out = push_side & active & (swinging | (hold > 0.0))
        target = np.where(out, direction * widen.fraction * self.reach, 0.0)
        rate = np.where(out, widen.spread_speed * self.period,
                        np.where(swinging, widen.return_speed * self.period, 0.0))
        offset += clip(target - offset, -rate, rate)
        s[L.lm_force_limit] = self.hold_and_yield(
            s, inputs, active, direction, swinging, push_side)
        s[BODY_DROP] = crouch_step(s[BODY_DROP], active, self.config.crouch, self.period)
        if active and s[PLAN_STEPS] == 0.0:
            com = float(inputs.get("com_lateral")[0])
            vel = float(inputs.get("com_lateral_velocity")[0])
            s[PLAN_OFFSET] = capture_point(com, vel, self.q) - com
            s[PLAN_STEP] = float(direction * widen.fraction * self.reach.max())
            s[PLAN_STEPS] = 1.0
        if not active:
            s[PLAN_STEPS] = 0.0

    def hold_and_yield(self, s, inputs, active, direction, swinging, push_side):
        """The LM force limits (N) of this tick; widen holds no leg and
        limits no joint."""
        return _UNLIMITED4
