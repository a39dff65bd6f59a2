"""Metrics: fall detection and zero crossings."""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix

from runner_drake.metrics import fall_check, torso_lowest_point, upward_zero_crossings

HALF = np.array([0.28, 0.14, 0.06])


def quat(roll=0.0, pitch=0.0):
    return RotationMatrix(RollPitchYaw(roll, pitch, 0.0)).ToQuaternion().wxyz()


def test_upright_is_not_a_fall():
    assert fall_check(quat(), [0, 0, 0.34], HALF, 60, 0.005) is None


def test_roll_pitch_and_torso_contact_are_falls():
    assert "roll" in fall_check(quat(roll=math.radians(61)), [0, 0, 0.34], HALF, 60, 0.005)
    assert "pitch" in fall_check(quat(pitch=math.radians(-61)), [0, 0, 0.34], HALF, 60, 0.005)
    assert "torso" in fall_check(quat(), [0, 0, 0.05], HALF, 60, 0.005)
    assert "non-finite" in fall_check([np.nan, 0, 0, 0], [0, 0, 0.3], HALF, 60, 0.005)


def test_torso_lowest_point_when_rolled():
    r = math.radians(30)
    z = torso_lowest_point(quat(roll=r), [0, 0, 0.3], HALF)
    assert z == pytest.approx(0.3 - 0.14 * math.sin(r) - 0.06 * math.cos(r))


def test_upward_zero_crossings_of_a_sine():
    t = np.linspace(0, 3, 3001)
    tc = upward_zero_crossings(t, np.sin(2 * math.pi * 1.67 * t + 0.3))
    assert np.mean(np.diff(tc)) == pytest.approx(1 / 1.67, rel=1e-4)


def test_torso_lowest_point_matches_drake_rotation_for_any_attitude():
    from pydrake.common.eigen_geometry import Quaternion
    from pydrake.math import RollPitchYaw, RotationMatrix
    rng = np.random.default_rng(3)
    half = np.array([0.2, 0.14, 0.06])
    for _ in range(20):
        q = rng.normal(size=4) * 2.0            # not normalised on purpose
        R = RotationMatrix(Quaternion(q / np.linalg.norm(q))).matrix()
        expected = 0.3 - np.abs(R[2, :]) @ half
        assert torso_lowest_point(q, [0, 0, 0.3], half) == pytest.approx(expected, abs=1e-12)
        rpy = RollPitchYaw(RotationMatrix(Quaternion(q / np.linalg.norm(q)))).vector()
        angle = math.degrees(max(abs(rpy[0]), abs(rpy[1])))
        reason = fall_check(q, [0, 0, 0.3], [0, 0, 0], angle - 1e-6, -1.0)
        assert reason is not None and ("roll" in reason or "pitch" in reason)


@pytest.fixture(scope="module")
def push_diagram():
    from runner_drake.config import Scenario, with_overrides
    from runner_drake.systems.diagram import build_diagram
    return build_diagram(with_overrides(Scenario(), **{"push.enabled": True,
                                                       "simulation.sim_time": 8.0}))


def _calm_run(built, t_end=8.0):
    """Hand-built logs of a recovered push: the reflex active 2.5-3.3 s, the
    body level and the filtered acceleration quiet after it."""
    t = np.arange(0.0, t_end + 1e-9, 0.005)
    n = len(t)
    active = ((t >= 2.5) & (t < 3.3)).astype(float)
    reflex_state = np.vstack([active, active, np.full(n, 2.5), np.full(n, 3.3)])
    nx = built.plant.num_positions() + built.plant.num_velocities()
    logs = {"rpy": (t, np.zeros((3, n))), "lateral_acc_filtered": (t, np.zeros((1, n))),
            "reflex_state": (t, reflex_state), "cpg_y": (t, np.ones((8, n))),
            "plant_state": (t, np.zeros((nx, n)))}
    summary = dict(fell=False, diverged=False, sim_time=t_end, requested_sim_time=t_end)
    return logs, summary


def _recovered(built, logs, summary):
    from runner_drake.metrics import reflex_summary
    return reflex_summary(built, logs, summary)["recovered"]


def test_the_recovery_rule_each_condition_alone_flips_the_verdict(push_diagram):
    """recovered = not fell, not diverged, ran its whole time, the reflex not
    active at the end, and over the last recovery_window (1.2 s) |roll| and
    |pitch| within 3 deg and |filtered lateral acceleration| within the
    threshold (2.5 m/s^2)."""
    built = push_diagram
    logs, summary = _calm_run(built)
    assert _recovered(built, logs, summary)
    t = logs["rpy"][0]
    late = t >= t[-1] - 1.2
    early = (t >= 6.0) & (t < t[-1] - 1.25)
    for name, row, inside, outside in (("rpy", 0, 2.9, 3.1), ("rpy", 1, -2.9, -3.1),
                                       ("lateral_acc_filtered", 0, 2.4, 2.6)):
        for value, want in ((inside, True), (outside, False)):
            scale = math.radians(1.0) if name == "rpy" else 1.0
            data = logs[name][1].copy()
            data[row, late] = value * scale
            changed = {**logs, name: (t, data)}
            assert _recovered(built, changed, summary) is want, (name, row, value)
        data = logs[name][1].copy()
        data[row, early] = outside * (math.radians(1.0) if name == "rpy" else 1.0)
        assert _recovered(built, {**logs, name: (t, data)}, summary), "outside the window"
    for key, value in (("fell", True), ("diverged", True), ("sim_time", 7.0)):
        assert _recovered(built, logs, {**summary, key: value}) is False, key


def test_a_run_too_short_to_judge_says_so(push_diagram):
    """recovered is None, with the reason, when the reflex is still stepping
    at the end or the run ends less than recovery_window after the reflex."""
    from runner_drake.metrics import reflex_summary
    built = push_diagram
    logs, summary = _calm_run(built)
    t = logs["rpy"][0]
    state = logs["reflex_state"][1].copy()
    state[:2, -5:] = 1.0                               # stepping at the end
    out = reflex_summary(built, {**logs, "reflex_state": (t, state)}, summary)
    assert out["recovered"] is None and "still stepping" in out["recovery_note"]
    short, short_summary = _calm_run(built, t_end=4.0)  # 0.7 s after the release
    out = reflex_summary(built, short, short_summary)
    assert out["recovered"] is None
    assert out["recovery_note"] == ("needs 1.2 s after the reflex ends; the run ended "
                                    "0.70 s after")
    assert reflex_summary(built, *_calm_run(built))["recovery_note"] is None


def test_the_outcome_word_in_its_order_of_precedence():
    from runner_drake.metrics import outcome
    assert outcome({"error": "boom", "diverged": True, "fell": True}) == "error"
    assert outcome({"diverged": True, "fell": True, "recovered": True}) == "diverged"
    assert outcome({"fell": True, "recovered": True}) == "fell"
    assert outcome({"fell": False, "recovered": True}) == "recovered"
    assert outcome({"fell": False, "recovered": False}) == "upright"
    assert outcome({"fell": False, "recovered": None}) == "upright"
    assert outcome({"error": None, "diverged": False, "fell": False}) == "upright"


def test_a_band_is_min_and_max_or_none():
    from runner_drake.metrics import _band
    assert _band(np.array([2.0, -1.5, 0.5])) == [-1.5, 2.0]
    assert _band(np.array([])) == [None, None]
    assert all(type(v) is float for v in _band(np.array([1, 3])))


def test_upward_zero_crossings_interpolate_and_count_a_touch_from_below():
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    s = np.array([-1.0, 3.0, 2.0, -2.0, 0.0, 1.0])
    # -1 -> 3 crosses at 0.25; -2 -> 0 reaches zero at 4.0; 0 -> 1 starts at
    # zero, not from below.
    np.testing.assert_allclose(upward_zero_crossings(t, s), [0.25, 4.0])
    assert len(upward_zero_crossings(t, np.array([0.0, 1.0, 0.0, 1.0, 0.5, 2.0]))) == 0


def test_the_verdict_at_exactly_the_window_and_its_notes():
    from runner_drake.metrics import recovery_verdict
    kw = dict(fell=False, diverged=False, ran_long_enough=True, active_end=False,
              upright_band=True, quiet=True, window=1.2, disturbance_end=3.0,
              reflex_released=True)
    assert recovery_verdict(end_time=4.2, **kw) == (True, None)
    ok, note = recovery_verdict(end_time=4.1, **kw)
    assert ok is None and note == "needs 1.2 s after the reflex ends; the run ended 1.10 s after"
    ok, note = recovery_verdict(end_time=4.1, **{**kw, "reflex_released": False})
    assert note == "needs 1.2 s after the push ends; the run ended 1.10 s after"


@pytest.mark.parametrize("slope, yaw", [(6.0, 0.0), (6.0, 36.0), (-4.0, -50.0)])
def test_the_attitude_about_a_slope_is_zero_on_it_at_any_heading(slope, yaw):
    """A torso lying on ground tilted by ``slope`` about world x, turned by
    ``yaw`` about the ground's normal, reads roll = pitch = 0 in the
    ground's frame; tipped 5 deg about its own forward axis, roll 5 deg."""
    from types import SimpleNamespace
    from pydrake.math import RollPitchYaw, RotationMatrix
    from pydrake.systems.framework import DiagramBuilder
    from runner_drake.config import Scenario, with_overrides
    from runner_drake.metrics import ground_relative_attitude
    from runner_drake.systems.model import ground_frame, make_runner
    scenario = with_overrides(Scenario(), **{"ground.slope_deg": slope})
    plant, _, model, _, _ = make_runner(DiagramBuilder(), scenario)
    iq = plant.GetBodyByName("torso", model).floating_positions_start()
    R_WG = ground_frame(scenario).rotation()
    samples = []
    for tip in (0.0, 5.0):
        R = R_WG.multiply(RotationMatrix(RollPitchYaw(np.radians([tip, 0.0, yaw]))))
        x = np.zeros(plant.num_positions() + plant.num_velocities())
        x[iq:iq + 4] = R.ToQuaternion().wxyz()
        samples.append(x)
    logs = {"plant_state": (np.array([0.0, 1.0]), np.array(samples).T)}
    built = SimpleNamespace(plant=plant, model=model, scenario=scenario)
    roll, pitch = ground_relative_attitude(built, logs, np.array([0.0, 1.0]))
    np.testing.assert_allclose(np.degrees(roll), [0.0, 5.0], atol=1e-9)
    np.testing.assert_allclose(np.degrees(pitch), [0.0, 0.0], atol=1e-9)


def test_peak_joint_speed_is_the_largest_fraction_of_a_rated_speed():
    """Over the samples, per actuated joint |v| / its URDF velocity limit:
    the joint with the largest, either sign, whatever the other joints do
    below their own ratings; an unactuated floating base does not count."""
    from pydrake.systems.framework import DiagramBuilder
    from runner_drake.metrics import peak_joint_speed
    from runner_drake.systems.model import add_runner
    plant, _, model = add_runner(DiagramBuilder())
    nq, nv = plant.num_positions(), plant.num_velocities()
    x = np.zeros((nq + nv, 3))
    knee = plant.GetJointByName("rh_knee_joint")
    lm = plant.GetJointByName("lf_lm_joint")
    x[nq + knee.velocity_start(), 1] = -18.0            # rated 15 rad/s: 1.2
    x[nq + lm.velocity_start(), 2] = 3.3                # rated 3 m/s: 1.1
    x[nq + plant.GetBodyByName("torso").floating_velocities_start_in_v(), 0] = 100.0
    joint, ratio = peak_joint_speed(plant, model, x)
    assert joint == "rh_knee_joint"
    assert ratio == pytest.approx(18.0 / knee.velocity_upper_limits()[0])
    assert knee.velocity_upper_limits()[0] == 15.0
    x[nq + lm.velocity_start(), 2] = -4.5               # now 1.5
    assert peak_joint_speed(plant, model, x) == ("lf_lm_joint", pytest.approx(1.5))
    assert peak_joint_speed(plant, model, x[:, :0]) == (None, None)
