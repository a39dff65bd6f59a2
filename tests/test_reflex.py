"""The reflex trigger block on synthetic signals: fire and release times."""

import math

import numpy as np
import pytest

from helpers import Stepper
from runner_drake.config import ReflexConfig, with_overrides
from runner_drake.core.trigger import CAUSES, ReflexTrigger

DT = 1e-3
T = 0.6


def hip_y(t):
    """A trot: legs 1, 3 touch down at t = 0, 0.6, ...; legs 2, 4 at 0.3, 0.9, ..."""
    s = math.sin(2 * math.pi * t / T)
    return [s, -s, s, -s]


def reflex(**fields):
    """A ReflexConfig with fields replaced by dotted name (``fast.x``)."""
    return with_overrides(ReflexConfig(), **fields)


def run(config, acc, vel=lambda t: 0.0, t_end=3.0):
    trig = Stepper(ReflexTrigger(config, DT))
    log = []
    for k in range(int(round(t_end / DT)) + 1):
        t = k * DT
        trig.step(t, lateral_acc_filtered=acc(t), heading_lateral_velocity=vel(t),
                  hip_y=hip_y(t))
        log.append((t, *trig.output("reflex_state"), trig.output("step_direction")[0]))
    return np.array(log)


def fire_and_release(log):
    active = log[:, 1] > 0.5
    on = log[np.argmax(active), 0] if active.any() else None
    off_idx = np.where(active[:-1] & ~active[1:])[0]
    off = log[off_idx[0] + 1, 0] if len(off_idx) else None
    return on, off


def pulse(t0, t1, value):
    return lambda t: value if t0 <= t < t1 else 0.5


def test_fires_above_threshold_and_releases_at_the_next_touchdown():
    cfg = reflex(trigger="paper")
    log = run(cfg, pulse(1.0, 1.3, 3.0))
    on, off = fire_and_release(log)
    assert on == pytest.approx(1.0)
    # Calm from 1.3 s; touchdowns at 1.2 (legs 1, 3), 1.5 (legs 2, 4): the
    # step in progress at 1.3 s ends at 1.5 s.
    assert off == pytest.approx(1.5, abs=2 * DT)
    # Direction of the push latched (+1 right); t_on / t_off recorded.
    assert log[np.argmin(np.abs(log[:, 0] - 1.1)), 5] == 1.0
    assert log[-1, 3] == pytest.approx(1.0)
    assert log[-1, 4] == pytest.approx(off, abs=2 * DT)


def test_an_armed_trigger_fires_only_from_its_arm_time():
    """The measured threshold's trigger is armed from settle_time: an
    acceleration over the threshold all along fires exactly then; the
    threshold given replaces reflex.acc_threshold."""
    trig = Stepper(ReflexTrigger(reflex(trigger="paper"), DT, acc_threshold=1.0,
                                 arm_time=1.0))
    on = None
    for k in range(1500):
        t = k * DT
        trig.step(t, lateral_acc_filtered=1.5, heading_lateral_velocity=0.0, hip_y=hip_y(t))
        if on is None and trig.output("reflex_state")[0] > 0.5:
            on = t
    assert on == pytest.approx(1.0)
    assert trig.block.acc_threshold == 1.0


def test_below_threshold_never_fires():
    log = run(reflex(trigger="paper"), pulse(1.0, 1.3, 2.49))
    assert not (log[:, 1] > 0.5).any()
    assert math.isnan(log[-1, 3])


def test_push_from_the_left_latches_negative_direction():
    log = run(reflex(trigger="paper"), pulse(1.0, 1.3, -4.0))
    on, off = fire_and_release(log)
    assert on == pytest.approx(1.0)
    during = log[(log[:, 0] > 1.0) & (log[:, 0] < off)]
    assert np.all(during[:, 2] == -1.0)
    assert np.all(during[:, 5] == -1.0)


def test_speed_trigger_fires_only_when_enabled():
    vel = lambda t: 0.5 if 1.0 <= t < 1.1 else 0.0
    calm = lambda t: 0.0
    on, _ = fire_and_release(run(reflex(**{"fast.speed_threshold": 0.25}), calm, vel))
    assert on == pytest.approx(1.0)
    assert fire_and_release(run(reflex(trigger="paper"), calm, vel))[0] is None


def test_release_waits_for_speed_and_min_active_time():
    cfg = reflex(**{"fast.speed_threshold": 0.25, "fast.release_speed": 0.2,
                    "min_active_time": 0.8})
    vel = lambda t: 0.5 if 1.0 <= t < 1.1 else 0.0
    on, off = fire_and_release(run(cfg, lambda t: 0.0, vel))
    # Calm at 1.1 s, but stepping lasts 0.8 s: the touchdown of legs 1, 3 at
    # 1.8 s ends it (not the one at 1.5 s).
    assert on == pytest.approx(1.0)
    assert off == pytest.approx(1.8, abs=2 * DT)


def test_stays_active_while_acceleration_is_high():
    log = run(reflex(trigger="paper"), pulse(1.0, 2.65, 3.0))
    on, off = fire_and_release(log)
    assert off == pytest.approx(2.7, abs=2 * DT)


def test_fast_trigger_fires_on_a_lasting_unfiltered_acceleration():
    trig = Stepper(ReflexTrigger(reflex(**{"trigger": "fast", "fast.raw_acc_threshold": 6.0,
                                           "fast.raw_acc_time": 0.005}), DT))
    fired = []
    for k in range(8):
        trig.step(k * DT, lateral_acc_filtered=0.5, heading_lateral_velocity=0.0,
                  hip_y=hip_y(0.0), lateral_acc=-7.0, roll=0.0)
        fired.append(trig.output("lm_enable")[0])
    assert fired == [0, 0, 0, 0, 1, 1, 1, 1]       # after 5 samples of 1 ms
    assert trig.output("step_direction")[0] == -1.0
    assert CAUSES[int(trig.output("reflex_cause")[0])] == "raw acceleration"
    # A 3 ms impact spike, or one that changes sign, does not fire it.
    spike = Stepper(ReflexTrigger(reflex(trigger="fast"), DT))
    for k, a in enumerate([20, -25, 18, 1, 30, 30, 30, 0, 0]):
        spike.step(k * DT, lateral_acc_filtered=0.5, heading_lateral_velocity=0.0,
                   hip_y=hip_y(0.0), lateral_acc=a, roll=0.0)
        assert spike.output("lm_enable")[0] == 0.0
    paper = Stepper(ReflexTrigger(reflex(trigger="paper"), DT))
    paper.step(0.0, lateral_acc_filtered=0.5, heading_lateral_velocity=1.0,
               hip_y=hip_y(0.0), lateral_acc=-7.0, roll=0.0)
    assert paper.output("lm_enable")[0] == 0.0


def test_fast_release_waits_for_the_roll_to_settle():
    cfg = reflex(**{"fast.speed_threshold": 0.25, "fast.release_roll_deg": 4.0})
    trig = Stepper(ReflexTrigger(cfg, DT))
    for k in range(int(round(2.0 / DT)) + 1):
        t = k * DT
        roll = math.radians(6.0) if t < 1.4 else 0.0       # tilted until 1.4 s
        trig.step(t, lateral_acc_filtered=0.0, heading_lateral_velocity=0.5 if t < 1.05 else 0.0,
                  hip_y=hip_y(t), roll=roll)
        if k * DT == pytest.approx(1.2):
            assert trig.output("lm_enable")[0] == 1.0   # touchdown, still tilted
    # Calm and level from 1.4 s: released at the next touchdown, 1.5 s.
    assert trig.output("reflex_state")[3] == pytest.approx(1.5, abs=2 * DT)


def test_fast_trigger_rests_after_a_release():
    cfg = reflex(**{"trigger": "fast", "fast.speed_threshold": 0.25,
                    "fast.refractory_time": 0.6})
    # A push, calm from 1.1 s (release at the 1.2 s touchdown), then a rebound
    # of 0.4 m/s at 1.5 s (inside the refractory time) and again at 2.5 s.
    vel = lambda t: 0.5 if 1.0 <= t < 1.1 else (-0.4 if 1.5 <= t < 1.6 or 2.5 <= t < 2.6 else 0.0)
    log = run(cfg, lambda t: 0.0, vel)
    active = log[:, 1] > 0.5
    at = lambda t: active[int(round(t / DT))]
    assert at(1.05) and not at(1.25)
    assert not at(1.55)          # resting: the rebound does not re-fire it
    assert at(2.55)              # later it does, to the left
    assert log[int(round(2.55 / DT)), 2] == -1.0


@pytest.mark.parametrize("acc,vel,cause", [(3.0, 0.0, "filtered acceleration"),
                                           (0.5, 0.5, "CoM speed"),
                                           (3.0, 0.5, "filtered acceleration")])
def test_the_cause_of_a_firing_is_kept(acc, vel, cause):
    trig = Stepper(ReflexTrigger(reflex(**{"fast.speed_threshold": 0.25}), DT))
    assert CAUSES[int(trig.output("reflex_cause")[0])] is None
    trig.step(0.0, lateral_acc_filtered=acc, heading_lateral_velocity=vel, hip_y=hip_y(0.0),
              lateral_acc=0.0, roll=0.0)
    assert trig.output("lm_enable")[0] == 1.0
    assert CAUSES[int(trig.output("reflex_cause")[0])] == cause



# The rule itself (core.trigger.trigger_update), one update at a time, at
# the edges of each condition: every comparison is the one its docstring
# states (strictly over a threshold fires; at or under a release threshold
# is calm).

from runner_drake.core.trigger import TRIGGER_LAYOUT, TriggerParams, trigger_update

L = TRIGGER_LAYOUT
P = TriggerParams(acc_threshold=2.0, speed_threshold=0.25, raw_acc_threshold=0.5,
                  raw_acc_time=0.003, refractory_time=0.5, release_speed=0.125,
                  release_roll_deg=2.0, min_active_time=0.5, period=0.001, arm_time=0.0,
                  ground_tilt_time=0.0)
STANCE = np.array([0.5, -0.5, 0.5, -0.5])
#: Feet (world, m; Drake's frame, y left) on level ground: lf, rf, rh, lh.
LEVEL = np.array([[0.24, 0.22, 0.0], [0.24, -0.22, 0.0], [-0.24, -0.22, 0.0],
                  [-0.24, 0.22, 0.0]])


def idle(**fields):
    return L.pack(t_on=np.nan, t_off=np.nan, prev_hip_y=STANCE, **fields)


def update(memory, t=1.0, acc=0.0, vel=0.0, raw=0.0, has_raw=True, roll=0.0,
           has_roll=True, hip_y=STANCE, fast=True, p=P, feet=LEVEL):
    return trigger_update(memory, t, acc, vel, raw, has_raw, roll, has_roll,
                          np.asarray(hip_y, float), fast, p, np.asarray(feet, float))[0]


def active(t_on=0.5, direction=1.0, **fields):
    return L.pack(active=1.0, direction=direction, t_on=t_on, t_off=np.nan, firings=1.0,
                  prev_hip_y=STANCE, **fields)


def test_each_firing_threshold_is_strict():
    for over, at in ((dict(acc=2.0 + 1e-9), dict(acc=2.0)),
                     (dict(vel=0.25 + 1e-9), dict(vel=0.25))):
        assert update(idle(), **over)[L["active"]][0] == 1.0, over
        assert update(idle(), **at)[L["active"]][0] == 0.0, at
    # The raw acceleration counts only when strictly over its threshold.
    m = idle()
    for _ in range(5):
        m = update(m, raw=0.5)
    assert m[L["active"]][0] == 0.0 and m[L["raw_time"]][0] == 0.0


def test_the_raw_acceleration_fires_after_its_time_with_one_sign():
    m = idle()
    times = []
    for k in range(3):
        m = update(m, t=1.0 + k * P.period, raw=0.75)
        times.append(m[L["raw_time"]][0])
    assert m[L["active"]][0] == 1.0 and m[L["direction"]][0] == 1.0
    assert m[L["cause"]][0] == 3.0 and m[L["t_on"]][0] == 1.002
    assert m[L["raw_time"]][0] == 0.0                  # reset by the firing
    np.testing.assert_allclose(times[:2], [0.001, 0.002])
    # Negative: counted down, fires to the left.
    m = idle()
    for k in range(3):
        m = update(m, raw=-0.75)
    assert m[L["direction"]][0] == -1.0
    # A change of sign restarts the count: alternating never fires.
    m = idle()
    for k in range(10):
        m = update(m, raw=0.75 if k % 2 else -0.75)
        assert abs(m[L["raw_time"]][0]) == pytest.approx(0.001)
    assert m[L["active"]][0] == 0.0
    # Two ticks one way, one the other, then three: fires on the last.
    m = idle()
    for raw, fired in ((0.75, 0), (0.75, 0), (-0.75, 0), (-0.75, 0), (-0.75, 1)):
        m = update(m, raw=raw)
        assert m[L["active"]][0] == fired


def test_the_raw_and_speed_conditions_need_the_fast_trigger_and_their_signal():
    def fires(**kw):
        m = idle()
        for _ in range(4):
            m = update(m, **kw)
        return m[L["active"]][0] == 1.0
    assert fires(raw=0.75)
    assert not fires(raw=0.75, has_raw=False)            # no IMU signal wired
    assert not fires(raw=0.75, fast=False)               # the paper's trigger
    assert not fires(vel=1.0, fast=False)
    assert not fires(raw=9.0, p=P._replace(raw_acc_threshold=0.0))     # 0 disables
    assert not fires(vel=9.0, p=P._replace(speed_threshold=0.0))
    assert fires(raw=0.75, p=P._replace(raw_acc_threshold=0.7))


def test_direction_is_the_sign_of_what_fired_and_firings_count():
    m = update(idle(), acc=-2.5)
    assert (m[L["direction"]][0], m[L["cause"]][0], m[L["firings"]][0]) == (-1.0, 1.0, 1.0)
    m = update(idle(), acc=1.0, p=P._replace(acc_threshold=0.5))
    assert m[L["direction"]][0] == 1.0
    assert math.isnan(m[L["t_off"]][0])
    # Release at a touchdown (legs 2 and 4 from swing to stance), fire
    # again: two firings.
    m = update(m, t=1.5, acc=0.0, hip_y=-STANCE)
    assert m[L["active"]][0] == 0.0 and m[L["t_off"]][0] == 1.5
    m = update(m, t=1.7, acc=-3.0, hip_y=-STANCE)
    assert m[L["firings"]][0] == 2.0 and m[L["direction"]][0] == -1.0


def test_the_speed_and_raw_conditions_rest_exactly_refractory_time():
    released = L.pack(t_on=0.25, t_off=1.0, firings=1.0, prev_hip_y=STANCE)
    assert update(released, t=1.0 + 0.25, vel=1.0)[L["active"]][0] == 0.0
    assert update(released, t=1.0 + 0.5, vel=1.0)[L["active"]][0] == 1.0
    # The filtered acceleration does not rest.
    assert update(released, t=1.25, acc=3.0)[L["active"]][0] == 1.0


def test_the_arm_time_gates_firing_only():
    p = P._replace(arm_time=2.0)
    assert update(idle(), t=1.0, acc=5.0, p=p)[L["active"]][0] == 0.0
    assert update(idle(), t=2.0, acc=5.0, p=p)[L["active"]][0] == 1.0
    # An active reflex is released before the arm time as after it.
    m = update(active(t_on=0.25), t=1.0, hip_y=-STANCE, p=p)
    assert update(m, t=1.001, hip_y=STANCE, p=p)[L["active"]][0] == 0.0


def release_after(m, **kw):
    """Whether the reflex releases at a touchdown at t = 1.0 (t_on 0.5)."""
    m = update(m, t=0.999, hip_y=-STANCE, **{k: v for k, v in kw.items() if k != "t"})
    return update(m, hip_y=STANCE, **kw)[L["active"]][0] == 0.0


def test_each_release_condition_at_its_edge():
    deg = 2.0
    assert release_after(active(), acc=2.0, vel=0.125, roll=math.radians(deg),
                         p=P._replace(release_roll_deg=math.degrees(math.radians(deg))))
    assert not release_after(active(), acc=2.0 + 1e-9)
    assert not release_after(active(), vel=0.125 + 1e-9)
    assert not release_after(active(), roll=math.radians(2.1))
    assert release_after(active(), roll=math.radians(2.1), has_roll=False)
    assert not release_after(active(), acc=3.0, has_roll=True, roll=0.0)
    # The paper's trigger releases on the filtered acceleration alone.
    assert release_after(active(), vel=5.0, roll=0.5, fast=False)
    # Exactly min_active_time after firing is long enough; just under is not.
    assert release_after(active(t_on=0.5))
    assert not release_after(active(t_on=0.5 + 1e-9))


def test_a_touchdown_is_a_hip_y_from_zero_or_below_to_above():
    m = active(t_on=0.0)
    m[L.prev_hip_y] = [0.0, -0.5, -0.5, -0.5]
    assert update(m, hip_y=[0.1, -0.5, -0.5, -0.5])[L["active"]][0] == 0.0
    m[L.prev_hip_y] = [0.1, -0.5, -0.5, -0.5]
    assert update(m, hip_y=[0.2, -0.5, -0.5, -0.5])[L["active"]][0] == 1.0
    m[L.prev_hip_y] = [-0.5, -0.5, -0.5, -0.1]
    assert update(m, hip_y=[-0.5, -0.5, -0.5, 0.0])[L["active"]][0] == 1.0


# The ground's roll the stance feet give (core.trigger.stance_roll) and the
# release band about it.

from runner_drake.core.trigger import MIN_STANCE_WIDTH, stance_roll


def tilted(deg):
    """LEVEL's feet on a ground rolled ``deg`` about the walking direction
    (positive: the left side up)."""
    a = math.radians(deg)
    R = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(a), -math.sin(a)],
                  [0.0, math.sin(a), math.cos(a)]])
    return LEVEL @ R.T


@pytest.mark.parametrize("deg", [-6.0, -1.0, 0.0, 3.0, 6.0])
def test_stance_roll_is_the_tilt_between_left_and_right_stance_feet(deg):
    for hip_y in (STANCE, -STANCE, [0.5, 0.5, 0.5, 0.5]):   # either diagonal, all four
        assert stance_roll(tilted(deg), np.asarray(hip_y, float)) == \
            pytest.approx(math.radians(deg), abs=1e-12)
    # A foot lifted off (not in stance by its hip's phase) does not count.
    feet = tilted(deg)
    feet[1, 2] += 0.05                  # rf is in swing (y < 0) with STANCE
    assert stance_roll(feet, STANCE) == pytest.approx(math.radians(deg), abs=1e-12)


def test_stance_roll_needs_a_stance_foot_on_each_side_far_enough_apart():
    assert math.isnan(stance_roll(LEVEL, np.array([0.5, -0.5, -0.5, 0.5])))  # left only
    assert math.isnan(stance_roll(LEVEL, np.array([-0.5, 0.5, 0.5, -0.5])))  # right only
    fore = np.array([0.5, 0.5, -0.5, -0.5])          # lf and rf, side by side
    near = LEVEL.copy()
    near[:, 1] *= 0.99 * MIN_STANCE_WIDTH / (2 * 0.22)
    assert math.isnan(stance_roll(near, fore))
    near[:, 1] *= 1.02 / 0.99
    assert stance_roll(near, fore) == 0.0


def test_the_release_band_is_about_the_ground_the_stance_feet_give():
    """On a 6 deg slope the torso standing rolled with the ground is calm
    once the filtered ground roll has followed the feet; a band about level
    (ground_tilt_time 0) never releases it. Mirrored for the other slope."""
    p = P._replace(ground_tilt_time=0.05)
    for deg in (6.0, -6.0):
        roll = math.radians(deg)
        m = idle()
        for k in range(400):                          # 0.4 s of trot, 8 time constants
            m = update(m, t=0.5 + k * P.period, feet=tilted(deg), p=p)
        assert m[L["ground_roll"]][0] == pytest.approx(roll, rel=1e-3)
        m[L["active"]], m[L["t_on"]], m[L["direction"]] = 1.0, 0.0, 1.0
        assert release_after(m, roll=roll, feet=tilted(deg), p=p)
        assert not release_after(m, roll=roll + math.radians(2.1), feet=tilted(deg), p=p)
        assert not release_after(m, roll=0.0, feet=tilted(deg), p=p)   # level is 6 deg off
        assert not release_after(active(), roll=roll, feet=tilted(deg))  # about level


def test_the_ground_roll_follows_with_its_time_constant_and_holds_while_active():
    p = P._replace(ground_tilt_time=0.1)
    m = update(idle(), feet=tilted(5.0), p=p)
    assert m[L["ground_roll"]][0] == pytest.approx(math.radians(5.0) * P.period / 0.1)
    # Held while the reflex is active, whatever the feet say.
    m = active(ground_roll=0.02)
    assert update(m, feet=tilted(20.0), p=p)[L["ground_roll"]][0] == 0.02
    # The paper's trigger does not measure it.
    assert update(idle(), feet=tilted(5.0), p=p, fast=False)[L["ground_roll"]][0] == 0.0
    # No stance foot on one side: unchanged.
    m = update(idle(ground_roll=0.01), feet=tilted(5.0), hip_y=[0.5, -0.5, -0.5, 0.5], p=p)
    assert m[L["ground_roll"]][0] == 0.01


@pytest.mark.parametrize("arm, auto, expected", [(0.0, False, 0.0), (1.5, False, 1.5),
                                                  (0.0, True, 2.0), (3.0, True, 3.0)])
def test_reflex_arm_time_reaches_the_trigger(arm, auto, expected):
    """reflex.arm_time arms the trigger; a measured ('auto') threshold arms it
    from simulation.settle_time (2 s) at the earliest."""
    from pydrake.systems.framework import DiagramBuilder
    from runner_drake.config import Scenario
    from runner_drake.core.blocks import reflex_blocks, trot_blocks
    from runner_drake.systems.model import make_runner
    over = {"reflex.arm_time": arm, "reflex.strategy": "paper" if auto else "brace"}
    scenario = with_overrides(Scenario(), **over)
    assert scenario.reflex.auto_threshold is auto
    _, _, _, geometry, index = make_runner(DiagramBuilder(), scenario)
    mapping = trot_blocks(scenario, geometry, index)["joint_mapping"]
    blocks = reflex_blocks(scenario, geometry, mapping, 3.0 if auto else None)
    assert blocks["reflex_trigger"].arm_time == expected


def test_a_push_before_the_arm_time_is_a_config_error():
    from runner_drake.config import ConfigError, Scenario
    with pytest.raises(ConfigError, match="reflex.arm_time"):
        with_overrides(Scenario(), **{"reflex.arm_time": 3.0, "push.enabled": True})
    # Without the reflex it has no effect on the push.
    with_overrides(Scenario(), **{"reflex.arm_time": 3.0, "push.enabled": True,
                                  "reflex.enabled": False})
