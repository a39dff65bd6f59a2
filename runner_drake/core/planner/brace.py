"""The brace strategy (the default): widen, plant the push-side legs, and
let the loaded LM joints yield within what the weight can balance."""

from __future__ import annotations

import numpy as np

from ..joints import UNLIMITED
from .base import PLANNER_LAYOUT as L, clip
from .widen import WidenPlanner


class BracePlanner(WidenPlanner):
    """Widen (widen.py), and

    * a push-side leg that swings is put down once its foot is
      ``brace.hold_reach`` of the way out (``leg_hold`` to 1 within
      ``brace.hold_time``: hip and knee to zero) and stays planted, wide,
      until the reflex ends; with ``brace.hold_stance`` a push-side leg in
      stance stays planted too; with ``brace.hold_all`` all four legs stop;
      the far-side legs trot on otherwise;
    * every loaded LM joint yields: its lateral force is limited to its
      share of F_max = yield_gain m g r / z, the largest lateral ground force
      whose moment about the CoM (F z) the weight can balance about the
      outermost loaded push-side foot at lateral distance r (m g r). Braking
      harder than that is what rolls a trotting robot over (r is about 0 on
      a trot diagonal), so the body gives way until a wide foot is down,
      then brakes at the limit; with ``brace.stiff_when_wide`` a planted,
      wide push-side leg stops yielding.
    """

    strategy = "brace"

    def hold_and_yield(self, s, inputs, active, direction, swinging, push_side):
        brace, widen = self.config.brace, self.config.widen
        offset = s[L.foot_offset]
        hold = s[L.leg_hold]
        rate = self.period / brace.hold_time if brace.hold_time > 0 else 1.0
        far_enough = np.abs(offset) >= brace.hold_reach * widen.fraction * self.reach
        down = (swinging & far_enough) | (hold > 0.0)
        if brace.hold_stance:
            down = down | ~swinging
        hold_target = (push_side & active & down).astype(float)
        if brace.hold_all and active:
            hold_target = np.where(push_side, hold_target, 1.0)
        hold += clip(hold_target - hold, -rate, rate)
        limit = super().hold_and_yield(s, inputs, active, direction, swinging, push_side)
        if active:
            feet = inputs.get("feet_lateral")
            com = float(inputs.get("com_lateral")[0])
            loaded = ~swinging | (hold >= 1.0)
            edge = direction * (feet - com)
            r = max(0.0, float(np.where(loaded & push_side, edge, 0.0).max()))
            f_max = brace.yield_gain * self.weight * r / self.com_height
            share = f_max / max(1, int(np.count_nonzero(loaded)))
            limit = np.where(loaded, share, UNLIMITED)
            if brace.stiff_when_wide:
                wide = np.abs(offset) >= 0.9 * widen.fraction * self.reach
                limit = np.where(push_side & (hold >= 1.0) & wide, UNLIMITED, limit)
        return limit
