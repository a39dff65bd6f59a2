"""Diagram-level: the paper's push experiment (Section V) on this model."""

import numpy as np
import pytest

from runner_drake.config import Scenario, with_overrides
from runner_drake.experiments.limit import push_timings
from runner_drake.experiments.runs import push_scenario
from runner_drake.simulate import simulate

PERIOD = Scenario().cpg.gait_period


def paper_push(**over):
    s = with_overrides(Scenario(), **{"push.enabled": True, "simulation.sim_time": 8.0})
    return with_overrides(s, **over) if over else s


def test_220N_without_the_reflex_overturns_the_robot():
    s = simulate(paper_push(**{"reflex.enabled": False,
                               "simulation.sim_time": 4.0})).summary
    assert s["fell"] is True
    assert 2.5 < s["fall_time"] < 3.5
    assert s["recovered"] is False


@pytest.mark.parametrize("direction", [0.0, 180.0])
def test_220N_with_the_reflex_recovers_from_either_side(direction):
    """The paper's push, 220 N x 0.2 s at t = 2.5 s: with the default reflex
    the robot recovers, stepping ends within two gait cycles of firing
    (paper: 2.5 -> 3.6 s), roll within +-15 deg (paper: -11.0 .. 9.8), and
    the trot is back in its bands by the end ('recovered'). Both sides."""
    result = simulate(paper_push(**{"push.direction_deg": direction}))
    s = result.summary
    assert not s["fell"], s
    assert s["recovered"], s
    assert 2.5 <= s["reflex_on_time"] <= 2.55
    assert s["reflex_off_time"] - s["reflex_on_time"] <= 2 * PERIOD
    lo, hi = s["roll_deg"]
    assert -15.0 <= lo and hi <= 15.0
    # The comparison of the paper: the same push without the reflex falls.
    assert simulate(paper_push(**{"push.direction_deg": direction,
                                  "reflex.enabled": False,
                                  "simulation.sim_time": 4.0})).summary["fell"]


def test_220N_with_the_paper_controller_as_written_falls():
    """The faithful strategy and trigger (docs/PAPER.md) do not save it."""
    s = simulate(paper_push(**{"reflex.strategy": "paper", "reflex.trigger": "paper",
                               "simulation.sim_time": 4.0})).summary
    assert s["fell"] is True


@pytest.mark.parametrize("direction", [0.0, 180.0])
def test_reflex_recovers_from_a_120N_push_from_either_side(direction):
    result = simulate(paper_push(**{"push.magnitude": 120.0,
                                    "push.direction_deg": direction}))
    s = result.summary
    assert not s["fell"]
    assert s["recovered"], s
    assert 2.5 <= s["reflex_on_time"] <= 2.55
    # Stepping ends within two gait cycles of firing (paper: 2.5 -> 3.6 s).
    assert s["reflex_off_time"] - s["reflex_on_time"] <= 2 * PERIOD
    lo, hi = s["roll_deg"]
    assert -15.0 <= lo and hi <= 15.0
    # The body goes the push's way: over the push the torso moves to the
    # robot's right (world -y) for a push to the right.
    t, x = result.logs["plant_state"]
    iq = result.built.plant.GetBodyByName("torso").floating_positions_start()
    during = (t >= 2.5) & (t <= 2.7)
    moved_right = -(x[iq + 5, during][-1] - x[iq + 5, during][0])
    assert abs(moved_right) > 0.01
    assert (moved_right > 0) == (direction == 0.0)


def test_do_no_harm_where_the_robot_stands_without_the_reflex():
    """160 N is withstood without the reflex at every timing (the robust
    limit is 165 N, docs/RESULTS.md); with the default reflex it must be too."""
    base = Scenario()
    for t in push_timings(base):
        s = simulate(push_scenario(base, magnitude=160.0, start=t, after=1.5)).summary
        assert not s["fell"], t


def test_a_push_scenario_may_start_after_the_base_scenarios_end():
    """The push and the run's end change in one validated step: a push at
    12 s on a 10 s base scenario runs to 2.5 s after the push."""
    s = push_scenario(Scenario(), magnitude=100.0, start=12.0)
    assert (s.push.start, s.push.duration) == (12.0, 0.2)
    assert s.simulation.sim_time == pytest.approx(14.7)


@pytest.mark.parametrize("over,cause", [
    ({}, "raw acceleration"),
    ({"reflex.trigger": "paper"}, "filtered acceleration"),
    ({"reflex.fast.raw_acc_threshold": 0.0}, "CoM speed"),
])
def test_the_summary_says_what_fired_the_reflex(over, cause):
    """The 220 N push fires the fast trigger on its lasting unfiltered
    acceleration; without that condition on the CoM speed, later; the paper's
    trigger on the filtered acceleration, later still."""
    s = simulate(with_overrides(Scenario(), **{
        "push.enabled": True, "simulation.sim_time": 2.7, **over})).summary
    assert s["reflex_fired_by"] == cause
    assert s["reflex_on_time"] >= 2.5


# The trigger in the loop: its firing time derived from its rule applied to
# the logged signals. The controller's tick at t (a discrete update) reads
# the plant after the plant's step at t, the state the logs record at t + h
# (a log at t samples the context before that step; see FallMonitor): the
# input of the tick at t[i] is the sample logged at t[i + 1].

def _logged_push(**over):
    """The 220 N push on the simulator's truth (the trigger's inputs are then
    the logged IMU signals, no sensor latency between them), every signal
    logged at every plant step."""
    s = with_overrides(Scenario(), **{
        "push.enabled": True, "sensing.mode": "truth", "simulation.log_period": 0.0,
        "simulation.log_signals": "all", **over})
    assert s.simulation.controller_period == s.plant_config.time_step
    return s, simulate(s)


def test_the_fast_trigger_fires_at_the_tick_its_rule_gives_on_the_logged_acceleration():
    """Fast trigger: |lateral_acc| over fast.raw_acc_threshold with one sign
    for fast.raw_acc_time, counted in controller periods."""
    s, run = _logged_push(**{"simulation.sim_time": 2.6})
    h = s.simulation.controller_period
    fast = s.reflex.fast
    t, raw = run.logs["lateral_acc"]
    raw = raw[0]
    ticks_needed = int(np.ceil(fast.raw_acc_time / h - 1e-9))      # 5 ms at 2 ms: 3
    run_length, fired_at = 0, None
    for k in range(1, len(t)):
        seen = raw[k]                         # the input of the tick at t[k] - h
        same_sign = run_length == 0 or np.sign(seen) == np.sign(raw[k - 1])
        run_length = (run_length + 1 if same_sign else 1) if abs(seen) > fast.raw_acc_threshold else 0
        if run_length >= ticks_needed:
            fired_at = t[k] - h
            break
    assert fired_at is not None
    assert run.summary["reflex_fired_by"] == "raw acceleration"
    assert run.summary["reflex_on_time"] == pytest.approx(fired_at, abs=1e-9)
    # The push's first plant step is the one from push.start; its acceleration
    # reaches the trigger at the next tick, then the persistence's ticks.
    assert fired_at == pytest.approx(s.push.start + ticks_needed * h, abs=1e-9)


def test_the_paper_trigger_fires_where_an_independent_butterworth_crosses_the_threshold():
    """The paper's trigger: the filtered lateral acceleration over the
    threshold measured on the trot. The filter here is scipy's analog
    Butterworth of order 2 at the walking frequency 1.67 Hz (the paper's
    cut-off), discretised by a zero-order hold at the controller period,
    run over the logged unfiltered acceleration from rest."""
    from scipy import signal
    s, run = _logged_push(**{"simulation.sim_time": 2.8, "reflex.trigger": "paper",
                             "reflex.strategy": "paper"})
    assert (s.sensing.lateral_filter_order, s.sensing.lateral_filter_cutoff_hz) == (2, 1.67)
    h = s.simulation.controller_period
    b, a = signal.butter(2, 2 * np.pi * 1.67, analog=True)
    A, B, C, _, _ = signal.cont2discrete(signal.tf2ss(b, a), h, method="zoh")
    t, raw = run.logs["lateral_acc"]
    threshold = run.summary["acc_threshold"]
    arm = s.simulation.settle_time
    # Tick i filters its input raw[i + 1] (x <- A x + B u, y = C x); the
    # trigger reads the filter's output as it was before the tick, y of
    # tick i - 1.
    x = np.zeros((2, 1))
    previous_y, fired_at = 0.0, None
    for i in range(len(t) - 1):
        if t[i] >= arm and abs(previous_y) > threshold:
            fired_at = t[i]
            break
        x = A @ x + B * raw[0, i + 1]
        previous_y = float((C @ x)[0, 0])
    assert run.summary["reflex_fired_by"] == "filtered acceleration"
    assert run.summary["reflex_on_time"] == pytest.approx(fired_at, abs=1e-9)
    # 0.1-0.3 s after the push: the filter's delay the fast trigger removes.
    assert 0.1 < fired_at - s.push.start < 0.3


@pytest.mark.parametrize("direction", [0.0, 180.0])
def test_the_ratio_damping_spreads_the_swinging_push_side_foot_sooner(direction):
    """reflex.widen.lm_damping = 'ratio' (the boosted LM joint keeps the
    in-plant PD's damping ratio) against 'boost' (damped as much more as it
    is stiffer): 80 ms into a 300 N kick at 2.5 s the push-side feet are
    further out, and the far side's are where the trot has them. Both
    sides: the push-side legs are the right ones for a push to the right."""
    from runner_drake.experiments.limit import protocol_scenario
    from pydrake.systems.framework import DiagramBuilder
    from runner_drake.systems.model import make_runner
    base = protocol_scenario(Scenario(), "kick")
    index = make_runner(DiagramBuilder(), base)[4]
    push_side = ("rf", "rh") if direction == 0.0 else ("lf", "lh")
    far_side = ("lf", "lh") if direction == 0.0 else ("rf", "rh")
    spread, far = {}, {}
    for mode in ("boost", "ratio"):
        s = push_scenario(with_overrides(base, **{"reflex.widen.lm_damping": mode,
                                                  "push.direction_deg": direction}),
                          magnitude=300.0, start=2.5, after=0.1)
        logs = simulate(s).logs
        t, x = logs["plant_state"]
        k = int(np.argmin(abs(t - 2.58)))
        lm = {leg: x[index.position[(leg, "lm")], k] for leg in push_side + far_side}
        # The joint's positive axis is the robot's left: outward is -q on the right.
        out = -1.0 if direction == 0.0 else 1.0
        spread[mode] = max(out * lm[leg] for leg in push_side)
        far[mode] = [lm[leg] for leg in far_side]
    assert spread["ratio"] > spread["boost"] + 0.03, spread
    assert spread["ratio"] > 0.12, spread                 # of the 0.165 m fore reach
    np.testing.assert_allclose(far["ratio"], far["boost"], atol=0.02)
