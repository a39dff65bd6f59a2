"""The Runner URDF: joints, actuators, mass, hydroelastic feet."""

import re

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from runner_drake.config import DEFAULT_URDF, ConfigError, Scenario, with_overrides
from runner_drake.frames import LEGS
from runner_drake.systems.model import JOINT_KINDS, make_runner


@pytest.fixture(scope="module")
def runner():
    builder = DiagramBuilder()
    plant, sg, model, geo, index = make_runner(builder)
    return builder, plant, sg, model, geo, index


def test_joints_and_actuators(runner):
    _, plant, _, model, _, index = runner
    assert plant.num_actuators() == 12
    assert plant.num_positions() == 7 + 12
    for leg in LEGS:
        for kind in JOINT_KINDS:
            joint = plant.GetJointByName(f"{leg}_{kind}_joint", model)
            assert joint.type_name() == ("prismatic" if kind == "lm" else "revolute")
            assert joint.position_lower_limits()[0] < 0 < joint.position_upper_limits()[0]
            act = plant.GetJointActuatorByName(f"{leg}_{kind}_actuator", model)
            assert act.effort_limit() > 0 and np.isfinite(act.effort_limit())
            gains = act.get_controller_gains()
            assert gains.p > 0 and gains.d > 0
            assert act.default_reflected_inertia() > 0
    assert sorted(index.actuator.values()) == list(range(12))


def test_mass_and_geometry(runner):
    _, plant, _, model, geo, _ = runner
    assert geo.total_mass == pytest.approx(22.0, abs=0.5)
    for leg in LEGS:
        g = geo.legs[leg]
        # Joint zero is the standing posture: foot below the hip, d = l_h cos
        # theta + l_k cos gamma.
        assert g.hip_to_foot == pytest.approx(
            g.thigh_length * np.cos(g.thigh_angle)
            + g.shank_length * np.cos(g.shank_angle), rel=1e-6)
        assert g.foot_radius > 0
    # Fore/hind and left/right hips are symmetric.
    p = {leg: geo.legs[leg].hip_in_torso for leg in LEGS}
    np.testing.assert_allclose(p["lf"] * [1, -1, 1], p["rf"])
    np.testing.assert_allclose(p["lf"] * [-1, 1, 1], p["lh"])
    assert 0.25 < geo.standing_com_height < 0.40


def test_feet_are_compliant_hydroelastic_and_touch_with_contact_surfaces():
    """Compliant feet on a rigid ground give hydroelastic contact surfaces
    (compliant on compliant would silently fall back to point contact)."""
    builder = DiagramBuilder()
    plant, sg, model, geo, index = make_runner(builder)
    plant.get_desired_state_input_port(model)  # exists: in-plant PD
    from pydrake.systems.primitives import ConstantVectorSource
    src = builder.AddSystem(ConstantVectorSource(np.zeros(24)))
    builder.Connect(src.get_output_port(), plant.get_desired_state_input_port(model))
    diagram = builder.Build()
    inspector = sg.model_inspector()
    for leg in LEGS:
        (gid,) = plant.GetCollisionGeometriesForBody(
            plant.GetBodyByName(f"{leg}_foot", model))
        props = inspector.GetProximityProperties(gid)
        assert props.HasProperty("hydroelastic", "compliance_type")
        assert props.GetProperty("hydroelastic", "hydroelastic_modulus") > 0
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    from pydrake.math import RigidTransform
    plant.SetFreeBodyPose(pctx, plant.GetBodyByName("torso", model),
                          RigidTransform([0, 0, geo.standing_height]))
    sim.AdvanceTo(0.3)
    results = plant.get_contact_results_output_port().Eval(pctx)
    assert results.num_hydroelastic_contacts() == 4
    assert results.num_point_pair_contacts() == 0
    # The four patches carry the robot's weight.
    fz = sum(results.hydroelastic_contact_info(i).F_Ac_W().translational()[2]
             for i in range(4))
    assert fz == pytest.approx(geo.total_mass * 9.81, rel=0.05)
    # It stands: the torso stays near the standing height.
    z = plant.GetPositions(pctx)[6]
    assert z == pytest.approx(geo.standing_height, abs=0.02)


def test_adjacent_links_do_not_collide(runner):
    _, plant, sg, model, _, _ = runner
    inspector = sg.model_inspector()
    foot = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("lf_foot", model))[0]
    torso = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("torso", model))[0]
    assert inspector.CollisionFiltered(foot, torso)


def _variant(tmp_path, pattern, replacement):
    text = DEFAULT_URDF.read_text()
    new, n = re.subn(pattern, replacement, text, count=1)
    assert n == 1
    path = tmp_path / "runner.urdf"
    path.write_text(new)
    return str(path)


def robot(urdf: str, check: bool = True) -> Scenario:
    """A scenario with robot.urdf set (validated unless ``check`` is off)."""
    if check:
        return with_overrides(Scenario(), **{"robot.urdf": urdf})
    scenario = Scenario()
    scenario.robot.urdf = urdf
    return scenario


def test_negative_mass_is_an_error_naming_the_link(tmp_path):
    urdf = _variant(tmp_path, r'<mass value="14.0"/>', '<mass value="-14.0"/>')
    with pytest.raises(ConfigError, match="torso.*mass -14"):
        make_runner(DiagramBuilder(), robot(urdf))


def test_missing_actuator_is_an_error(tmp_path):
    urdf = _variant(tmp_path, r'<transmission name="lf_hip_transmission">',
                    '<transmission name="lf_hip_transmission_x">')
    # Renaming the transmission keeps it; dropping its effort removes the actuator.
    urdf = _variant(tmp_path, r'(name="lf_hip_joint" type="revolute">(?:.|\n)*?effort=")40',
                    r'\g<1>0')
    with pytest.raises(ConfigError, match="lf_hip_actuator"):
        make_runner(DiagramBuilder(), robot(urdf))


def test_missing_urdf_is_an_error():
    with pytest.raises(ConfigError, match="robot.urdf"):
        make_runner(DiagramBuilder(), robot("/nonexistent/runner.urdf", check=False))
    with pytest.raises(ConfigError, match="robot.urdf.*does not exist"):
        robot("/nonexistent/runner.urdf")


def test_a_model_file_that_does_not_parse_is_an_error_naming_the_field(tmp_path):
    broken = tmp_path / "broken.urdf"
    broken.write_text(DEFAULT_URDF.read_text()[:5000])      # cut off mid-file
    with pytest.raises(ConfigError, match="robot.urdf.*does not parse"):
        robot(str(broken))
    # Past the validation pass, Drake's own parse error is one too.
    with pytest.raises(ConfigError, match="robot.urdf.*Drake cannot load it"):
        make_runner(DiagramBuilder(), robot(str(broken), check=False))


def test_a_joint_naming_an_unknown_link_is_an_error(tmp_path):
    urdf = _variant(tmp_path, r'<child link="lf_thigh"/>', '<child link="lf_tigh"/>')
    with pytest.raises(ConfigError, match="lf_hip_joint.*unknown child link 'lf_tigh'"):
        robot(urdf)


def test_a_push_on_an_unknown_link_is_an_error():
    with pytest.raises(ConfigError, match="push.body = 'tail'"):
        with_overrides(Scenario(), **{"push.body": "tail"})


def test_two_legs_collide_and_a_leg_never_with_itself_or_the_torso():
    """Condition iii of the paper ("No interference occurs between any two
    legs") is a contact a run can show: every pair of geometries of two
    different legs is a collision candidate, no pair within a leg or with
    the torso is; robot.leg_collisions: false removes the leg pairs and keeps
    the ground's."""
    from runner_drake.config import with_overrides
    counts = {}
    for on in (True, False):
        builder = DiagramBuilder()
        plant, sg, model, geo, index = make_runner(
            builder, with_overrides(Scenario(), **{"robot.leg_collisions": on}))
        inspector = sg.model_inspector()
        pairs = [tuple(inspector.GetName(g).split("::")[-1] for g in pair)
                 for pair in inspector.GetCollisionCandidates()]
        robot = [p for p in pairs if "ground_collision" not in p]
        for a, b in robot:
            assert a[:2] != b[:2] and "torso_collision" not in (a, b)
        counts[on] = (len(robot), len(pairs) - len(robot))
    # 4 legs x (thigh, shank, foot): 66 pairs less 4 x 3 within a leg.
    assert counts[True] == (54, 13) and counts[False] == (0, 13)
