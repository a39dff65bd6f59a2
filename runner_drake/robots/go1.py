"""A Unitree Go1: its URDF from the ``example-robot-data`` package (MPL-2.0;
``pip install -e ".[robots]"``), rewritten at run time to the controller's
conventions, and the scenario defaults for its size.

The package's ``go1.urdf`` holds the robot's geometry and inertia (13.1 kg,
12 actuated joints). :func:`go1_urdf` writes a copy (once per package
version, under the temporary directory) in which

* names follow the controller's leg table: the trunk is ``torso``; per leg
  (``FL``/``FR``/``RR``/``RL`` become ``lf``/``rf``/``rh``/``lh``) the hip
  abduction is the lateral joint ``{leg}_lm_joint``, the thigh joint
  ``{leg}_hip_joint``, the calf joint ``{leg}_knee_joint``, each driven by
  ``{leg}_{kind}_actuator``; the foot body is ``{leg}_foot``;
* joint zero is the standing posture: the thigh joint's frame is turned by
  STANDING_THIGH and the calf's by STANDING_CALF (the foot then lies
  directly below the thigh joint), and the thigh's axis is reversed so that
  a positive hip angle swings the foot forward, as on Runner. Unitree's
  angles are therefore

      thigh = STANDING_THIGH - q_hip,   calf = STANDING_CALF + q_knee,
      hip abduction = q_lm,

  and the joint limits are the package's, moved the same way;
* each actuator carries Drake's in-plant PD (GAINS), its rotor inertia
  (the package's rotor link's, about the joint's axis: 1.118e-4 kg m^2)
  and gear ratio (GEAR_RATIO), so its reflected inertia I N^2 is Drake's;
  effort limits are the package's (23.7 N m hip and thigh, 35.55 N m calf);
* the feet's spheres (r = 0.02 m) are compliant hydroelastic with the
  properties of Runner's feet (FOOT_PROPERTIES); the trunk box, the
  thigh and calf boxes and the hip cylinders are point-contact geometry;
  the rotors' cylinders are dropped (they sit inside the hip and thigh
  geometry); each leg's bodies do not collide with each other or the trunk
  (one collision filter group per leg), legs collide with each other;
* the sensor links (cameras, ultrasound, laser frames: 1e-5 kg or less
  each) and the massless ``base`` root are dropped, and ``imu_link`` is
  kept as the IMU's mount; the visuals are the package's meshes, simplified
  once towards MESH_FACES triangles and written as OBJ beside the rewritten
  URDF (the package's COLLADA files hold 0.5 M triangles, 80 MB in every
  replay page; simplified, 36 k and 1.3 MB), the collision shapes where a
  link has none (the rotors' and the
  feet's small visuals are dropped).

The joints' ``dynamics`` keep their viscous damping (0.01 N m s/rad) and
lose the dry friction (0.2 N m) Drake does not model.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path
from xml.etree import ElementTree as ET

from ..errors import ConfigError
from .description import RobotDescription

#: Unitree's leg prefixes -> the controller's leg names.
LEG_NAMES = {"FL": "lf", "FR": "rf", "RR": "rh", "RL": "lh"}
#: Unitree's joint kinds -> the controller's (the lateral joint is 'lm').
JOINT_KINDS = {"hip": "lm", "thigh": "hip", "calf": "knee"}

#: The standing posture (rad, Unitree's angles): thigh 0.8, calf -1.6 puts
#: the foot below the thigh joint (thigh and calf are both 0.213 m),
#: 0.2968 m down: 2 x 0.213 cos 0.8.
STANDING_THIGH = 0.8
STANDING_CALF = -2.0 * STANDING_THIGH

#: Reduction of each joint's drive: the motor's planetary gear 6.33:1, the
#: knee's linkage 1.5:1 more (the package's calf effort limit, 35.55 N m,
#: is 1.5 x the hip's 23.7 N m).
GEAR_RATIO = {"lm": 6.33, "hip": 6.33, "knee": 6.33 * 1.5}
#: Drake's in-plant PD per joint kind: (kp (N m/rad), kd (N m s/rad)).
GAINS = {"lm": (150.0, 3.0), "hip": (150.0, 3.0), "knee": (150.0, 3.0)}
#: The feet's hydroelastic properties (Runner's).
FOOT_PROPERTIES = (("hydroelastic_modulus", "5.0e6"), ("mesh_resolution_hint", "0.04"),
                   ("hunt_crossley_dissipation", "5.0"), ("relaxation_time", "0.01"))

#: Triangles kept per mesh when simplifying the package's meshes for drawing
#: (the trunk's 351 k triangles, a leg part's 16-30 k).
MESH_FACES = {"trunk": 8000}
MESH_FACES_DEFAULT = 2000

_DRAKE = "http://drake.mit.edu"
_PACKAGE = "package://example-robot-data/"
#: Bumped whenever the rewrite changes (the cached file's key).
_VERSION = 4


def package_urdf() -> Path:
    """The package's go1.urdf (ConfigError when example-robot-data is not
    installed)."""
    import sys
    for entry in sys.path:     # the wheel installs its files under site-packages
        path = (Path(entry or ".") / "cmeel.prefix" / "share" / "example-robot-data"
                / "robots" / "go1_description" / "urdf" / "go1.urdf")
        if path.is_file():
            return path
    raise ConfigError(
        "robot.model = 'go1' needs the example-robot-data package (its Go1 URDF): "
        "pip install -e \".[robots]\"")


def go1_urdf() -> Path:
    """The rewritten Go1 URDF (module docstring), written once per package
    file and rewrite version."""
    source = package_urdf()
    text = source.read_bytes()
    key = hashlib.sha1(text + repr((_VERSION, STANDING_THIGH, GEAR_RATIO, GAINS,
                                    FOOT_PROPERTIES, MESH_FACES,
                                    MESH_FACES_DEFAULT)).encode()).hexdigest()[:16]
    path = Path(tempfile.gettempdir()) / "runner_drake_robots" / f"go1_{key}.urdf"
    if not path.exists():
        share = source.parents[3]
        meshes = path.with_suffix("")
        meshes.mkdir(parents=True, exist_ok=True)

        def mesh_file(uri: str) -> str:
            name = Path(uri).stem
            out = meshes / f"{name}.obj"
            if not out.exists():
                simplify_mesh(share / uri[len(_PACKAGE):], out,
                              MESH_FACES.get(name, MESH_FACES_DEFAULT))
            return str(out)

        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(rewrite(text.decode(), mesh_file))
        tmp.replace(path)
    return path


def simplify_mesh(source: Path, out: Path, faces: int) -> None:
    """Writes ``source`` (any format trimesh reads; COLLADA here) to ``out``
    as an OBJ of about ``faces`` triangles (quadric decimation; more where
    many small disconnected pieces cannot shrink: the trunk keeps 28.5 k of
    351 k), in the source's own frame and metres."""
    try:
        import fast_simplification
        import trimesh
    except ImportError as error:
        raise ConfigError(f"robot.model = 'go1' draws simplified meshes and needs "
                          f"{error.name}: pip install -e \".[robots]\"") from None
    mesh = trimesh.load(str(source), force="mesh")
    mesh.merge_vertices()       # COLLADA repeats a vertex per triangle
    if len(mesh.faces) > faces:
        vertices, triangles = fast_simplification.simplify(
            mesh.vertices, mesh.faces, target_reduction=1.0 - faces / len(mesh.faces))
        mesh = trimesh.Trimesh(vertices, triangles)
    tmp = out.with_suffix(f".{os.getpid()}.tmp.obj")
    mesh.export(str(tmp))
    tmp.replace(out)


def _kept(name: str) -> bool:
    if name in ("trunk", "imu_link"):
        return True
    prefix, _, rest = name.partition("_")
    return prefix in LEG_NAMES and rest in ("hip", "hip_rotor", "thigh", "thigh_rotor",
                                            "calf", "calf_rotor", "foot")


def _rename(name: str) -> str:
    if name == "trunk":
        return "torso"
    prefix, _, rest = name.partition("_")
    if prefix not in LEG_NAMES:
        return name
    leg = LEG_NAMES[prefix]
    kind, _, tail = rest.partition("_")
    if tail == "joint" and kind in JOINT_KINDS:
        return f"{leg}_{JOINT_KINDS[kind]}_joint"
    return f"{leg}_{rest}"


def _pose(node):
    origin = node.find("origin")
    if origin is None:
        origin = ET.SubElement(node, "origin", xyz="0 0 0", rpy="0 0 0")
    return origin


def rewrite(text: str, mesh_file) -> str:
    """The package's go1.urdf text rewritten (module docstring);
    ``mesh_file(uri)``: the file to draw for the package's mesh ``uri``
    (``package://example-robot-data/...``)."""
    ET.register_namespace("drake", _DRAKE)
    root = ET.fromstring(text)
    robot = ET.Element("robot", name="go1")
    for material in root.findall("material"):
        robot.append(material)
    links = {link.get("name"): link for link in root.findall("link")}
    kept = {n for n in links if _kept(n)}
    for name in sorted(kept, key=list(links).index):
        link = links[name]
        link.set("name", _rename(name))
        meshes = False
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            if mesh is not None and mesh.get("filename", "").startswith(_PACKAGE):
                mesh.set("filename", mesh_file(mesh.get("filename")))
                meshes = True
            else:
                link.remove(visual)
        collisions = link.findall("collision")
        if name.endswith("_rotor") or name == "imu_link":
            for c in collisions:
                link.remove(c)
            collisions = []
        for c in collisions:
            c.set("name", f"{_rename(name)}_collision")
            if meshes:
                continue
            visual = ET.Element("visual")
            for child in c:
                visual.append(_copy(child))
            ET.SubElement(visual, "material", name="silver" if name != "trunk" else "grey")
            link.insert(0, visual)
        if name.endswith("_foot"):
            (sphere,) = collisions
            props = ET.SubElement(sphere, f"{{{_DRAKE}}}proximity_properties")
            ET.SubElement(props, f"{{{_DRAKE}}}compliant_hydroelastic")
            for key, value in FOOT_PROPERTIES:
                ET.SubElement(props, f"{{{_DRAKE}}}{key}", value=value)
        robot.append(link)
    rotor_inertia = {}      # about the joint's axis: x for the abduction, y otherwise
    for name in kept:
        if name.endswith("_rotor"):
            inertia = links[name].find("inertial/inertia")
            axis = "ixx" if name.endswith("_hip_rotor") else "iyy"
            rotor_inertia[name] = float(inertia.get(axis))
    for joint in root.findall("joint"):
        parent, child = joint.find("parent").get("link"), joint.find("child").get("link")
        if parent not in kept or child not in kept:
            continue
        name = joint.get("name")
        joint.set("name", _rename(name))
        joint.find("parent").set("link", _rename(parent))
        joint.find("child").set("link", _rename(child))
        dynamics = joint.find("dynamics")
        if dynamics is not None and "friction" in dynamics.attrib:
            del dynamics.attrib["friction"]
        kind = JOINT_KINDS.get(name.partition("_")[2].rpartition("_")[0])
        if joint.get("type") == "revolute" and kind in ("hip", "knee"):
            offset = STANDING_THIGH if kind == "hip" else STANDING_CALF
            origin = _pose(joint)
            r, p, y = (float(v) for v in origin.get("rpy", "0 0 0").split())
            if r != 0.0 or y != 0.0:         # a pitch offset adds only to a pure pitch
                raise ConfigError(f"{source_name(joint)}: the Go1 rewrite expects a "
                                  "thigh or calf frame with no roll or yaw")
            origin.set("rpy", f"0 {p + offset:.17g} 0")
            limit = joint.find("limit")
            lo, hi = float(limit.get("lower")), float(limit.get("upper"))
            if kind == "hip":        # q_hip = STANDING_THIGH - thigh, axis reversed
                joint.find("axis").set("xyz", "0 -1 0")
                lo, hi = offset - hi, offset - lo
            else:
                lo, hi = lo - offset, hi - offset
            limit.set("lower", f"{lo:.17g}")
            limit.set("upper", f"{hi:.17g}")
        robot.append(joint)
    for prefix, leg in LEG_NAMES.items():
        for unitree, kind in JOINT_KINDS.items():
            rotor = rotor_inertia[f"{prefix}_{unitree}_rotor"]
            robot.append(_transmission(leg, kind, rotor))
    for prefix, leg in LEG_NAMES.items():
        group = ET.SubElement(robot, f"{{{_DRAKE}}}collision_filter_group",
                              name=f"{leg}_leg")
        for link in ("torso", f"{leg}_hip", f"{leg}_thigh", f"{leg}_calf", f"{leg}_foot"):
            ET.SubElement(group, f"{{{_DRAKE}}}member", link=link)
        ET.SubElement(group, f"{{{_DRAKE}}}ignored_collision_filter_group", name=f"{leg}_leg")
    ET.indent(robot)
    header = ("<?xml version=\"1.0\"?>\n<!-- Written by runner_drake/robots/go1.py from "
              "example-robot-data's go1.urdf (MPL-2.0); do not edit. -->\n")
    return header + ET.tostring(robot, encoding="unicode") + "\n"


def source_name(joint) -> str:
    return f"example-robot-data's go1.urdf, joint {joint.get('name')!r}"


def _copy(node):
    return ET.fromstring(ET.tostring(node))


def _transmission(leg: str, kind: str, rotor_inertia: float):
    t = ET.Element("transmission", name=f"{leg}_{kind}_transmission")
    ET.SubElement(t, "type").text = "transmission_interface/SimpleTransmission"
    j = ET.SubElement(t, "joint", name=f"{leg}_{kind}_joint")
    ET.SubElement(j, "hardwareInterface").text = "EffortJointInterface"
    a = ET.SubElement(t, "actuator", name=f"{leg}_{kind}_actuator")
    ET.SubElement(a, f"{{{_DRAKE}}}rotor_inertia", value=f"{rotor_inertia:.17g}")
    ET.SubElement(a, f"{{{_DRAKE}}}gear_ratio", value=f"{GEAR_RATIO[kind]:.17g}")
    kp, kd = GAINS[kind]
    ET.SubElement(a, f"{{{_DRAKE}}}controller_gains", p=f"{kp:g}", d=f"{kd:g}")
    return t


def _mass(path) -> float:
    """The sum of a URDF's link masses (kg)."""
    return sum(float(m.get("value")) for m in ET.parse(str(path)).getroot().iter("mass"))


def scenario_defaults(base) -> dict:
    """The scenario fields set for the Go1 (dotted keys):

    * the trot: a 2 Hz gait (swing 0.25 s; Runner's 0.3 s gives 1.65 Hz),
      0.3 m/s commanded, knee swing 0.45 rad (the values that keep roll and
      pitch within 1.5 deg over 10 s, docs/RESULTS.md);
    * lengths scaled by the legs' hip-foot distance (0.297 / 0.364 m of
      Runner): the crouch 0.08 m, the knee-lift cap 0.04 m; the lateral
      foot reach 0.10 m (the abduction reaches 0.198 m);
    * three of the reflex's settings (docs/RESULTS.md measures each against
      Runner's value): the trigger armed from 2 s (the start-up from
      standing fires it and leaves the brace on), stepping for at least the
      push's 0.2 s (a release inside the push lets it fire again only after
      the refractory time), and the lateral joints tracking at the in-plant
      PD's stiffness while stepping (the abduction motors, 23.7 N m,
      saturate under Runner's 5x);
    * forces scaled by the weight (13.10 / 22.0 kg of Runner): the push
      (the paper's 220 N becomes 131 N, 1.02 g for both) and ``base``'s
      (the schema's) sweep grid.
    """
    from .runner import RUNNER_URDF
    scale = _mass(go1_urdf()) / _mass(RUNNER_URDF)
    return {
        "cpg.swing_time": 0.25,
        "gait.forward_speed": 0.3,
        "gait.knee_amplitude": 0.45,
        "reflex.slide_travel": 0.10,
        "reflex.crouch.depth": 0.08,
        "reflex.amplitudes.max_knee_lift": 0.04,
        "reflex.min_active_time": 0.2,
        "reflex.arm_time": 2.0,
        "reflex.widen.lm_gain_boost": 1.0,
        "push.magnitude": round(220.0 * scale, 1),
        "sweep.forces": [round(f * scale, 1) for f in base.sweep.forces],
    }


GO1 = RobotDescription(
    name="go1",
    knee_sign={"lf": 1.0, "rf": 1.0, "rh": 1.0, "lh": 1.0},
    linkage_ratio={"lf": 1.0, "rf": 1.0, "rh": 1.0, "lh": 1.0},
    urdf=go1_urdf,
    defaults=scenario_defaults,
    summary="Unitree Go1 (example-robot-data's URDF), hip abduction as the lateral joint",
)
