"""The robot's own sensors (``sensing.mode: onboard``): a torso IMU and joint
encoders, the only place where the simulator's truth enters the onboard
controller.

IMU (:func:`add_imu`), all compiled Drake systems (no Python per sample):
    Drake's ``Accelerometer`` (specific force, gravity included, torso frame)
    and ``Gyroscope`` (body rate, torso frame), fixed at the model's
    ``imu_link`` (the Go1's) or else the torso origin (Runner) and fed by the
    plant's body poses, velocities and accelerations; the estimator reads
    them as the torso origin's (on the Go1 the 7 cm lever arm's
    alpha x r + w x (w x r) is part of what it reads, as on a robot whose
    estimator ignores the mount);
    + seeded Gaussian white noise (``RandomSource`` x ``sensing.accel_noise``
      / ``gyro_noise``, a new sample each IMU period) and a constant bias on
      the accelerometer (``sensing.accel_bias``, each axis);
    -> sampled and held at ``sensing.imu_rate`` (``ZeroOrderHold``);
    -> delayed by ``sensing.latency`` (``DiscreteTimeDelay``: latency_line).
    Outputs: specific_force (3, m/s^2), body_rate (3, rad/s).

Joint encoders (:class:`JointEncoders`): every joint's position quantised to
its resolution (``sensing.encoder_resolution`` rad for the revolute hips and
knees, ``sensing.linear_encoder_resolution`` m for the LM slides) at the IMU
period, velocities by differencing two samples, as a robot gets them (the
rule: core/encoders.py). The fused controller samples them in its own tick
from the encoders' shafts (:func:`add_encoder_shafts`, a compiled selector of
the joints' exact positions).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common import RandomDistribution, RandomGenerator
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JointIndex as DrakeJointIndex
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (Adder, ConstantVectorSource, DiscreteTimeDelay,
                                        Gain, MatrixGain, RandomSource, ZeroOrderHold)
from pydrake.systems.sensors import Accelerometer, Gyroscope

from ..config import SensingConfig, common_step
from ..core.encoders import encoder_sample, quantise


def joint_rows(plant, model):
    """(position rows, velocity rows, revolute flags) of the robot's joints
    in the plant's state, the floating base left out: the encoders' order."""
    q_rows, v_rows, revolute = [], [], []
    for i in plant.GetJointIndices(model):
        joint = plant.get_joint(DrakeJointIndex(int(i)))
        if joint.num_positions() != 1 or joint.num_velocities() != 1:
            continue
        q_rows.append(joint.position_start())
        v_rows.append(plant.num_positions() + joint.velocity_start())
        revolute.append(joint.type_name() == "revolute")
    return np.array(q_rows), np.array(v_rows), np.array(revolute)


class JointEncoders(LeafSystem):
    """Joint encoders: quantised positions and differenced velocities.

    Input: state (nq + nv), the plant's (the encoders read the joints).
    State and output ``encoders`` (2 nj): [positions (nj; rad or m), velocities
    (nj; rad/s or m/s)], in :func:`joint_rows` order, updated every ``period``;
    the velocity is (q[k] - q[k-1]) / period of the quantised positions.
    """

    def __init__(self, plant, model, period: float, resolution: float,
                 linear_resolution: float):
        super().__init__()
        self.q_rows, self.v_rows, revolute = joint_rows(plant, model)
        self.nj = len(self.q_rows)
        self.period = period
        self.resolution = np.where(revolute, resolution, linear_resolution).astype(float)
        nx = plant.num_positions() + plant.num_velocities()
        self.state_port = self.DeclareVectorInputPort("state", nx)
        q0 = plant.GetPositions(plant.CreateDefaultContext())
        x0 = np.concatenate([self.quantise(q0[self.q_rows]), np.zeros(self.nj)])
        group = self.DeclareDiscreteState(BasicVector(x0))
        self.DeclareStateOutputPort("encoders", group)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialise)

    def quantise(self, q):
        """Each position rounded to its joint's resolution (0: exact)."""
        return quantise(np.ascontiguousarray(q, dtype=float), self.resolution)

    def _initialise(self, context, discrete_state):
        q = self.quantise(self.state_port.Eval(context)[self.q_rows])
        discrete_state.set_value(0, np.concatenate([q, np.zeros(self.nj)]))

    def _update(self, context, discrete_state):
        old = context.get_discrete_state(0).get_value()
        q = np.ascontiguousarray(self.state_port.Eval(context)[self.q_rows])
        discrete_state.set_value(0, encoder_sample(old, q, self.resolution, self.period))


def encoder_resolutions(plant, model, sensing: SensingConfig) -> np.ndarray:
    """Each joint's encoder resolution in :func:`joint_rows` order (rad for
    the revolute joints, m for the LM slides)."""
    revolute = joint_rows(plant, model)[2]
    return np.where(revolute, sensing.encoder_resolution,
                    sensing.linear_encoder_resolution).astype(float)


def add_encoder_shafts(builder: DiagramBuilder, plant, model, *,
                       name: str = "joint_encoders"):
    """The encoders' shafts: a compiled selector (``MatrixGain``) of every
    joint's exact position from the plant's state, in :func:`joint_rows`
    order (nj; rad or m), for a controller that samples and quantises them
    in its own tick (core/encoders.py). Returns its output port."""
    q_rows = joint_rows(plant, model)[0]
    select = np.zeros((len(q_rows), plant.num_positions() + plant.num_velocities()))
    select[np.arange(len(q_rows)), q_rows] = 1.0
    shafts = builder.AddNamedSystem(name, MatrixGain(select))
    builder.Connect(plant.get_state_output_port(), shafts.get_input_port())
    return shafts.get_output_port()


def latency_line(period: float, latency: float) -> tuple:
    """(update step (s), steps) of the IMU's delay line for a sample period
    and a latency. A latency that is not a multiple of the period needs a
    line at the largest step dividing both (1 ms for 5 ms at 500 Hz), which
    adds simulator steps between the plant's. The estimator reads the line
    only at its own samples, every period, and there a line at the period
    with floor(latency / period) steps gives it the same samples (tested:
    tests/test_sensors.py), so that line is used whenever the latency is at
    least one period."""
    step = common_step(period, latency)
    if step < period - 1e-12 and latency >= period - 1e-12:
        return period, int(math.floor(latency / period + 1e-9))
    return step, int(round(latency / step))


def add_sample_and_delay(builder: DiagramBuilder, port, name: str, period: float,
                         latency: float):
    """A sensor's sampling in ``builder``: ``port`` (3) held every
    ``period`` (``ZeroOrderHold``) and delayed by ``latency``
    (``DiscreteTimeDelay``: latency_line). Returns the delayed output port.
    engines/imu_chain.py is the same chain without Drake."""
    hold = builder.AddNamedSystem(f"{name}_sample", ZeroOrderHold(period, 3))
    builder.Connect(port, hold.get_input_port())
    port = hold.get_output_port()
    if latency > 0:
        step, lag = latency_line(period, latency)
        delay = builder.AddNamedSystem(f"{name}_latency", DiscreteTimeDelay(step, lag, 3))
        builder.Connect(port, delay.get_input_port())
        port = delay.get_output_port()
    return port


def imu_mount(plant, torso) -> RigidTransform:
    """The IMU's pose in the torso frame: the model's ``imu_link`` welded to
    the torso where it has one (the Go1's, 7 cm from the trunk's origin),
    else the torso origin (Runner)."""
    model = torso.model_instance()
    if not plant.HasBodyNamed("imu_link", model):
        return RigidTransform()
    ctx = plant.CreateDefaultContext()
    return plant.CalcRelativeTransform(ctx, torso.body_frame(),
                                       plant.GetBodyByName("imu_link", model).body_frame())


def add_imu(builder: DiagramBuilder, plant, torso, sensing: SensingConfig, *,
            name: str = "imu"):
    """The torso IMU chain of the module docstring in ``builder``: returns
    (specific_force port, body_rate port, [the noise sources]) ."""
    period = sensing.imu_period
    gravity = plant.gravity_field().gravity_vector()
    X_BS = imu_mount(plant, torso)
    accel = builder.AddNamedSystem(f"{name}_accelerometer",
                                   Accelerometer(torso, X_BS, gravity))
    gyro = builder.AddNamedSystem(f"{name}_gyroscope", Gyroscope(torso, X_BS))
    for sensor in (accel, gyro):
        builder.Connect(plant.get_body_poses_output_port(),
                        sensor.get_body_poses_input_port())
        builder.Connect(plant.get_body_spatial_velocities_output_port(),
                        sensor.get_body_velocities_input_port())
    builder.Connect(plant.get_body_spatial_accelerations_output_port(),
                    accel.get_body_accelerations_input_port())

    sources = []
    ports = []
    for label, sensor, sigma, bias in (("specific_force", accel, sensing.accel_noise,
                                        sensing.accel_bias),
                                       ("body_rate", gyro, sensing.gyro_noise, 0.0)):
        port = sensor.get_measurement_output_port()
        if sigma > 0 or bias != 0:
            adder = builder.AddNamedSystem(f"{name}_{label}_sum", Adder(2, 3))
            builder.Connect(port, adder.get_input_port(0))
            if sigma > 0:
                noise = builder.AddNamedSystem(f"{name}_{label}_noise", RandomSource(
                    RandomDistribution.kGaussian, 3, period))
                gain = builder.AddNamedSystem(f"{name}_{label}_noise_gain",
                                              Gain(sigma, 3))
                builder.Connect(noise.get_output_port(), gain.get_input_port())
                builder.Connect(gain.get_output_port(), adder.get_input_port(1))
                sources.append(noise)
            else:
                zero = builder.AddNamedSystem(f"{name}_{label}_no_noise",
                                              ConstantVectorSource(np.zeros(3)))
                builder.Connect(zero.get_output_port(), adder.get_input_port(1))
            if bias != 0:
                offset = builder.AddNamedSystem(f"{name}_{label}_bias",
                                                ConstantVectorSource(np.full(3, bias)))
                bias_sum = builder.AddNamedSystem(f"{name}_{label}_biased", Adder(2, 3))
                builder.Connect(adder.get_output_port(), bias_sum.get_input_port(0))
                builder.Connect(offset.get_output_port(), bias_sum.get_input_port(1))
                adder = bias_sum
            port = adder.get_output_port()
        ports.append(add_sample_and_delay(builder, port, f"{name}_{label}", period,
                                          sensing.latency))
    return ports[0], ports[1], sources


def seed_noise(sources, root_diagram, root_context, seed: int) -> None:
    """Seeds each noise source from ``seed`` (the same seed, the same noise)."""
    generator = RandomGenerator(seed)
    for source in sources:
        source.SetRandomContext(source.GetMyMutableContextFromRoot(root_context), generator)
