"""The scenario's sections but the reflex's: the CPG, the gait, the robot,
the ground, the sensing, the simulation, the push and the sweep grid."""

import math
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError
from .fields import _Section, _param
from .reflex import STRATEGIES
from ..robots.description import ROBOT_MODELS
from ..robots.runner import RUNNER_URDF

PACKAGE_ROOT = Path(__file__).resolve().parent.parent.parent
DEFAULT_URDF = RUNNER_URDF





PAPER_K_T = [[0.0, -1.0, 1.0, -1.0],
             [-1.0, 0.0, -1.0, 1.0],
             [1.0, -1.0, 0.0, -1.0],
             [-1.0, 1.0, -1.0, 0.0]]


@dataclass
class CpgConfig(_Section):
    """The Hopf oscillator network of Eq. 2 with the coupling of Eqs. 3-8.

    The oscillators run in normalised units: ``mu0 = 1`` gives a unit limit
    cycle, and the joint mapping scales x to hip radians (Eq. 10). The paper
    takes a, b, tau from its ref. [c5] without giving numbers; a = b = 50
    keeps the trot coupling's effect on the amplitude small (x amplitude
    within 0.2% of sqrt(mu), r within 3%) and reproduces the paper's Fig. 7:
    LM oscillators lock to their hip within a quarter cycle for lambda = 5
    and take several cycles for lambda = 1.
    """
    a: float = _param(50.0, lo=0.0, lo_open=True,
                      doc="x convergence rate of Eq. 2 (1/s)")
    b: float = _param(50.0, lo=0.0, lo_open=True,
                      doc="y convergence rate of Eq. 2 (1/s)")
    mu0: float = _param(1.0, lo=0.0, lo_open=True,
                        doc="nominal amplitude parameter mu0 of Eq. 10 (A = sqrt(mu))")
    tau: float = _param(50.0, lo=0.0, lo_open=True,
                        doc="steepness of the stance/swing frequency switch of Eq. 2 (1/unit y)")
    duty_ratio: float = _param(0.5, lo=0.0, hi=1.0, lo_open=True, hi_open=True,
                               doc="duty ratio beta of Eq. 2 (stance fraction); paper: 0.5")
    swing_time: float = _param(0.3, lo=0.0, lo_open=True,
                               doc="swing duration t_sw (s); w_sw = pi / t_sw; paper: 0.3 s")
    coupling_trot: list[list[float]] = _param(PAPER_K_T, doc="K_t of Eq. 6: hip-hip coupling (4x4)")
    coupling_lambda: float = _param(4.0, lo=0.0, doc=(
        "lambda of Eq. 7, K_tc = lambda I; paper: 3..5, its run uses 4"))
    lm_rest_rate: float = _param(50.0, lo=0.0, lo_open=True, doc=(
        "rate (1/s) at which a disabled LM oscillator relaxes to rest at the origin"))
    initial_state: list[float] = _param(
        [0.02, -0.01, 0.016, -0.02, 0.004, 0.002, -0.006, 0.0], doc=(
            "initial [x1..x4, y1..y4] of the hip oscillators: a small, perturbed "
            "start; the trot phase locking comes from K_t"))

    @property
    def swing_frequency(self) -> float:
        """w_sw = pi / t_sw (rad/s)."""
        return math.pi / self.swing_time

    @property
    def stance_frequency(self) -> float:
        """w_st = (1 - beta) / beta * w_sw (rad/s), Eq. 2."""
        return (1.0 - self.duty_ratio) / self.duty_ratio * self.swing_frequency

    @property
    def gait_period(self) -> float:
        """T = t_sw + t_st = t_sw / (1 - beta) (s); paper: 0.6 s (1.67 Hz)."""
        return self.swing_time / (1.0 - self.duty_ratio)

    def check(self) -> None:
        k = self.coupling_trot
        if (not isinstance(k, list) or len(k) != 4
                or any(not isinstance(r, list) or len(r) != 4 for r in k)):
            raise ConfigError(
                "cpg.coupling_trot must be a square 4x4 matrix (K_t of Eq. 6), "
                f"got {k!r}")
        if len(self.initial_state) != 8:
            raise ConfigError(
                "cpg.initial_state must have 8 entries [x1..x4, y1..y4], got "
                f"{len(self.initial_state)}")


@dataclass
class GaitConfig(_Section):
    """Gait amplitudes (paper Section III-B)."""
    forward_speed: float = _param(0.25, lo=0.0, hi=1.5, lo_open=True, doc=(
        "commanded forward speed v (m/s); hip amplitude A_h0 = arctan((s/2)/d), "
        "s = v T / 2 (Eq. 10)"))
    knee_amplitude: float = _param(0.35, lo=0.0, hi=1.2, doc=(
        "normal knee swing amplitude A_k0 (rad), Eqs. 13-14"))
    min_hip_amplitude: float = _param(0.174, lo=0.0, hi=1.0, doc=(
        "A_hmin (rad): minimum hip amplitude while stepping laterally, so "
        "legs do not collide (paper Section III-B: 0.174 rad)"))


@dataclass
class RobotConfig(_Section):
    """The robot: its model and model file, and the world's changes to it."""
    model: str = _param("runner", choices=ROBOT_MODELS, doc=(
        "the robot (runner_drake/robots): 'runner', the paper's (models/runner.urdf), "
        "or 'go1', a Unitree Go1 (example-robot-data's URDF, pip install -e "
        "\".[robots]\"; hip abduction as the lateral joint). Switching the model "
        "sets the fields that depend on the robot (gait, push, reflex sizes) to "
        "its defaults unless the same file or override sets them"))
    urdf: str = _param("", doc=(
        "robot model file (URDF); empty means robot.model's (models/runner.urdf "
        "for runner)"))
    leg_collisions: bool = _param(True, doc=(
        "two legs collide (the URDF's thigh, shank and foot geometry; the "
        "paper's condition iii, Section II-B: 'No interference occurs between "
        "any two legs', so a crossing step is a contact a run shows); false "
        "lets legs pass through each other"))
    foot_mesh_resolution: float = _param(0.0, lo=0.0, hi=0.2, doc=(
        "override of the foot's drake:mesh_resolution_hint (m); 0 keeps the "
        "URDF's value"))
    payload_mass: float = _param(0.0, lo=0.0, hi=30.0, doc=(
        "a payload (kg) welded to the torso at payload_offset, a 0.2 x 0.2 x "
        "0.05 m box: part of the world, not of the controller's model (which "
        "stays the URDF's robot)"))
    payload_offset: list[float] = _param([0.0, 0.0, 0.085], doc=(
        "the payload's centre in the torso frame (m; x forward, y left, z up); "
        "default on the torso's top face"))
    effort_scale: float = _param(1.0, lo=0.05, hi=2.0, doc=(
        "every actuator's effort limit is the URDF's times this (weaker or "
        "stronger motors than the controller's model assumes)"))

    def check(self) -> None:
        if len(self.payload_offset) != 3:
            raise ConfigError(f"robot.payload_offset must have 3 entries, got "
                              f"{self.payload_offset!r}")

    @property
    def urdf_path(self) -> Path:
        if self.urdf:
            return Path(self.urdf)
        from ..robots import description
        return description(self.model).urdf()


@dataclass
class GroundConfig(_Section):
    """The rigid hydroelastic ground: flat, tilted or rough."""
    friction: float = _param(0.8, lo=0.0, hi=3.0, lo_open=True, doc=(
        "the Coulomb coefficient (static = dynamic) a foot meets on the ground: "
        "the ground and every robot geometry carry it, so Drake's combination "
        "2 m1 m2 / (m1 + m2) of the two gives exactly this (the URDF holds none)"))
    slope_deg: float = _param(0.0, lo=-20.0, hi=20.0, doc=(
        "the ground tilted about the walking direction (deg; positive: the "
        "robot's left side higher); the robot starts standing on it"))
    roughness: float = _param(0.0, lo=0.0, hi=0.05, doc=(
        "rough ground (m): a seeded field of flat rigid tiles whose tops lie "
        "uniformly in [0, roughness] above the ground; 0 is flat ground"))
    tile_size: float = _param(0.2, lo=0.05, hi=2.0, doc="the rough ground's tile edge (m)")
    seed: int = _param(0, lo=0, hi=2 ** 31 - 1, doc="seed of the rough ground's heights")


SENSING_MODES = ("onboard", "truth")


@dataclass
class SensingConfig(_Section):
    """Body sensing (paper Section V-C) and what the controller measures.

    ``mode: onboard``: the controller sees only what the robot's own sensors
    give (systems/sensors.py): a torso IMU (Drake's Accelerometer and
    Gyroscope, sampled at ``imu_rate``, with seeded Gaussian noise, a bias
    and a latency) and joint encoders (quantised positions, differenced
    velocities), through a state estimator (core/estimator.py).
    ``mode: truth``: the controller reads the simulator's state and body
    accelerations directly, for comparison.
    """
    lateral_filter_cutoff_hz: float = _param(1.67, lo=0.0, lo_open=True, doc=(
        "Butterworth low-pass cut-off (Hz); paper: the walking frequency 1.67 Hz"))
    lateral_filter_order: int = _param(2, choices=(1, 2, 3, 4), doc=(
        "Butterworth order; the paper does not give it"))
    mode: str = _param("onboard", choices=SENSING_MODES, doc=(
        "'onboard': the controller sees the IMU and the encoders through the "
        "state estimator; 'truth': the simulator's state and accelerations"))
    imu_rate: float = _param(500.0, lo=10.0, hi=10000.0, doc=(
        "IMU sample rate (Hz); the estimator runs at this rate"))
    accel_noise: float = _param(0.04, lo=0.0, hi=10.0, doc=(
        "accelerometer white noise, each axis (m/s^2 rms per sample)"))
    gyro_noise: float = _param(0.005, lo=0.0, hi=1.0, doc=(
        "gyroscope white noise, each axis (rad/s rms per sample)"))
    accel_bias: float = _param(0.0, lo=-5.0, hi=5.0, doc=(
        "constant accelerometer bias (m/s^2) on each of the IMU's three axes"))
    latency: float = _param(0.005, lo=0.0, hi=0.1, doc=(
        "IMU latency (s): the delay line after the sample-and-hold, a multiple "
        "of 0.1 ms. Drake's hold and delay line (systems/sensors.py) hand the "
        "estimator at t the sample taken at t - (latency line + one update + one "
        "sample period): 8 ms for the default 5 ms at 500 Hz (tests/test_mujoco.py)"))
    seed: int = _param(0, lo=0, hi=2 ** 31 - 1, doc="seed of the sensor noise")
    encoder_resolution: float = _param(3.835e-4, lo=0.0, hi=0.1, doc=(
        "revolute joint encoder resolution (rad), 0 = exact; default 2 pi / "
        "2^14, a 14-bit absolute encoder"))
    linear_encoder_resolution: float = _param(1e-5, lo=0.0, hi=0.01, doc=(
        "LM (prismatic) joint encoder resolution (m), 0 = exact"))
    attitude_gain: float = _param(0.2, lo=0.0, hi=100.0, doc=(
        "complementary (Mahony) attitude filter gain (rad/s per unit of "
        "gravity-direction error): the accelerometer's pull on the gyro-"
        "integrated attitude. The torso's own accelerations in the trot (up "
        "to 0.6 g sideways) average out over 1 / gain seconds; a 220 N push "
        "(1 g for 0.2 s) tilts the estimate by about gain x 0.14 rad"))
    attitude_accel_gate: float = _param(0.8, lo=0.0, hi=5.0, lo_open=True, doc=(
        "the accelerometer corrects the attitude only while the horizontal "
        "part of its specific force is under this many g: the trot's own "
        "accelerations (at most 0.6 g at the torso) pass, a hard push's do not"))
    velocity_process_noise: float = _param(1.0, lo=0.0, lo_open=True, doc=(
        "the velocity Kalman filter's process noise density ((m/s^2)/sqrt(Hz)): "
        "how fast trust in the IMU-propagated torso velocity decays"))
    velocity_measurement_noise: float = _param(0.05, lo=0.0, lo_open=True, doc=(
        "the velocity Kalman filter's leg-odometry noise (m/s rms)"))
    velocity_innovation_gate: float = _param(3.0, lo=0.0, lo_open=True, doc=(
        "leg odometry further than this many standard deviations from the "
        "IMU's prediction is refused (a slipping foot)"))
    contact_margin: float = _param(0.01, lo=0.0, hi=0.2, lo_open=True, doc=(
        "a foot is estimated loaded when it is within this height (m) of the "
        "lowest foot, in the estimated gravity-aligned torso frame"))

    @property
    def imu_period(self) -> float:
        return 1.0 / self.imu_rate

    def check(self) -> None:
        if self.mode != "onboard":
            return
        ticks = self.latency / 1e-4
        if abs(ticks - round(ticks)) > 1e-6:
            raise ConfigError(
                f"sensing.latency = {self.latency:g} s is not a multiple of 0.1 ms")
        if abs(1e6 / self.imu_rate - round(1e6 / self.imu_rate)) > 1e-6:
            raise ConfigError(
                f"sensing.imu_rate = {self.imu_rate:g} Hz does not give a sample "
                "period of whole microseconds")


ENGINES = ("drake", "mujoco")
MUJOCO_CONES = ("elliptic", "pyramidal")
MUJOCO_INTEGRATORS = ("implicitfast", "implicit", "euler", "rk4")


@dataclass
class MujocoConfig(_Section):
    """MuJoCo's contact, integrator and step (``simulation.engine: mujoco``
    only; MuJoCo's time step is plant_config.time_step / substeps). The
    defaults are the convergence check's (docs/RESULTS.md, "Two engines"):
    with them the probes agree with a step half as long."""
    cone: str = _param("elliptic", choices=MUJOCO_CONES, doc=(
        "friction cone: 'elliptic' (Coulomb's), or 'pyramidal' (MuJoCo's "
        "default, whose feet slip in this trot: the torso rolls 4-6 deg)"))
    impratio: float = _param(10.0, lo=1.0, hi=100.0, doc=(
        "frictional to normal impedance ratio: higher resists slip in stance"))
    contact_timeconst: float = _param(0.02, lo=0.0, hi=1.0, lo_open=True, doc=(
        "the contact's time constant (s; MuJoCo's solref[0], at least twice the "
        "time step): the softness of the feet's contact"))
    contact_dampratio: float = _param(1.0, lo=0.0, hi=10.0, lo_open=True, doc=(
        "the contact's damping ratio (MuJoCo's solref[1]; 1 is critical)"))
    integrator: str = _param("implicitfast", choices=MUJOCO_INTEGRATORS, doc=(
        "MuJoCo's integrator: 'implicitfast' treats the PD's damping implicitly, "
        "as Drake's SAP treats the whole PD"))
    noslip_iterations: int = _param(0, lo=0, hi=100, doc=(
        "MuJoCo's no-slip solver iterations (0: off)"))
    solver_tolerance: float = _param(1e-8, lo=0.0, hi=1e-2, lo_open=True, doc=(
        "MuJoCo's constraint solver tolerance (its opt.tolerance, MuJoCo's default)"))
    substeps: int = _param(2, lo=1, hi=32, doc=(
        "MuJoCo steps per plant step (plant_config.time_step / substeps is MuJoCo's "
        "time step); the controller, the sensors and the logs keep the plant step. "
        "2 (1 ms) is the convergence check's choice (docs/RESULTS.md)"))

    def check(self) -> None:
        pass


@dataclass
class SimulationConfig(_Section):
    """Simulation length, integrator and what counts as a fall."""
    sim_time: float = _param(10.0, lo=0.0, hi=3600.0, lo_open=True,
                             doc="simulated time (s)")
    controller_period: float = _param(0.002, lo=0.0, hi=0.02, doc=(
        "period of the discrete controller events: IMU filter, trigger, planner, "
        "amplitudes (s); 0 means the plant step. Part of the controller's design, "
        "not of the numerics"))
    implementation: str = _param("fused", choices=("fused", "diagram"), doc=(
        "how the controller runs: 'diagram', the block diagram of the paper's "
        "modules (one LeafSystem per block), or 'fused', the same blocks in one "
        "discrete system (systems/fused.py). The same run, signal by signal "
        "(tests/test_controller.py)"))
    engine: str = _param("drake", choices=ENGINES, doc=(
        "the physics engine: 'drake', the reference (MultibodyPlant, hydroelastic "
        "feet), or 'mujoco' (point-contact feet, the mujoco section's contact; "
        "pip install -e \".[mujoco]\"), the same fused controller on both "
        "(engines/mujoco_sim.py)"))
    log_signals: str = _param("cheap", choices=("cheap", "all"), doc=(
        "which signals are logged: 'cheap' the ones served from C++ (plant "
        "state, targets, filter, CPG, reflex and planner state; roll, pitch and "
        "yaw are derived from the logged plant state), enough for every "
        "summary; 'all' adds those computed in Python (IMU, CoM, ZMP, CoP, "
        "feet), for figures"))
    log_period: float = _param(0.005, lo=0.0, hi=0.1, doc=(
        "period of the signal logs (s); 0 means the plant step"))
    settle_time: float = _param(2.0, lo=0.0, doc=(
        "start-up transient (s) excluded from the steady-trot bands"))
    fall_angle_deg: float = _param(60.0, lo=0.0, hi=180.0, lo_open=True, doc=(
        "|roll| or |pitch| beyond this is a fall (deg)"))
    fall_torso_clearance: float = _param(0.005, lo=0.0, doc=(
        "the torso touching the ground (its lowest corner below this height, m) "
        "is a fall"))
    stop_on_fall: bool = _param(True, doc="end the simulation at a fall")
    fall_check_period: float = _param(0.01, lo=0.0, hi=0.1, lo_open=True, doc=(
        "how often the fall check runs (s of simulated time); a fall takes "
        "hundreds of ms, so 10 ms loses nothing and keeps Python off the "
        "plant's every step"))
    recovery_window: float = _param(1.2, lo=0.0, lo_open=True, doc=(
        "'recovered' looks at the last this-many seconds (s): two gait cycles"))
    recovery_roll_deg: float = _param(3.0, lo=0.0, lo_open=True, doc=(
        "'recovered': |roll| within this (deg) over the window; the normal trot "
        "stays within about 2 deg"))
    recovery_pitch_deg: float = _param(3.0, lo=0.0, lo_open=True, doc=(
        "'recovered': |pitch| within this (deg) over the window"))
    stop_on_outcome: bool = _param(False, doc=(
        "end a pushed run once its outcome is known: at a fall (with "
        "stop_on_fall), or once it meets the recovery criteria over the last "
        "recovery_window; checked every outcome_check_period. The batch "
        "commands (limit, sweep, map, ablation, robustness) turn it on unless "
        "it is set"))
    outcome_check_period: float = _param(0.1, lo=0.0, hi=1.0, lo_open=True, doc=(
        "how often stop_on_outcome checks the recovery criteria (s of "
        "simulated time), rounded to the plant's steps"))


PUSH_POINTS = ("cog", "body_com", "side")


@dataclass
class PushConfig(_Section):
    """The lateral impact (paper Section V-C: 220 N at the CoG, t = 2.5 s, 0.2 s)."""
    enabled: bool = _param(False, doc="apply the push")
    magnitude: float = _param(220.0, lo=0.0, hi=5000.0, doc="force (N)")
    start: float = _param(2.5, lo=0.0, doc="start time (s)")
    duration: float = _param(0.2, lo=0.0, hi=10.0, lo_open=True, doc="duration (s)")
    direction_deg: float = _param(0.0, lo=-360.0, hi=360.0, doc=(
        "horizontal direction (deg): 0 = the robot's right (the paper's +x), "
        "180 = left, 90 = forward; fixed in the world (the robot starts "
        "heading along world +x)"))
    body: str = _param("torso", doc="body the force acts on")
    point: str = _param("cog", choices=PUSH_POINTS, doc=(
        "where on the body the force acts: 'cog' the robot's centre of gravity "
        "at the standing posture (the paper, Section V-C: the force is applied "
        "'on the CoG point'), fixed in the body; 'body_com' the body's own "
        "centre of mass (for the torso 0.041 m above the robot's CoG); 'side' "
        "the body box's side face the push enters (the left face for a push to "
        "the right), push.height above the standing CoG: a kick or a collision"))
    height: float = _param(0.0, lo=-0.5, hi=0.5, doc=(
        "with push.point = 'side': the point's height above the robot's "
        "standing CoG (m, body z); it must lie on the side face"))
    offset: list[float] = _param([0.0, 0.0, 0.0], doc=(
        "application point relative to push.point, body frame (m)"))

    @property
    def impulse(self) -> float:
        """The push's impulse (N s): magnitude times duration."""
        return self.magnitude * self.duration

    def check(self) -> None:
        if len(self.offset) != 3:
            raise ConfigError(f"push.offset must have 3 entries, got {len(self.offset)}")
        if self.height != 0.0 and self.point != "side":
            raise ConfigError(
                f"push.height = {self.height:g} m cannot take effect with push.point = "
                f"{self.point!r}: set push.point = 'side'")


@dataclass
class SweepConfig(_Section):
    """A grid of push experiments (``runner-drake sweep``, ``map``): the
    product of every list, ``replicas`` times. The base scenario is the rest
    of the file; each run overrides its push (and reflex) fields."""
    forces: list[float] = _param(
        [50.0 + 29.0 * k for k in range(11)], lo=0.0, hi=5000.0, doc=(
            "push magnitudes (N); default the paper's Fig. 24 grid, 50..340 N "
            "in 11 steps"))
    directions_deg: list[float] = _param([0.0], lo=-360.0, hi=360.0, doc=(
        "push directions (deg, 0 = the robot's right, 180 = left)"))
    phases: list[float] = _param([0.0], lo=0.0, hi=1.0, hi_open=True, doc=(
        "push start within the gait cycle, as a fraction of the period T: "
        "start = push.start + phase T"))
    durations: list[float] = _param([0.2], lo=0.0, hi=10.0, lo_open=True,
                                    doc="push durations (s)")
    reflex: list[bool] = _param([True, False], doc="reflex on / off settings to run")
    strategies: list[str] = _param([], choices=None, doc=(
        "reflex strategies for the reflex-on runs; empty means the scenario's"))
    replicas: int = _param(1, lo=1, hi=1000, doc=(
        "runs per grid point; replica k > 0 perturbs the CPG's initial state "
        "with seeded noise (std replica_noise), so outcomes near a boundary "
        "show their spread"))
    replica_noise: float = _param(0.01, lo=0.0, hi=0.5, doc=(
        "std of the initial-state perturbation of replicas k > 0 (oscillator units)"))
    after: float = _param(2.5, lo=0.0, lo_open=True, doc=(
        "simulated time after the push ends (s)"))

    def check(self) -> None:
        for name in ("forces", "directions_deg", "phases", "durations", "reflex"):
            if not getattr(self, name):
                raise ConfigError(f"sweep.{name} must not be empty")
        for s in self.strategies:
            if s not in STRATEGIES:
                raise ConfigError(f"sweep.strategies: {s!r} is not allowed: must be "
                                  f"one of {', '.join(map(repr, STRATEGIES))}")
