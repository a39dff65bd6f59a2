"""LIPM (Eqs. 16-19), capture point, yardsticks and the LateralStepPlanner."""

import math

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from helpers import step_discrete
from runner_drake.config import ConfigError, CpgConfig, PlantConfig, ReflexConfig
from runner_drake.joints import linkage_ratio
from runner_drake.lipm import (
    LateralStepPlanner,
    capturability_distance,
    capture_point,
    foot_reach,
    lipm_frequency,
    lipm_propagate,
    lipm_transition,
    tipping_impulse,
)
from runner_drake.model import make_runner


def integrate_lipm(x, xd, p, t, q, n=20000):
    """RK4 of xdd = q^2 (x - p)."""
    h = t / n
    f = lambda s: np.array([s[1], q * q * (s[0] - p)])
    s = np.array([x, xd], float)
    for _ in range(n):
        k1 = f(s); k2 = f(s + h / 2 * k1); k3 = f(s + h / 2 * k2); k4 = f(s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s


@pytest.mark.parametrize("x0,xd0,p,t", [(0.0, 0.8, 0.05, 0.3), (0.02, -0.4, -0.1, 0.5),
                                        (0.1, 0.0, 0.0, 0.2)])
def test_transition_matches_numerical_integration(x0, xd0, p, t):
    q = lipm_frequency(0.31)
    assert q == pytest.approx(math.sqrt(9.81 / 0.31))
    np.testing.assert_allclose(lipm_propagate(x0, xd0, p, t, q),
                               integrate_lipm(x0, xd0, p, t, q), rtol=1e-7, atol=1e-9)


def test_transition_matrix_form():
    q, t = 5.0, 0.2
    T = lipm_transition(t, q)
    np.testing.assert_allclose(T, [[math.cosh(1.0), math.sinh(1.0) / 5],
                                   [5 * math.sinh(1.0), math.cosh(1.0)]])
    # Composition: T(a) T(b) = T(a + b).
    np.testing.assert_allclose(lipm_transition(0.1, q) @ lipm_transition(0.15, q),
                               lipm_transition(0.25, q))


def test_step_at_the_capture_point_brings_the_com_to_rest():
    q = lipm_frequency(0.31)
    x0, xd0 = 0.0, 1.2
    xi = capture_point(x0, xd0, q)
    assert xi == pytest.approx(1.2 / q)
    x, xd = lipm_propagate(x0, xd0, xi, 3.0, q)
    assert xd == pytest.approx(0.0, abs=1e-6)
    assert x == pytest.approx(xi, abs=1e-6)
    # A shorter step lets it fall on, a longer one sends it back.
    assert lipm_propagate(x0, xd0, 0.9 * xi, 1.0, q)[1] > 0.1
    assert lipm_propagate(x0, xd0, 1.1 * xi, 1.0, q)[1] < -0.1


def test_tipping_yardstick_matches_notes():
    # NOTES.md: 22 kg at z = 0.34 m: r = 0.15 m about 20 N s, r = 0.30 m about 45 N s.
    I_roll = 0.44
    assert tipping_impulse(22.0, 0.34, 0.15, I_roll) == pytest.approx(20.0, rel=0.05)
    assert tipping_impulse(22.0, 0.34, 0.30, I_roll) == pytest.approx(45.0, rel=0.05)


def test_capturability_recursion():
    q, dt = 5.6, 0.3
    assert capturability_distance(0, 0.2, dt, 0.05, q) == pytest.approx(0.05)
    d1 = (0.2 + 0.05 - 0.05) * math.exp(-q * dt) + 0.05
    assert capturability_distance(1, 0.2, dt, 0.05, q) == pytest.approx(d1)
    assert capturability_distance(2, 0.2, dt, 0.05, q) > d1


@pytest.fixture(scope="module")
def geometry():
    return make_runner(DiagramBuilder(), PlantConfig())[3]


def test_slide_travel_beyond_the_joint_range_is_an_error(geometry):
    with pytest.raises(ConfigError, match="reflex.slide_travel"):
        foot_reach(geometry, "rh", 0.05)
    assert foot_reach(geometry, "lf", 0.03) == pytest.approx(5.5 * 0.03)
    assert foot_reach(geometry, "rh", 0.03) == pytest.approx(6.08 * 0.03)


def planner(geometry, **kw):
    cfg = ReflexConfig(**kw)
    cpg = CpgConfig()
    p = LateralStepPlanner(cfg, geometry, cpg.swing_time, 1e-3)
    return p, p.CreateDefaultContext()


def inputs(active, direction, x, y, com=0.0, vel=0.0, zmp=0.0, feet=(0.15, -0.15, -0.15, 0.15)):
    return dict(reflex_state=[active, direction, 0.0, np.nan], cpg_x=x, cpg_y=y,
                com_lateral=com, com_lateral_velocity=vel, zmp_lateral=zmp,
                feet_lateral=feet)


def test_paper_strategy_steps_by_the_capture_point_at_zero_crossings(geometry):
    p, ctx = planner(geometry, strategy="paper")
    q = p.q
    # Legs 1, 3 mid-swing (x crossing up at y = -1), legs 2, 4 mid-stance.
    before = [-0.01, 0.01, -0.01, 0.01, -0.01, 0.01, -0.01, 0.01]
    after = [0.01, -0.01, 0.01, -0.01, 0.01, -0.01, 0.01, -0.01]
    y = [-1, 1, -1, 1, -1, 1, -1, 1]
    assert p.swing_time_left(0.0, -1.0) == pytest.approx(0.15)
    step_discrete(p, ctx, 0.0, **inputs(1.0, 1.0, before, y, vel=0.4))
    step_discrete(p, ctx, 0.001, **inputs(1.0, 1.0, after, y, vel=0.4))
    amp = p.GetOutputPort("lm_slide_amplitude").Eval(ctx)
    # Swing legs: a quarter of the swing left (0.15 s), stance legs: half a swing.
    for i in range(4):
        # Swing legs (y < 0): the phase atan2(y, x) runs to 0 at w_sw = pi / 0.3.
        t_left = (-math.atan2(y[i], after[i]) / (math.pi / 0.3) if y[i] < 0 else 0.15)
        x_td, xd_td = lipm_propagate(0.0, 0.4, 0.0, t_left, q)
        expected = min(xd_td / q, 5.5 * 0.03 if i < 2 else 6.08 * 0.03)
        assert amp[i] * linkage_ratio(["lf", "rf", "rh", "lh"][i]) == pytest.approx(
            expected, rel=1e-3)
    # A step against the push is never taken (condition i).
    p2, ctx2 = planner(geometry, strategy="paper")
    step_discrete(p2, ctx2, 0.0, **inputs(1.0, 1.0, before, y, vel=-0.4))
    step_discrete(p2, ctx2, 0.001, **inputs(1.0, 1.0, after, y, vel=-0.4))
    np.testing.assert_allclose(p2.GetOutputPort("lm_slide_amplitude").Eval(ctx2), 0.0)


def test_paper_strategy_limits_the_slide_travel(geometry):
    p, ctx = planner(geometry, strategy="paper")
    before = [-0.01] * 8
    after = [0.01] * 8
    y = [-1] * 8
    step_discrete(p, ctx, 0.0, **inputs(1.0, 1.0, before, y, vel=5.0))
    step_discrete(p, ctx, 0.001, **inputs(1.0, 1.0, after, y, vel=5.0))
    np.testing.assert_allclose(p.GetOutputPort("lm_slide_amplitude").Eval(ctx), 0.03)


def test_no_amplitude_change_between_zero_crossings(geometry):
    p, ctx = planner(geometry, strategy="paper")
    x = [0.5] * 8
    y = [-0.5] * 8
    step_discrete(p, ctx, 0.0, **inputs(0.0, 1.0, x, y, vel=1.0))
    for k in range(1, 5):
        step_discrete(p, ctx, k * 1e-3, **inputs(1.0, 1.0, x, y, vel=1.0))
    np.testing.assert_allclose(p.GetOutputPort("lm_slide_amplitude").Eval(ctx), 0.0)


def test_widen_moves_only_swinging_push_side_feet_out(geometry):
    p, ctx = planner(geometry, strategy="widen", brace_speed=2.0)
    # Push to the right: RF (2) and RH (3) are on the push side; RF swings.
    y = [1.0, -1.0, 1.0, -1.0, 0, 0, 0, 0]
    for k in range(200):
        step_discrete(p, ctx, k * 1e-3, **inputs(1.0, 1.0, [0.0] * 8, y))
    off = p.GetOutputPort("lm_foot_offset").Eval(ctx)
    assert off[1] == pytest.approx(5.5 * 0.03)        # RF out to its reach
    assert off[2] == 0.0                              # RH loaded: not moved
    assert off[0] == 0.0 and off[3] == 0.0            # far side untouched
    # 2 m/s: 0.165 m take 83 steps of 1 ms.
    p, ctx = planner(geometry, strategy="widen", brace_speed=2.0)
    for k in range(40):
        step_discrete(p, ctx, k * 1e-3, **inputs(1.0, 1.0, [0.0] * 8, y))
    assert p.GetOutputPort("lm_foot_offset").Eval(ctx)[1] == pytest.approx(0.08)


def test_brace_puts_the_foot_down_and_limits_lateral_force(geometry):
    p, ctx = planner(geometry, strategy="brace", brace_speed=4.0, hold_time=0.03,
                     yield_gain=1.0, stiff_when_wide=False, hold_stance=False,
                     lm_gain_boost=5.0)
    y = [1.0, -1.0, 1.0, -1.0, 0, 0, 0, 0]
    feet = (-0.15, 0.15, 0.15, -0.15)    # paper lateral: right is positive
    for k in range(100):
        step_discrete(p, ctx, k * 1e-3, **inputs(1.0, 1.0, [0.0] * 8, y, feet=feet))
    hold = p.GetOutputPort("leg_hold").Eval(ctx)
    assert hold[1] == pytest.approx(1.0) and hold[0] == hold[2] == hold[3] == 0.0
    limit = p.GetOutputPort("lm_force_limit").Eval(ctx)
    # Loaded: LF, RH (stance) and RF (held). F_max = m g r / z with the
    # outermost loaded push-side foot at r = 0.15 m, shared by three legs.
    f_max = geometry.total_mass * 9.81 * 0.15 / geometry.standing_com_height
    np.testing.assert_allclose(limit[[0, 1, 2]], f_max / 3, rtol=1e-6)
    assert limit[3] > 1e8                                 # LH swings: unlimited
    # Released: the limits go, the hold ramps out.
    for k in range(100, 140):
        step_discrete(p, ctx, k * 1e-3, **inputs(0.0, 1.0, [0.0] * 8, y, feet=feet))
    assert np.all(p.GetOutputPort("lm_force_limit").Eval(ctx) > 1e8)
    assert np.all(p.GetOutputPort("leg_hold").Eval(ctx) == 0.0)


def test_brace_keeps_the_push_side_stance_foot_planted_and_stiffens_lm(geometry):
    p, ctx = planner(geometry, strategy="brace", hold_stance=True, lm_gain_boost=5.0)
    y = [1.0, -1.0, 1.0, -1.0, 0, 0, 0, 0]
    feet = (-0.15, 0.15, 0.15, -0.15)
    step_discrete(p, ctx, 0.0, **inputs(0.0, 1.0, [0.0] * 8, y, feet=feet))
    np.testing.assert_allclose(p.GetOutputPort("lm_gain").Eval(ctx), 1.0)
    for k in range(1, 100):
        step_discrete(p, ctx, k * 1e-3, **inputs(1.0, 1.0, [0.0] * 8, y, feet=feet))
    hold = p.GetOutputPort("leg_hold").Eval(ctx)
    assert hold[2] == pytest.approx(1.0)            # RH, in stance: stays down
    assert hold[1] == pytest.approx(1.0)            # RF: out, then down
    assert hold[0] == 0.0 and hold[3] == 0.0        # far side trots on
    np.testing.assert_allclose(p.GetOutputPort("lm_gain").Eval(ctx), 5.0)


def test_brace_crouches_at_its_speed_and_rises_after(geometry):
    """body_drop ramps to crouch_depth at crouch_speed while active (1 ms
    period: 2 m/s is 2 mm a step) and back at rise_speed; 'paper' never."""
    p, ctx = planner(geometry, strategy="brace", crouch_depth=0.1, crouch_speed=2.0,
                     rise_speed=0.2)
    y = [1.0, -1.0, 1.0, -1.0, 0, 0, 0, 0]
    feet = (-0.15, 0.15, 0.15, -0.15)
    drop = []
    for k in range(80):
        step_discrete(p, ctx, k * 1e-3, **inputs(1.0, 1.0, [0.0] * 8, y, feet=feet))
        drop.append(p.GetOutputPort("body_drop").Eval(ctx)[0])
    assert drop[9] == pytest.approx(0.02)          # 10 steps x 2 mm
    assert drop[-1] == pytest.approx(0.1)          # held at the depth
    for k in range(80, 180):
        step_discrete(p, ctx, k * 1e-3, **inputs(0.0, 1.0, [0.0] * 8, y, feet=feet))
    assert p.GetOutputPort("body_drop").Eval(ctx)[0] == pytest.approx(0.1 - 100 * 0.2e-3)
    for k in range(180, 600):
        step_discrete(p, ctx, k * 1e-3, **inputs(0.0, 1.0, [0.0] * 8, y, feet=feet))
    assert p.GetOutputPort("body_drop").Eval(ctx)[0] == 0.0
    paper, pctx = planner(geometry, strategy="paper", crouch_depth=0.1)
    for k in range(50):
        step_discrete(paper, pctx, k * 1e-3, **inputs(1.0, 1.0, [0.0] * 8, y, feet=feet))
    assert paper.GetOutputPort("body_drop").Eval(pctx)[0] == 0.0


def test_yardsticks_include_the_crouched_stance(geometry):
    from runner_drake.lipm import yardsticks
    cfg = ReflexConfig(crouch_depth=0.1)
    y = yardsticks(geometry, cfg, 0.2, 0.3)
    zc = geometry.standing_com_height - 0.1
    assert y["crouched_com_height"] == pytest.approx(zc)
    want = tipping_impulse(geometry.total_mass, zc, y["half_stance_width"] + y["foot_reach"],
                           geometry.roll_inertia) / 0.2
    assert y["tipping_force_spread_crouched"] == pytest.approx(want)
    assert y["tipping_force_spread_crouched"] > y["tipping_force_spread"]
    assert "tipping_force_spread_crouched" not in yardsticks(
        geometry, ReflexConfig(crouch_depth=0.0), 0.2, 0.3)
