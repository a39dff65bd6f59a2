"""The robot models (robot.model): the Go1's rewritten URDF against the
package's, the lateral joint's mapping by hand and against Drake's
kinematics (both sides), the robot's scenario defaults, and the Go1's trot
and push."""

import math
import sys
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from runner_drake.config import ConfigError, Scenario, load_scenario, with_overrides
from runner_drake.core.block import Inputs
from runner_drake.core.joints import JointMap, lateral_offset, lateral_position, lateral_rate
from runner_drake.frames import LEGS
from runner_drake.robots import ROBOT_MODELS, description
from runner_drake.robots import go1 as go1_module
from runner_drake.systems.model import make_runner

GO1 = {"robot.model": "go1"}


@pytest.fixture(scope="module")
def go1():
    scenario = with_overrides(Scenario(), **GO1)
    plant, scene_graph, model, geometry, index = make_runner(DiagramBuilder(), scenario)
    return scenario, plant, model, geometry, index


def test_models_and_descriptions():
    assert ROBOT_MODELS == ("runner", "go1")
    for name in ROBOT_MODELS:
        assert description(name).name == name
    runner = description("runner")
    assert runner.knee_sign == {"lf": 1.0, "rf": 1.0, "rh": -1.0, "lh": -1.0}
    assert runner.linkage_ratio == {"lf": 5.5, "rf": 5.5, "rh": 6.08, "lh": 6.08}
    assert runner.defaults(Scenario()) == {}


def test_go1_mass_joints_and_actuators(go1):
    scenario, plant, model, geometry, index = go1
    source = ET.parse(str(go1_module.package_urdf())).getroot()
    masses = {link.get("name"): float(link.find("inertial/mass").get("value"))
              for link in source.findall("link") if link.find("inertial/mass") is not None}
    kept = sum(m for name, m in masses.items() if go1_module._kept(name))
    dropped = sum(m for name, m in masses.items() if not go1_module._kept(name))
    assert geometry.total_mass == pytest.approx(kept, abs=1e-12)
    assert geometry.total_mass == pytest.approx(13.1004, abs=1e-4)
    assert dropped < 1e-3                      # the sensor links and the base root
    assert plant.num_actuators() == 12 and index.num_actuators == 12
    assert plant.num_positions() == 7 + 12 and plant.num_velocities() == 6 + 12
    for leg in LEGS:
        for kind in ("lm", "hip", "knee"):
            assert plant.HasJointActuatorNamed(f"{leg}_{kind}_actuator", model)
            assert index.gains[(leg, kind)] == go1_module.GAINS[kind]
        actuator = plant.GetJointActuatorByName(f"{leg}_knee_actuator", model)
        assert actuator.effort_limit() == pytest.approx(35.55)
        assert actuator.default_gear_ratio() == pytest.approx(6.33 * 1.5)
        assert actuator.default_rotor_inertia() == pytest.approx(0.000111842)
        assert plant.GetJointActuatorByName(f"{leg}_lm_actuator", model).effort_limit() == \
            pytest.approx(23.7)


def test_go1_joint_zero_is_the_standing_posture(go1):
    """Joint zero: thigh 0.8, calf -1.6 rad in Unitree's angles, the foot
    0.2968 m below the thigh joint; the limits moved with the zero (the
    thigh's reversed)."""
    scenario, plant, model, geometry, index = go1
    for leg in LEGS:
        g = geometry.legs[leg]
        assert g.hip_to_foot == pytest.approx(2 * 0.213 * math.cos(0.8), abs=1e-9)
        assert g.thigh_length == pytest.approx(0.213) and g.shank_length == pytest.approx(0.213)
        assert g.thigh_angle == pytest.approx(0.8) and g.shank_angle == pytest.approx(0.8)
        # Unitree's thigh [-0.686, 4.501] -> 0.8 - thigh; calf [-2.818, -0.888] -> calf + 1.6.
        assert g.hip_limits == pytest.approx((0.8 - 4.501, 0.8 + 0.686))
        assert g.knee_limits == pytest.approx((-2.818 + 1.6, -0.888 + 1.6))
        assert g.knee_sign == 1.0 and g.linkage_ratio == 1.0
        assert g.lateral_kind == "revolute"
        assert g.lateral_height == pytest.approx(0.2968, abs=1e-4)
        side = 1.0 if leg in ("lf", "lh") else -1.0
        assert g.lateral_offset == pytest.approx(side * 0.08)
    assert geometry.half_stance_width == pytest.approx(0.04675 + 0.08)
    assert geometry.standing_height == pytest.approx(0.2968 + 0.02, abs=1e-4)


def test_a_positive_hip_angle_swings_the_go1_foot_forward_and_the_knee_flexes_negative(go1):
    scenario, plant, model, geometry, index = go1
    ctx = plant.CreateDefaultContext()
    foot = plant.GetBodyByName("lf_foot", model)

    def foot_at(**angles):
        q = plant.GetPositions(ctx).copy()
        q[:] = 0.0
        q[0] = 1.0                      # the base's quaternion
        for kind, value in angles.items():
            q[index.position[("lf", kind)]] = value
        plant.SetPositions(ctx, q)
        return foot.EvalPoseInWorld(ctx).translation()

    rest = foot_at()
    assert foot_at(hip=0.2)[0] > rest[0] + 0.05           # forward
    assert foot_at(knee=-0.3)[2] > rest[2] + 0.01         # lifted: flexed


def test_lateral_mapping_by_hand():
    # A slide: the joint position is the foot's offset.
    assert lateral_offset(0.0, 0.3, 0.08, 0.05) == 0.05
    assert lateral_rate(0.0, 0.3, 0.08, 0.7) == 1.0
    assert lateral_position(0.0, 0.3, 0.08, -0.04) == -0.04
    # An abduction: h sin q - y0 (1 - cos q), h = 0.2968, y0 = 0.08, q = 0.2:
    # 0.2968 x 0.198669 - 0.08 x 0.019933 = 0.058965 - 0.001595.
    assert lateral_offset(1.0, 0.2968, 0.08, 0.2) == pytest.approx(0.0573705, abs=1e-6)
    # Mirror: the right leg (y0 = -0.08) turned by -0.2 moves its foot out as far.
    assert lateral_offset(1.0, 0.2968, -0.08, -0.2) == pytest.approx(-0.0573705, abs=1e-6)
    assert lateral_rate(1.0, 0.2968, 0.08, 0.2) == pytest.approx(
        0.2968 * math.cos(0.2) - 0.08 * math.sin(0.2))
    for y0 in (0.08, -0.08):
        for dy in (-0.15, -0.05, 0.0, 0.03, 0.12):
            q = lateral_position(1.0, 0.2968, y0, dy)
            assert lateral_offset(1.0, 0.2968, y0, q) == pytest.approx(dy, abs=1e-12)
        assert lateral_position(1.0, 0.2968, y0, 0.0) == pytest.approx(0.0, abs=1e-15)
    h = 1e-6
    assert (lateral_offset(1.0, 0.3, 0.08, 0.3 + h) - lateral_offset(1.0, 0.3, 0.08, 0.3 - h)) \
        / (2 * h) == pytest.approx(lateral_rate(1.0, 0.3, 0.08, 0.3), rel=1e-8)


def test_the_series_mapping_is_the_rule_value_by_value():
    """lateral_offsets (a log's series, in the metrics) gives lateral_offset
    of each value, bit for bit, in the series' shape, for both kinds and
    both sides."""
    from runner_drake.core.joints import lateral_offsets
    q = np.linspace(-0.4, 0.4, 12).reshape(3, 4)
    for kind, y0 in ((0.0, 0.0), (1.0, 0.08), (1.0, -0.08)):
        out = lateral_offsets(kind, 0.2968, y0, q)
        assert out.shape == q.shape
        assert [float(v) for v in out.ravel()] == [
            lateral_offset(kind, 0.2968, y0, float(v)) for v in q.ravel()]


@pytest.mark.parametrize("leg", LEGS)
def test_lateral_mapping_matches_drake_kinematics(go1, leg):
    """The foot's lateral displacement in the torso frame as Drake computes
    it for abduction angles on both sides equals lateral_offset, and the
    geometry's limits are the joint's limits mapped."""
    scenario, plant, model, geometry, index = go1
    g = geometry.legs[leg]
    ctx = plant.CreateDefaultContext()
    torso = plant.GetBodyByName("torso", model)
    foot = plant.GetBodyByName(f"{leg}_foot", model)
    joint = plant.GetJointByName(f"{leg}_lm_joint", model)

    def foot_y(q):
        joint.set_angle(ctx, q)
        return plant.CalcRelativeTransform(ctx, torso.body_frame(),
                                           foot.body_frame()).translation()[1]

    y_rest = foot_y(0.0)
    for q in (-0.6, -0.2, 0.1, 0.45):
        assert foot_y(q) - y_rest == pytest.approx(g.lateral_foot_offset(q), abs=1e-12)
    lo, hi = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
    assert g.lm_limits == pytest.approx((foot_y(lo) - y_rest, foot_y(hi) - y_rest), abs=1e-12)


@pytest.mark.parametrize("foot", [0.05, -0.05, 0.09])
def test_the_joint_map_turns_a_foot_offset_into_the_abduction_angle(go1, foot):
    """A lateral foot offset (positive right) for every leg becomes the
    abduction angle that puts each foot there, with the rate through the
    mapping's derivative; hip and knee as on Runner."""
    scenario, plant, model, geometry, index = go1
    m = JointMap(scenario.cpg, scenario.gait, geometry, index)
    zeros = np.zeros(8)
    out = m.outputs["desired_state"].fn(Inputs(
        cpg_x=zeros, cpg_y=np.full(8, 0.5), state_derivative=np.zeros(16),
        lm_foot_offset=np.full(4, foot)))
    na = index.num_actuators
    for leg in LEGS:
        g = geometry.legs[leg]
        q = out[index.actuator[(leg, "lm")]]
        assert g.lateral_foot_offset(q) == pytest.approx(-foot, abs=1e-12)
        assert np.sign(q) == -np.sign(foot)
        assert out[na + index.actuator[(leg, "lm")]] == 0.0
        assert out[index.actuator[(leg, "hip")]] == 0.0


def test_switching_the_model_sets_its_defaults_and_keeps_what_is_set():
    base = Scenario()
    go1 = with_overrides(base, **GO1)
    defaults = description("go1").defaults(base)
    for key, value in defaults.items():
        section, *rest = key.split(".")
        v = getattr(go1, section)
        for part in rest:
            v = getattr(v, part)
        assert v == value, key
    # The paper's 220 N on 22 kg, the same fraction of the Go1's weight.
    assert go1.push.magnitude == pytest.approx(220.0 * 13.100448 / 22.0, abs=0.05)
    assert go1.cpg.swing_time == 0.25 and go1.reflex.slide_travel == 0.10
    # A field set with the switch is kept; one set before it is reset.
    mine = with_overrides(base, **GO1, **{"push.magnitude": 90.0})
    assert mine.push.magnitude == 90.0 and mine.gait.knee_amplitude == 0.45
    edited = with_overrides(with_overrides(base, **{"cpg.swing_time": 0.28}), **GO1)
    assert edited.cpg.swing_time == 0.25
    # Once on the Go1, other overrides leave its values alone.
    assert with_overrides(go1, **{"push.start": 3.0}).cpg.swing_time == 0.25
    # Back to Runner: the schema's defaults.
    assert with_overrides(go1, **{"robot.model": "runner"}) == base
    # A file naming the model gets the same; pickling keeps the values.
    loaded = load_scenario(data="robot:\n  model: go1\npush:\n  magnitude: 77.0\n")
    assert loaded.gait.knee_amplitude == 0.45 and loaded.push.magnitude == 77.0
    import pickle
    assert pickle.loads(pickle.dumps(go1)) == go1


def test_go1_without_its_package_is_a_config_error(monkeypatch):
    monkeypatch.setattr(sys, "path", [p for p in sys.path if "site-packages" not in p])
    with pytest.raises(ConfigError, match="robot.model = 'go1' needs the example-robot-data"):
        go1_module.package_urdf()


def test_unknown_model_is_a_config_error():
    with pytest.raises(ConfigError, match="robot.model"):
        with_overrides(Scenario(), **{"robot.model": "a1"})


def test_the_rewrite_is_cached_and_deterministic():
    path = go1_module.go1_urdf()
    text = path.read_text()
    assert go1_module.go1_urdf() == path
    source, folder = go1_module.package_urdf(), path.with_suffix("")
    mesh_file = lambda uri: str(folder / f"{Path(uri).stem}.obj")     # noqa: E731
    assert go1_module.rewrite(source.read_text(), mesh_file) == text
    root = ET.fromstring(text)
    names = {link.get("name") for link in root.findall("link")}
    assert "torso" in names and "base" not in names and "imu_link" in names
    assert not any(n.startswith(("camera", "ultraSound")) for n in names)
    assert "package://" not in text                    # meshes by absolute path
    meshes = [m.get("filename") for m in root.iter("mesh")]
    assert len(meshes) == 13 and all(Path(m).is_file() and m.endswith(".obj")
                                     for m in meshes)


def test_the_drawn_meshes_are_the_package_s_simplified(tmp_path):
    """A leg part keeps its shape (bounding box within 2 mm of the COLLADA
    file's) with a tenth of the triangles or fewer."""
    import trimesh
    share = go1_module.package_urdf().parents[1] / "meshes"
    for name in ("calf", "hip"):
        source = trimesh.load(str(share / f"{name}.dae"), force="mesh")
        go1_module.simplify_mesh(share / f"{name}.dae", tmp_path / f"{name}.obj", 2000)
        drawn = trimesh.load(str(tmp_path / f"{name}.obj"), force="mesh")
        assert len(drawn.faces) <= 2200 and len(drawn.faces) * 10 <= len(source.faces)
        assert np.allclose(drawn.bounds, source.bounds, atol=0.002)


def test_go1_on_mujoco_is_a_config_error():
    pytest.importorskip("mujoco")
    with pytest.raises(ConfigError, match="robot.model = 'go1' runs on simulation.engine"):
        with_overrides(Scenario(), **GO1, **{"simulation.engine": "mujoco"})


@pytest.fixture(scope="module")
def go1_trot():
    from runner_drake.simulate import simulate
    return simulate(with_overrides(Scenario(), **GO1)).summary


def test_go1_trots_in_its_bands(go1_trot):
    """10 s with the default reflex armed: no fall, 0.2 m/s or more, roll and
    pitch within +-3 deg after the 2 s start-up, the configured 2 Hz."""
    s = go1_trot
    assert s["robot"] == "go1" and s["sim_time"] == pytest.approx(10.0)
    assert s["fell"] is False
    assert s["forward_speed"] >= 0.2
    assert max(abs(v) for v in s["roll_deg"]) <= 3.0
    assert max(abs(v) for v in s["pitch_deg"]) <= 3.0
    assert s["gait_frequency_hz"] == pytest.approx(2.0, rel=0.02)


@pytest.mark.parametrize("direction", [0.0, 180.0])
def test_go1_push_30_percent_over_the_bare_limit(direction):
    """65 N for 0.2 s at the CoG from t = 2.5 s (1.3 x the bare Go1's robust
    limit of 50 N, docs/RESULTS.md), to the right and to the left: the bare
    trot falls, the default reflex recovers."""
    from runner_drake.simulate import simulate
    base = with_overrides(Scenario(), **GO1, **{
        "push.enabled": True, "push.magnitude": 65.0, "push.direction_deg": direction,
        "simulation.sim_time": 6.7})
    bare = simulate(with_overrides(base, **{"reflex.enabled": False})).summary
    braced = simulate(base).summary
    assert bare["fell"] is True
    assert braced["fell"] is False and braced["recovered"] is True
    assert braced["push_g"] == pytest.approx(65.0 / (13.100448 * 9.81))
    assert 2.5 < braced["reflex_on_time"] < 2.7           # fired by this push
