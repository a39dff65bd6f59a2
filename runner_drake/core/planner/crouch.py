"""The crouch (improved strategies): lower the body while stepping.

A lower CoM shortens the push's roll lever and raises the energy needed to
tip the body over its spread feet. The joint map turns the drop into hip
and knee offsets with the feet kept under the hips (joints.crouch_offsets).
"""

from __future__ import annotations


def crouch_step(drop: float, active: bool, config, period: float) -> float:
    """The body drop (m) after one tick of ``period`` (s): towards
    ``config.depth`` at ``config.speed`` (m/s) while the reflex is active,
    back to 0 at ``config.rise_speed`` (m/s) after it (config: the
    reflex.crouch section)."""
    depth = config.depth if active else 0.0
    rate = (config.speed if depth > drop else config.rise_speed) * period
    drop += min(max(depth - drop, -rate), rate)
    return 0.0 if abs(drop) < 1e-12 else drop
