"""The onboard state estimate as the plant's signals (``sensing.mode: onboard``).

``OnboardEstimate`` runs the core StateEstimator (core/estimator.py) on
the IMU's and the encoders' samples, with the feet from the compiled
kinematics (systems/kinematics.py), in one compiled call per sample
(``onboard_sample``); the fused controller calls it in its tick.
``OnboardEstimator``, the block diagram's system, runs it at the IMU period
and serves the estimate under the names and sizes of the plant outputs the
controller reads, so the controller's blocks run unchanged on it:

Inputs:
    specific_force (3, m/s^2, torso frame), body_rate (3, rad/s, torso
        frame): the IMU (systems/sensors.py).
    encoders (2 nj): the joint encoders' [positions; velocities].
    aligned_encoders (2 nj): the same delayed by the IMU's latency (to the
        IMU period), so that leg odometry and the IMU it is fused with
        describe the same instant; the state's joint entries take the fresh
        ones.

State and outputs (updated every IMU period; state output ports, so reading
them runs no Python):
    state (nq + nv): the estimated plant state: the torso's quaternion and
        position, the encoders' joint positions, the torso's angular velocity
        (world) and velocity (world), the encoders' joint velocities.
    generalized_acceleration (nv): the torso's estimated angular and linear
        acceleration (world) at the floating joint's entries, 0 elsewhere.
    estimator_memory: the core block's memory (ESTIMATOR_LAYOUT), for logs.

Output computed when read (the paper strategy's Eq. 15 ZMP only):
    body_spatial_accelerations (abstract list, one per plant body): every
        body moves with the torso as one rigid body: the torso's estimated
        spatial acceleration shifted to the body's origin. Onboard nothing
        measures each link's acceleration, so Eq. 15 sums the bodies' masses
        at their estimated positions with that shared motion.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import Value
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialAcceleration
from pydrake.systems.framework import BasicVector, LeafSystem

from ..config import SensingConfig
from ..core.compiled import compiled
from ..core.estimator import ESTIMATOR_LAYOUT, StateEstimator, estimator_sample
from .kinematics import RobotKinematics, feet_in_base
from .sensors import joint_rows


class OnboardEstimate:
    """The estimator (core StateEstimator) on the sensors' samples, with the
    controller model's kinematics for the feet: the one implementation that
    OnboardEstimator and the fused controller (which runs it in its tick)
    both call. ``x0``, ``vd0``, ``memory0``: the estimate before the first
    sample (standing still where the robot starts)."""

    def __init__(self, plant, model, sensing: SensingConfig, start: RigidTransform,
                 foot_height: float):
        self.plant = plant
        self.nq, self.nv = plant.num_positions(), plant.num_velocities()
        torso = plant.GetBodyByName("torso", model)
        self.iq = torso.floating_positions_start()
        self.iv = torso.floating_velocities_start_in_v()
        self.q_rows, self.v_rows, _ = joint_rows(plant, model)
        self.nj = len(self.q_rows)
        #: [iq, iv, nq, q_rows..., v_rows...]: where onboard_sample writes.
        self.rows = np.concatenate([[self.iq, self.iv, self.nq], self.q_rows,
                                    self.v_rows]).astype(np.int64)
        self.num_bodies = plant.num_bodies()
        self.kinematics = RobotKinematics(plant, model)
        # The prior: standing still where the robot starts (``start``, the
        # torso's pose at t = 0: a robot aligns its IMU while it stands).
        quaternion = start.rotation().ToQuaternion().wxyz()
        position = start.translation()
        self.block = StateEstimator(
            sensing.imu_period, attitude_gain=sensing.attitude_gain,
            accel_gate=sensing.attitude_accel_gate,
            process_noise=sensing.velocity_process_noise,
            measurement_noise=sensing.velocity_measurement_noise,
            innovation_gate=sensing.velocity_innovation_gate,
            contact_margin=sensing.contact_margin, foot_height=foot_height,
            position0=position, initial_quaternion=quaternion)
        self.layout = self.block.layout
        self.memory0 = self.block.memory0
        x0 = np.zeros(self.nq + self.nv)
        x0[:self.nq] = plant.GetPositions(plant.CreateDefaultContext())
        x0[self.iq:self.iq + 4] = quaternion
        x0[self.iq + 4:self.iq + 7] = position
        self.x0 = x0
        self.vd0 = np.zeros(self.nv)

    def feet_in_torso(self, joint_positions) -> np.ndarray:
        """(12,) the foot origins in the torso frame for these joint positions."""
        return self.kinematics.feet_in_torso(self.q_rows, joint_positions).reshape(-1)

    def sample(self, memory, x, t, specific_force, body_rate, encoders, aligned_positions):
        """One IMU sample: (memory, state, generalized acceleration) after it,
        from the estimator's ``memory`` and estimated state ``x`` before it,
        the IMU's sample, the encoders' [positions; velocities] and the
        positions aligned with the IMU's latency; None while no sample has
        arrived yet (the latency's first ticks: the specific force is all
        zero before the first)."""
        m = np.array(memory, dtype=float)
        x = np.array(x, dtype=float)
        vd = np.zeros(self.nv)
        if not self.sample_into(m, x, vd, specific_force, body_rate, encoders,
                                aligned_positions):
            return None
        return m, x, vd

    def sample_into(self, m, x, vd, specific_force, body_rate, encoders,
                    aligned_positions) -> bool:
        """:meth:`sample` in place on the arrays ``m``, ``x`` and ``vd`` (the
        last all zero but the torso's entries); False, and nothing written,
        while no sample has arrived."""
        k = self.kinematics
        return onboard_sample(
            m, x, vd, np.ascontiguousarray(specific_force, dtype=float),
            np.ascontiguousarray(body_rate, dtype=float),
            np.ascontiguousarray(encoders, dtype=float),
            np.ascontiguousarray(aligned_positions, dtype=float), self.rows, k.ints, k.R_PF,
            k.p_PF, k.axis, k.R_MB, k.p_MB, k.feet, k._q, self.block.params)

    def body_accelerations(self, x, vd) -> list:
        """Every body's spatial acceleration (a list by body index) for the
        estimated state ``x`` and acceleration ``vd``: the torso's, shifted
        to each body's origin (the robot moving as one rigid body)."""
        iv = self.nq + self.iv
        w = x[iv:iv + 3]
        A_torso = SpatialAcceleration(vd[self.iv:self.iv + 3], vd[self.iv + 3:self.iv + 6])
        p_torso = x[self.iq + 4:self.iq + 7]
        accs = [SpatialAcceleration()] * self.num_bodies
        for index, (_, p_WB) in self.kinematics.poses(x).items():
            accs[index] = A_torso.Shift(p_WB - p_torso, w)
        return accs


# Where onboard_sample reads the estimator's memory (ESTIMATOR_LAYOUT).
_Q, _POS, _W, _V, _ALPHA, _ACC, _STARTED = (ESTIMATOR_LAYOUT[name].start for name in (
    "quaternion", "position", "angular_velocity", "velocity", "angular_acceleration",
    "acceleration", "started"))


def onboard_sample(m, x, vd, f_B, w_B, encoders, aligned_q, rows, ints, R_PF, p_PF, axis,
                   R_MB, p_MB, feet, q_kin, params):
    """OnboardEstimate.sample in one compiled call, in place: the feet in the
    torso frame from the aligned joint positions (core/kinematics.py), the
    estimator's sample (estimator_sample) on the memory ``m``, and the
    estimate written into the state ``x`` and acceleration ``vd`` (rows:
    OnboardEstimate.rows). False, and nothing written, while the specific
    force is all zero before the first sample."""
    if m[_STARTED] < 0.5:
        arrived = False
        for i in range(3):
            if f_B[i] != 0.0:
                arrived = True
        if not arrived:
            return False
    iq, iv, nq = rows[0], rows[1], rows[2]
    nj = aligned_q.shape[0]
    for i in range(nj):
        q_kin[rows[3 + i]] = aligned_q[i]
    feet_B = feet_in_base(ints, R_PF, p_PF, axis, R_MB, p_MB, feet, q_kin)
    estimator_sample(m, f_B, w_B, feet_B, params)
    for i in range(4):
        x[iq + i] = m[_Q + i]
    for i in range(3):
        x[iq + 4 + i] = m[_POS + i]
        x[nq + iv + i] = m[_W + i]
        x[nq + iv + 3 + i] = m[_V + i]
        vd[iv + i] = m[_ALPHA + i]
        vd[iv + 3 + i] = m[_ACC + i]
    for i in range(nj):
        x[rows[3 + i]] = encoders[i]
        x[rows[3 + nj + i]] = encoders[nj + i]
    return True


onboard_sample = compiled(onboard_sample)


def onboard_estimate(scenario, plant, model, geometry) -> OnboardEstimate:
    """The estimator of ``scenario`` on the controller's model (its plant,
    model instance and RunnerGeometry): its prior is the start pose, its
    foot height the feet's mean radius."""
    from .model import start_pose
    return OnboardEstimate(
        plant, model, scenario.sensing, start_pose(scenario, geometry),
        foot_height=float(np.mean([leg.foot_radius for leg in geometry.legs.values()])))


def encoder_lag(sensing: SensingConfig) -> int:
    """IMU periods by which the encoders are delayed to meet the IMU's
    samples (the latency, to the IMU period)."""
    return int(round(sensing.latency / sensing.imu_period))


class OnboardEstimator(LeafSystem):
    __doc__ = __doc__

    def __init__(self, estimate: OnboardEstimate):
        super().__init__()
        self.estimate = estimate
        self.layout = estimate.layout
        self.nj = estimate.nj
        self.num_bodies = estimate.num_bodies
        self.force_port = self.DeclareVectorInputPort("specific_force", 3)
        self.rate_port = self.DeclareVectorInputPort("body_rate", 3)
        self.encoder_port = self.DeclareVectorInputPort("encoders", 2 * self.nj)
        self.aligned_port = self.DeclareVectorInputPort("aligned_encoders", 2 * self.nj)
        self._x = self.DeclareDiscreteState(BasicVector(estimate.x0))
        self._vd = self.DeclareDiscreteState(BasicVector(estimate.vd0))
        self._m = self.DeclareDiscreteState(BasicVector(estimate.memory0))
        self.DeclareStateOutputPort("state", self._x)
        self.DeclareStateOutputPort("generalized_acceleration", self._vd)
        self.DeclareStateOutputPort("estimator_memory", self._m)
        self.DeclareAbstractOutputPort(
            "body_spatial_accelerations",
            lambda: Value([SpatialAcceleration()] * self.num_bodies),
            self._calc_body_accelerations,
            prerequisites_of_calc={self.xd_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(estimate.block.period, 0.0, self._update)

    def _update(self, context, discrete_state):
        sample = self.estimate.sample(
            context.get_discrete_state(self._m).get_value(),
            context.get_discrete_state(self._x).get_value(), context.get_time(),
            self.force_port.Eval(context), self.rate_port.Eval(context),
            self.encoder_port.Eval(context), self.aligned_port.Eval(context)[:self.nj])
        if sample is None:
            return
        m, x, vd = sample
        discrete_state.set_value(self._x, x)
        discrete_state.set_value(self._vd, vd)
        discrete_state.set_value(self._m, m)

    def _calc_body_accelerations(self, context, value):
        value.set_value(self.estimate.body_accelerations(
            context.get_discrete_state(self._x).get_value(),
            context.get_discrete_state(self._vd).get_value()))
