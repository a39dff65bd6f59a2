"""Diagram-level: the controller on onboard sensing (sensors -> estimator ->
controller), in both shells."""

import numpy as np
import pytest

from runner_drake.config import Scenario, with_overrides
from runner_drake.metrics import estimation_errors
from runner_drake.simulate import simulate
from runner_drake.systems.diagram import build_diagram


def onboard(**over):
    return with_overrides(Scenario(), **{"sensing.mode": "onboard", **over})


@pytest.mark.parametrize("implementation", ["fused", "diagram"])
def test_no_truth_signal_reaches_the_controller(implementation):
    """Only the sensors read the plant. The block diagram's controller is fed
    by the estimator (and an empty contact-results constant), the estimator
    by the IMU chain and the encoders; the fused controller, which runs the
    encoders' rule and the estimator in its tick, by the IMU chain and the
    encoders' shafts."""
    built = build_diagram(onboard(**{"simulation.implementation": implementation}))
    diagram, plant = built.diagram, built.plant
    controller = built.systems["controller"]
    sources = {}
    for (dst, dst_port), (src, _) in diagram.connection_map().items():
        sources.setdefault(dst.get_name(), set()).add(src.get_name())
    imu = {"imu_specific_force_latency", "imu_body_rate_latency"}
    if implementation == "diagram":
        assert sources[controller.get_name()] == {"state_estimator", "no_contact_results"}
        assert plant.get_name() not in sources["state_estimator"]
        assert sources["state_estimator"] == imu | {"joint_encoders", "encoder_alignment"}
    else:
        assert "state_estimator" not in built.systems
        assert sources[controller.get_name()] == imu | {"joint_encoders",
                                                        "no_contact_results"}
        assert type(diagram.GetSubsystemByName("joint_encoders")).__name__ == "MatrixGain"
    connected = {int(dst_port) for (dst, dst_port) in diagram.connection_map()
                 if dst.get_name() == controller.get_name()}
    assert connected == set(range(controller.num_input_ports()))
    readers_of_plant = {dst for dst, srcs in sources.items() if plant.get_name() in srcs}
    assert readers_of_plant <= {"imu_accelerometer", "imu_gyroscope", "joint_encoders",
                                "centre_of_pressure", "lateral_push", "fall_monitor",
                                "scene_graph"} | {n for n in readers_of_plant
                                                  if n.startswith("log_")}


def test_the_estimate_follows_the_truth_on_the_trot():
    """On the 6 s trot with the default noise and latency: attitude within
    0.5 deg rms of the truth, the lateral (world y) velocity within 0.05 m/s
    rms, the height within 1 cm, each foot loaded about as often as in a
    trot (62-65 % of the samples with the true attitude)."""
    err = estimation_errors(simulate(onboard(**{"simulation.sim_time": 6.0})))
    for name in ("roll_deg", "pitch_deg", "yaw_deg"):
        assert err[name]["rms"] < 0.5, (name, err[name])
    assert err["velocity_y_mps"]["rms"] < 0.05
    assert err["height_m"]["rms"] < 0.01
    assert all(0.5 < f < 0.75 for f in err["loaded_fraction"]), err["loaded_fraction"]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_trot_never_fires_the_reflex_with_sensor_noise(seed):
    s = simulate(onboard(**{"sensing.seed": seed})).summary
    assert not s["fell"] and s["reflex_firings"] == 0, s


@pytest.mark.parametrize("direction", [0.0, 180.0])
def test_the_220N_push_is_recovered_on_onboard_sensing(direction):
    """The paper's push with the default reflex, from either side: it fires
    within the latency and a sample of the push (truth: 2.506 s)."""
    s = simulate(onboard(**{"push.enabled": True, "simulation.sim_time": 8.0,
                            "push.direction_deg": direction})).summary
    assert s["recovered"], s
    latency = Scenario().sensing.latency
    assert 2.5 + latency <= s["reflex_on_time"] <= 2.5 + latency + 0.02


def test_onboard_and_truth_differ_only_in_what_the_controller_sees():
    """Same plant, same push: the onboard run's controller attitude log is
    the estimate, the summary judges the truth."""
    over = {"push.enabled": True, "simulation.sim_time": 3.0,
            "simulation.log_signals": "all"}
    result = simulate(onboard(**over))
    assert "rpy_estimated" in result.logs
    t, rpy = result.logs["rpy"]
    t_e, rpy_e = result.logs["rpy_estimated"]
    assert not np.array_equal(rpy[:, -len(t_e):], rpy_e)
    n = min(len(t), len(t_e))
    assert np.max(np.abs(np.degrees(rpy[:, -n:] - rpy_e[:, -n:]))) < 3.0
