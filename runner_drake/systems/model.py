"""The plant: Runner from ``models/runner.urdf`` on a rigid hydroelastic ground.

:func:`add_runner` adds the robot and the ground to a builder;
:class:`RunnerGeometry` reads every controller quantity that depends on
geometry or mass from the finalized plant, so the URDF stays the only home of
those facts.
"""

from __future__ import annotations

import logging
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


def add_runner(builder, scenario=None):
    """Adds the MultibodyPlant (Runner + ground) and its SceneGraph, as the
    scenario's ``plant_config``, ``robot`` and ``ground`` say (default: a
    default Scenario).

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
    _add_ground(plant, scenario.ground.friction)
    if scenario.robot.foot_mesh_resolution > 0:
        _set_foot_mesh_resolution(plant, scene_graph, model,
                                  scenario.robot.foot_mesh_resolution)
    plant.Finalize()
    if not scenario.robot.leg_collisions:
        _exclude_self_collisions(plant, scene_graph, model)
    return plant, scene_graph, model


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


def _add_ground(plant, friction: float) -> None:
    """A rigid hydroelastic half-space at z = 0, and a visual box (Meshcat does
    not draw half-spaces)."""
    props = ProximityProperties()
    AddRigidHydroelasticProperties(props)
    props.AddProperty("material", "coulomb_friction",
                      CoulombFriction(friction, friction))
    world = plant.world_body()
    plant.RegisterCollisionGeometry(world, RigidTransform(), HalfSpace(),
                                    "ground_collision", props)
    plant.RegisterVisualGeometry(
        world, RigidTransform([0.0, 0.0, -0.0101]), Box(60.0, 12.0, 0.02),
        "ground_visual", np.array([0.55, 0.6, 0.55, 1.0]))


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
    lm_limits: tuple              # LM (prismatic) joint travel (m, positive = left)
    hip_limits: tuple
    knee_limits: tuple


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
    def from_plant(plant, scene_graph, model) -> "RunnerGeometry":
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
            geo.legs[leg] = LegGeometry(
                name=leg,
                hip_in_torso=p_hip,
                thigh_length=l_h,
                shank_length=l_k,
                thigh_angle=float(np.arctan2(abs(thigh[0]), -thigh[2])),
                shank_angle=float(np.arctan2(abs(shank[0]), -shank[2])),
                hip_to_foot=float(p_hip[2] - p_foot[2]),
                foot_radius=_foot_radius(plant, inspector, foot),
                lm_limits=(lm.position_lower_limits()[0],
                           lm.position_upper_limits()[0]),
                hip_limits=(hip.position_lower_limits()[0],
                            hip.position_upper_limits()[0]),
                knee_limits=(knee.position_lower_limits()[0],
                             knee.position_upper_limits()[0]),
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


def make_runner(builder, scenario=None):
    """:func:`add_runner` plus the geometry and joint index read from it."""
    plant, scene_graph, model = add_runner(builder, scenario)
    geometry = RunnerGeometry.from_plant(plant, scene_graph, model)
    index = JointIndex.from_plant(plant, model)
    return plant, scene_graph, model, geometry, index
