"""LateralPush: the lateral impact as an externally applied spatial force."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import BasicVector, LeafSystem

from ..config import PushConfig
from ..errors import ConfigError
from ..frames import FORWARD_AXIS, LATERAL_AXIS


def push_direction_world(direction_deg: float) -> np.ndarray:
    """Unit horizontal direction in world: 0 deg = the robot's right (the
    paper's +x lateral, world -y for a robot heading along +x), 90 = forward."""
    a = math.radians(direction_deg)
    return math.cos(a) * LATERAL_AXIS + math.sin(a) * FORWARD_AXIS


def cog_in_body(plant, body) -> np.ndarray:
    """The centre of mass of ``body``'s model instance at the joint-zero
    (standing) posture, in ``body``'s frame (m)."""
    ctx = plant.CreateDefaultContext()
    p_WCoG = plant.CalcCenterOfMassPositionInWorld(ctx, [body.model_instance()])
    X_WB = plant.EvalBodyPoseInWorld(ctx, body)
    return X_WB.inverse().multiply(p_WCoG)


def body_box(plant, scene_graph, body) -> tuple:
    """(centre (3, m), half extents (3, m)) in ``body``'s frame of its box
    collision geometry; a ConfigError naming push.point if it has none."""
    from pydrake.geometry import Box
    inspector = scene_graph.model_inspector()
    for gid in plant.GetCollisionGeometriesForBody(body):
        shape = inspector.GetShape(gid)
        if isinstance(shape, Box):
            X_BG = inspector.GetPoseInFrame(gid)
            if not X_BG.rotation().IsExactlyIdentity():
                continue
            return (np.asarray(X_BG.translation(), float),
                    np.array([shape.width(), shape.depth(), shape.height()]) / 2.0)
    raise ConfigError(f"push.point = 'side' needs a box collision geometry on push.body = "
                      f"{body.name()!r} (its side face is where the push lands)")


def application_point(plant, body, point: str, height: float = 0.0,
                      scene_graph=None) -> np.ndarray:
    """The push's point in ``body``'s frame (m), before push.offset:
    ``point = 'cog'`` the robot's standing CoG (:func:`cog_in_body`),
    ``'body_com'`` the body's own centre of mass, ``'side'`` the CoG moved
    ``height`` up (body z) and onto the body box's left face (+y); the push
    lands on the face it enters (:func:`side_point`). A height beyond the
    face is a ConfigError naming push.height."""
    if point == "body_com":
        return np.asarray(body.default_com(), float)
    p = cog_in_body(plant, body)
    if point != "side":
        return p
    centre, half = body_box(plant, scene_graph, body)
    z = p[2] + height
    top, bottom = centre[2] + half[2], centre[2] - half[2]
    if not bottom - 1e-9 <= z <= top + 1e-9:
        raise ConfigError(
            f"push.height = {height:g} m puts the push off {body.name()!r}'s side face: "
            f"must be in [{bottom - p[2]:.4f}, {top - p[2]:.4f}] m above the standing CoG")
    return np.array([p[0], centre[1] + half[1], min(max(z, bottom), top)])


def side_point(p_left_B: np.ndarray, force_W: np.ndarray) -> np.ndarray:
    """A ``side`` push's point for the force ``force_W`` (N, world): the
    face it enters, the left face (``p_left_B``, +y) for a push towards the
    robot's right, the mirror (-y) for one towards its left."""
    lateral = float(LATERAL_AXIS @ np.asarray(force_W, float))
    return p_left_B if lateral >= 0.0 else p_left_B * np.array([1.0, -1.0, 1.0])


#: The period of an event that fires once (s).
_ONCE = 1e9


class LateralPush(LeafSystem):
    """A constant horizontal force on one body for a time window.

    Parameters (PushConfig): magnitude (N), start (s), duration (s),
    direction_deg (0 = the robot's right), body (default the torso), point
    (``cog``: the robot's standing centre of gravity, fixed in the body, the
    paper's "on the CoG point"; ``body_com``: the body's own CoM; ``side``:
    on the body box's side face the push enters, ``height`` (m) above the
    standing CoG: a kick or a collision, with a moment arm) and offset from
    that point (m, body frame; default 0). ``scene_graph`` (the plant's) is
    needed for ``side`` only.

    State: the applied force, switched by two timed events, so the outputs
    are state ports that cost no Python per plant step. The switches fall
    on the discrete plant's own step times (``start`` and ``start +
    duration`` rounded to the plant's step h, each computed as k h as Drake
    computes the plant's sample times), so that no switch splits a step of
    the block diagram's continuous state and the order is the same whatever
    the rounding of the times: the plant's step from t is an unrestricted
    update computed from the same context as a switch at t, so the steps
    from ``start + h`` to ``start + duration``, ``duration / h`` of them,
    feel the force (tested). A continuous plant (h = 0) is switched at
    ``start`` and ``start + duration``. The ``force`` log at t shows the
    force the plant's step from t reads.

    :meth:`apply` sets the force from outside the simulation (a push armed
    while the simulation runs, between two AdvanceTo calls). The timed
    push's force is a numeric parameter of the Context (:meth:`set_force`),
    so one diagram, simulated up to the push once, serves pushes of any
    magnitude and direction (simulate's ``reuse_prefix``).

    Outputs:
        spatial_forces (abstract list of ExternallyAppliedSpatialForce): to
            the plant's applied_spatial_force input.
        force (3, N, world): the applied force, zero outside the window.
    """

    def __init__(self, plant, config: PushConfig, scene_graph=None):
        super().__init__()
        self.config = config
        body = plant.GetBodyByName(config.body)
        self.body_index = body.index()
        self.side = config.point == "side"
        self.p_BoBq_B = (application_point(plant, body, config.point, config.height,
                                           scene_graph)
                         + np.asarray(config.offset)).copy()
        self.force_W = config.magnitude * push_direction_world(config.direction_deg)
        if not config.enabled:
            self.force_W = np.zeros(3)
        t0, t1 = config.start, config.start + config.duration
        h = plant.time_step()
        # One event each, on the plant's step grid (a period far longer than
        # any run, so each fires once).
        self.switch_times = (round(t0 / h) * h, round(t1 / h) * h) if h > 0 else (t0, t1)
        self._spatial_index = self.DeclareAbstractState(Value(self._spatial(np.zeros(3))))
        self._force_index = self.DeclareDiscreteState(3)
        self._timed_force = self.DeclareNumericParameter(BasicVector(self.force_W))
        self.DeclareStateOutputPort("spatial_forces", self._spatial_index)
        self.DeclareStateOutputPort("force", self._force_index)
        if config.enabled:
            for t_switch in self.switch_times:
                self.DeclarePeriodicUnrestrictedUpdateEvent(_ONCE, t_switch, self._switch)

    def apply(self, context, force_W) -> None:
        """Sets the applied force (N, world) in the root ``context`` until
        the next switch: for a push armed at run time (runner_drake.live),
        the caller advances to the push's end and sets it back to zero.
        The plant's step from the context's time is the first to feel it."""
        ctx = self.GetMyMutableContextFromRoot(context)
        f_W = np.asarray(force_W, float)
        ctx.get_mutable_abstract_state(self._spatial_index).set_value(self._spatial(f_W))
        ctx.get_mutable_discrete_state(self._force_index).SetFromVector(f_W)

    def set_force(self, context, force_W) -> None:
        """Sets the timed push's force (N, world) in the root ``context``,
        before the push starts."""
        self.GetMyMutableContextFromRoot(context).get_mutable_numeric_parameter(
            self._timed_force).SetFromVector(np.asarray(force_W, float))

    def point(self, force_W) -> np.ndarray:
        """Where the force ``force_W`` (N, world) acts, in the body's frame (m)."""
        return side_point(self.p_BoBq_B, force_W) if self.side else self.p_BoBq_B

    def _spatial(self, f_W) -> list:
        f = ExternallyAppliedSpatialForce()
        f.body_index = self.body_index
        f.p_BoBq_B = self.point(f_W)
        f.F_Bq_W = SpatialForce(np.zeros(3), np.asarray(f_W, float))
        return [f]

    def _switch(self, context, state):
        on = context.get_time() < self.switch_times[1]
        f_W = (context.get_numeric_parameter(self._timed_force).get_value().copy() if on
               else np.zeros(3))
        state.get_mutable_abstract_state(self._spatial_index).set_value(self._spatial(f_W))
        state.get_mutable_discrete_state(self._force_index).SetFromVector(f_W)
