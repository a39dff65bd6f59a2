"""ground.friction is the coefficient a foot meets on the ground: read from
the built SceneGraph's proximity properties for every foot-ground pair, and
felt by a standing robot pushed sideways."""

import re

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from runner_drake.config import DEFAULT_URDF, Scenario, with_overrides
from runner_drake.frames import GRAVITY, LATERAL_AXIS, LEGS
from runner_drake.systems.model import combined_friction, make_runner, start_pose


def _coulomb(inspector, gid):
    return inspector.GetProximityProperties(gid).GetProperty("material", "coulomb_friction")


def _pair_frictions(scenario):
    """(static, dynamic) of every foot-ground geometry pair of the built plant."""
    builder = DiagramBuilder()
    plant, sg, model, _, _ = make_runner(builder, scenario)
    inspector = sg.model_inspector()
    ground = plant.GetCollisionGeometriesForBody(plant.world_body())
    assert ground
    pairs = []
    for leg in LEGS:
        for foot in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(f"{leg}_foot")):
            a = _coulomb(inspector, foot)
            for g in ground:
                b = _coulomb(inspector, g)
                pairs.append((combined_friction(a.static_friction(), b.static_friction()),
                              combined_friction(a.dynamic_friction(), b.dynamic_friction())))
    return pairs


def test_combination_rule_is_drakes_harmonic_mean():
    assert combined_friction(0.8, 0.4) == pytest.approx(0.5333333, abs=1e-6)
    assert combined_friction(0.5, 0.5) == 0.5
    assert combined_friction(1.6, 0.8) == combined_friction(0.8, 1.6)


@pytest.mark.parametrize("mu", [0.4, 0.6, 1.6])
@pytest.mark.parametrize("world", ["flat", "slope", "rough"])
def test_every_foot_meets_the_configured_friction(mu, world):
    over = {"ground.friction": mu}
    if world == "slope":
        over["ground.slope_deg"] = -4.0
    if world == "rough":
        over["ground.roughness"] = 0.01
    pairs = _pair_frictions(with_overrides(Scenario(), **over))
    assert len(pairs) == 4 * (2 if world == "rough" else 1)
    for static, dynamic in pairs:
        assert static == pytest.approx(mu, abs=1e-12)
        assert dynamic == pytest.approx(mu, abs=1e-12)


def test_a_urdf_that_carries_its_own_foot_friction_is_overridden(tmp_path):
    text = DEFAULT_URDF.read_text()
    new, n = re.subn(r"(<drake:relaxation_time value=\"[^\"]+\"/>)",
                     r'\1<drake:mu_dynamic value="0.3"/><drake:mu_static value="0.35"/>', text)
    assert n == 4
    path = tmp_path / "runner.urdf"
    path.write_text(new)
    scenario = with_overrides(Scenario(), **{"robot.urdf": str(path), "ground.friction": 0.9})
    for static, dynamic in _pair_frictions(scenario):
        assert (static, dynamic) == (pytest.approx(0.9), pytest.approx(0.9))


def _slide(mu: float, force_over_weight: float, sign: float, seconds: float = 0.8) -> float:
    """Lateral travel (m, positive right) of the feet, on average, of the
    standing robot (joint PD
    at the standing posture) under a constant horizontal force of
    ``force_over_weight`` times its weight at its CoG, towards the right for
    ``sign`` = +1 and the left for -1."""
    scenario = with_overrides(Scenario(), **{"ground.friction": mu})
    builder = DiagramBuilder()
    plant, _, model, geo, index = make_runner(builder, scenario)
    src = builder.AddSystem(ConstantVectorSource(np.zeros(2 * index.num_actuators)))
    builder.Connect(src.get_output_port(), plant.get_desired_state_input_port(model))
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    torso = plant.GetBodyByName("torso", model)
    plant.SetFreeBodyPose(pctx, torso, start_pose(scenario, geo))
    f = ExternallyAppliedSpatialForce()
    f.body_index = torso.index()
    com = plant.CalcCenterOfMassPositionInWorld(pctx, [model])
    f.p_BoBq_B = plant.EvalBodyPoseInWorld(pctx, torso).inverse().multiply(com)
    weight = geo.total_mass * GRAVITY
    f.F_Bq_W = SpatialForce(np.zeros(3), sign * force_over_weight * weight * LATERAL_AXIS)
    feet = [plant.GetBodyByName(f"{leg}_foot", model) for leg in LEGS]

    def feet_lateral():
        return np.mean([LATERAL_AXIS @ plant.EvalBodyPoseInWorld(pctx, b).translation()
                        for b in feet])
    sim.AdvanceTo(0.3)               # settle on the feet first
    y0 = feet_lateral()
    plant.get_applied_spatial_force_input_port().FixValue(pctx, [f])
    sim.AdvanceTo(0.3 + seconds)
    X = plant.EvalBodyPoseInWorld(pctx, torso)
    assert abs(X.rotation().ToRollPitchYaw().roll_angle()) < 0.3, "it tipped instead"
    return float(feet_lateral() - y0)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_standing_robot_slides_just_above_the_configured_friction(sign):
    """A sideways force of 0.45 times the weight at the CoG slides the
    feet on mu = 0.35 (a foot coefficient of 0.8 combined with it would
    have made 0.49 and held them) and not on mu = 0.55, either way."""
    slid = _slide(0.35, 0.45, sign)
    held = _slide(0.55, 0.45, sign)
    assert sign * slid > 0.2
    assert abs(held) < 0.05           # the legs give 1.5-2.5 cm, sliding or not
