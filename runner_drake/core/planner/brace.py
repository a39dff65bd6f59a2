"""The brace strategy (the default): widen, plant the push-side legs, and
let the loaded LM joints yield within what the weight can balance."""

from __future__ import annotations

from .widen import WidenPlanner


class BracePlanner(WidenPlanner):
    """Widen (widen.py), and, by widen.brace_hold,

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
