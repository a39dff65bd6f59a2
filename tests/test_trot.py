"""Diagram-level: Runner trots for 10 s under the CPG."""


import numpy as np
import pytest

from runner_drake.config import Scenario, with_overrides
from runner_drake.simulate import simulate


@pytest.fixture(scope="module")
def trot():
    return simulate(with_overrides(Scenario(), **{"simulation.sim_time": 10.0}))


def test_trots_ten_seconds_without_falling(trot):
    s = trot.summary
    assert not s["fell"] and not s["diverged"]
    assert s["sim_time"] == pytest.approx(10.0)


def test_gait_frequency_within_3_percent(trot):
    assert trot.summary["gait_frequency_hz"] == pytest.approx(1.67, rel=0.03)


def test_filtered_lateral_acc_below_normal_walking_bound(trot):
    assert trot.summary["peak_filtered_lateral_acc"] < 2.0


def test_roll_and_pitch_within_3_degree_bands(trot):
    lo, hi = trot.summary["roll_deg"]
    assert hi - lo < 3.0
    lo, hi = trot.summary["pitch_deg"]
    assert hi - lo < 3.0


def test_normal_trot_never_fires_the_reflex(trot):
    assert trot.summary["reflex_enabled"] is True
    assert trot.summary["reflex_on_time"] is None
    assert trot.summary["reflex_firings"] == 0


def test_yaw_drift_under_5_degrees(trot):
    assert abs(trot.summary["yaw_drift_deg"]) < 5.0


def test_forward_speed_matches_hip_amplitude(trot):
    s = trot.summary
    # Eq. 10: s = v T / 2 and A_h = arctan((s/2)/d)  =>  v = 4 d tan(A_h) / T.
    assert s["expected_forward_speed"] == pytest.approx(Scenario().gait.forward_speed)
    assert s["forward_speed"] == pytest.approx(s["expected_forward_speed"], rel=0.2)


def test_signals_are_logged(trot):
    logs = trot.logs
    for name in ("plant_state", "cpg_x", "cpg_y", "desired_state", "rpy",
                 "lateral_acc_filtered", "reflex_state", "mu"):
        t, data = logs[name]
        assert t[-1] == pytest.approx(10.0, abs=0.01)
        assert data.shape[1] == len(t)
    # The default logs only what C++ serves; Python-computed signals need 'all'.
    assert "lateral_acc" not in logs and "zmp_lateral" not in logs


def test_all_signals_and_the_derived_attitude():
    r = simulate(with_overrides(Scenario(), **{"simulation.sim_time": 1.0,
                                               "simulation.log_signals": "all"}))
    for name in ("lateral_acc", "com", "zmp_lateral", "cop_lateral", "feet_lateral"):
        assert name in r.logs
    t, imu = r.logs["rpy"]
    t2, derived = r.built.rpy_from_state_log(*r.logs["plant_state"])
    np.testing.assert_allclose(t2, t)
    np.testing.assert_allclose(derived, imu, atol=1e-12)


def test_same_config_gives_identical_summaries():
    s = with_overrides(Scenario(), **{"simulation.sim_time": 2.5,
                                      "simulation.settle_time": 1.0})
    a, b = simulate(s).summary, simulate(s).summary
    for key in ("wall_time", "compile_time", "real_time_factor"):
        a.pop(key), b.pop(key)
    assert a == b


def test_four_oscillator_network_trots_too():
    s = with_overrides(Scenario(), **{"reflex.enabled": False,
                                      "simulation.sim_time": 4.0})
    summary = simulate(s).summary
    assert not summary["fell"]
    assert summary["forward_speed"] == pytest.approx(
        summary["expected_forward_speed"], rel=0.2)
