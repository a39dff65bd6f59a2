"""The lateral step planner: one class per strategy behind one interface.

``reflex.strategy`` chooses it:

* ``paper`` (paper.py): the LIPM capture step on the LM oscillators, the
  paper's Section IV as reflex.paper reads it; ``paper_literal``: the same
  planner with the literal rule;
* ``widen`` (widen.py): the push-side feet spread outward while they swing;
* ``brace`` (brace.py): widen, the push-side legs planted, the loaded LM
  joints yielding within the roll-balance force limit.

The improved strategies (widen, brace) also crouch (crouch.py).
"""

from __future__ import annotations

from .base import PLANNER_LAYOUT, StepPlanner
from .brace import BracePlanner
from .paper import PaperPlanner
from .widen import WidenPlanner

PLANNERS = {"paper": PaperPlanner, "paper_literal": PaperPlanner, "widen": WidenPlanner,
            "brace": BracePlanner}


def make_planner(config, geometry, swing_time: float, period: float,
                 mu0: float = 1.0) -> StepPlanner:
    """The planner of ``config.strategy`` (a ReflexConfig); ``mu0`` is the
    oscillators' nominal amplitude parameter (cpg.mu0)."""
    return PLANNERS[config.strategy](config, geometry, swing_time, period, mu0)


__all__ = ["PLANNERS", "PLANNER_LAYOUT", "StepPlanner", "BracePlanner", "PaperPlanner",
           "WidenPlanner", "make_planner"]
