"""LateralPush: the lateral impact as an externally applied spatial force."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem

from .config import PushConfig
from .frames import FORWARD_AXIS, LATERAL_AXIS


def push_direction_world(direction_deg: float) -> np.ndarray:
    """Unit horizontal direction in world: 0 deg = the robot's right (the
    paper's +x lateral, world -y for a robot heading along +x), 90 = forward."""
    a = math.radians(direction_deg)
    return math.cos(a) * LATERAL_AXIS + math.sin(a) * FORWARD_AXIS


class LateralPush(LeafSystem):
    """A constant horizontal force on one body for a time window.

    Parameters (PushConfig): magnitude (N), start (s), duration (s),
    direction_deg (0 = the robot's right), body (default the torso), offset
    of the application point from the body's CoM (m, body frame; default 0,
    i.e. at the torso CoM).

    Outputs:
        spatial_forces (abstract list of ExternallyAppliedSpatialForce): to
            the plant's applied_spatial_force input.
        force (3, N, world): the applied force, zero outside the window.
    """

    def __init__(self, plant, config: PushConfig):
        super().__init__()
        self.config = config
        body = plant.GetBodyByName(config.body)
        self.body_index = body.index()
        self.p_BoBq_B = (body.default_com() + np.asarray(config.offset)).copy()
        self.force_W = config.magnitude * push_direction_world(config.direction_deg)
        if not config.enabled:
            self.force_W = np.zeros(3)
        self.t0 = config.start
        self.t1 = config.start + config.duration
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: Value([ExternallyAppliedSpatialForce()]),
            self._calc_spatial, prerequisites_of_calc={self.time_ticket()})
        self.DeclareVectorOutputPort(
            "force", 3, self._calc_force, prerequisites_of_calc={self.time_ticket()})

    def force_at(self, t: float) -> np.ndarray:
        return self.force_W if self.t0 <= t < self.t1 else np.zeros(3)

    def _calc_spatial(self, context, output):
        f = ExternallyAppliedSpatialForce()
        f.body_index = self.body_index
        f.p_BoBq_B = self.p_BoBq_B
        f.F_Bq_W = SpatialForce(np.zeros(3), self.force_at(context.get_time()))
        output.set_value([f])

    def _calc_force(self, context, output):
        output.SetFromVector(self.force_at(context.get_time()))
