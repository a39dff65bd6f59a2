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
    from .systems.diagram import build_diagram
    built = build_diagram(scenario)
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


def add_replay_markers(meshcat, built, logs, push) -> None:
    """Adds the CoM (a red ball) and the push (an orange arrow into the torso,
    visible while it acts) to the recording, frame by frame from the logs."""
    from pydrake.geometry import Cylinder, MeshcatCone, Rgba, Sphere
    from pydrake.math import RigidTransform
    from .systems.push import push_direction_world
    meshcat.SetObject("/replay/com", Sphere(0.025), Rgba(0.85, 0.1, 0.1, 1.0))
    length = 0.25
    meshcat.SetObject("/replay/push/shaft", Cylinder(0.012, length), Rgba(1.0, 0.55, 0.0, 1.0))
    meshcat.SetTransform("/replay/push/shaft", RigidTransform([0, 0, 0.05 + length / 2]))
    meshcat.SetObject("/replay/push/head", MeshcatCone(0.05, 0.03, 0.03),
                      Rgba(1.0, 0.55, 0.0, 1.0))
    # The cone's apex is at its origin and it opens along +z: the tip at the
    # group's origin, next to the torso.
    plant = built.plant
    ctx = plant.CreateDefaultContext()
    t, x = logs["plant_state"]
    torso = plant.GetBodyByName("torso", built.model)
    direction = push_direction_world(push.direction_deg)
    R = _look_at_rotation(-direction)         # z points back from the torso to the tail
    for k in range(len(t)):
        plant.SetPositionsAndVelocities(ctx, x[:, k])
        com = plant.CalcCenterOfMassPositionInWorld(ctx, [built.model])
        meshcat.SetTransform("/replay/com", RigidTransform(com), time_in_recording=float(t[k]))
        p = torso.EvalPoseInWorld(ctx).translation()
        on = push.enabled and push.start <= t[k] < push.start + push.duration
        meshcat.SetTransform("/replay/push", RigidTransform(R, p - 0.12 * direction),
                             time_in_recording=float(t[k]))
        meshcat.SetProperty("/replay/push", "visible", bool(on), time_in_recording=float(t[k]))


def simulate_with_replay(scenario: Scenario, html_path: str | Path, progress=None):
    """Simulates ``scenario`` with Meshcat recording and writes the offline
    HTML replay; returns the RunResult."""
    import logging
    from pydrake.geometry import Meshcat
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
    html_path = Path(html_path)
    html_path.parent.mkdir(parents=True, exist_ok=True)
    html_path.write_text(meshcat.StaticHtml())
    result.summary["replay"] = str(html_path)
    return result
