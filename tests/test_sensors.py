"""The onboard sensors (systems/sensors.py): Drake's IMU with noise, bias
and latency, and the joint encoders."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from runner_drake.config import Scenario, SensingConfig, with_overrides
from runner_drake.systems.sensors import JointEncoders, add_imu, seed_noise

PERIOD = 0.002


def _imu_on_a_spinning_block(sensing, t_end=1.0, spin=(0.0, 0.0, 0.7)):
    """A free 1 kg block in free fall, spinning about z at 0.7 rad/s (no
    torque, so the rate stays constant): the accelerometer reads 0 and the
    gyro the spin, plus the noise and bias. Returns (t, force, rate)."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, PERIOD)
    body = plant.AddRigidBody("torso", SpatialInertia(
        1.0, np.zeros(3), UnitInertia.SolidBox(0.1, 0.1, 0.1)))
    plant.Finalize()
    force, rate, sources = add_imu(builder, plant, body, sensing)
    logs = [LogVectorOutput(port, builder, PERIOD) for port in (force, rate)]
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    seed_noise(sources, diagram, context, sensing.seed)
    pc = plant.GetMyMutableContextFromRoot(context)
    plant.SetFreeBodyPose(pc, body, RigidTransform([0.0, 0.0, 10.0]))
    plant.SetFreeBodySpatialVelocity(pc, body, _spatial(spin))
    simulator.AdvanceTo(t_end)
    f, w = (log.FindLog(context) for log in logs)
    return f.sample_times(), f.data(), w.data()


def _spatial(w):
    from pydrake.multibody.math import SpatialVelocity
    return SpatialVelocity(np.array(w), np.zeros(3))


def quiet(**over):
    values = dict(mode="onboard", accel_noise=0.0, gyro_noise=0.0, latency=0.0)
    values.update(over)
    return SensingConfig(**values)


def test_the_imu_reads_free_fall_as_zero_and_the_spin_in_the_body_frame():
    t, f, w = _imu_on_a_spinning_block(quiet())
    late = t > 0.01
    assert np.allclose(f[:, late], 0.0, atol=1e-9)
    assert np.allclose(w[:, late], np.array([[0.0], [0.0], [0.7]]), atol=1e-9)


def test_the_noise_has_the_configured_size_and_the_bias_its_offset():
    t, f, w = _imu_on_a_spinning_block(quiet(accel_noise=0.04, gyro_noise=0.005,
                                             accel_bias=0.3, seed=7), t_end=2.0)
    late = t > 0.01
    assert np.mean(f[:, late]) == pytest.approx(0.3, abs=0.004)
    assert np.std(f[:, late], axis=1) == pytest.approx([0.04] * 3, rel=0.1)
    assert np.std(w[:, late], axis=1) == pytest.approx([0.005] * 3, rel=0.1)
    # A new sample each IMU period (500 Hz), uncorrelated from one to the next.
    x = f[0, late] - np.mean(f[0, late])
    assert abs(np.corrcoef(x[:-1], x[1:])[0, 1]) < 0.1


def test_the_same_seed_gives_the_same_noise_and_another_seed_other_noise():
    a = _imu_on_a_spinning_block(quiet(accel_noise=0.04, seed=1), t_end=0.1)[1]
    b = _imu_on_a_spinning_block(quiet(accel_noise=0.04, seed=1), t_end=0.1)[1]
    c = _imu_on_a_spinning_block(quiet(accel_noise=0.04, seed=2), t_end=0.1)[1]
    assert np.array_equal(a, b) and not np.allclose(a, c)


@pytest.mark.parametrize("latency", [0.004, 0.005, 0.01])
def test_a_sample_arrives_latency_seconds_after_it_was_taken(latency):
    """The noise itself is the test signal: with a latency L the sequence is
    the undelayed one shifted by L (to the IMU period's sampling)."""
    t0, f0, _ = _imu_on_a_spinning_block(quiet(accel_noise=0.04, seed=3), t_end=0.3)
    t1, f1, _ = _imu_on_a_spinning_block(quiet(accel_noise=0.04, seed=3, latency=latency),
                                         t_end=0.3)
    shift = int(round(latency / PERIOD))
    k = np.arange(60, 140)
    # The delay line updates at the step dividing the period and the latency,
    # so a sample is seen between L and L + one period after it was taken.
    candidates = [np.max(np.abs(f1[:, k] - f0[:, k - s])) for s in (shift, shift + 1)]
    assert min(candidates) == 0.0
    assert np.max(np.abs(f1[:, k] - f0[:, k])) > 0.01


def test_the_encoders_quantise_positions_and_difference_them():
    from runner_drake.config import Scenario
    from runner_drake.systems.model import make_runner
    builder = DiagramBuilder()
    plant, _, model, _, _ = make_runner(builder, Scenario())
    res, lin = 2 * math.pi / 2 ** 14, 1e-5
    enc = builder.AddSystem(JointEncoders(plant, model, PERIOD, res, lin))
    builder.Connect(plant.get_state_output_port(), enc.get_input_port())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(context)
    q = plant.GetPositions(pc)
    rng = np.random.default_rng(0)
    q[enc.q_rows] = rng.uniform(-0.5, 0.5, len(enc.q_rows)) * np.where(
        enc.resolution > 1e-4, 1.0, 0.05)
    plant.SetPositions(pc, q)
    ec = enc.GetMyMutableContextFromRoot(context)
    values = enc.quantise(q[enc.q_rows])
    steps = values / enc.resolution
    assert np.allclose(steps, np.round(steps), atol=1e-9)
    assert np.all(np.abs(values - q[enc.q_rows]) <= enc.resolution / 2 + 1e-12)
    # One update from a known previous sample: velocity = difference / period.
    prev = values - 3 * enc.resolution
    ec.SetDiscreteState(0, np.concatenate([prev, np.zeros(enc.nj)]))
    updated = enc.EvalUniquePeriodicDiscreteUpdate(ec).get_vector(0).CopyToVector()
    assert np.allclose(updated[:enc.nj], values)
    assert np.allclose(updated[enc.nj:], 3 * enc.resolution / PERIOD)


def test_the_latency_line_steps_at_the_imu_period_when_it_can():
    from runner_drake.systems.sensors import latency_line
    assert latency_line(0.002, 0.005) == (0.002, 2)
    assert latency_line(0.002, 0.004) == (0.002, 2)
    assert latency_line(0.004, 0.010) == (0.004, 2)
    assert latency_line(0.002, 0.001) == (0.001, 1)       # under one period: fine


@pytest.mark.parametrize("imu_rate, latency", [(500.0, 0.003), (500.0, 0.005),
                                               (500.0, 0.009), (250.0, 0.006)])
def test_the_estimator_sees_the_same_samples_through_either_latency_line(
        monkeypatch, imu_rate, latency):
    """The line at the IMU period with floor(latency / period) steps and the
    line at the finer common step give the estimator the same samples: the
    same run, every estimator state, through a push."""
    from runner_drake.config import common_step
    from runner_drake.simulate import simulate
    from runner_drake.systems import sensors
    scenario = with_overrides(Scenario(), **{
        "sensing.imu_rate": imu_rate, "sensing.latency": latency, "push.enabled": True,
        "push.start": 0.2, "push.magnitude": 150.0, "simulation.sim_time": 0.6})
    coarse = simulate(scenario).logs

    def fine(period, latency):
        step = common_step(period, latency)
        return step, int(round(latency / step))

    monkeypatch.setattr(sensors, "latency_line", fine)
    reference = simulate(scenario).logs
    for name in ("estimator_memory", "plant_state", "desired_state"):
        np.testing.assert_array_equal(coarse[name][1], reference[name][1], err_msg=name)
