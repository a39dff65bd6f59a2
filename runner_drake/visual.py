"""Pictures of the system: the block diagram (Graphviz SVG) and the Meshcat
replay (a self-contained HTML file that opens offline in a browser)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np

from .config import ConfigError, Scenario


def diagram_dot(scenario: Scenario, max_depth: int = 3) -> str:
    """The Graphviz source of the whole diagram (plant, controller modules,
    push, logs), ``max_depth`` levels of sub-diagrams expanded."""
    from .simulate import acc_threshold
    from .systems.diagram import build_diagram
    built = build_diagram(scenario, acc_threshold=acc_threshold(scenario))
    return built.diagram.GetGraphvizString(max_depth=max_depth)


def render_diagram(scenario: Scenario, out: str | Path, max_depth: int = 3) -> Path:
    """Writes the diagram as SVG (or .dot / .png by the file's suffix)."""
    out = Path(out)
    dot_source = diagram_dot(scenario, max_depth)
    if out.suffix == ".dot":
        out.write_text(dot_source)
        return out
    fmt = out.suffix.lstrip(".") or "svg"
    if fmt not in ("svg", "png", "pdf"):
        raise ConfigError(f"--out {out}: the suffix must be .svg, .png, .pdf or .dot")
    dot = shutil.which("dot")
    if dot is None:
        raise ConfigError("Graphviz 'dot' is not installed (apt-get install graphviz); "
                          "write a .dot file instead, or install it")
    out.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run([dot, f"-T{fmt}", "-o", str(out)], input=dot_source.encode(),
                   check=True, capture_output=True)
    return out


def _look_at_rotation(direction_W):
    """A rotation whose z axis is ``direction_W`` (unit)."""
    from pydrake.math import RotationMatrix
    z = np.asarray(direction_W, float)
    z = z / np.linalg.norm(z)
    helper = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RotationMatrix(np.column_stack([x, y, z]))


#: The push arrow's shaft length (m) and how far its tip stays from the
#: torso origin (m).
ARROW_LENGTH = 0.25
ARROW_STANDOFF = 0.12


def add_marker_objects(meshcat, root: str) -> None:
    """The CoM (a red ball, ``root/com``) and the push (an orange arrow,
    ``root/push``, its tip at the group's origin pointing along the group's
    -z) as Meshcat objects."""
    from pydrake.geometry import Cylinder, MeshcatCone, Rgba, Sphere
    from pydrake.math import RigidTransform
    meshcat.SetObject(f"{root}/com", Sphere(0.025), Rgba(0.85, 0.1, 0.1, 1.0))
    meshcat.SetObject(f"{root}/push/shaft", Cylinder(0.012, ARROW_LENGTH),
                      Rgba(1.0, 0.55, 0.0, 1.0))
    meshcat.SetTransform(f"{root}/push/shaft", RigidTransform([0, 0, 0.05 + ARROW_LENGTH / 2]))
    # The cone's apex is at its origin and it opens along +z: the tip at the
    # group's origin, next to the torso.
    meshcat.SetObject(f"{root}/push/head", MeshcatCone(0.05, 0.03, 0.03),
                      Rgba(1.0, 0.55, 0.0, 1.0))


def push_arrow_pose(p_torso, direction_W):
    """The arrow group's pose for a push along ``direction_W`` (unit, world)
    on a torso at ``p_torso`` (m): the tip next to the torso, the shaft
    back along the push."""
    from pydrake.math import RigidTransform
    direction = np.asarray(direction_W, float)
    R = _look_at_rotation(-direction)         # z points back from the torso to the tail
    return RigidTransform(R, np.asarray(p_torso, float) - ARROW_STANDOFF * direction)


def add_replay_markers(meshcat, built, logs, push) -> None:
    """Adds the CoM (a red ball) and the push (an orange arrow into the torso,
    visible while the plant feels it: the logged push force) to the
    recording, frame by frame from the logs."""
    from pydrake.math import RigidTransform
    from .systems.push import push_direction_world
    add_marker_objects(meshcat, "/replay")
    plant = built.plant
    ctx = plant.CreateDefaultContext()
    t, x = logs["plant_state"]
    t_f, force = logs["push_force"]
    acting = np.linalg.norm(force, axis=0) > 0.0
    torso = plant.GetBodyByName("torso", built.model)
    direction = push_direction_world(push.direction_deg)
    for k in range(len(t)):
        plant.SetPositionsAndVelocities(ctx, x[:, k])
        com = plant.CalcCenterOfMassPositionInWorld(ctx, [built.model])
        meshcat.SetTransform("/replay/com", RigidTransform(com), time_in_recording=float(t[k]))
        p = torso.EvalPoseInWorld(ctx).translation()
        on = acting[min(np.searchsorted(t_f, t[k] - 1e-9), len(t_f) - 1)]
        meshcat.SetTransform("/replay/push", push_arrow_pose(p, direction),
                             time_in_recording=float(t[k]))
        meshcat.SetProperty("/replay/push", "visible", bool(on), time_in_recording=float(t[k]))


def torso_start(built, logs) -> np.ndarray:
    """The torso origin (m, world) at the first logged sample."""
    t, x = logs["plant_state"]
    iq = built.plant.GetBodyByName("torso", built.model).floating_positions_start()
    return x[iq + 4:iq + 7, 0].copy()


def simulate_with_replay(scenario: Scenario, html_path: str | Path, progress=None):
    """Simulates ``scenario`` with Meshcat recording and writes the offline
    HTML replay, its camera behind the robot and following it (the user can
    still turn it); returns the RunResult."""
    import logging
    from pydrake.geometry import Meshcat
    from .scene import add_follow_script, set_camera_behind, torso_path
    from .simulate import simulate
    # Meshcat announces the URL it listens on; a replay is a file, so the
    # note (the server ends with this call) would only mislead.
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.WARNING)
    try:
        meshcat = Meshcat()
    finally:
        drake_log.setLevel(level)
    meshcat.StartRecording(frames_per_second=64.0, set_visualizations_while_recording=False)
    result = simulate(scenario, meshcat=meshcat, progress=progress)
    add_replay_markers(meshcat, result.built, result.logs, scenario.push)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    # The camera starts behind the robot and follows its torso (scene.py).
    set_camera_behind(meshcat, torso_start(result.built, result.logs))
    html_path = Path(html_path)
    html_path.parent.mkdir(parents=True, exist_ok=True)
    html_path.write_text(add_follow_script(meshcat.StaticHtml(), torso_path(result.built)))
    result.summary["replay"] = str(html_path)
    return result
