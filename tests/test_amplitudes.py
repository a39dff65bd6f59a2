"""The amplitude blocks (Eqs. 9-13) against hand-computed values."""

import math

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from helpers import Stepper
from runner_drake.core.amplitudes import (
    HipAmplitude,
    KneeAmplitude,
    adapted_mu,
    hip_amplitude,
    knee_lift_drop,
    min_knee_amplitude,
    speed_from_hip_amplitude,
)
from runner_drake.frames import LEGS
from runner_drake.systems.model import make_runner


def test_eq10_hip_amplitude_by_hand():
    # v = 0.25 m/s, T = 0.6 s: s = 0.075 m; d = 0.329 m: A_h = atan(0.0375 / 0.329).
    assert hip_amplitude(0.25, 0.6, 0.329) == pytest.approx(math.atan(0.0375 / 0.329))
    assert speed_from_hip_amplitude(hip_amplitude(0.4, 0.6, 0.3), 0.6, 0.3) == pytest.approx(0.4)


def test_eq10_mu_adaptation():
    assert adapted_mu(1.0, 0.1, 0.174) == pytest.approx((0.174 / 0.1) ** 2)
    assert adapted_mu(1.0, 0.2, 0.174) == 1.0
    assert adapted_mu(2.0, 0.174, 0.174) == 2.0


def test_eq11_and_eq13_by_hand():
    # h_c = 1/2 alpha t_sw^2 l_c
    assert knee_lift_drop(4.0, 0.3, 0.25) == pytest.approx(0.5 * 4.0 * 0.09 * 0.25)
    d, a_h, l_h, th, l_k, ga, h = 0.329, 0.174, 0.19, math.radians(30), 0.19, math.radians(30), 0.045
    expected = math.acos((d * math.cos(a_h) - l_h * math.cos(th) - h) / l_k) - ga
    assert min_knee_amplitude(d, a_h, l_h, th, l_k, ga, h) == pytest.approx(expected)
    # No extra lift at the standing posture with A_h = 0: A_kmin = 0.
    d0 = l_h * math.cos(th) + l_k * math.cos(ga)
    assert min_knee_amplitude(d0, 0.0, l_h, th, l_k, ga, 0.0) == pytest.approx(0.0, abs=1e-9)


def test_hip_amplitude_changes_mu_only_at_zero_crossings():
    hip = Stepper(HipAmplitude(1.0, 0.1, 0.174, 1e-3))
    x = np.array([0.5, -0.5, 0.5, -0.5, 0, 0, 0, 0])
    hip.step(0.0, reflex_state=[0, 0, 0, 0], cpg_x=x)
    hip.step(0.001, reflex_state=[1, 1, 0, 0], cpg_x=x)
    np.testing.assert_allclose(hip.output("mu"), 1.0)
    # Leg 1 crosses zero: only its mu changes, to mu0 (A_hmin / A_h0)^2.
    x2 = x.copy()
    x2[0] = -0.01
    hip.step(0.002, reflex_state=[1, 1, 0, 0], cpg_x=x2)
    mu = hip.output("mu")
    assert mu[0] == pytest.approx((0.174 / 0.1) ** 2)
    np.testing.assert_allclose(mu[1:], 1.0)
    # The reflex ends: mu returns to mu0 at the next zero crossing only.
    hip.step(0.003, reflex_state=[0, 1, 0, 0], cpg_x=x2)
    assert hip.output("mu")[0] == pytest.approx((0.174 / 0.1) ** 2)
    hip.step(0.004, reflex_state=[0, 1, 0, 0], cpg_x=x)
    np.testing.assert_allclose(hip.output("mu"), 1.0)


@pytest.fixture(scope="module")
def runner():
    builder = DiagramBuilder()
    return make_runner(builder)


def test_knee_amplitude_at_lift_off_by_hand(runner):
    plant, sg, model, geo, index = runner
    hip_scale = 0.1134
    knee = Stepper(KneeAmplitude(geo, 0.35, hip_scale, 0.3, 1e-3))
    pctx = plant.CreateDefaultContext()
    from pydrake.math import RigidTransform
    plant.SetFreeBodyPose(pctx, plant.GetBodyByName("torso", model),
                          RigidTransform([0, 0, geo.standing_height]))
    feet = np.array([plant.GetBodyByName(f"{leg}_foot", model).EvalPoseInWorld(pctx)
                     .translation() for leg in LEGS]).reshape(-1)
    common = dict(reflex_state=[1, 1, 0, 0], roll_acc=5.0, mu=np.ones(8),
                  feet_position=feet)
    y_before = np.array([0.01, -0.5, 0.01, -0.5, 0, 0, 0, 0])
    y_after = np.array([0.01, -0.5, -0.01, -0.5, 0, 0, 0, 0])     # leg 3 (RH) lifts
    knee.step(0.0, cpg_y=y_before, **common)
    knee.step(0.001, cpg_y=y_after, **common)
    a_k = knee.output("knee_amplitude")
    # RH: distance to the support line RF-LH through the body centre, at the
    # standing posture: |cross(u, w)| / |u| with u = LH - RF, w = RH - RF
    # (the feet under the hips, from the model).
    hip = {leg: geo.legs[leg].hip_in_torso[:2] for leg in LEGS}
    u = hip["lh"] - hip["rf"]
    w = hip["rh"] - hip["rf"]
    l_c = abs(u[0] * w[1] - u[1] * w[0]) / np.linalg.norm(u)
    h_c = 0.5 * 5.0 * 0.3 ** 2 * l_c          # positive roll: the right foot drops
    g = geo.legs["rh"]
    expected = min_knee_amplitude(g.hip_to_foot, hip_scale, g.thigh_length, g.thigh_angle,
                                  g.shank_length, g.shank_angle, h_c)
    assert expected > 0.35
    assert a_k[2] == pytest.approx(expected, rel=1e-6)
    assert knee.output("knee_lift")[2] == pytest.approx(h_c, rel=1e-6)
    np.testing.assert_allclose(a_k[[0, 1, 3]], 0.35)      # no lift-off: unchanged
    # A left foot lifting while the body rolls right rises: no extra lift.
    knee2 = Stepper(KneeAmplitude(geo, 0.35, hip_scale, 0.3, 1e-3))
    yb = np.array([0.01, 0.5, 0.5, 0.5, 0, 0, 0, 0])
    ya = np.array([-0.01, 0.5, 0.5, 0.5, 0, 0, 0, 0])    # leg 1 (LF) lifts
    knee2.step(0.0, cpg_y=yb, **common)
    knee2.step(0.001, cpg_y=ya, **common)
    assert knee2.output("knee_amplitude")[0] == pytest.approx(0.35)
    # The reflex ends: A_k0 and no lift come back as the leg next lifts.
    knee.step(0.002, cpg_y=y_before, **{**common, "reflex_state": [0, 1, 0, 0]})
    assert knee.output("knee_amplitude")[2] == pytest.approx(expected, rel=1e-6)
    knee.step(0.003, cpg_y=y_after, **{**common, "reflex_state": [0, 1, 0, 0]})
    np.testing.assert_allclose(knee.output("knee_amplitude"), 0.35)
    np.testing.assert_allclose(knee.output("knee_lift"), 0.0)


def test_knee_lift_cap(runner):
    plant, sg, model, geo, index = runner
    knee = KneeAmplitude(geo, 0.35, 0.1134, 0.3, 1e-3, max_lift=0.05)
    _, h_c = knee.amplitude_for(2, 200.0, 0.25, 1.0)
    assert h_c == pytest.approx(0.05)
