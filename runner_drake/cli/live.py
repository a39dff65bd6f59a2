"""``runner-drake live``: the robot in the browser, pushed by the user."""

from __future__ import annotations

from .scenarios import _scenario


def cmd_live(args) -> int:
    from ..live import run_live
    return run_live(_scenario(args), port=args.port, sim_time=args.sim_time)
