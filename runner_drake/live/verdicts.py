"""A live push's verdict from the logs since it began (``push_verdict``),
and the reflex's state read from the diagram (``reflex_state``)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .meter import PushRecord

#: A push not judged this long after it ends (s) is reported as not recovered.
VERDICT_WAIT = 6.0
#: How often a push's verdict is tried once it can be given (s, simulated).
JUDGE_PERIOD = 0.1


def _slice_logs(logs: dict, t0: float) -> dict:
    """The logs from time ``t0`` on."""
    out = {}
    for name, (t, data) in logs.items():
        keep = t >= t0 - 1e-9
        out[name] = (t[keep], data[..., keep])
    return out


def _side(direction_deg: float) -> str:
    """How the lines name a push direction: right (0 deg), left (180 deg)
    or the angle (0 = right, 90 = forward)."""
    d = direction_deg % 360.0
    if math.isclose(d, 0.0, abs_tol=1e-9) or math.isclose(d, 360.0, abs_tol=1e-9):
        return "right"
    if math.isclose(d, 180.0, abs_tol=1e-9):
        return "left"
    return f"{direction_deg:g} deg"


def felt_steps(start: float, end: float, h: float) -> int:
    """How many of the discrete plant's steps feel a force set at context
    time ``start`` and cleared at ``end``, both between two AdvanceTo
    calls: the steps at the times k h (as Drake computes the plant's sample
    times) with start <= k h < end. A step at ``start`` is computed after
    the force was set, a step at ``end`` after it was cleared (the step is
    the first update of the AdvanceTo that follows), and a step time a
    rounding past ``end`` (350 x 0.002 = 0.7000000000000001) is after it."""
    k = np.arange(math.floor(start / h) - 1, math.ceil(end / h) + 2)
    times = k * h
    return int(np.count_nonzero((times >= start) & (times < end)))


def push_verdict(built, logs, push: PushRecord, now: float):
    """(recovered, note) for ``push`` by the project's rule
    (metrics.recovery_verdict_at) on ``logs`` from the push on, judged at
    ``now`` (s); the robot has not fallen (the fall monitor says so)."""
    from ..metrics import recovery_verdict_at
    scenario = built.scenario
    pushed = dataclasses.replace(scenario, push=dataclasses.replace(
        scenario.push, enabled=True, start=push.start, magnitude=push.magnitude,
        duration=push.duration, direction_deg=push.direction_deg))
    judged = dataclasses.replace(built, scenario=pushed)
    return recovery_verdict_at(judged, _slice_logs(logs, push.start), now)


def reflex_state(built, context):
    """The trigger's reflex_state now: [active, direction, on time (s), off
    time (s)] (see core/trigger.py); None when the diagram has no reflex."""
    ctrl = built.systems["controller"]
    cctx = ctrl.GetMyContextFromRoot(context)
    if built.state_log is not None and "reflex_state" in built.state_log[1]:
        state = ctrl.GetOutputPort("controller_state").Eval(cctx)
        return np.asarray(state[built.state_log[1]["reflex_state"]], float)
    if ctrl.HasOutputPort("reflex_state"):
        return np.asarray(ctrl.GetOutputPort("reflex_state").Eval(cctx), float)
    return None


def _loggers(built):
    loggers = list(built.loggers.values())
    if built.state_log is not None:
        loggers.append(built.state_log[0])
    return loggers
