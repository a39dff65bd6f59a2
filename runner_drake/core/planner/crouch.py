"""The crouch (improved strategies): lower the body while stepping.

A lower CoM shortens the push's roll lever and raises the energy needed to
tip the body over its spread feet. The joint map turns the drop into hip
and knee offsets with the feet kept under the hips (joints.crouch_offsets).
"""

from __future__ import annotations

from ..compiled import compiled


def crouch_drop(drop, active, depth, speed, rise_speed, period):
    """The body drop (m) after one tick of ``period`` (s): towards ``depth``
    (m) at ``speed`` (m/s) while the reflex is active, back to 0 at
    ``rise_speed`` (m/s) after it."""
    goal = depth if active else 0.0
    rate = (speed if goal > drop else rise_speed) * period
    drop += min(max(goal - drop, -rate), rate)
    return 0.0 if abs(drop) < 1e-12 else drop


crouch_drop = compiled(crouch_drop)


def crouch_step(drop: float, active: bool, config, period: float) -> float:
    """crouch_drop with the reflex.crouch section ``config``."""
    return crouch_drop(drop, active, config.depth, config.speed, config.rise_speed, period)
