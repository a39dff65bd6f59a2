"""The step planner strategies (paper, widen, brace) and the crouch, on
synthetic signals."""

import math

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from helpers import Stepper
from runner_drake.config import CpgConfig, ReflexConfig, with_overrides
from runner_drake.robots.runner import RUNNER
from runner_drake.core.lipm import lipm_propagate
from runner_drake.core.planner import PLANNERS, make_planner
from runner_drake.core.planner.crouch import crouch_step
from runner_drake.core.planner.paper import paper_commands, paper_idle_step
from runner_drake.systems.model import make_runner


@pytest.fixture(scope="module")
def geometry():
    return make_runner(DiagramBuilder())[3]


def planner(geometry, strategy, **fields):
    """(planner block, its stepper) of ``strategy`` with ReflexConfig fields
    replaced (``widen__spread_speed=2.0`` sets reflex.widen.spread_speed)."""
    cfg = with_overrides(ReflexConfig(), strategy=strategy,
                         **{k.replace("__", "."): v for k, v in fields.items()})
    block = make_planner(cfg, geometry, CpgConfig().swing_time, 1e-3)
    return block, Stepper(block)


def inputs(active, direction, x, y, com=0.0, vel=0.0, zmp=0.0, feet=(0.15, -0.15, -0.15, 0.15),
           forward_velocity=0.0):
    """Planner inputs; the world signals (Drake: x forward, y left) agree
    with the lateral ones (paper lateral = -y), the feet 0.24 m fore and aft."""
    fore = (0.24, 0.24, -0.24, -0.24)
    return dict(reflex_state=[active, direction, 0.0, np.nan], cpg_x=x, cpg_y=y,
                com_lateral=com, com_lateral_velocity=vel, zmp_lateral=zmp,
                feet_lateral=feet, com=[0.0, -com, 0.35],
                com_velocity=[forward_velocity, -vel, 0.0], zmp_forward=0.0,
                feet_position=np.ravel([[f, -l, 0.02] for f, l in zip(fore, feet)]))


def test_paper_strategy_steps_by_the_capture_point_at_zero_crossings(geometry):
    p, p_run = planner(geometry, "paper_literal")
    q = p.q
    # Legs 1, 3 mid-swing (x crossing up at y = -1), legs 2, 4 mid-stance.
    before = [-0.01, 0.01, -0.01, 0.01, -0.01, 0.01, -0.01, 0.01]
    after = [0.01, -0.01, 0.01, -0.01, 0.01, -0.01, 0.01, -0.01]
    y = [-1, 1, -1, 1, -1, 1, -1, 1]
    assert p.swing_time_left(0.0, -1.0) == pytest.approx(0.15)
    p_run.step(0.0, **inputs(1.0, 1.0, before, y, vel=0.4))
    p_run.step(0.001, **inputs(1.0, 1.0, after, y, vel=0.4))
    amp = p_run.output("lm_slide_amplitude")
    # Swing legs: a quarter of the swing left (0.15 s), stance legs: half a swing.
    for i in range(4):
        # Swing legs (y < 0): the phase atan2(y, x) runs to 0 at w_sw = pi / 0.3.
        t_left = (-math.atan2(y[i], after[i]) / (math.pi / 0.3) if y[i] < 0 else 0.15)
        x_td, xd_td = lipm_propagate(0.0, 0.4, 0.0, t_left, q)
        expected = min(xd_td / q, 5.5 * 0.03 if i < 2 else 6.08 * 0.03)
        assert amp[i] * RUNNER.linkage_ratio[["lf", "rf", "rh", "lh"][i]] == pytest.approx(
            expected, rel=1e-3)
    # A step against the push is never taken (condition i).
    p2, p2_run = planner(geometry, "paper_literal")
    p2_run.step(0.0, **inputs(1.0, 1.0, before, y, vel=-0.4))
    p2_run.step(0.001, **inputs(1.0, 1.0, after, y, vel=-0.4))
    np.testing.assert_allclose(p2_run.output("lm_slide_amplitude"), 0.0)


def test_paper_strategy_limits_the_slide_travel(geometry):
    p, p_run = planner(geometry, "paper_literal")
    before = [-0.01] * 8
    after = [0.01] * 8
    y = [-1] * 8
    p_run.step(0.0, **inputs(1.0, 1.0, before, y, vel=5.0))
    p_run.step(0.001, **inputs(1.0, 1.0, after, y, vel=5.0))
    np.testing.assert_allclose(p_run.output("lm_slide_amplitude"), 0.03)


@pytest.mark.parametrize("strategy", ["paper", "paper_literal"])
def test_no_amplitude_change_between_zero_crossings(geometry, strategy):
    p, p_run = planner(geometry, strategy)
    x = [0.5] * 8
    y = [-0.5] * 8
    p_run.step(0.0, **inputs(0.0, 1.0, x, y, vel=1.0))
    for k in range(1, 5):
        p_run.step(k * 1e-3, **inputs(1.0, 1.0, x, y, vel=1.0))
    np.testing.assert_allclose(p_run.output("lm_slide_amplitude"), 0.0)
    np.testing.assert_allclose(p_run.output("lm_foot_offset"), 0.0)


def _foot(p_run, ratio, x_lm):
    """The joint map's lateral foot command (m): offset + ratio X_L x_lm."""
    return (p_run.output("lm_foot_offset")
            + ratio * p_run.output("lm_slide_amplitude") * np.asarray(x_lm))


def _gait(phase):
    """Synthetic oscillators at a trot phase (rad): legs 1, 3 at ``phase``,
    legs 2, 4 half a cycle later; each LM oscillator on its hip's circle."""
    hip = [phase, phase + math.pi, phase, phase + math.pi]
    x = [math.cos(-math.pi + a) for a in hip]       # -1 at lift-off (y crossing down)
    y = [math.sin(-math.pi + a) for a in hip]       # < 0 in swing
    return x + x, y + y


def test_paper_stance_hold_moves_only_swing_feet_and_keeps_the_command_continuous(
        geometry):
    p, p_run = planner(geometry, "paper")
    ratio = p.ratio
    feet, lateral = [], []
    n = 600
    for k in range(n + 1):          # one gait cycle: legs 1, 3 swing first
        x, y = _gait(2 * math.pi * k / n - 1e-6)
        p_run.step(k * 1e-3, **inputs(1.0, 1.0, x, y, vel=0.4))
        feet.append(_foot(p_run, ratio, x[4:]))
        lateral.append(y[:4])
    feet, stance = np.array(feet), np.array(lateral) > 0
    # Continuous: no command jumps by more than a tenth of the reach.
    assert np.max(np.abs(np.diff(feet, axis=0))) < 0.1 * p.reach.max()
    # A loaded leg does not move while it stays in stance.
    for i in range(4):
        runs = np.split(np.arange(n + 1), np.where(np.diff(stance[:, i].astype(int)))[0] + 1)
        for run in runs:
            if stance[run[0], i] and len(run) > 2:
                assert np.ptp(feet[run[1:], i]) < 1e-12
    # Every foot ends the cycle stepped toward the push (to the right).
    assert np.all(feet[-1] > 0.02)


def test_paper_release_runs_the_lm_oscillators_until_every_leg_is_home(geometry):
    literal, literal_run = planner(geometry, "paper_literal")
    p, p_run = planner(geometry, "paper")
    n = 600
    keep = []
    for k in range(3 * n):
        x, y = _gait(2 * math.pi * k / n - 1e-6)
        active = 1.0 if k < n else 0.0           # the reflex ends after a cycle
        p_run.step(k * 1e-3, **inputs(active, 1.0, x, y, vel=0.4))
        literal_run.step(k * 1e-3, **inputs(active, 1.0, x, y, vel=0.4))
        keep.append(p_run.output("lm_keep_running")[0])
        assert literal_run.output("lm_keep_running")[0] == 0.0
    keep = np.array(keep)
    assert keep[n - 1] == 1.0 and keep[n + 10] == 1.0    # still moving after release
    assert keep[-1] == 0.0                               # all home within two cycles
    np.testing.assert_allclose(p_run.output("lm_foot_offset"), 0.0)
    np.testing.assert_allclose(p_run.output("lm_slide_amplitude"), 0.0)


def test_paper_lm_drive_is_a_lead_screw(geometry):
    assert np.all(planner(geometry, "paper")[1].output("lm_gain") == 10.0)
    assert np.all(planner(geometry, "paper", paper__lead_screw_gain=3.0)[1]
                  .output("lm_gain") == 3.0)
    assert np.all(planner(geometry, "paper_literal")[1].output("lm_gain") == 1.0)


def test_widen_moves_only_swinging_push_side_feet_out(geometry):
    p, p_run = planner(geometry, "widen", widen__spread_speed=2.0)
    # Push to the right: RF (2) and RH (3) are on the push side; RF swings.
    y = [1.0, -1.0, 1.0, -1.0, 0, 0, 0, 0]
    for k in range(200):
        p_run.step(k * 1e-3, **inputs(1.0, 1.0, [0.0] * 8, y))
    off = p_run.output("lm_foot_offset")
    assert off[1] == pytest.approx(5.5 * 0.03)        # RF out to its reach
    assert off[2] == 0.0                              # RH loaded: not moved
    assert off[0] == 0.0 and off[3] == 0.0            # far side untouched
    # 2 m/s: 0.165 m take 83 steps of 1 ms.
    p, p_run = planner(geometry, "widen", widen__spread_speed=2.0)
    for k in range(40):
        p_run.step(k * 1e-3, **inputs(1.0, 1.0, [0.0] * 8, y))
    assert p_run.output("lm_foot_offset")[1] == pytest.approx(0.08)


def test_brace_puts_the_foot_down_and_limits_lateral_force(geometry):
    p, p_run = planner(geometry, "brace", widen__spread_speed=4.0, brace__hold_time=0.03,
                     brace__yield_gain=1.0, brace__stiff_when_wide=False, brace__hold_stance=False,
                     widen__lm_gain_boost=5.0)
    y = [1.0, -1.0, 1.0, -1.0, 0, 0, 0, 0]
    feet = (-0.15, 0.15, 0.15, -0.15)    # paper lateral: right is positive
    for k in range(100):
        p_run.step(k * 1e-3, **inputs(1.0, 1.0, [0.0] * 8, y, feet=feet))
    hold = p_run.output("leg_hold")
    assert hold[1] == pytest.approx(1.0) and hold[0] == hold[2] == hold[3] == 0.0
    limit = p_run.output("lm_force_limit")
    # Loaded: LF, RH (stance) and RF (held). F_max = m g r / z with the
    # outermost loaded push-side foot at r = 0.15 m, shared by three legs.
    f_max = geometry.total_mass * 9.81 * 0.15 / geometry.standing_com_height
    np.testing.assert_allclose(limit[[0, 1, 2]], f_max / 3, rtol=1e-6)
    assert limit[3] > 1e8                                 # LH swings: unlimited
    # Released: the limits go, the hold ramps out.
    for k in range(100, 140):
        p_run.step(k * 1e-3, **inputs(0.0, 1.0, [0.0] * 8, y, feet=feet))
    assert np.all(p_run.output("lm_force_limit") > 1e8)
    assert np.all(p_run.output("leg_hold") == 0.0)


def test_brace_keeps_the_push_side_stance_foot_planted_and_stiffens_lm(geometry):
    p, p_run = planner(geometry, "brace", brace__hold_stance=True, widen__lm_gain_boost=5.0)
    y = [1.0, -1.0, 1.0, -1.0, 0, 0, 0, 0]
    feet = (-0.15, 0.15, 0.15, -0.15)
    p_run.step(0.0, **inputs(0.0, 1.0, [0.0] * 8, y, feet=feet))
    np.testing.assert_allclose(p_run.output("lm_gain"), 1.0)
    for k in range(1, 100):
        p_run.step(k * 1e-3, **inputs(1.0, 1.0, [0.0] * 8, y, feet=feet))
    hold = p_run.output("leg_hold")
    assert hold[2] == pytest.approx(1.0)            # RH, in stance: stays down
    assert hold[1] == pytest.approx(1.0)            # RF: out, then down
    assert hold[0] == 0.0 and hold[3] == 0.0        # far side trots on
    np.testing.assert_allclose(p_run.output("lm_gain"), 5.0)


def test_brace_crouches_at_its_speed_and_rises_after(geometry):
    """body_drop ramps to crouch_depth at crouch_speed while active (1 ms
    period: 2 m/s is 2 mm a step) and back at rise_speed; 'paper' never."""
    p, p_run = planner(geometry, "brace", crouch__depth=0.1, crouch__speed=2.0,
                     crouch__rise_speed=0.2)
    y = [1.0, -1.0, 1.0, -1.0, 0, 0, 0, 0]
    feet = (-0.15, 0.15, 0.15, -0.15)
    drop = []
    for k in range(80):
        p_run.step(k * 1e-3, **inputs(1.0, 1.0, [0.0] * 8, y, feet=feet))
        drop.append(p_run.output("body_drop")[0])
    assert drop[9] == pytest.approx(0.02)          # 10 steps x 2 mm
    assert drop[-1] == pytest.approx(0.1)          # held at the depth
    for k in range(80, 180):
        p_run.step(k * 1e-3, **inputs(0.0, 1.0, [0.0] * 8, y, feet=feet))
    assert p_run.output("body_drop")[0] == pytest.approx(0.1 - 100 * 0.2e-3)
    for k in range(180, 600):
        p_run.step(k * 1e-3, **inputs(0.0, 1.0, [0.0] * 8, y, feet=feet))
    assert p_run.output("body_drop")[0] == 0.0
    paper, paper_run = planner(geometry, "paper", crouch__depth=0.1)
    for k in range(50):
        paper_run.step(k * 1e-3, **inputs(1.0, 1.0, [0.0] * 8, y, feet=feet))
    assert paper_run.output("body_drop")[0] == 0.0


def test_one_planner_per_strategy_behind_one_interface(geometry):
    for name, cls in PLANNERS.items():
        block, _ = planner(geometry, name)
        assert type(block) is cls and block.strategy == name
        assert block.name == "lateral_step_planner"
        assert set(block.outputs) == {"lm_slide_amplitude", "lm_foot_offset", "leg_hold",
                                      "lm_force_limit", "plan", "lm_gain", "body_drop",
                                      "lm_keep_running"}


def test_crouch_rule_by_hand():
    cfg = with_overrides(ReflexConfig(), **{"crouch.depth": 0.1, "crouch.speed": 2.0,
                                            "crouch.rise_speed": 0.2}).crouch
    assert crouch_step(0.0, True, cfg, 0.002) == pytest.approx(0.004)
    assert crouch_step(0.099, True, cfg, 0.002) == pytest.approx(0.1)       # no overshoot
    assert crouch_step(0.1, False, cfg, 0.002) == pytest.approx(0.1 - 0.0004)
    assert crouch_step(1e-13, False, cfg, 0.002) == 0.0


def test_paper_diagonal_pendulum_is_the_lateral_one_turned_into_the_stance_diagonal(
        geometry):
    """With the CoG and ZMP on the stance diagonal and a purely lateral
    velocity, the diagonal pendulum plans the lateral rule's step (the
    normal's lateral component cancels); a forward velocity adds its
    component along the normal, scaled the same way."""
    before = [-0.01, 0.01, -0.01, 0.01, -0.01, 0.01, -0.01, 0.01]
    after = [0.01, -0.01, 0.01, -0.01, 0.01, -0.01, 0.01, -0.01]
    y = [-1, 1, -1, 1, -1, 1, -1, 1]          # legs 2, 4 (RF, LH) in stance
    feet = (0.15, -0.15, -0.15, 0.15)
    steps = {}
    for rule, vf in (("lateral", 0.0), ("diagonal", 0.0), ("diagonal", 0.3)):
        p, run = planner(geometry, "paper", paper__foothold=rule)
        run.step(0.0, **inputs(1.0, 1.0, before, y, vel=0.2, feet=feet, forward_velocity=vf))
        run.step(0.001, **inputs(1.0, 1.0, after, y, vel=0.2, feet=feet, forward_velocity=vf))
        steps[(rule, vf)] = run.memory[p.layout.lm_step].copy()
    np.testing.assert_allclose(steps[("diagonal", 0.0)], steps[("lateral", 0.0)], rtol=1e-12)
    # RF (0.24, -0.15 lateral) to LH (-0.24, 0.15): u = (0.30, -0.48) / |.| in
    # (lateral, forward), n = (0.48, 0.30) / |.|: a forward velocity v_f adds
    # v_f n_f / n_l = 0.625 v_f to the lateral velocity the step is planned with.
    q = p.q
    for i in range(4):
        t_left = (-math.atan2(y[i], after[i]) / (math.pi / 0.3) if y[i] < 0 else 0.15)
        expected = (0.2 + 0.625 * 0.3) * math.cosh(q * t_left) / q
        assert steps[("diagonal", 0.3)][i] == pytest.approx(min(expected, p.reach[i]), rel=1e-9)


from runner_drake.core.block import Inputs
from runner_drake.core.joints import UNLIMITED
from runner_drake.core.planner.base import PLANNER_LAYOUT, at_rest, lm_moving
from runner_drake.core.planner.widen import brace_hold


def test_at_rest_and_lm_moving_see_every_part_of_the_memory(geometry):
    p, _ = planner(geometry, "brace")
    L = PLANNER_LAYOUT
    rest = np.array(p.memory0, dtype=float)
    assert at_rest(rest) and not lm_moving(rest)
    for part, moving in (("slide_amplitude", True), ("foot_offset", True), ("lm_step", True),
                         ("lm_held", True), ("leg_hold", False), ("lm_force_limit", False)):
        for i in range(4):
            s = rest.copy()
            s[L[part].start + i] = 0.01 if part != "lm_force_limit" else 100.0
            assert not at_rest(s), (part, i)
            assert lm_moving(s) == moving, (part, i)
    for part in ("plan", "body_drop"):
        s = rest.copy()
        s[L[part].stop - 1] = 1.0
        assert not at_rest(s) and not lm_moving(s), part
    s = rest.copy()
    s[L.plan.start] = 0.3                       # an offset planned, no step yet
    assert at_rest(s)


def _brace_limits(p, offset, hold, swinging, push_side, feet, com=0.0, active=True,
                  direction=1.0):
    L = PLANNER_LAYOUT
    s = np.array(p.memory0, dtype=float)
    s[L.foot_offset] = offset
    s[L.leg_hold] = hold
    limit = brace_hold(s, active, direction, np.asarray(swinging), np.asarray(push_side),
                       np.asarray(feet, dtype=float), com, p.params)
    return s[L.leg_hold], np.asarray(limit)


def test_brace_holds_and_yields_by_its_rule(geometry):
    """F_max = yield_gain m g r / z about the outermost loaded push-side foot
    (r from the CoM, towards the push), shared by the loaded legs; a planted
    wide push-side leg is stiff; a swinging push-side foot goes down only
    once hold_reach of the way out, at period / hold_time a tick."""
    p, _ = planner(geometry, "brace", brace__hold_stance=False, brace__hold_time=0.01)
    reach = p.config.widen.fraction * p.reach
    push_side = [False, True, True, False]
    swinging = [True, True, False, False]          # LF, RF swing; RH, LH stance
    feet = np.array([0.15, -0.25, -0.18, 0.15])     # lateral, positive right
    # RF out only half way: not put down; RH in stance (not held without
    # hold_stance); loaded: RH, LH; r = RH's 0.18 m plus the CoM's 0.02 m
    # to the left.
    hold, limit = _brace_limits(p, [0.0, 0.5 * reach[1], 0.0, 0.0], np.zeros(4), swinging,
                                push_side, -feet, com=-0.02)
    np.testing.assert_allclose(hold, 0.0)
    f_max = p.config.brace.yield_gain * p.weight * (0.18 + 0.02) / p.com_height
    np.testing.assert_allclose(limit, [UNLIMITED, UNLIMITED, f_max / 2, f_max / 2])
    # RF all the way out: goes down at 1 ms / 10 ms a tick; still swinging,
    # so not loaded until fully down.
    hold, limit = _brace_limits(p, [0.0, reach[1], 0.0, 0.0], np.zeros(4), swinging,
                                push_side, -feet)
    np.testing.assert_allclose(hold, [0.0, 0.1, 0.0, 0.0])
    # Fully down and wide: loaded and stiff; the edge is now RF's 0.25 m.
    hold, limit = _brace_limits(p, [0.0, reach[1], 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], swinging,
                                push_side, -feet)
    f_max = p.config.brace.yield_gain * p.weight * 0.25 / p.com_height
    np.testing.assert_allclose(limit, [UNLIMITED, UNLIMITED, f_max / 3, f_max / 3])
    # The far side's feet do not count as the edge, however far out.
    far = np.array([0.9, -0.25, -0.18, 0.15])
    _, limit2 = _brace_limits(p, [0.0, reach[1], 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], swinging,
                              push_side, -far)
    np.testing.assert_allclose(limit2, limit)
    # Pushed left: the edge is measured the other way.
    _, left = _brace_limits(p, [0.0, 0.0, 0.0, 0.0], np.zeros(4), [False] * 4,
                            [True, False, False, True], -feet, direction=-1.0)
    f_max = p.config.brace.yield_gain * p.weight * 0.15 / p.com_height
    np.testing.assert_allclose(left, [f_max / 4] * 4)
    # Not active: the hold ramps out, nothing is limited.
    hold, limit = _brace_limits(p, [0.0, reach[1], 0.0, 0.0], [0.0, 0.5, 0.0, 0.0], swinging,
                                push_side, -feet, active=False)
    np.testing.assert_allclose(hold, [0.0, 0.4, 0.0, 0.0])
    assert np.all(limit == UNLIMITED)


def test_brace_options_hold_stance_hold_all_and_instant_hold(geometry):
    push_side = [False, True, True, False]
    swinging = [True, True, False, False]
    feet = -np.array([0.15, -0.15, -0.15, 0.15])
    p, _ = planner(geometry, "brace", brace__hold_stance=True, brace__hold_time=0.0)
    hold, _ = _brace_limits(p, np.zeros(4), np.zeros(4), swinging, push_side, feet)
    np.testing.assert_allclose(hold, [0.0, 0.0, 1.0, 0.0])   # RH in stance, at once
    p, _ = planner(geometry, "brace", brace__hold_stance=False, brace__hold_all=True,
                   brace__hold_time=0.0)
    hold, _ = _brace_limits(p, np.zeros(4), np.zeros(4), swinging, push_side, feet)
    np.testing.assert_allclose(hold, [1.0, 0.0, 0.0, 1.0])   # far side stops; RF, RH not down
    p, _ = planner(geometry, "brace", brace__stiff_when_wide=False)
    reach = p.config.widen.fraction * p.reach
    _, limit = _brace_limits(p, [0.0, reach[1], 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], swinging,
                             push_side, feet)
    assert limit[1] < UNLIMITED                                 # yields like the others
    # Wide means 90 % of the widen reach.
    p, _ = planner(geometry, "brace")
    _, limit = _brace_limits(p, [0.0, 0.9 * reach[1], 0.0, 0.0], [0.0, 1.0, 0.0, 0.0],
                             swinging, push_side, feet)
    assert limit[1] == UNLIMITED
    _, limit = _brace_limits(p, [0.0, 0.89 * reach[1], 0.0, 0.0], [0.0, 1.0, 0.0, 0.0],
                             swinging, push_side, feet)
    assert limit[1] < UNLIMITED


def test_the_diagonal_pendulum_uses_the_one_diagonal_in_stance(geometry):
    """stance = hip y > 0. Exactly one diagonal in stance (LF-RH or RF-LH):
    the diagonal's normal; both, neither, three legs, or a y of exactly 0
    on a stance leg: the lateral pendulum."""
    p, _ = planner(geometry, "paper", paper__foothold="diagonal")
    # A skewed stance, so that each diagonal has its own normal.
    feet = (0.15, -0.10, -0.20, 0.12)
    base = inputs(1.0, 1.0, [0.0] * 8, [0.0] * 8, com=0.01, vel=0.2, zmp=0.02, feet=feet,
                  forward_velocity=0.3)
    reader = Inputs(**base)
    lateral = (0.01, 0.2, 0.02, 1.0)

    def state(y):
        return p.pendulum_state(reader, np.array(y + [0.0] * 4, float))
    one = state([1.0, -1.0, 1.0, -1.0])
    other = state([-1.0, 1.0, -1.0, 1.0])
    assert one[3] != 1.0 and other[3] != 1.0 and one[3] != pytest.approx(other[3])
    for y in ([1.0, 1.0, 1.0, 1.0], [-1.0] * 4, [1.0, 1.0, 1.0, -1.0], [1.0, -1.0, 1.0, 1.0],
              [1.0, 0.0, 0.0, -1.0], [0.0, -1.0, 1.0, -1.0], [-1.0, 1.0, -1.0, 0.0],
              [1.0, -1.0, -1.0, 1.0]):
        assert state(y) == pytest.approx(lateral), y
    # y exactly 0 is swing: LF-RH with RF at 0 is still one diagonal.
    assert state([1.0, 0.0, 1.0, -1.0]) == pytest.approx(one)
    # The docstring's numbers for the RF-LH diagonal, in (lateral, forward)
    # coordinates: the feet at (feet_lateral, +-0.24), the CoM at (0.01, 0),
    # its velocity (0.2, 0.3), the ZMP at (0.02, 0).
    pa, pb = np.array([feet[1], 0.24]), np.array([feet[3], -0.24])
    u = (pb - pa) / np.linalg.norm(pb - pa)
    n = np.array([u[1], -u[0]])
    n = n if n[0] > 0 else -n
    com, vel, zmp = np.array([0.01, 0.0]), np.array([0.2, 0.3]), np.array([0.02, 0.0])
    assert other == pytest.approx((n @ (com - pa), n @ vel, n @ (zmp - pa), 1.0 / n[0]))


def test_widen_plan_by_hand_at_a_fraction_of_the_reach(geometry):
    """widen.fraction 0.5: a swinging push-side foot goes to half its reach
    at spread_speed; released, a swinging foot returns at return_speed and a
    stance foot stays; the plan records the capture-point offset and the
    planned step once per firing and is cleared when the reflex ends. A
    hold > 0 keeps a foot going out after it lands (y = 0 is stance)."""
    from runner_drake.core.lipm import capture_point
    from runner_drake.core.planner.base import PLAN_OFFSET, PLAN_STEP, PLAN_STEPS
    p, run = planner(geometry, "widen", widen__fraction=0.5, widen__spread_speed=2.0,
                     widen__return_speed=1.0)
    y = [0.0, -1.0, 1.0, -1.0, 0, 0, 0, 0]       # RF swings; LF's y = 0 is stance
    run.step(0.0, **inputs(1.0, 1.0, [0.0] * 8, y, com=0.01, vel=0.3))
    s = run.memory
    assert s[PLAN_OFFSET] == pytest.approx(capture_point(0.01, 0.3, p.q) - 0.01)
    assert s[PLAN_STEP] == pytest.approx(0.5 * p.reach.max())
    assert s[PLAN_STEPS] == 1.0
    np.testing.assert_allclose(run.output("lm_foot_offset"), [0.0, 0.002, 0.0, 0.0])
    for k in range(1, 200):
        run.step(k * 1e-3, **inputs(1.0, 1.0, [0.0] * 8, y, com=0.05, vel=0.0))
    assert run.memory[PLAN_STEPS] == 1.0                                   # planned once
    assert run.memory[PLAN_OFFSET] == pytest.approx(capture_point(0.01, 0.3, p.q) - 0.01)
    np.testing.assert_allclose(run.output("lm_foot_offset"), [0.0, 0.5 * p.reach[1], 0.0, 0.0])
    # Released: RF (still swinging) returns at 1 m/s, 1 mm a tick; the plan clears.
    run.step(0.2, **inputs(0.0, 1.0, [0.0] * 8, y))
    assert run.output("lm_foot_offset")[1] == pytest.approx(0.5 * p.reach[1] - 0.001)
    assert run.memory[PLAN_STEPS] == 0.0
    # In stance it stays where it is.
    stance = [0.0, 1.0, 1.0, -1.0, 0, 0, 0, 0]
    run.step(0.201, **inputs(0.0, 1.0, [0.0] * 8, stance))
    assert run.output("lm_foot_offset")[1] == pytest.approx(0.5 * p.reach[1] - 0.001)


def hold(p, s, active, x, y, steps):
    """The paper planner's stance hold (paper_commands) with ``steps``: leg
    -> the step A planned at its zero crossing this tick."""
    stepping, amounts = np.zeros(4, dtype=np.bool_), np.zeros(4)
    for i, a in steps.items():
        stepping[i], amounts[i] = True, a
    paper_commands(s, active, 1.0, np.asarray(x, float), np.asarray(y, float), stepping,
                   amounts, np.zeros(4), 0.0, p.params)


def test_the_paper_stance_hold_by_its_formula(geometry):
    """A new A in mid-swing: the foot goes f = f_0 + (A - f_0) (p - p_0) /
    (1 - p_0) along the swing progress p = (1 + x_lm) / 2 from where it is;
    at touchdown it is held, in stance it stays; after p_0 >= 0.95 it goes
    to A at once; released, a foot landing within 1 mm of home is home."""
    p, _ = planner(geometry, "paper", paper__stance="hold")
    L = PLANNER_LAYOUT
    s = np.array(p.memory0, dtype=float)
    s[L.prev_hip_y] = [-0.5, 0.5, 0.5, -0.5]          # LF, LH swing
    x = np.zeros(8)
    x[4] = -0.6                                       # LF's LM oscillator: p = 0.2
    y = np.array([-0.4, 0.5, 0.5, -0.4, 0, 0, 0, 0])
    hold(p, s, True, x, y, {0: 0.08})
    r = p.ratio[0]

    def foot(x_lm):
        return s[L.foot_offset][0] + s[L.slide_amplitude][0] * r * x_lm
    assert s[L.lm_progress0][0] == pytest.approx(0.2)
    assert foot(-0.6) == pytest.approx(0.0, abs=1e-15)            # from where it was
    assert foot(0.4) == pytest.approx(0.08 * (0.7 - 0.2) / 0.8)   # p = 0.7
    assert foot(1.0) == pytest.approx(0.08)                        # lands on A
    # LH swings with no step: it keeps its (zero) offset; the stance legs stay.
    assert s[L.foot_offset][3] == 0.0 and s[L.slide_amplitude][3] == 0.0
    # Touchdown at p = 1: held there, then in stance no amplitude.
    x[4] = 1.0
    s[L.prev_hip_y] = y[:4]
    hold(p, s, True, x, np.array([0.1, 0.5, 0.5, -0.4, 0, 0, 0, 0]), {})
    assert s[L.lm_held][0] == pytest.approx(0.08)
    assert (s[L.foot_offset][0], s[L.slide_amplitude][0]) == (pytest.approx(0.08), 0.0)
    # A step planned late in a swing (p_0 >= 0.95) goes to A at once.
    s2 = np.array(p.memory0, dtype=float)
    s2[L.prev_hip_y] = [-0.5, 0.5, 0.5, -0.5]
    x2 = np.zeros(8)
    x2[4] = 0.92                                       # p = 0.96
    hold(p, s2, True, x2, y, {0: 0.05})
    assert (s2[L.foot_offset][0], s2[L.slide_amplitude][0]) == (0.05, 0.0)
    # Released: a foot that lands within 1 mm of home is home.
    s3 = np.array(p.memory0, dtype=float)
    s3[L.prev_hip_y] = [-0.5, 0.5, 0.5, -0.5]
    s3[L.foot_offset][0] = 0.0009
    hold(p, s3, False, np.zeros(8), np.array([0.2, 0.5, 0.5, -0.4, 0, 0, 0, 0]), {})
    assert s3[L.lm_held][0] == 0.0
    s3 = np.array(p.memory0, dtype=float)
    s3[L.prev_hip_y] = [-0.5, 0.5, 0.5, -0.5]
    s3[L.foot_offset][0] = 0.0011
    hold(p, s3, False, np.zeros(8), np.array([0.2, 0.5, 0.5, -0.4, 0, 0, 0, 0]), {})
    assert s3[L.lm_held][0] == pytest.approx(0.0011)


def test_widen_moves_each_leg_by_its_rule(geometry):
    """One 1 ms tick pushed to the right (direction +1: the right legs RF
    and RH are the push side), leg by leg: RF swings, so it moves out at
    spread_speed; RH stands (y = 0.5, in (0, 1)) with a partial hold, so it
    moves out too; LF swings home at return_speed; LH stands and stays."""
    from runner_drake.core.planner.widen import widen_plan
    p, _ = planner(geometry, "widen", widen__fraction=0.5)
    L = PLANNER_LAYOUT
    s = np.array(p.memory0, dtype=float)
    s[L.foot_offset] = [0.03, 0.0, 0.01, -0.02]
    s[L.leg_hold] = [0.0, 0.0, 0.4, 0.0]
    y_hip = np.array([-0.3, -0.2, 0.5, 0.5])
    widen_plan(s, True, 1.0, y_hip, np.zeros(4), 0.01, 0.2, p.params)
    spread, back = 4.0 * 1e-3, 0.5 * 1e-3
    np.testing.assert_allclose(s[L.foot_offset], [0.03 - back, spread, 0.01 + spread, -0.02])
    # The plan: the capture offset xd / q and the step fraction x the
    # largest reach, once.
    assert s[L.plan.start] == pytest.approx(0.2 / p.q)
    assert s[L.plan.start + 1] == pytest.approx(0.5 * p.reach.max())
    assert s[L.plan.start + 2] == 1.0
    widen_plan(s, False, 0.0, y_hip, np.zeros(4), 0.01, 0.2, p.params)
    assert s[L.plan.start + 2] == 0.0


def test_brace_shares_the_limit_with_one_loaded_leg_and_holds_at_once(geometry):
    """hold_time 0 puts a leg down in one tick; with one leg loaded it takes
    the whole F_max; hold_all stops the far-side legs too."""
    p, _ = planner(geometry, "brace", brace__hold_stance=False, brace__hold_time=0.0,
                   brace__stiff_when_wide=False)
    reach = p.config.widen.fraction * p.reach
    swinging = [True, True, False, True]           # only RH loaded
    push_side = [False, True, True, False]
    feet = np.array([0.15, -0.25, -0.18, 0.15])
    hold, limit = _brace_limits(p, [0.0, reach[1], 0.0, 0.0], np.zeros(4), swinging,
                                push_side, -feet)
    np.testing.assert_allclose(hold, [0.0, 1.0, 0.0, 0.0])
    f_max = p.config.brace.yield_gain * p.weight * 0.25 / p.com_height
    np.testing.assert_allclose(limit, [UNLIMITED, f_max / 2, f_max / 2, UNLIMITED])
    hold, limit = _brace_limits(p, np.zeros(4), np.zeros(4), swinging, push_side, -feet)
    f_max = p.config.brace.yield_gain * p.weight * 0.18 / p.com_height
    np.testing.assert_allclose(limit, [UNLIMITED, UNLIMITED, f_max, UNLIMITED])
    p, _ = planner(geometry, "brace", brace__hold_all=True, brace__hold_time=0.0,
                   brace__hold_stance=False)
    hold, _ = _brace_limits(p, np.zeros(4), np.zeros(4), swinging, push_side, -feet)
    np.testing.assert_allclose(hold, [1.0, 0.0, 0.0, 1.0])


def test_the_improved_planner_step_at_rest_and_stepping(geometry):
    """At rest (idle, nothing left) nothing is written and the code is 0;
    stepping, the plan is written (2) and the LM oscillators' x remembered
    where it is not zero."""
    from runner_drake.core.planner.widen import improved_planner_step
    p, _ = planner(geometry, "brace")
    L = PLANNER_LAYOUT
    x = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.0, -0.7, 0.8])
    y = np.array([-0.1, 0.2, 0.3, -0.4, 0.0, 0.0, 0.0, 0.0])
    s = np.array(p.memory0, dtype=float)
    before = s.copy()
    assert improved_planner_step(s, False, 0.0, x, y, np.zeros(4), 0.0, 0.0, p.params) == 0
    np.testing.assert_array_equal(s, before)
    s[L.prev_lm_x] = [9.0, 9.0, 9.0, 9.0]
    assert improved_planner_step(s, True, 1.0, x, y, np.zeros(4), 0.0, 0.0, p.params) == 2
    np.testing.assert_array_equal(s[L.prev_lm_x], [0.5, 9.0, -0.7, 0.8])
    assert s[L.plan.start + 2] == 1.0


@pytest.mark.parametrize("stance", ["hold", "sweep"])
def test_the_paper_planner_s_compiled_step_where_it_needs_no_pendulum(geometry, stance):
    """paper_idle_step (the fused shell's compiled tick) against the block's
    own step on the ticks that plan no step: idle (at rest, or with steps
    left, a leg whose LM oscillator crosses zero stepping back to 0) and
    active with no zero crossing. The same memory to the bit, the same code."""
    from runner_drake.core.block import ALL, MEMORY, Inputs
    p, _ = planner(geometry, "paper", paper__stance=stance)
    L = PLANNER_LAYOUT
    rng = np.random.default_rng(3)
    checked = set()
    for trial in range(200):
        s = np.array(p.memory0, dtype=float)
        if trial % 4:                          # something left from stepping
            for part in ("slide_amplitude", "foot_offset", "lm_step", "lm_held"):
                s[L[part]] = rng.uniform(-0.02, 0.02, 4) * (rng.random(4) < 0.5)
            s[L.lm_progress0] = rng.uniform(0.0, 1.0, 4)
        s[L.prev_lm_x] = rng.uniform(-1.0, 1.0, 4)
        s[L.prev_hip_y] = rng.uniform(-1.0, 1.0, 4)
        active = trial % 3 == 0
        x, y = rng.uniform(-1.0, 1.0, 8), rng.uniform(-1.0, 1.0, 8)
        if active:                             # no LM zero crossing
            x[4:] = np.abs(x[4:]) * np.sign(s[L.prev_lm_x])
        if trial % 5 == 1 and not active:      # an LM oscillator at exactly 0
            x[4 + trial % 4] = 0.0
        if trial % 7 == 2:                     # a leg landing 0.5 mm from home
            k = trial % 4
            s[L.prev_hip_y.start + k], y[k] = -0.3, 0.3
            s[L.foot_offset.start + k], s[L.slide_amplitude.start + k] = 0.0005, 0.0
            s[L.lm_step.start + k] = 0.0
            s[L.lm_step.start + (k + 1) % 4] = 0.01
        want, what = p.step(s.copy(), 0.0, Inputs(
            **inputs(float(active), 1.0, x, y)))
        got = s.copy()
        code = paper_idle_step(got, active, 1.0, x, y, np.zeros(4), 0.0, p.params)
        assert {1: MEMORY, 2: ALL}[code] == what
        np.testing.assert_array_equal(got, want)
        checked.add((active, what))
    assert checked == {(False, MEMORY), (False, ALL), (True, ALL)}


@pytest.mark.parametrize("leg", range(4))
def test_the_paper_planner_s_commands_leg_by_leg(geometry, leg):
    """A step for one leg moves that leg only, by its own linkage ratio:
    in mid-swing (hold) from where it is, f = A (p - p_0) / (1 - p_0); as a
    slide amplitude A / ratio (sweep)."""
    p, _ = planner(geometry, "paper", paper__stance="hold")
    L = PLANNER_LAYOUT
    s = np.array(p.memory0, dtype=float)
    s[L.prev_hip_y] = -0.5                           # every leg swinging
    x = np.zeros(8)
    x[4:] = [-0.6, -0.4, -0.2, 0.2]
    x[4 + leg] = -0.2                                # p_0 = 0.4
    y = np.array([-0.4] * 4 + [0.0] * 4)
    hold(p, s, True, x, y, {leg: 0.06})
    r = p.ratio[leg]
    f = s[L.foot_offset][leg] + s[L.slide_amplitude][leg] * r * 0.4    # p = 0.7
    assert f == pytest.approx(0.06 * (0.7 - 0.4) / 0.6)
    assert s[L.lm_progress0][leg] == pytest.approx(0.4) and s[L.lm_step][leg] == 0.06
    others = [i for i in range(4) if i != leg]
    assert not s[L.foot_offset][others].any() and not s[L.slide_amplitude][others].any()
    assert not s[L.lm_step][others].any()
    assert list(s[L.prev_hip_y]) == [-0.4] * 4
    # The next tick, still in swing (p = 0.5), no new step: the move goes on.
    before = s.copy()
    x[4 + leg] = 0.0
    hold(p, s, True, x, y, {})
    np.testing.assert_array_equal(s, before)
    # A step planned late in the swing (p_0 >= 0.95) goes to A at once.
    late = np.array(p.memory0, dtype=float)
    late[L.prev_hip_y] = -0.5
    x[4 + leg] = 0.92
    hold(p, late, True, x, y, {leg: 0.05})
    assert (late[L.foot_offset][leg], late[L.slide_amplitude][leg]) == (0.05, 0.0)
    assert not late[L.foot_offset][others].any() and not late[L.slide_amplitude][others].any()
    sweep, _ = planner(geometry, "paper", paper__stance="sweep")
    s = np.array(sweep.memory0, dtype=float)
    hold(sweep, s, True, x, y, {leg: 0.06})
    assert s[L.slide_amplitude][leg] == 0.06 / sweep.ratio[leg]
    assert not s[L.slide_amplitude][others].any()


def test_the_paper_planner_s_zero_crossing_test():
    """lm_crossed: some LM oscillator's sign differs from the one kept (a
    zero is a sign of its own)."""
    from runner_drake.core.planner.paper import lm_crossed
    L = PLANNER_LAYOUT
    s = np.zeros(L.size)
    s[L.prev_lm_x] = [0.3, -0.2, 0.5, -0.1]
    x = np.zeros(8)
    x[:4] = [-1.0, 1.0, -1.0, 1.0]                   # the hips do not count
    x[4:] = [0.1, -0.9, 0.2, -0.4]
    assert not lm_crossed(s, x)
    for leg in range(4):
        flipped = x.copy()
        flipped[4 + leg] *= -1.0
        assert lm_crossed(s, flipped), leg
        zero = x.copy()
        zero[4 + leg] = 0.0
        assert lm_crossed(s, zero), leg
    s[L.prev_lm_x] = 0.0
    assert not lm_crossed(s, np.zeros(8))


# The default strategy's changes run by the paper's planner
# (reflex.paper_additions) and the LM drive (reflex.lm_drive).


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_paper_with_the_widen_foothold_steps_the_push_side_out_and_the_far_side_home(
        geometry, direction):
    """At the LM zero crossings the push-side legs' step is widen.fraction
    of their reach towards the push, the far-side legs' 0, whatever the
    pendulum says (a push to the right, and its mirror)."""
    p, run = planner(geometry, "paper_literal", paper_additions=["widen"],
                     widen__fraction=0.6)
    before = [-0.01] * 8
    after = [0.01] * 8
    y = [-1] * 8                                  # all swinging: the sweep rule moves all
    run.step(0.0, **inputs(1.0, direction, before, y, vel=0.05 * direction))
    run.step(0.001, **inputs(1.0, direction, after, y, vel=0.05 * direction))
    amp = run.output("lm_slide_amplitude")
    for i, leg in enumerate(["lf", "rf", "rh", "lh"]):
        push_side = p.right[i] == direction
        expected = direction * 0.6 * p.reach[i] if push_side else 0.0
        assert amp[i] * RUNNER.linkage_ratio[leg] == pytest.approx(expected, abs=1e-12), leg


def test_paper_with_the_crouch_lowers_the_body_while_stepping_and_rises_after(geometry):
    p, run = planner(geometry, "paper", paper_additions=["crouch"], crouch__depth=0.08,
                     crouch__speed=2.0, crouch__rise_speed=0.5)
    x, y = [0.5] * 8, [-0.5] * 8
    for k in range(30):                           # 30 ticks of 1 ms at 2 m/s: 0.06 m
        run.step(k * 1e-3, **inputs(1.0, 1.0, x, y))
    assert run.output("body_drop")[0] == pytest.approx(0.06)
    for k in range(30, 60):
        run.step(k * 1e-3, **inputs(1.0, 1.0, x, y))
    assert run.output("body_drop")[0] == pytest.approx(0.08)   # held at the depth
    for k in range(60, 80):                       # released: up at 0.5 m/s
        run.step(k * 1e-3, **inputs(0.0, 1.0, x, y))
    assert run.output("body_drop")[0] == pytest.approx(0.08 - 20 * 0.5e-3)
    # Without the addition the paper's planner never crouches.
    p0, run0 = planner(geometry, "paper")
    for k in range(30):
        run0.step(k * 1e-3, **inputs(1.0, 1.0, x, y))
    assert run0.output("body_drop")[0] == 0.0


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_paper_with_plant_and_yield_plants_the_push_side_stance_legs_and_limits_the_loaded(
        geometry, direction):
    """brace.hold_stance: a push-side leg in stance is put down within
    brace.hold_time; every loaded LM joint brakes with its share of
    yield_gain m g r / z, r the outer loaded push-side foot's distance."""
    p, run = planner(geometry, "paper", paper_additions=["plant_yield"], brace__hold_time=0.01,
                     brace__yield_gain=0.5)
    feet = (-0.15, 0.15, 0.15, -0.15)             # lateral, positive right
    x = [0.5] * 8
    y = [1.0, 1.0, 1.0, 1.0, 0, 0, 0, 0]          # all four in stance
    for k in range(10):                           # 10 ticks of 1 ms: hold_time
        run.step(k * 1e-3, **inputs(1.0, direction, x, y, com=0.0, feet=feet))
    hold = run.output("leg_hold")
    for i in range(4):
        assert hold[i] == pytest.approx(1.0 if p.right[i] == direction else 0.0), i
    r = 0.15                                      # each side's feet 0.15 m out
    share = 0.5 * p.weight * r / p.com_height / 4
    np.testing.assert_allclose(run.output("lm_force_limit"), share, rtol=1e-12)
    # Without the addition the paper's planner neither plants nor limits.
    p0, run0 = planner(geometry, "paper")
    run0.step(0.0, **inputs(1.0, direction, x, y, feet=feet))
    np.testing.assert_array_equal(run0.output("leg_hold"), 0.0)
    assert np.all(run0.output("lm_force_limit") >= 1e9)


def test_the_lm_drive_lead_screw_or_compliant_on_either_planner(geometry):
    x, y = [0.5] * 8, [-0.5] * 8
    # The paper's own: the lead screw, always.
    p, run = planner(geometry, "paper", paper__lead_screw_gain=7.0)
    np.testing.assert_array_equal(p.initial_outputs()["lm_gain"], 7.0)
    # Compliant on the paper's planner: 1 at rest, the boost while it carries a step.
    p, run = planner(geometry, "paper_literal", lm_drive="compliant", widen__lm_gain_boost=3.0)
    np.testing.assert_array_equal(p.initial_outputs()["lm_gain"], 1.0)
    run.step(0.0, **inputs(1.0, 1.0, [-0.01] * 8, y, vel=0.4))
    run.step(0.001, **inputs(1.0, 1.0, [0.01] * 8, y, vel=0.4))
    assert np.any(run.output("lm_slide_amplitude") != 0.0)
    np.testing.assert_array_equal(run.output("lm_gain"), 3.0)
    # The lead screw on the brace: its gain always, at rest and stepping.
    b, brun = planner(geometry, "brace", lm_drive="lead_screw", paper__lead_screw_gain=9.0)
    np.testing.assert_array_equal(b.initial_outputs()["lm_gain"], 9.0)
    brun.step(0.0, **inputs(1.0, 1.0, x, y))
    np.testing.assert_array_equal(brun.output("lm_gain"), 9.0)
    # The brace's own: compliant, boosted while stepping.
    b, brun = planner(geometry, "brace")
    np.testing.assert_array_equal(b.initial_outputs()["lm_gain"], 1.0)
    brun.step(0.0, **inputs(1.0, 1.0, x, y))
    np.testing.assert_array_equal(brun.output("lm_gain"), b.config.widen.lm_gain_boost)


def test_paper_additions_on_another_strategy_or_twice_are_errors():
    from runner_drake.config import ConfigError
    with pytest.raises(ConfigError, match="reflex.paper_additions.*cannot take effect"):
        with_overrides(ReflexConfig(), strategy="brace", paper_additions=["crouch"])
    with pytest.raises(ConfigError, match="names a change twice"):
        with_overrides(ReflexConfig(), strategy="paper", paper_additions=["crouch", "crouch"])
    with pytest.raises(ConfigError, match="reflex.paper_additions"):
        with_overrides(ReflexConfig(), strategy="paper", paper_additions=["brace"])


def test_lm_damping_runs_on_the_compliant_drive_only():
    """'ratio' sets the joint map's damping exponent to 0.5 wherever the
    compliant drive runs (the brace, or the paper's planner with
    lm_drive compliant); on the lead screw it is an error, and without the
    reflex nothing is boosted."""
    from runner_drake.config import ConfigError
    assert ReflexConfig().lm_damping_exponent == 1.0
    brace = with_overrides(ReflexConfig(), **{"widen.lm_damping": "ratio"})
    assert brace.lm_damping_exponent == 0.5
    paper = with_overrides(ReflexConfig(), strategy="paper", lm_drive="compliant",
                           **{"widen.lm_damping": "ratio"})
    assert paper.lm_damping_exponent == 0.5
    assert with_overrides(brace, enabled=False).lm_damping_exponent == 1.0
    for strategy, drive in (("paper", "strategy"), ("brace", "lead_screw")):
        with pytest.raises(ConfigError, match="reflex.widen.lm_damping = 'ratio' cannot "
                                              "take effect with the lead_screw LM drive"):
            with_overrides(ReflexConfig(), strategy=strategy, lm_drive=drive,
                           **{"widen.lm_damping": "ratio"})
