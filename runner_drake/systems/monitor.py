"""FallMonitor: records the first fall in the Context and ends the run there."""

from __future__ import annotations

import math

from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

import numpy as np

from ..metrics import fall_code, fall_reasons


class FallMonitor(LeafSystem):
    """Checks for a fall every ``period`` seconds of simulated time (a
    periodic unrestricted update: no Python at the plant's other steps).

    A fall is |roll| or |pitch| over ``angle_deg`` or the torso's lowest
    corner below ``clearance`` (metrics.fall_code, compiled). The first one is
    recorded in the monitor's state and, with ``stop``, ends the simulation
    (EventStatus.ReachedTermination, so AdvanceTo returns there). The record
    lives in the Context, so a diagram simulated twice from the same initial
    state reports the same fall: read it with :meth:`fall`. The check at time
    t reads the plant state the logs record at t: Drake computes the
    unrestricted updates of one time, the plant's step among them, from the
    same context (a discrete update would run after the plant's step and
    see the next state). Like every update, a check at t runs at the start
    of the step from t, so a run that ends at T was last checked at the
    period before T.

    Input: state (nq + nv), the plant's state.
    State (discrete, 2): [fall time (s; NaN: no fall), reason code (0: none;
        k: ``reasons[k - 1]``)].
    ``progress(t)``, if given, is called at every check (progress bars).
    """

    def __init__(self, plant, torso_body, half_size, angle_deg: float, clearance: float,
                 period: float, stop: bool = True, progress=None):
        super().__init__()
        self.iq = torso_body.floating_positions_start()
        self.half_size = np.ascontiguousarray(half_size, dtype=float)
        self.angle_deg = angle_deg
        self.clearance = clearance
        self.stop = stop
        self.progress = progress
        #: Every reason fall_check can give, in code order.
        self.reasons = fall_reasons(angle_deg)
        n = plant.num_positions() + plant.num_velocities()
        self.state_port = self.DeclareVectorInputPort("state", n)
        self.record_index = self.DeclareDiscreteState(BasicVector([math.nan, 0.0]))
        self.DeclareStateOutputPort("fall", self.record_index)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._check)

    def _check(self, context, state):
        x = self.state_port.Eval(context)
        iq = self.iq
        code = fall_code(x[iq:iq + 4], x[iq + 4:iq + 7], self.half_size,
                         float(self.angle_deg), float(self.clearance))
        reason = self.reasons[code - 1] if code else None
        t = context.get_time()
        record = context.get_discrete_state(self.record_index).get_value()
        if reason and not record[1]:
            state.get_mutable_discrete_state(self.record_index).SetFromVector(
                [t, self.reasons.index(reason) + 1.0])
        if self.progress is not None:
            self.progress(t)
        if reason and self.stop:
            return EventStatus.ReachedTermination(self, reason)
        return EventStatus.Succeeded()

    def fall(self, context) -> dict:
        """{"time": s or None, "reason": str or None} recorded in the root
        ``context`` of the diagram this monitor is in."""
        context = self.GetMyContextFromRoot(context)
        t, code = context.get_discrete_state(self.record_index).get_value()
        if not code:
            return {"time": None, "reason": None}
        return {"time": float(t), "reason": self.reasons[int(code) - 1]}
