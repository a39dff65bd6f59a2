"""A world that differs from the controller's model: a payload, weaker
motors, a tilted and a rough ground (systems/model.py)."""

import math

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from runner_drake.config import Scenario, with_overrides
from runner_drake.simulate import simulate
from runner_drake.systems.diagram import build_diagram
from runner_drake.systems.model import (TILE_FIELD, make_runner, start_pose, tile_heights,
                                        tile_mesh)


def world(**over):
    return with_overrides(Scenario(), **over)


def test_a_payload_is_in_the_world_and_not_in_the_controllers_model():
    built = build_diagram(world(**{"robot.payload_mass": 4.4}))
    plant, known = built.plant, built.controller_model
    ctx = plant.CreateDefaultContext()
    assert plant.CalcTotalMass(ctx, [built.model]) == pytest.approx(22.0 + 4.4)
    assert known.plant is not plant
    assert known.geometry.total_mass == pytest.approx(22.0)
    assert plant.num_positions() == known.plant.num_positions()
    # The fused controller's kinematics run on the model.
    assert built.systems["fused_controller"].plant is known.plant


def test_the_payload_sits_at_its_offset():
    built = build_diagram(world(**{"robot.payload_mass": 2.0,
                                   "robot.payload_offset": [0.1, 0.0, 0.085]}))
    plant = built.plant
    ctx = plant.CreateDefaultContext()
    X = plant.GetBodyByName("payload").EvalPoseInWorld(ctx)
    X_torso = plant.GetBodyByName("torso").EvalPoseInWorld(ctx)
    assert np.allclose(X_torso.inverse().multiply(X).translation(), [0.1, 0.0, 0.085])


def test_effort_scale_scales_every_actuator_in_the_world_only():
    nominal = make_runner(DiagramBuilder(), Scenario())[0]
    built = build_diagram(world(**{"robot.effort_scale": 0.8}))
    for plant, scale in ((built.plant, 0.8), (built.controller_model.plant, 1.0)):
        for i in plant.GetJointActuatorIndices():
            a = plant.get_joint_actuator(i)
            b = nominal.GetJointActuatorByName(a.name())
            assert a.effort_limit() == pytest.approx(b.effort_limit() * scale)


def test_the_robot_starts_standing_on_a_tilted_ground_and_trots_on():
    s = world(**{"ground.slope_deg": 6.0, "simulation.sim_time": 3.0})
    built = build_diagram(s)
    X = start_pose(s, built.geometry)
    roll = math.degrees(math.atan2(X.rotation().matrix()[2, 1], X.rotation().matrix()[2, 2]))
    assert roll == pytest.approx(6.0)
    summary = simulate(s).summary
    assert not summary["fell"]
    lo, hi = summary["roll_deg"]
    assert lo < 6.0 < hi and hi - lo < 6.0           # the trot rolls about the slope


def test_the_rough_ground_is_seeded_tiles_in_its_height_range():
    g = world(**{"ground.roughness": 0.02}).ground
    h = tile_heights(g)
    (x0, x1), (y0, y1) = TILE_FIELD
    assert h.shape == (round((x1 - x0) / g.tile_size), round((y1 - y0) / g.tile_size))
    assert h.min() >= 0.0 and h.max() <= 0.02 and h.max() - h.min() > 0.015
    assert np.array_equal(h, tile_heights(g))
    other = world(**{"ground.roughness": 0.02, "ground.seed": 1}).ground
    assert not np.array_equal(h, tile_heights(other))
    verts, tris = tile_mesh(g)
    # Every tile's top is in the mesh at its height, and each face is a
    # proper triangle.
    assert set(np.round(np.unique(verts[:, 2]), 12)) >= set(np.round(h.ravel(), 12))
    a, b, c = (verts[tris[:, k]] for k in range(3))
    assert np.all(np.linalg.norm(np.cross(b - a, c - a), axis=1) > 1e-9)
    # Tops face up.
    normals = np.cross(b - a, c - a)
    flat = np.isclose(a[:, 2], b[:, 2]) & np.isclose(b[:, 2], c[:, 2])
    assert np.all(normals[flat, 2] > 0)


def test_the_robot_trots_on_rough_ground():
    summary = simulate(world(**{"ground.roughness": 0.01,
                                "simulation.sim_time": 3.0})).summary
    assert not summary["fell"] and not summary["diverged"]


def test_recovery_on_a_slope_is_judged_about_the_slope():
    """The recovery band is about the ground's roll: a 3 deg slope's trot
    (roll about 3 deg) is not 'outside the band'."""
    s = world(**{"ground.slope_deg": 3.0, "push.enabled": True,
                 "simulation.sim_time": 8.0})
    summary = simulate(s).summary
    assert summary["recovered"], summary
