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


# The rules one update at a time.

from runner_drake.core.amplitudes import (KNEE_DONE, KNEE_IDLE, KNEE_LAYOUT, KNEE_LIFT,
                                          knee_update, support_line_distances)


def test_knee_update_says_what_to_do_for_each_case():
    K = KNEE_LAYOUT
    a0 = 0.3
    y_stance = np.array([0.5, 0.5, 0.5, 0.5])
    rest = K.pack(knee_amplitude=[a0] * 4, prev_hip_y=y_stance)
    # Idle with nothing to undo: only the y memory moves.
    s, what = knee_update(rest, False, np.array([0.4, -0.2, 0.4, 0.0]), a0)
    assert what == KNEE_IDLE
    np.testing.assert_array_equal(s[K.prev_hip_y], [0.4, -0.2, 0.4, 0.0])
    np.testing.assert_array_equal(s[K.knee_amplitude], [a0] * 4)
    # Stepping, a foot lifts (y from > 0 to <= 0, 0 itself counts): LIFT.
    for y in ([0.4, 0.0, 0.4, 0.4], [0.4, -0.1, 0.4, 0.4]):
        assert knee_update(rest, True, np.array(y), a0)[1] == KNEE_LIFT
    # Stepping, no foot lifts (from 0 is no lift; staying up is none).
    up = K.pack(knee_amplitude=[a0] * 4, prev_hip_y=[0.0, 0.5, 0.5, 0.5])
    assert knee_update(up, True, np.array([-0.1, 0.6, 0.6, 0.6]), a0)[1] == KNEE_DONE
    # A touchdown (y from <= 0 to > 0) is no lift either.
    down = K.pack(knee_amplitude=[a0] * 4, prev_hip_y=[-0.2, 0.5, 0.5, 0.5])
    assert knee_update(down, True, np.array([0.3, 0.6, 0.6, 0.6]), a0)[1] == KNEE_DONE
    # Idle with an amplitude or a lift left over (any leg, either part):
    # each foot gets A_k0 and h_c 0 back as it lifts, the others keep theirs.
    for part, value in (("knee_amplitude", 0.2), ("knee_lift", 0.01)):
        for leg in range(4):
            s0 = rest.copy()
            s0[K[part].start + leg] = value
            s, what = knee_update(s0, False, np.array([0.4, 0.4, 0.4, 0.4]), a0)
            assert what == KNEE_DONE, (part, leg)
            np.testing.assert_array_equal(s[K[part]], s0[K[part]])        # no lift yet
            y = np.array([0.4, 0.4, 0.4, 0.4])
            y[leg] = -0.1
            s, what = knee_update(s0, False, y, a0)
            assert what == KNEE_DONE
            np.testing.assert_array_equal(s[K.knee_amplitude], [a0] * 4)
            np.testing.assert_array_equal(s[K.knee_lift], 0.0)


def test_support_line_distances_by_hand():
    """Legs 1 LF, 2 RF, 3 RH, 4 LH; LF and RH are one diagonal. A rectangle
    0.48 x 0.30: each foot's distance from the other diagonal's line is
    0.48 * 0.30 / |diagonal|; a foot moved onto that line is at 0."""
    feet = np.array([[0.24, 0.15, 0.02], [0.24, -0.15, 0.0], [-0.24, -0.15, 0.0],
                     [-0.24, 0.15, 0.5]])
    d = 0.48 * 0.30 / math.hypot(0.48, 0.30)
    np.testing.assert_allclose(support_line_distances(feet), [d] * 4)
    on_line = feet.copy()
    on_line[0, :2] = [0.0, 0.0]              # LF on the RF-LH line (the centre)
    assert support_line_distances(on_line)[0] == pytest.approx(0.0, abs=1e-12)
    skew = on_line.copy()
    skew[1, :2] = [0.1, -0.4]                # RF off the LF-RH line, asymmetrically
    out = support_line_distances(skew)
    # RF from the line through LF (0, 0) and RH (-0.24, -0.15).
    u = np.array([-0.24, -0.15])
    w = np.array([0.1, -0.4])
    assert out[1] == pytest.approx(abs(u[0] * w[1] - u[1] * w[0]) / np.linalg.norm(u))
    # LH from the line through LF and RH as well.
    w = np.array([-0.24, 0.15])
    assert out[3] == pytest.approx(abs(u[0] * w[1] - u[1] * w[0]) / np.linalg.norm(u))


def test_hip_update_by_hand():
    from runner_drake.core.amplitudes import HIP_LAYOUT, hip_update
    H = HIP_LAYOUT
    mu0, mu_s = 1.0, 1.6
    mem = H.pack(mu=[mu0] * 8, prev_hip_x=[0.5, -0.5, 0.5, -0.5])
    # Idle, every hip at mu0: nothing changes but the x memory; a zero x
    # keeps the memory.
    s, changed = hip_update(mem, False, np.array([-0.4, 0.0, 0.6, 0.3]), mu0, mu_s)
    assert changed is False
    np.testing.assert_array_equal(s[H.mu], mem[H.mu])
    np.testing.assert_array_equal(s[H.prev_hip_x], [-0.4, -0.5, 0.6, 0.3])
    # Active: the hips whose x changed sign (either way) take mu_stepping.
    s, changed = hip_update(mem, True, np.array([-0.4, -0.1, 0.6, 0.3]), mu0, mu_s)
    assert changed is True
    np.testing.assert_array_equal(s[H.mu][:4], [mu_s, mu0, mu0, mu_s])
    # No sign change: nothing to do, not changed.
    s, changed = hip_update(mem, True, np.array([0.4, -0.1, 0.6, -0.3]), mu0, mu_s)
    assert changed is False and np.all(s[H.mu][:4] == mu0)
    # Released with one hip (the fourth) still at mu_stepping: it goes back
    # to mu0 at its own sign change, the others stay.
    left = mem.copy()
    left[H.mu.start + 3] = mu_s
    s, changed = hip_update(left, False, np.array([-0.4, 0.5, 0.6, -0.3]), mu0, mu_s)
    assert changed is False and s[H.mu.start + 3] == mu_s
    s, changed = hip_update(left, False, np.array([-0.4, 0.5, 0.6, 0.3]), mu0, mu_s)
    assert changed is True
    np.testing.assert_array_equal(s[H.mu][:4], [mu0] * 4)


def test_the_filter_design_refuses_what_it_cannot_build():
    from runner_drake.config import ConfigError
    from runner_drake.core.filter import butterworth_state_space
    for cutoff, order in ((0.0, 2), (-1.0, 2), (1.0, 0)):
        with pytest.raises(ConfigError, match="cut-off > 0 and order >= 1"):
            butterworth_state_space(cutoff, order)
    A, B, C, D = butterworth_state_space(0.5, 1)            # a cut-off under 1 Hz
    assert A[0, 0] == pytest.approx(-2 * math.pi * 0.5)
