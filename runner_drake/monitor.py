"""FallMonitor: ends the simulation when the robot falls."""

from __future__ import annotations

from pydrake.systems.framework import EventStatus, LeafSystem

from .metrics import fall_check


class FallMonitor(LeafSystem):
    """Checks for a fall every ``period`` seconds of simulated time (a
    periodic publish event: no Python at the plant's other steps).

    A fall is |roll| or |pitch| over ``angle_deg`` or the torso's lowest
    corner below ``clearance`` (metrics.fall_check); the first one is
    recorded in ``fall_time`` / ``fall_reason`` and, with ``stop``, ends the
    simulation (EventStatus.ReachedTermination, so AdvanceTo returns there).

    Input: state (nq + nv), the plant's state.
    ``progress(t)``, if given, is called at every check (progress bars).
    One monitor records one run: build a new diagram per simulation.
    """

    def __init__(self, plant, torso_body, half_size, angle_deg: float, clearance: float,
                 period: float, stop: bool = True, progress=None):
        super().__init__()
        self.iq = torso_body.floating_positions_start()
        self.half_size = half_size
        self.angle_deg = angle_deg
        self.clearance = clearance
        self.stop = stop
        self.progress = progress
        self.fall_time = None
        self.fall_reason = None
        n = plant.num_positions() + plant.num_velocities()
        self.state_port = self.DeclareVectorInputPort("state", n)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._check)

    def _check(self, context):
        x = self.state_port.Eval(context)
        iq = self.iq
        reason = fall_check(x[iq:iq + 4], x[iq + 4:iq + 7], self.half_size,
                            self.angle_deg, self.clearance)
        t = context.get_time()
        if reason and self.fall_time is None:
            self.fall_time, self.fall_reason = t, reason
        if self.progress is not None:
            self.progress(t)
        if reason and self.stop:
            return EventStatus.ReachedTermination(self, reason)
        return EventStatus.Succeeded()
