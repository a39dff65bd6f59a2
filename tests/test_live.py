"""runner-drake live without a browser: the loop, its pushes and verdicts,
the controls' effects, the real-time report, the follow camera and the
replay's camera, and the command's exits."""

import base64
import os
import re
import signal
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from runner_drake.config import Scenario, with_overrides
from runner_drake.live import (PUSH_RIGHT, REFLEX, RESET, STOP, LiveSession, PushRecord,
                               RealTimeMeter, Window, felt_steps, open_meshcat)
from runner_drake.scene import CAMERA_OFFSET, FollowCamera, add_follow_script

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def meshcat():
    return open_meshcat(None)


def _session(meshcat, lines, **over):
    s = with_overrides(Scenario(), **over) if over else Scenario()
    return LiveSession(s, meshcat, sim_time=None, out=lines.append, rate=1e6)


def test_a_scheduled_push_is_applied_judged_and_timed(meshcat):
    """The scenario's push (push.enabled) armed at push.start: the force the
    plant got, the project's verdict and the real-time report."""
    lines = []
    s = with_overrides(Scenario(), **{"push.enabled": True, "push.start": 1.0})
    session = LiveSession(s, meshcat, sim_time=3.5, out=lines.append, rate=4.0)
    assert session.run() == 0
    text = "\n".join(lines)
    assert "push applied: right, 220 N for 0.2 s at t = 1.000 s" in text
    impulse = re.search(r"push ended at t = 1\.200 s: the simulation applied (\S+) N s", text)
    assert float(impulse.group(1)) == pytest.approx(44.0, abs=0.05)
    assert re.search(r"reflex fired at t = 1\.0\d\d s", text)
    recovered = re.search(r"recovered at t = (\S+) s from the 220 N right", text)
    # The recovery rule needs the reflex released and 1.2 s calm after it.
    released = float(re.findall(r"reflex released at t = (\S+) s", text)[-1])
    assert float(recovered.group(1)) >= released + 1.2 - 1e-9
    assert "reached --sim-time 3.5 s" in text
    report = re.search(r"real-time factor (\S+) \(trotting, (\S+) s simulated\), (\S+) "
                       r"\(through the 220 N right", text)
    trot, trot_time, push = (float(v) for v in report.groups())
    meter = session.meter
    assert trot_time == pytest.approx(meter.trot.sim, abs=0.05)
    # Every chunk but the first (the simulator's one-time work) is metered.
    metered = meter.trot.sim + sum(p.window.sim for p in meter.pushes)
    assert metered == pytest.approx(3.5 - session._chunk())
    # Paced at 4x real time; the factors report what was achieved.
    assert 0.5 < trot <= 4.2 and 0.5 < push <= 4.2
    assert session.meter.pushes[0].verdict == "recovered"


def test_controls_push_reset_reflex_and_stop(meshcat):
    lines = []
    session = _session(meshcat, lines)
    session.controls = type("NoPanel", (), {"force": lambda self: 150.0,
                                            "duration": lambda self: 0.1})()
    session.start()
    start_pose = session.torso()
    for _ in range(20):
        session._advance()
    assert session.context.get_time() == pytest.approx(20 * 0.032)
    session._handle([PUSH_RIGHT])
    t0 = session.context.get_time()
    assert lines[-1] == f"live: push applied: right, 150 N for 0.1 s at t = {t0:.3f} s"
    force = session.built.systems["lateral_push"].GetOutputPort("force").Eval(
        session.built.systems["lateral_push"].GetMyContextFromRoot(session.context))
    assert force == pytest.approx([0.0, -150.0, 0.0])      # the robot's right is -y
    while session.push is not None and session.push.impulse is None:
        session._advance()
    assert session.context.get_time() == pytest.approx(t0 + 0.1)   # a chunk ends the push
    assert session.last_push.impulse == pytest.approx(15.0, abs=0.05)
    assert "push ended" in lines[-1] or any("push ended" in line for line in lines[-3:])

    # Reset: the robot stands at the start pose again, time back to zero.
    session._handle([RESET])
    assert session.context.get_time() == 0.0
    assert session.torso() == pytest.approx(start_pose)
    assert session.push is None and session.last_push.verdict == "not judged (reset)"

    # Reflex off: the diagram without the reflex (the 4-oscillator network).
    session._handle([REFLEX])
    assert session.built.scenario.reflex.enabled is False
    assert "reflex: off" in session.label.text
    assert session.context.get_time() == 0.0
    session._handle([REFLEX])
    assert session.built.scenario.reflex.enabled is True
    session._handle([STOP])
    assert session.stopped and session.done()


def test_the_meter_says_when_real_time_was_not_kept():
    meter = RealTimeMeter()
    meter.add(10.0, 10.0, 4.0, None)
    push = PushRecord("right", 220.0, 0.2, 5.0, 0.0)
    meter.pushes.append(push)
    meter.add(2.0, 2.5, 2.2, push, lag=0.3)
    lines = meter.report()
    assert lines[0] == ("live: real-time factor 1.00 (trotting, 10.0 s simulated), 0.80 "
                        "(through the 220 N right for 0.2 s at t = 5.000 s)")
    assert "2.50x (trotting), 0.91x (through the 220 N right" in lines[1]
    assert lines[2] == ("live: most behind the wall clock: 0.000 s (trotting), 0.300 s "
                        "(through the 220 N right for 0.2 s at t = 5.000 s)")
    assert lines[3].startswith("live: could not keep real time: through the 220 N")
    assert len(RealTimeMeter().report()) == 1
    assert Window().paced() is None


def test_a_scheduled_push_keeps_its_direction(meshcat):
    lines = []
    s = with_overrides(Scenario(), **{"push.enabled": True, "push.start": 0.5011,
                                      "push.direction_deg": 90.0, "push.duration": 0.1001})
    session = LiveSession(s, meshcat, sim_time=0.7, out=lines.append, rate=1e6)
    session.run()
    # On plant steps (2 ms): from 0.502 s for 0.1 s, forward (+x).
    assert "live: push applied: 90 deg, 220 N for 0.1 s at t = 0.502 s" in lines
    t, f = session._log("push_force")
    assert np.abs(f[0]).max() == pytest.approx(220.0) and np.abs(f[1]).max() < 1e-9
    assert session.last_push.impulse == pytest.approx(22.0, abs=0.05)


def test_the_steps_that_feel_a_live_push(meshcat):
    """felt_steps for a push on whole 2 ms steps whose end rounds (0.7 s:
    the step at 350 x 0.002 = 0.7000000000000001) and one whose end does
    not (1.2 s): 100 steps each, as the report says; the torso's lateral
    acceleration (every plant step logged) jumps back between the step
    from end - h, which still feels the force, and the step from end."""
    assert felt_steps(0.5, 0.7, 0.002) == 100 and felt_steps(1.0, 1.2, 0.002) == 100
    assert felt_steps(0.5, 0.5, 0.002) == 0 and felt_steps(0.5, 0.502, 0.002) == 1
    for start in (0.5, 1.0):
        lines = []
        s = with_overrides(Scenario(), **{"push.enabled": True, "push.start": start,
                                          "reflex.enabled": False,
                                          "simulation.log_period": 0.0})
        session = LiveSession(s, meshcat, sim_time=start + 0.25, out=lines.append, rate=1e6)
        assert session.run() == 0
        assert "applied 44.0 N s over 100 plant steps" in "\n".join(lines)
        t, x = session._log("plant_state")
        built = session.built
        torso = built.plant.GetBodyByName("torso", built.model)
        vy = x[built.plant.num_positions() + torso.floating_velocities_start_in_v() + 4]
        step_acc = np.diff(vy) / 0.002                   # of the step from t[k]
        k = int(np.argmin(np.abs(t - (start + 0.2))))
        assert step_acc[k - 1] < -2.0 and step_acc[k] - step_acc[k - 1] > 8.0


class _FakeMeshcat:
    """What FollowCamera uses of Meshcat, with a page reporting ``reported``."""

    def __init__(self):
        self.reported = None
        self.poses = []
        self.connections = 1

    def GetNumActiveConnections(self):
        return self.connections

    def GetTrackedCameraPose(self):
        if self.reported is None:
            return None
        from pydrake.math import RigidTransform
        return RigidTransform(self.reported)

    def SetCameraPose(self, camera, target):
        self.poses.append((np.array(camera), np.array(target)))


def test_the_live_camera_follows_and_keeps_the_users_turn():
    m = _FakeMeshcat()
    camera = FollowCamera(m, height=0.3)
    m.reported = np.array([0.0, -3.0, 1.0])      # the page's default view, at connection
    camera.update([0.0, 0.0, 0.31])
    camera.update([0.1, 0.0, 0.29])
    c, t = m.poses[-1]
    assert t == pytest.approx([0.1, 0.0, 0.3])    # the torso, at the start height
    assert c - t == pytest.approx(CAMERA_OFFSET)  # behind and above: not the stale view
    m.reported = c.copy()                         # the page drew the pose sent
    camera.update([0.2, 0.0, 0.3])
    turned = m.poses[-1][1] + np.array([0.5, -1.5, 0.6])
    m.reported = turned                           # the user turned the camera
    camera.update([0.3, 0.05, 0.3])
    c, t = m.poses[-1]
    assert c - t == pytest.approx([0.5, -1.5, 0.6])
    assert t == pytest.approx([0.3, 0.05, 0.3])


def _messages(html):
    import msgpack
    for b in re.findall(r'octet-binary;base64,([A-Za-z0-9+/=]+)"', html):
        try:
            yield msgpack.unpackb(base64.b64decode(b), strict_map_key=False)
        except Exception:
            continue                              # assets (textures, buffers)


def test_the_replay_camera_starts_behind_the_torso_and_follows_it(tmp_path):
    from runner_drake.visual import simulate_with_replay, torso_start
    s = with_overrides(Scenario(), **{"simulation.sim_time": 0.3})
    html = tmp_path / "r.html"
    result = simulate_with_replay(s, html)
    text = html.read_text()
    p0 = torso_start(result.built, result.logs)
    messages = list(_messages(text))
    target = [m["value"] for m in messages if m.get("type") == "set_target"][-1]
    camera = [m["value"] for m in messages if m.get("type") == "set_property"
              and m["path"] == "/Cameras/default/rotated/<object>"
              and m["property"] == "position"][-1]
    # three.js axes are (x, z, -y) of the world's.
    assert target == pytest.approx([p0[0], p0[2], -p0[1]], abs=1e-9)
    behind = p0 + CAMERA_OFFSET
    assert camera == pytest.approx([behind[0], behind[2], -behind[1]], abs=1e-9)
    # The page's follow loop reads the torso the recording animates.
    assert '["drake", "visualizer", "runner", "torso"]' in text
    animation = [m for m in messages if m.get("type") == "set_animation"][-1]
    paths = {a["path"] for a in animation["animations"]}
    assert "/drake/visualizer/runner/torso" in paths
    assert text.rstrip().endswith("</html>")
    with pytest.raises(ValueError):
        add_follow_script("<html>no body</html>", "/x")


def _cli(*args, **kw):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.Popen([sys.executable, "-m", "runner_drake.cli", *args], cwd=REPO,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, **kw)


def test_a_port_in_use_exits_2_naming_it():
    with socket.socket() as s:
        s.bind(("localhost", 0))
        s.listen()
        port = s.getsockname()[1]
        proc = _cli("live", "--port", str(port), "--sim-time", "1")
        out, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, (out, err)
    assert f"--port {port}: Meshcat could not listen there" in err


def test_a_bad_scenario_field_exits_2_before_serving():
    proc = _cli("live", "--set", "push.magnitude=-3")
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 2
    assert "push.magnitude" in err and "live: open" not in out


def test_ctrl_c_ends_live_cleanly_with_the_report():
    proc = _cli("live", "--set", "push.enabled=true", "--set", "push.start=0.5")
    line = ""
    while "live: push applied" not in line:      # 0.5 s simulated, in real time
        line = proc.stdout.readline()
        assert line, proc.stderr.read()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert "live: interrupted (Ctrl-C)" in out
    assert re.search(r"live: real-time factor \S+ \(trotting, \S+ s simulated\)", out)


def test_ctrl_c_ends_the_loop_at_the_chunk_in_flight(meshcat):
    """SIGINT sets a flag and the loop ends after the chunk it is simulating:
    no KeyboardInterrupt inside the simulator's callbacks, the report
    printed, the previous handler back."""
    import os
    import time
    lines = []
    chunks = []

    def clock():
        chunks.append(session.context.get_time())
        if len(chunks) == 9:                        # in the 5th chunk's pacing
            os.kill(os.getpid(), signal.SIGINT)
        return time.perf_counter()

    s = with_overrides(Scenario(), **{"push.enabled": False})
    session = LiveSession(s, meshcat, sim_time=10.0, out=lines.append, rate=1e6,
                          clock=clock)
    before = signal.getsignal(signal.SIGINT)
    assert session.run() == 0
    assert signal.getsignal(signal.SIGINT) is before
    assert "live: interrupted (Ctrl-C)" in lines
    assert any(line.startswith("live: real-time factor") for line in lines)
    # The chunk in flight ended; no other began.
    assert chunks[8] <= session.context.get_time() <= chunks[8] + session._chunk() + 1e-9
    assert chunks[8] < 1.0


def test_without_the_reflex_the_push_overturns_the_robot_and_a_timed_run_ends(meshcat):
    lines = []
    s = with_overrides(Scenario(), **{"push.enabled": True, "push.start": 1.0,
                                      "reflex.enabled": False})
    session = LiveSession(s, meshcat, sim_time=6.0, out=lines.append, rate=1e6)
    assert session.run() == 0
    text = "\n".join(lines)
    fell = re.search(r"live: fell at t = (\S+) s after the 220 N right for 0.2 s at "
                     r"t = 1\.000 s \(\|roll\| over 60 deg\); press Reset", text)
    assert fell and 1.2 < float(fell.group(1)) < 3.0
    assert "the run ends at the fall (--sim-time was given)" in text
    assert "recovered at" not in text and "reflex fired" not in text
    assert session.label.text == "fell | reflex: off"
    assert session.push_label.text == "last push: 220 N right for 0.2 s"
    assert session.meter.pushes[0].verdict == "fell"
