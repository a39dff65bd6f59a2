"""Runner in MuJoCo, built from ``models/runner.urdf`` at run time.

The URDF stays the one home of the robot: MuJoCo's own URDF import reads the
links, masses, inertias, joints, limits and damping; what that import leaves
out is added here from the Drake plant built from the same file (so that
both engines read one parse of the robot's actuators):

* a free joint on the torso (a plain URDF import welds the root link to the
  world) and no fusion of static bodies (it would merge the torso into the
  world and the feet into the shanks);
* an actuator per joint with Drake's in-plant PD, u = kp (q_d - q) + kd (v_d -
  v) clamped to the effort limit (``drake:controller_gains``, the URDF's
  effort times ``robot.effort_scale``): a MuJoCo position actuator with
  ``kv`` = kd, its control q_d + (kd / kp) v_d, its force range the limit;
* the rotor's reflected inertia, ``drake:rotor_inertia`` x
  ``drake:gear_ratio`` ^ 2, as the joint's armature (Drake's reflected
  inertia);
* Drake's collision filter groups (``drake:collision_filter_group``) as
  exclude pairs; ``robot.leg_collisions: false`` as contact bits that let
  the robot touch only the ground;
* the ground: a plane at z = 0 of the ground frame (tilted by
  ``ground.slope_deg``), the rough ground's tiles as boxes (the same seeded
  heights, systems.model.tile_heights), and the payload (a box body welded
  to the torso, no collision, as in Drake);
* friction: MuJoCo combines two geometries' coefficients by a mixing rule
  (the larger, by default) where Drake takes 2 m1 m2 / (m1 + m2); every
  robot geometry and the ground carry ``ground.friction``, so both rules
  give the foot exactly that coefficient (tests/test_mujoco.py reads it from
  the compiled model);
* the contact options of the scenario's ``mujoco`` section (cone, impratio,
  the contact's time constant and damping ratio, the integrator, the
  solver's tolerance) and
  MuJoCo's time step, the plant step ``plant_config.time_step`` over
  ``mujoco.substeps`` (the controller ticks at the plant step).

Contact differs in kind: MuJoCo's feet are point contacts of the 2 cm
spheres through its soft constraints, Drake's are compliant hydroelastic
spheres. docs/RESULTS.md ("Two engines") compares what that changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.etree import ElementTree

import numpy as np

from ..errors import ConfigError

#: The free joint's name in the MuJoCo model.
FREE_JOINT = "torso_free"
#: Contact bits (contype, conaffinity): robot geometries that touch one
#: another and the ground, robot geometries that touch only the ground, and
#: the ground.
_ROBOT_BITS, _ROBOT_GROUND_ONLY_BITS, _GROUND_BITS = (1, 1), (1, 0), (0, 1)


def import_mujoco():
    """The mujoco module, or a ConfigError that says how to install it."""
    try:
        import mujoco
    except ImportError:
        raise ConfigError(
            "simulation.engine = 'mujoco' needs the mujoco package: "
            "pip install -e \".[mujoco]\"") from None
    return mujoco


@dataclass
class MujocoRobot:
    """The compiled MuJoCo model and where each part of Drake's state and
    actuation sits in it.

    ``q_rows``/``v_rows``: for each of the Drake plant's one-dof joints (by
    name), its qpos and qvel address in MuJoCo (``drake_q``, ``drake_v``:
    the matching rows of Drake's state); ``actuator_of``: MuJoCo's actuator
    index for each of the Drake model's actuators, in Drake's actuation
    order; ``kd_over_kp``: kd / kp of each MuJoCo actuator (the shift that
    carries the velocity target); ``torso``: the torso's body id.
    """
    model: object
    torso: int
    free_q: int
    free_v: int
    q_rows: np.ndarray
    v_rows: np.ndarray
    drake_q: np.ndarray
    drake_v: np.ndarray
    actuator_of: np.ndarray
    kd_over_kp: np.ndarray
    drake_iq: int
    drake_iv: int
    nq: int
    nv: int


def collision_filter_pairs(urdf_path) -> set:
    """Link pairs whose contact Drake's collision filter groups exclude:
    every pair within a group that ignores itself and across a group and
    each group it ignores."""
    def local(tag):
        return tag.rsplit("}", 1)[-1]

    root = ElementTree.parse(str(urdf_path)).getroot()
    groups, ignores = {}, {}
    for element in root.iter():
        if local(element.tag) != "collision_filter_group":
            continue
        name = element.get("name")
        groups[name] = [m.get("link") for m in element if local(m.tag) == "member"]
        ignores[name] = [g.get("name") for g in element
                         if local(g.tag) == "ignored_collision_filter_group"]
    pairs = set()
    for name, ignored in ignores.items():
        for other in ignored:
            for a in groups.get(name, []):
                for b in groups.get(other, []):
                    if a != b:
                        pairs.add(tuple(sorted((a, b))))
    return pairs


def _actuators(plant, model):
    """[(joint name, kp, kd, effort limit, reflected inertia)] of the Drake
    model's actuators, in its actuation order."""
    from pydrake.multibody.tree import JointActuatorIndex
    out = []
    for i in plant.GetJointActuatorIndices(model):
        actuator = plant.get_joint_actuator(JointActuatorIndex(int(i)))
        gains = actuator.get_controller_gains()
        reflected = actuator.default_rotor_inertia() * actuator.default_gear_ratio() ** 2
        out.append((actuator.joint().name(), gains.p, gains.d, actuator.effort_limit(),
                    reflected))
    return out


def _ground_quaternion(slope_deg: float) -> list:
    """The ground frame's orientation (w, x, y, z): tilted about x by the slope."""
    half = math.radians(slope_deg) / 2.0
    return [math.cos(half), math.sin(half), 0.0, 0.0]


def build_mujoco_robot(scenario, plant, model) -> MujocoRobot:
    """The MuJoCo model of ``scenario``'s world (module docstring), with
    the Drake world plant ``plant`` (finalized; its model instance
    ``model``) giving the actuators and the state layout to map to."""
    mujoco = import_mujoco()
    path = scenario.robot.urdf_path
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as e:       # MuJoCo's parse errors are plain exceptions
        raise ConfigError(f"robot.urdf = {str(path)!r}: MuJoCo cannot load it: "
                          f"{str(e).strip().splitlines()[0]}") from None
    spec.compiler.fusestatic = False
    torso = spec.body("torso")
    free = torso.add_freejoint()
    free.name = FREE_JOINT
    # The IMU at the torso origin, as Drake's Accelerometer and Gyroscope.
    imu = torso.add_site()
    imu.name = "imu"
    for sensor_type, name in ((mujoco.mjtSensor.mjSENS_ACCELEROMETER, "imu_accelerometer"),
                              (mujoco.mjtSensor.mjSENS_GYRO, "imu_gyro")):
        sensor = spec.add_sensor()
        sensor.name = name
        sensor.type = sensor_type
        sensor.objtype = mujoco.mjtObj.mjOBJ_SITE
        sensor.objname = "imu"

    friction = scenario.ground.friction
    robot_bits = _ROBOT_BITS if scenario.robot.leg_collisions else _ROBOT_GROUND_ONLY_BITS
    for geom in spec.geoms:
        geom.friction = [friction, 0.0, 0.0]
        geom.contype, geom.conaffinity = robot_bits
        geom.condim = 3
    if scenario.robot.leg_collisions:
        for a, b in sorted(collision_filter_pairs(path)):
            exclude = spec.add_exclude()
            exclude.bodyname1, exclude.bodyname2 = a, b

    # Actuators: Drake's PD, clamped at the effort limit; rotor inertia as armature.
    for name, kp, kd, limit, reflected in _actuators(plant, model):
        joint = spec.joint(name)
        joint.armature = reflected
        actuator = spec.add_actuator()
        actuator.name = f"{name}_pd"
        actuator.target = name
        actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
        actuator.set_to_position(kp=kp, kv=kd)
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.forcerange = [-limit, limit]

    # The world: ground, rough tiles, payload.
    ground = scenario.ground
    quat = _ground_quaternion(ground.slope_deg)
    plane = spec.worldbody.add_geom()
    plane.name = "ground"
    plane.type = mujoco.mjtGeom.mjGEOM_PLANE
    plane.size = [0.0, 0.0, 1.0]
    plane.quat = quat
    plane.friction = [friction, 0.0, 0.0]
    plane.contype, plane.conaffinity = _GROUND_BITS
    plane.condim = 3
    if ground.roughness > 0:
        _add_tiles(spec, mujoco, ground, quat, friction)
    robot = scenario.robot
    if robot.payload_mass > 0:
        size = np.array([0.2, 0.2, 0.05])
        payload = torso.add_body()
        payload.name = "payload"
        payload.pos = list(robot.payload_offset)
        payload.mass = robot.payload_mass
        payload.inertia = list(robot.payload_mass / 12.0 * np.array(
            [size[1] ** 2 + size[2] ** 2, size[0] ** 2 + size[2] ** 2,
             size[0] ** 2 + size[1] ** 2]))
        payload.explicitinertial = True

    _set_options(spec, mujoco, scenario)
    try:
        m = spec.compile()
    except Exception as e:
        raise ConfigError(f"robot.urdf = {str(path)!r}: MuJoCo cannot compile it: "
                          f"{str(e).strip().splitlines()[0]}") from None
    return _index(m, mujoco, plant, model)


def _add_tiles(spec, mujoco, ground, quat, friction) -> None:
    """The rough ground's tiles (systems.model.tile_heights, TILE_FIELD):
    a box per tile from z = -0.05 m to its top, in the ground frame."""
    from ..systems.model import TILE_FIELD, tile_heights
    heights = tile_heights(ground)
    (x0, _), (y0, _) = TILE_FIELD
    s = ground.tile_size
    R = _rotation_x(ground.slope_deg)
    floor = 0.05
    for i in range(heights.shape[0]):
        for j in range(heights.shape[1]):
            top = heights[i, j]
            centre_G = np.array([x0 + (i + 0.5) * s, y0 + (j + 0.5) * s,
                                 (top - floor) / 2.0])
            tile = spec.worldbody.add_geom()
            tile.name = f"tile_{i}_{j}"
            tile.type = mujoco.mjtGeom.mjGEOM_BOX
            tile.size = [s / 2.0, s / 2.0, (top + floor) / 2.0]
            tile.pos = list(R @ centre_G)
            tile.quat = quat
            tile.friction = [friction, 0.0, 0.0]
            tile.contype, tile.conaffinity = _GROUND_BITS
            tile.condim = 3


def _rotation_x(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


_CONES = {"elliptic": "mjCONE_ELLIPTIC", "pyramidal": "mjCONE_PYRAMIDAL"}
_INTEGRATORS = {"implicitfast": "mjINT_IMPLICITFAST", "euler": "mjINT_EULER",
                "implicit": "mjINT_IMPLICIT", "rk4": "mjINT_RK4"}


def _set_options(spec, mujoco, scenario) -> None:
    cfg = scenario.mujoco
    option = spec.option
    option.timestep = scenario.plant_config.time_step / cfg.substeps
    option.gravity = [0.0, 0.0, -9.81]
    option.cone = getattr(mujoco.mjtCone, _CONES[cfg.cone])
    option.impratio = cfg.impratio
    option.integrator = getattr(mujoco.mjtIntegrator, _INTEGRATORS[cfg.integrator])
    option.noslip_iterations = cfg.noslip_iterations
    option.tolerance = cfg.solver_tolerance
    for geom in spec.geoms:
        geom.solref = [cfg.contact_timeconst, cfg.contact_dampratio]


def _index(m, mujoco, plant, model) -> MujocoRobot:
    """Where Drake's joints, actuators and free body sit in the MuJoCo model."""
    from pydrake.multibody.tree import JointIndex as DrakeJointIndex
    q_rows, v_rows, drake_q, drake_v = [], [], [], []
    for i in plant.GetJointIndices(model):
        joint = plant.get_joint(DrakeJointIndex(int(i)))
        if joint.num_positions() != 1:
            continue
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, joint.name())
        if jid < 0:
            raise ConfigError(f"robot.urdf: joint {joint.name()!r} is not in MuJoCo's "
                              "import of the model")
        q_rows.append(m.jnt_qposadr[jid])
        v_rows.append(m.jnt_dofadr[jid])
        drake_q.append(joint.position_start())
        drake_v.append(joint.velocity_start())
    actuator_of, ratio = [], np.zeros(m.nu)
    for name, kp, kd, _, _ in _actuators(plant, model):
        aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{name}_pd")
        actuator_of.append(aid)
        ratio[aid] = kd / kp if kp > 0 else 0.0
    free = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, FREE_JOINT)
    torso = plant.GetBodyByName("torso", model)
    return MujocoRobot(
        model=m, torso=mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso"),
        free_q=int(m.jnt_qposadr[free]), free_v=int(m.jnt_dofadr[free]),
        q_rows=np.array(q_rows, dtype=np.int64), v_rows=np.array(v_rows, dtype=np.int64),
        drake_q=np.array(drake_q, dtype=np.int64), drake_v=np.array(drake_v, dtype=np.int64),
        actuator_of=np.array(actuator_of, dtype=np.int64),
        kd_over_kp=ratio, drake_iq=torso.floating_positions_start(),
        drake_iv=torso.floating_velocities_start_in_v(), nq=plant.num_positions(),
        nv=plant.num_velocities())

