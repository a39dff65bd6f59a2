"""ZmpEstimator (Eq. 15) and the measured centre of pressure."""

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from runner_drake.frames import LATERAL_AXIS
from runner_drake.systems.model import make_runner
from runner_drake.systems.zmp import ZmpEstimator, zmp_lateral


def test_bodies_at_rest_give_the_com():
    m = [2.0, 3.0, 5.0]
    p = [[0.1, 0.3], [-0.2, 0.1], [0.05, 0.5]]
    a = [[0, 0], [0, 0], [0, 0]]
    com = np.dot(m, np.array(p)[:, 0]) / sum(m)
    assert zmp_lateral(m, p, a) == pytest.approx(com)


def test_point_mass_follows_the_lipm_relation():
    # x_ZMP = x - z xdd / g for zdd = 0.
    assert zmp_lateral([22.0], [[0.05, 0.31]], [[2.0, 0.0]]) == pytest.approx(
        0.05 - 0.31 * 2.0 / 9.81)


def test_eq15_by_hand():
    m = np.array([1.0, 2.0])
    p = np.array([[0.1, 0.2], [-0.1, 0.4]])
    a = np.array([[1.0, 0.5], [-2.0, -1.0]])
    g = 9.81
    num = sum(m[i] * (a[i, 1] + g) * p[i, 0] - m[i] * a[i, 0] * p[i, 1] for i in range(2))
    den = sum(m[i] * (a[i, 1] + g) for i in range(2))
    assert zmp_lateral(m, p, a) == pytest.approx(num / den)


def test_estimator_on_the_robot_at_rest_and_the_measured_cop():
    builder = DiagramBuilder()
    plant, sg, model, geo, index = make_runner(builder)
    src = builder.AddSystem(ConstantVectorSource(np.zeros(24)))
    builder.Connect(src.get_output_port(), plant.get_desired_state_input_port(model))
    zmp = builder.AddSystem(ZmpEstimator(plant, model))
    builder.Connect(plant.get_state_output_port(), zmp.GetInputPort("state"))
    builder.Connect(plant.get_body_spatial_accelerations_output_port(),
                    zmp.GetInputPort("body_spatial_accelerations"))
    builder.Connect(plant.get_contact_results_output_port(),
                    zmp.GetInputPort("contact_results"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    plant.SetFreeBodyPose(pctx, plant.GetBodyByName("torso", model),
                          RigidTransform([0.0, -0.04, geo.standing_height]))
    sim.AdvanceTo(0.5)
    zctx = zmp.GetMyContextFromRoot(ctx)
    com_lat = LATERAL_AXIS @ plant.CalcCenterOfMassPositionInWorld(pctx, [model])
    assert com_lat == pytest.approx(0.04, abs=0.01)
    # Standing still: ZMP (Eq. 15) and CoP both at the CoM's lateral position.
    assert zmp.GetOutputPort("zmp_lateral").Eval(zctx)[0] == pytest.approx(com_lat, abs=2e-3)
    assert zmp.GetOutputPort("cop_lateral").Eval(zctx)[0] == pytest.approx(com_lat, abs=5e-3)
