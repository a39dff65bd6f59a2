"""The plant: Runner from ``models/runner.urdf`` on a rigid hydroelastic ground.

:func:`add_runner` adds the robot and the ground to a builder;
:class:`RunnerGeometry` reads every controller quantity that depends on
geometry or mass from the finalized plant, so the URDF stays the only home of
those facts.
"""

from __future__ import annotations

import logging
import os
from xml.etree import ElementTree
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import (
    AddRigidHydroelasticProperties,
    Box,
    HalfSpace,
    ProximityProperties,
    RoleAssign,
    Sphere,
)
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction

from ..config import ConfigError, Scenario
from ..frames import LEGS

class _NoDeformableHalfSpaceWarning(logging.Filter):
    """Drake warns that a half-space takes no part in *deformable* contact.
    Runner has no deformable bodies, so that one message is dropped."""

    def filter(self, record):
        return "half spaces are not currently supported for deformable" not in record.getMessage()


logging.getLogger("drake").addFilter(_NoDeformableHalfSpaceWarning())

#: The joint kinds of each leg, in the URDF's actuator order.
JOINT_KINDS = ("lm", "hip", "knee")


def add_runner(builder, scenario=None, *, world: bool = True):
    """Adds the MultibodyPlant (Runner + ground) and its SceneGraph, as the
    scenario's ``plant_config``, ``robot`` and ``ground`` say (default: a
    default Scenario).

    ``world``: the world as the scenario makes it (payload, effort scale,
    tilted or rough ground); ``False``: the robot as its controller knows it,
    the URDF's on flat ground (the controller's model; :func:`make_runner`).

    Returns (plant, scene_graph, model_instance). The plant is finalized. A
    model file Drake cannot parse is a ConfigError naming robot.urdf.
    """
    scenario = scenario if scenario is not None else Scenario()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    path = scenario.robot.urdf_path
    if not path.is_file():
        raise ConfigError(f"robot.urdf = {str(path)!r} does not exist")
    try:
        (model,) = Parser(plant).AddModels(str(path))
    except (RuntimeError, ValueError) as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ConfigError(f"robot.urdf = {str(path)!r}: Drake cannot load it: {first}") \
            from None
    check_model(plant, model, path)
    set_robot_friction(plant, scene_graph, model, scenario.ground.friction)
    if world:
        _add_world(plant, model, scenario)
    else:
        _add_ground(plant, scenario.ground.friction)
    if scenario.robot.foot_mesh_resolution > 0:
        _set_foot_mesh_resolution(plant, scene_graph, model,
                                  scenario.robot.foot_mesh_resolution)
    plant.Finalize()
    if not scenario.robot.leg_collisions:
        _exclude_self_collisions(plant, scene_graph, model)
    return plant, scene_graph, model


def combined_friction(mu_a: float, mu_b: float) -> float:
    """The Coulomb coefficient Drake uses between two geometries of
    coefficients ``mu_a`` and ``mu_b``: 2 mu_a mu_b / (mu_a + mu_b) (static
    and dynamic each, point and hydroelastic contact alike)."""
    return 2.0 * mu_a * mu_b / (mu_a + mu_b) if mu_a + mu_b > 0 else 0.0


def set_robot_friction(plant, scene_graph, model, friction: float) -> None:
    """Gives every collision geometry of the robot the Coulomb coefficient
    ``friction`` (static = dynamic), replacing what the URDF says. The
    ground carries the same coefficient (:func:`_add_ground`), so by
    :func:`combined_friction` a foot meets the ground at exactly
    ``ground.friction``: the scenario is the one home of that number."""
    inspector = scene_graph.model_inspector()
    for i in plant.GetBodyIndices(model):
        for gid in plant.GetCollisionGeometriesForBody(plant.get_body(i)):
            props = ProximityProperties(inspector.GetProximityProperties(gid))
            value = CoulombFriction(friction, friction)
            if props.HasProperty("material", "coulomb_friction"):
                props.UpdateProperty("material", "coulomb_friction", value)
            else:
                props.AddProperty("material", "coulomb_friction", value)
            scene_graph.AssignRole(plant.get_source_id(), gid, props, RoleAssign.kReplace)


def _exclude_self_collisions(plant, scene_graph, model) -> None:
    """No contact between any two of the robot's own geometries (the legs
    pass through each other); contact with the ground is unchanged."""
    from pydrake.geometry import CollisionFilterDeclaration
    bodies = [plant.get_body(i) for i in plant.GetBodyIndices(model)]
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(plant.CollectRegisteredGeometries(bodies)))


def check_model(plant, model, path) -> None:
    """Fails fast on a model the controller cannot drive: a negative or
    non-finite mass, or a leg joint or actuator missing (Drake itself only
    warns about a bad mass and then replaces it with 1 kg)."""
    root = ElementTree.parse(str(path)).getroot()
    for link in root.iter("link"):
        mass = link.find("inertial/mass")
        if mass is None:
            continue
        try:
            m = float(mass.get("value"))
        except (TypeError, ValueError):
            m = float("nan")
        name = link.get("name")
        if not np.isfinite(m) or m <= 0:
            raise ConfigError(
                f"{path}: link {name!r} has mass {mass.get('value')} kg: the mass "
                "must be finite and > 0")
        body_mass = plant.GetBodyByName(name, model).default_mass()
        if not np.isclose(body_mass, m):
            raise ConfigError(
                f"{path}: link {name!r}: Drake read mass {body_mass:g} kg where "
                f"the URDF says {m:g} kg (is its inertia physically valid?)")
    for leg in LEGS:
        for kind in JOINT_KINDS:
            name = f"{leg}_{kind}_joint"
            if not plant.HasJointNamed(name, model):
                raise ConfigError(f"{path}: joint {name!r} is missing")
            if not plant.HasJointActuatorNamed(f"{leg}_{kind}_actuator", model):
                raise ConfigError(
                    f"{path}: actuator {leg}_{kind}_actuator is missing (a URDF "
                    "actuator needs a SimpleTransmission and effort > 0)")


def _add_ground(plant, friction: float, X_WG=None) -> None:
    """A rigid hydroelastic half-space at z = 0 of the ground frame ``X_WG``
    (default the world's) of Coulomb coefficient ``friction`` (the robot's
    geometries carry the same, :func:`set_robot_friction`), and a visual box
    (Meshcat does not draw half-spaces)."""
    X_WG = X_WG if X_WG is not None else RigidTransform()
    props = ProximityProperties()
    AddRigidHydroelasticProperties(props)
    props.AddProperty("material", "coulomb_friction",
                      CoulombFriction(friction, friction))
    world = plant.world_body()
    plant.RegisterCollisionGeometry(world, X_WG, HalfSpace(), "ground_collision", props)
    plant.RegisterVisualGeometry(
        world, X_WG.multiply(RigidTransform([0.0, 0.0, -0.0101])), Box(60.0, 12.0, 0.02),
        "ground_visual", np.array([0.55, 0.6, 0.55, 1.0]))


def differs_from_model(scenario) -> bool:
    """Whether the world differs from the controller's model of it."""
    r, g = scenario.robot, scenario.ground
    return r.payload_mass > 0 or r.effort_scale != 1.0 or g.slope_deg != 0 or g.roughness > 0


def ground_frame(scenario) -> RigidTransform:
    """The ground's frame in world: tilted by ground.slope_deg about the
    walking direction (x), through the origin."""
    from pydrake.math import RotationMatrix
    return RigidTransform(RotationMatrix.MakeXRotation(np.radians(scenario.ground.slope_deg)),
                          np.zeros(3))


def start_pose(scenario, geometry) -> RigidTransform:
    """The torso's pose at t = 0: standing on the ground (tilted with it),
    above the rough ground's highest tile."""
    X_WG = ground_frame(scenario)
    lift = scenario.ground.roughness + (0.002 if scenario.ground.roughness > 0 else 0.0)
    return X_WG.multiply(RigidTransform([0.0, 0.0, geometry.standing_height + lift]))


def _add_world(plant, model, scenario) -> None:
    """The world of the scenario: the ground (tilted, rough), the payload
    and the actuators' effort limits."""
    from pydrake.multibody.tree import SpatialInertia
    robot, ground = scenario.robot, scenario.ground
    X_WG = ground_frame(scenario)
    _add_ground(plant, ground.friction, X_WG)
    if ground.roughness > 0:
        _add_tiles(plant, ground, X_WG)
    if robot.payload_mass > 0:
        size = (0.2, 0.2, 0.05)
        payload = plant.AddRigidBody("payload", model, SpatialInertia.SolidBoxWithMass(
            robot.payload_mass, *size))
        plant.WeldFrames(plant.GetBodyByName("torso", model).body_frame(),
                         payload.body_frame(), RigidTransform(robot.payload_offset))
        plant.RegisterVisualGeometry(payload, RigidTransform(), Box(*size), "payload_visual",
                                     np.array([0.8, 0.5, 0.2, 1.0]))
    if robot.effort_scale != 1.0:
        for i in plant.GetJointActuatorIndices():     # (per model: empty before Finalize)
            actuator = plant.get_mutable_joint_actuator(i)
            actuator.set_effort_limit(actuator.effort_limit() * robot.effort_scale)


#: The rough ground's extent (m) in the ground frame: (x range, y range),
#: the robot's path (a 10 s trot covers 2 m).
TILE_FIELD = ((-0.5, 3.5), (-1.0, 1.0))


def tile_heights(ground) -> np.ndarray:
    """The rough ground's tile top heights (m), [x index, y index], seeded."""
    nx, ny = (int(round((b - a) / ground.tile_size)) for a, b in TILE_FIELD)
    return np.random.default_rng(ground.seed).uniform(0.0, ground.roughness, (nx, ny))


def tile_mesh(ground):
    """(vertices (n, 3), triangles (m, 3)) of the rough ground's surface in
    the ground frame: each tile's flat top and the step faces between tiles
    and at the field's edge down to z = 0, facing outward."""
    h = tile_heights(ground)
    (x0, _), (y0, _) = TILE_FIELD
    s = ground.tile_size
    nx, ny = h.shape
    verts, tris = [], []

    def quad(a, b, c, d):            # counter-clockwise seen from outside
        k = len(verts)
        verts.extend([a, b, c, d])
        tris.extend([(k, k + 1, k + 2), (k, k + 2, k + 3)])

    def height(i, j):
        return h[i, j] if 0 <= i < nx and 0 <= j < ny else 0.0

    for i in range(nx):
        for j in range(ny):
            xa, xb, ya, yb, z = x0 + i * s, x0 + (i + 1) * s, y0 + j * s, y0 + (j + 1) * s, h[i, j]
            quad((xa, ya, z), (xb, ya, z), (xb, yb, z), (xa, yb, z))
            # The step to the +x and the +y neighbour (or to the ground at
            # the edge), facing the lower side; the -x / -y edges of the
            # field as well.
            zx = height(i + 1, j)
            if zx < z:
                quad((xb, ya, zx), (xb, yb, zx), (xb, yb, z), (xb, ya, z))
            elif zx > z:
                quad((xb, yb, z), (xb, ya, z), (xb, ya, zx), (xb, yb, zx))
            zy = height(i, j + 1)
            if zy < z:
                quad((xb, yb, zy), (xa, yb, zy), (xa, yb, z), (xb, yb, z))
            elif zy > z:
                quad((xa, yb, z), (xb, yb, z), (xb, yb, zy), (xa, yb, zy))
            if i == 0 and z > 0:
                quad((xa, yb, 0.0), (xa, ya, 0.0), (xa, ya, z), (xa, yb, z))
            if j == 0 and z > 0:
                quad((xa, ya, 0.0), (xb, ya, 0.0), (xb, ya, z), (xa, ya, z))
    return np.array(verts, float), np.array(tris, int)


def _tile_obj(ground) -> str:
    """The rough ground's surface as an OBJ file (written once per field, in
    the temporary directory) for Drake's Mesh."""
    import hashlib
    import tempfile
    from pathlib import Path
    key = hashlib.sha1(repr((ground.roughness, ground.tile_size, ground.seed,
                             TILE_FIELD)).encode()).hexdigest()[:16]
    path = Path(tempfile.gettempdir()) / "runner_drake_ground" / f"tiles_{key}.obj"
    if not path.exists():
        verts, tris = tile_mesh(ground)
        path.parent.mkdir(parents=True, exist_ok=True)
        lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in verts]
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in tris]
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text("\n".join(lines) + "\n")
        tmp.replace(path)
    return str(path)


def _add_tiles(plant, ground, X_WG) -> None:
    """Flat rigid tiles, tops uniformly in [0, roughness] above the ground,
    over TILE_FIELD (seeded): one rigid hydroelastic surface mesh (Drake 1.51
    crashed copying its geometry engine with a few hundred separate boxes)."""
    from pydrake.geometry import Mesh
    props = ProximityProperties()
    AddRigidHydroelasticProperties(props)
    props.AddProperty("material", "coulomb_friction",
                      CoulombFriction(ground.friction, ground.friction))
    mesh = Mesh(_tile_obj(ground))
    world = plant.world_body()
    plant.RegisterCollisionGeometry(world, X_WG, mesh, "rough_ground_collision", props)
    plant.RegisterVisualGeometry(world, X_WG, mesh, "rough_ground_visual",
                                 np.array([0.6, 0.62, 0.55, 1.0]))


def _set_foot_mesh_resolution(plant, scene_graph, model, hint: float) -> None:
    inspector = scene_graph.model_inspector()
    for leg in LEGS:
        body = plant.GetBodyByName(f"{leg}_foot", model)
        for gid in plant.GetCollisionGeometriesForBody(body):
            props = ProximityProperties(inspector.GetProximityProperties(gid))
            props.UpdateProperty("hydroelastic", "resolution_hint", hint)
            scene_graph.AssignRole(plant.get_source_id(), gid, props,
                                   RoleAssign.kReplace)


@dataclass
class LegGeometry:
    """One leg's geometry at the joint-zero (standing) posture, SI units."""
    name: str
    hip_in_torso: np.ndarray      # LM/hip joint position in the torso frame (m)
    thigh_length: float           # l_h (m)
    shank_length: float           # l_k (m)
    thigh_angle: float            # theta: thigh angle from vertical (rad)
    shank_angle: float            # gamma: shank angle from vertical (rad)
    hip_to_foot: float            # d: vertical hip-to-foot-centre distance (m)
    foot_radius: float            # (m)
    lm_limits: tuple              # the lateral joint's travel as foot offset (m, + left)
    hip_limits: tuple
    knee_limits: tuple
    knee_sign: float = 1.0        # Eq. 14's sign (robots/: +1 knee behind the hip)
    linkage_ratio: float = 1.0    # Eq. 1: foot offset per unit lateral command
    lateral_kind: str = "prismatic"   # the lateral joint: 'prismatic' or 'revolute'
    lateral_height: float = 0.0   # revolute: foot centre below its axis, standing (m)
    lateral_offset: float = 0.0   # revolute: foot centre's y from its axis (m, + left)

    @property
    def lateral_code(self) -> float:
        """lateral_kind as the compiled rules take it: 0 slide, 1 abduction
        (core/joints.py lateral_offset)."""
        return 1.0 if self.lateral_kind == "revolute" else 0.0

    def lateral_foot_offset(self, q):
        """The foot's lateral displacement (m, positive left) for the lateral
        joint's position ``q`` (m or rad; core/joints.py lateral_offset)."""
        from ..core.joints import lateral_offsets
        return lateral_offsets(self.lateral_code, self.lateral_height, self.lateral_offset,
                               np.ascontiguousarray(q, dtype=float))


@dataclass
class RunnerGeometry:
    """Geometry and mass read from the finalized plant (never retyped)."""
    legs: dict = field(default_factory=dict)      # name -> LegGeometry
    total_mass: float = 0.0                       # kg
    torso_mass: float = 0.0                       # kg
    torso_size: np.ndarray = None                 # box size (m)
    standing_height: float = 0.0                  # torso origin height standing (m)
    standing_com_height: float = 0.0              # CoM height standing (m)
    hip_to_foot: float = 0.0                      # d, mean over legs (m)
    roll_inertia: float = 0.0               # whole-body roll inertia about CoM (kg m^2)

    @staticmethod
    def from_plant(plant, scene_graph, model, robot: str = "runner") -> "RunnerGeometry":
        """``robot``: the robot.model whose description gives what the
        URDF cannot (robots/description.py)."""
        from ..core.joints import lateral_offset
        from ..robots import description
        desc = description(robot)
        ctx = plant.CreateDefaultContext()
        torso = plant.GetBodyByName("torso", model)
        F = torso.body_frame()
        geo = RunnerGeometry()
        inspector = scene_graph.model_inspector()
        for leg in LEGS:
            lm = plant.GetJointByName(f"{leg}_lm_joint", model)
            hip = plant.GetJointByName(f"{leg}_hip_joint", model)
            knee = plant.GetJointByName(f"{leg}_knee_joint", model)
            foot = plant.GetBodyByName(f"{leg}_foot", model)
            p_hip = plant.CalcRelativeTransform(
                ctx, F, hip.frame_on_child()).translation()
            p_knee = plant.CalcRelativeTransform(
                ctx, F, knee.frame_on_child()).translation()
            p_foot = plant.CalcRelativeTransform(
                ctx, F, foot.body_frame()).translation()
            thigh = p_knee - p_hip
            shank = p_foot - p_knee
            if abs(p_foot[0] - p_hip[0]) > 1e-3 or abs(p_foot[1] - p_hip[1]) > 1e-3:
                raise ConfigError(
                    f"{leg}: the URDF's joint-zero posture must put the foot "
                    "directly below the hip (the CPG maps hip = 0 to a "
                    "vertical leg)")
            l_h = float(np.linalg.norm(thigh))
            l_k = float(np.linalg.norm(shank))
            lo, hi = lm.position_lower_limits()[0], lm.position_upper_limits()[0]
            kind, height, offset = _lateral_joint(plant, ctx, F, lm, foot, leg)
            if kind == "revolute":
                lo, hi = (lateral_offset(1.0, height, offset, v) for v in (lo, hi))
            geo.legs[leg] = LegGeometry(
                name=leg,
                hip_in_torso=p_hip,
                thigh_length=l_h,
                shank_length=l_k,
                thigh_angle=float(np.arctan2(abs(thigh[0]), -thigh[2])),
                shank_angle=float(np.arctan2(abs(shank[0]), -shank[2])),
                hip_to_foot=float(p_hip[2] - p_foot[2]),
                foot_radius=_foot_radius(plant, inspector, foot),
                lm_limits=(float(lo), float(hi)),
                hip_limits=(hip.position_lower_limits()[0],
                            hip.position_upper_limits()[0]),
                knee_limits=(knee.position_lower_limits()[0],
                             knee.position_upper_limits()[0]),
                knee_sign=float(desc.knee_sign[leg]),
                linkage_ratio=float(desc.linkage_ratio[leg]),
                lateral_kind=kind, lateral_height=height, lateral_offset=offset,
            )
        geo.total_mass = float(plant.CalcTotalMass(ctx, [model]))
        geo.torso_mass = float(torso.default_mass())
        geo.torso_size = _torso_box(plant, inspector, torso)
        leg0 = geo.legs[LEGS[0]]
        geo.hip_to_foot = float(np.mean([g.hip_to_foot for g in geo.legs.values()]))
        # Torso origin height when standing on the feet at joint zero.
        geo.standing_height = float(
            leg0.hip_to_foot + leg0.foot_radius - leg0.hip_in_torso[2])
        base_pose = RigidTransform([0.0, 0.0, geo.standing_height])
        plant.SetFreeBodyPose(ctx, torso, base_pose)
        geo.standing_com_height = float(
            plant.CalcCenterOfMassPositionInWorld(ctx, [model])[2])
        com = plant.CalcCenterOfMassPositionInWorld(ctx, [model])
        M = plant.CalcSpatialInertia(
            ctx, plant.world_frame(), plant.GetBodyIndices(model))
        I_com = M.Shift(com).CalcRotationalInertia().CopyToFullMatrix3()
        geo.roll_inertia = float(I_com[0, 0])
        return geo

    @property
    def lm_reach(self) -> dict:
        """Largest lateral foot displacement the LM joint travel allows (m)."""
        return {n: min(abs(g.lm_limits[0]), abs(g.lm_limits[1]))
                for n, g in self.legs.items()}

    @property
    def half_stance_width(self) -> float:
        """Lateral distance from the body centre line to the feet (m)."""
        return float(np.mean([abs(g.hip_in_torso[1]) for g in self.legs.values()]))


def _lateral_joint(plant, ctx, F, joint, foot, leg):
    """(kind, height, offset) of a leg's lateral joint: a prismatic slide
    along the torso's y (height and offset unused), or a revolute joint
    about the torso's x (hip abduction) with the foot centre ``height``
    below and ``offset`` beside (y) its axis at joint zero."""
    X_FJ = plant.CalcRelativeTransform(ctx, F, joint.frame_on_child())
    kind = joint.type_name()
    if kind == "prismatic":
        axis = X_FJ.rotation().multiply(joint.translation_axis())
        if not np.allclose(axis, [0.0, 1.0, 0.0], atol=1e-9):
            raise ConfigError(f"{joint.name()}: a prismatic lateral joint must move along "
                              f"the torso's +y, not {axis}")
        return kind, 0.0, 0.0
    if kind == "revolute":
        axis = X_FJ.rotation().multiply(joint.revolute_axis())
        if not np.allclose(axis, [1.0, 0.0, 0.0], atol=1e-9):
            raise ConfigError(f"{joint.name()}: a revolute lateral joint must turn about "
                              f"the torso's +x (hip abduction), not {axis}")
        p = plant.CalcRelativeTransform(ctx, F, foot.body_frame()).translation() \
            - X_FJ.translation()
        return kind, float(-p[2]), float(p[1])
    raise ConfigError(f"{joint.name()}: the lateral joint of leg {leg} must be prismatic "
                      f"or revolute, not {kind}")


def _foot_radius(plant, inspector, foot_body) -> float:
    for gid in plant.GetCollisionGeometriesForBody(foot_body):
        shape = inspector.GetShape(gid)
        if isinstance(shape, Sphere):
            return float(shape.radius())
    raise ConfigError(f"{foot_body.name()} must have a sphere collision geometry")


def _torso_box(plant, inspector, torso):
    for gid in plant.GetCollisionGeometriesForBody(torso):
        shape = inspector.GetShape(gid)
        if isinstance(shape, Box):
            return np.array([shape.width(), shape.depth(), shape.height()])
    raise ConfigError("the URDF's torso must have a box collision geometry")


@dataclass
class JointIndex:
    """Where each joint sits in the plant's q, v and in the desired-state input."""
    position: dict      # (leg, kind) -> index into the full q vector
    velocity: dict      # (leg, kind) -> index into the full v vector
    actuator: dict      # (leg, kind) -> index into the model's actuation / desired state
    num_actuators: int
    gains: dict         # (leg, kind) -> (kp, kd) of the in-plant PD

    @staticmethod
    def from_plant(plant, model) -> "JointIndex":
        pos, vel, act, gains = {}, {}, {}, {}
        actuated = plant.GetJointActuatorIndices(model)
        order = {int(a): k for k, a in enumerate(actuated)}
        for leg in LEGS:
            for kind in JOINT_KINDS:
                joint = plant.GetJointByName(f"{leg}_{kind}_joint", model)
                pos[(leg, kind)] = joint.position_start()
                vel[(leg, kind)] = joint.velocity_start()
                actuator = plant.GetJointActuatorByName(
                    f"{leg}_{kind}_actuator", model)
                act[(leg, kind)] = order[int(actuator.index())]
                g = actuator.get_controller_gains()
                gains[(leg, kind)] = (g.p, g.d)
        return JointIndex(pos, vel, act, len(actuated), gains)


def make_runner(builder, scenario=None, *, world: bool = True):
    """:func:`add_runner` plus the geometry and joint index read from it."""
    plant, scene_graph, model = add_runner(builder, scenario, world=world)
    scenario = scenario if scenario is not None else Scenario()
    geometry = RunnerGeometry.from_plant(plant, scene_graph, model, scenario.robot.model)
    index = JointIndex.from_plant(plant, model)
    return plant, scene_graph, model, geometry, index


@dataclass
class ControllerModel:
    """The robot as its controller knows it: the URDF's, on flat ground. When
    the world differs (a payload, an effort scale, a tilted or rough ground)
    this is a plant of its own, kept alive with the builder that made it;
    otherwise the world's plant itself."""
    plant: object
    model: object
    geometry: "RunnerGeometry"
    index: "JointIndex"
    builder: object = None


def controller_model(scenario, plant, model, geometry, index) -> ControllerModel:
    """The controller's model for the world plant ``plant`` (same joints, same
    state layout: the payload is welded)."""
    if not differs_from_model(scenario):
        return ControllerModel(plant, model, geometry, index)
    from pydrake.systems.framework import DiagramBuilder
    builder = DiagramBuilder()
    m_plant, _, m_model, m_geometry, m_index = make_runner(builder, scenario, world=False)
    assert m_plant.num_positions() == plant.num_positions()
    return ControllerModel(m_plant, m_model, m_geometry, m_index, builder)
