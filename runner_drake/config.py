"""Typed configuration: the one home of every gain, gait and plant parameter.

A Scenario is dataclasses of this package's parameters, each field with its
unit, its allowed range and where in the paper it comes from, and Drake's
own MultibodyPlantConfig (``plant_config``) and SimulatorConfig
(``simulator_config``), as RussTedrake/manipulation's scenarios embed them.
Geometry and mass do *not* live here: they live in ``models/runner.urdf``
and are read from the plant (:class:`runner_drake.systems.model.RunnerGeometry`).

Scenarios load from YAML (parsed by :mod:`pydrake.common.yaml`): a file
gives only the fields it changes. Loading checks keys and types;
:func:`validate`, one explicit pass after loading, checks every range and
the cross-field rules. Both raise :class:`ConfigError` naming the field,
e.g. ``cpg.duty_ratio = 1.2 is out of range: must be in (0, 1)``.
"""

import copy
import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from xml.etree import ElementTree

from pydrake.common.yaml import yaml_dump_typed, yaml_load
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from .errors import ConfigError

PACKAGE_ROOT = Path(__file__).resolve().parent.parent
DEFAULT_URDF = PACKAGE_ROOT / "models" / "runner.urdf"


def _param(default, *, lo=None, hi=None, lo_open=False, hi_open=False,
           choices=None, doc=""):
    """A dataclass field with a documented allowed range (or set of choices)."""
    meta = dict(lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open,
                choices=choices, doc=doc)
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda d=default: _deepcopy(d),
                     metadata=meta)
    return field(default=default, metadata=meta)


def _deepcopy(value):
    if isinstance(value, list):
        return [_deepcopy(v) for v in value]
    if isinstance(value, dict):
        return {k: _deepcopy(v) for k, v in value.items()}
    return value


def _range_text(meta) -> str:
    if meta.get("choices"):
        return "one of " + ", ".join(repr(c) for c in meta["choices"])
    lo, hi = meta.get("lo"), meta.get("hi")
    left = "(" if (lo is None or meta.get("lo_open")) else "["
    right = ")" if (hi is None or meta.get("hi_open")) else "]"
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    return f"in {left}{lo_s}, {hi_s}{right}"


def _check_scalar(name: str, value, meta) -> None:
    if meta.get("choices"):
        if value not in meta["choices"]:
            raise ConfigError(
                f"{name} = {value!r} is not allowed: must be "
                f"{_range_text(meta)}")
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return
    if not math.isfinite(value):
        raise ConfigError(f"{name} = {value!r} is not finite: must be "
                          f"{_range_text(meta)}")
    lo, hi = meta.get("lo"), meta.get("hi")
    bad = False
    if lo is not None:
        bad |= value <= lo if meta.get("lo_open") else value < lo
    if hi is not None:
        bad |= value >= hi if meta.get("hi_open") else value > hi
    if bad:
        raise ConfigError(f"{name} = {value!r} is out of range: must be "
                          f"{_range_text(meta)}")


class _Section:
    """A config section: ``check()`` holds its cross-field rules, run by
    :func:`validate` after every field's range."""

    def check(self) -> None:
        """Cross-field checks; sections override."""


# --------------------------------------------------------------------------
# The schemas.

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
    """The robot model file."""
    urdf: str = _param("", doc="robot model (URDF); empty means models/runner.urdf")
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
        return Path(self.urdf) if self.urdf else DEFAULT_URDF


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
        "IMU latency (s): a sample reaches the estimator this long after it "
        "was taken; a multiple of 0.1 ms"))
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


STRATEGIES = ("paper", "paper_literal", "widen", "brace")
#: The default strategy's changes the paper's planner can run too
#: (reflex.paper_additions; the fast trigger is reflex.trigger, the LM drive
#: reflex.lm_drive).
PAPER_ADDITIONS = ("crouch", "widen", "plant_yield")
LM_DRIVES = ("lead_screw", "compliant")
#: The strategies that run the paper's planner (core/planner/paper.py).
PAPER_STRATEGIES = ("paper", "paper_literal")
TRIGGERS = ("paper", "fast")


@dataclass
class PaperConfig(_Section):
    """How the ``paper`` strategy reads the paper where the text leaves room.

    Each field is one element of the paper's controller; its default is
    the reading of the text, its other value the literal rule the equations
    alone give (``paper_literal`` uses all of those; docs/PAPER.md).
    """
    release: str = _param("zero_crossing", choices=("zero_crossing", "relax"), doc=(
        "how stepping ends. 'zero_crossing' (Section IV-B: 'the calculation of "
        "the knee and hip joint amplitude is executed when the joint rotative "
        "angle is 0, likewise, the alteration of step length ... should be "
        "executed under the same condition'): each "
        "leg's LM amplitude returns to 0 at its next zero crossing and the LM "
        "oscillators run until every amplitude is 0, then rest; 'relax': the "
        "LM oscillators relax to rest at cpg.lm_rest_rate as soon as the "
        "reflex ends"))
    threshold: str = _param("auto", choices=("auto", "fixed"), doc=(
        "the trigger threshold. 'auto' (Section V-C: 'the acceleration is kept "
        "within 2000mm/s^2, so the threshold is set as 2500mm/s^2'): the "
        "settled trot's largest filtered lateral acceleration times "
        "threshold_scale, measured by a trot of the same scenario without a "
        "push; the trigger is armed from simulation.settle_time. 'fixed': "
        "reflex.acc_threshold"))
    threshold_scale: float = _param(1.25, lo=1.0, hi=10.0, doc=(
        "'auto' threshold over the trot's largest filtered acceleration; the "
        "paper: 2500 / 2000 mm/s^2"))
    threshold_window: float = _param(2.4, lo=0.1, hi=60.0, doc=(
        "how long the 'auto' threshold's trot is watched after "
        "simulation.settle_time (s): four gait cycles"))
    stance: str = _param("hold", choices=("hold", "sweep"), doc=(
        "what a loaded leg does with the LM signal. 'hold' (Section II-B: 'the "
        "swing phase of lateral trot must be consistent with that of the "
        "longitudinal trot to prevent the legs in stance swing from receiving "
        "the laterally moving signal'): a stance leg keeps the lateral position it landed with, a "
        "swing leg moves from where it lifted off to its planned foothold "
        "along its LM oscillator's half wave; 'sweep': every leg follows "
        "A x of its LM oscillator, so the loaded legs sweep back at ground level"))
    foothold: str = _param("diagonal", choices=("diagonal", "lateral"), doc=(
        "the pendulum of Eqs. 16-19. 'diagonal' (Section IV-B: 'the swinging "
        "plane is perpendicular to line fixed by the supporting legs' and 'With "
        "coordinate transformation, we can obtain the foothold in x "
        "direction'): the CoG, its velocity and the ZMP are taken along the "
        "horizontal normal of the stance diagonal, the capture offset found "
        "there is turned into a lateral step by dividing by the normal's "
        "lateral component; 'lateral': the pendulum on the lateral axis"))
    lead_screw_gain: float = _param(10.0, lo=1.0, hi=20.0, doc=(
        "the LM drive's stiffness over the trot's compliant in-plant PD "
        "(Section II-A: 'The screw 2 transforms the rotational motion of the "
        "motor 1 into the linear motion of the sliding table 3'; a lead screw "
        "is read as not back-drivable, the factor itself is this package's "
        "choice); 1 is the compliant PD"))


#: The literal rule: the PaperConfig values ``paper_literal`` runs with.
PAPER_LITERAL = dict(release="relax", threshold="fixed", stance="sweep", foothold="lateral",
                     lead_screw_gain=1.0)


@dataclass
class FastTriggerConfig(_Section):
    """The 'fast' trigger's extra conditions (reflex.trigger: fast): fire on
    the lateral CoM speed or a lasting unfiltered acceleration too, and
    release only once the body is calm."""
    speed_threshold: float = _param(0.25, lo=0.0, doc=(
        "also fire when |lateral CoM speed| exceeds this (m/s); 0 disables"))
    raw_acc_threshold: float = _param(6.0, lo=0.0, doc=(
        "also fire when the unfiltered lateral acceleration exceeds this "
        "(m/s^2); 0 disables (the paper filters first). The normal trot stays "
        "under about 3.7 m/s^2 unfiltered"))
    raw_acc_time: float = _param(0.005, lo=0.0, hi=0.1, doc=(
        "the unfiltered acceleration must stay over raw_acc_threshold, with "
        "one sign, this long (s): a push lasts, a foot impact is a spike of a "
        "few ms"))
    release_speed: float = _param(0.25, lo=0.0, doc=(
        "stepping ends only once |lateral CoM speed| is also below this (m/s)"))
    release_roll_deg: float = _param(4.0, lo=0.0, hi=90.0, lo_open=True, doc=(
        "stepping ends only once |roll - ground roll| is also below this (deg): "
        "the torso's roll about the ground's tilt the stance feet give"))
    ground_tilt_time: float = _param(1.0, lo=0.0, hi=60.0, doc=(
        "time constant (s) of the low-pass filter on the ground roll the "
        "stance feet give (held while the reflex is active); 0 measures the "
        "release band about level"))
    refractory_time: float = _param(1.2, lo=0.0, doc=(
        "after a release the speed and unfiltered-acceleration conditions "
        "rest this long (s), so the rebound of a recovery does not re-fire "
        "them; the filtered-acceleration condition always works"))


@dataclass
class WidenConfig(_Section):
    """How the improved strategies ('widen' and 'brace') spread the
    push-side feet."""
    spread_speed: float = _param(4.0, lo=0.0, lo_open=True, doc=(
        "foot speed (m/s) of the outward move"))
    return_speed: float = _param(0.5, lo=0.0, lo_open=True, doc=(
        "foot speed (m/s) at which spread feet return, during their swing only"))
    fraction: float = _param(1.0, lo=0.0, hi=1.0, doc=(
        "fraction of the foot reach the feet spread to"))
    lm_gain_boost: float = _param(5.0, lo=1.0, hi=10.0, doc=(
        "while the reflex is active the LM joints track this many times "
        "stiffer than the trot's compliant in-plant PD"))


@dataclass
class BraceConfig(_Section):
    """The 'brace' strategy's planted legs and yielding LM joints."""
    yield_gain: float = _param(0.8, lo=0.0, hi=2.0, doc=(
        "fraction of the roll-balance force limit m g r / z the LM joints may "
        "brake with"))
    hold_stance: bool = _param(True, doc=(
        "a push-side leg in stance when the reflex fires stays planted (does "
        "not lift to step out) until the reflex ends"))
    hold_all: bool = _param(False, doc=(
        "put all four feet down (the gait stops while the reflex is active), "
        "not only the push-side ones"))
    stiff_when_wide: bool = _param(True, doc="a planted wide push-side leg stops yielding")
    hold_reach: float = _param(1.0, lo=0.0, hi=1.0, doc=(
        "a swinging push-side foot is put down once it is this fraction of the "
        "way out"))
    hold_time: float = _param(0.02, lo=0.0, doc=(
        "time (s) in which a push-side swing leg is put down and stopped"))


@dataclass
class CrouchConfig(_Section):
    """The improved strategies' crouch: while stepping, lower the body with
    the feet kept under the hips (two-link inverse kinematics of each leg).
    A lower CoM shortens the push's roll lever and raises the energy needed
    to tip over the spread feet. The 'paper' strategy never crouches."""
    depth: float = _param(0.10, lo=0.0, hi=0.15, doc="how far (m); 0 disables")
    speed: float = _param(2.0, lo=0.0, lo_open=True, doc=(
        "how fast the body is lowered once the reflex fires (m/s)"))
    rise_speed: float = _param(0.2, lo=0.0, lo_open=True, doc=(
        "how fast it rises back after the stepping ends (m/s)"))


@dataclass
class AmplitudeConfig(_Section):
    """How the improved strategies apply Eqs. 9-13 (the 'paper' strategy
    always uses them as written)."""
    adapt_hip: bool = _param(False, doc=(
        "apply the hip amplitude minimum of Eqs. 9-10"))
    max_knee_lift: float = _param(0.05, lo=0.0, hi=0.3, doc=(
        "cap on the extra lift h_c of Eq. 11 (m), 0 = no cap; with a measured "
        "roll acceleration Eq. 11 asks for tens of cm"))


@dataclass
class ReflexConfig(_Section):
    """The lateral-impact reflex (paper Sections III-IV).

    ``enabled: false`` is the 4-oscillator trot network alone. The default
    strategy and trigger are this package's improvement; ``strategy: paper``
    with ``trigger: paper`` is the paper's controller as written
    (docs/PAPER.md). The sections hold what belongs to one part: ``fast``
    the fast trigger, ``widen`` the feet spreading of 'widen' and 'brace',
    ``brace`` the planted legs and yield of 'brace', ``crouch`` and
    ``amplitudes`` the improved strategies' crouch and Eqs. 9-13.
    """
    enabled: bool = _param(True, doc="the lateral stepping reflex on or off")
    strategy: str = _param("brace", choices=STRATEGIES, doc=(
        "how the LM joints step: 'paper' (the swing legs step toward the push "
        "in phase with the trot, by the LIPM planner's step, read as "
        "reflex.paper says), 'paper_literal' (the same with the literal rule: "
        "every reflex.paper element at its literal value), 'widen' (each "
        "push-side foot spreads outward while it swings, no LM oscillation), "
        "'brace' (widen, "
        "and the push-side legs stop swinging: both push-side feet down, the "
        "far-side legs trot on)"))
    trigger: str = _param("strategy", choices=("strategy",) + TRIGGERS, doc=(
        "'paper': fire on the filtered lateral acceleration alone (Section "
        "V-C); 'fast': also on the lateral CoM speed and the unfiltered "
        "acceleration (reflex.fast); 'strategy': the strategy's own, 'paper' "
        "for paper and paper_literal, 'fast' for widen and brace"))
    lm_drive: str = _param("strategy", choices=("strategy",) + LM_DRIVES, doc=(
        "how stiff the LM joints track: 'lead_screw' reflex.paper.lead_screw_gain "
        "times the in-plant PD, always (a screw is not back-drivable); "
        "'compliant' the in-plant PD, reflex.widen.lm_gain_boost times stiffer "
        "while stepping; 'strategy' the strategy's own: lead_screw for paper and "
        "paper_literal, compliant for widen and brace"))
    paper_additions: list[str] = _param([], choices=PAPER_ADDITIONS, doc=(
        "the default strategy's changes run by the paper's planner (paper and "
        "paper_literal only; runner-drake ablation --from paper --add): 'crouch' "
        "the body lowers by reflex.crouch while stepping; 'widen' each push-side "
        "swing leg steps out to reflex.widen.fraction of its reach and the "
        "far-side legs stay, in place of the LIPM step; 'plant_yield' the brace "
        "strategy's planted push-side legs and yielding loaded LM joints "
        "(reflex.brace)"))
    acc_threshold: float = _param(2.5, lo=0.0, lo_open=True, doc=(
        "fire when |filtered lateral acceleration| exceeds this (m/s^2); "
        "paper: 2500 mm/s^2 (the 'paper' strategy measures its own: "
        "reflex.paper.threshold)"))
    min_active_time: float = _param(0.0, lo=0.0, doc=(
        "stepping lasts at least this long after firing (s); the paper: 0"))
    slide_travel: float = _param(0.03, lo=0.0, hi=0.1, lo_open=True, doc=(
        "LM slide travel x_L limit (m); with Eq. 1 the foot reach is 5.5 x_L "
        "(fore) and 6.08 x_L (hind); checked against the URDF joint range"))
    com_height: float = _param(0.0, lo=0.0, hi=2.0, doc=(
        "LIPM height z_g (m); 0 means the model's standing CoM height"))
    paper: PaperConfig = field(default_factory=PaperConfig)
    fast: FastTriggerConfig = field(default_factory=FastTriggerConfig)
    widen: WidenConfig = field(default_factory=WidenConfig)
    brace: BraceConfig = field(default_factory=BraceConfig)
    crouch: CrouchConfig = field(default_factory=CrouchConfig)
    amplitudes: AmplitudeConfig = field(default_factory=AmplitudeConfig)

    @property
    def paper_planner(self) -> bool:
        """Whether the strategy runs the paper's planner (paper, paper_literal)."""
        return self.strategy in PAPER_STRATEGIES

    @property
    def lm_drive_rule(self) -> str:
        """The LM drive that runs: ``lm_drive``, or the strategy's own."""
        if self.lm_drive != "strategy":
            return self.lm_drive
        return "lead_screw" if self.paper_planner else "compliant"

    @property
    def trigger_rule(self) -> str:
        """The trigger that runs: ``trigger``, or the strategy's own."""
        if self.trigger != "strategy":
            return self.trigger
        return "paper" if self.paper_planner else "fast"

    @property
    def paper_rules(self) -> "PaperConfig":
        """The reading of the paper the planner and trigger run:
        ``paper``'s section, or the literal rule for ``paper_literal``."""
        if self.strategy == "paper_literal":
            return dataclasses.replace(self.paper, **PAPER_LITERAL)
        return self.paper

    @property
    def auto_threshold(self) -> bool:
        """Whether the trigger threshold is measured on the trot (and the
        trigger armed only from simulation.settle_time)."""
        return self.strategy == "paper" and self.paper.threshold == "auto"

    def check(self) -> None:
        if self.paper_additions and not self.paper_planner:
            raise ConfigError(
                f"reflex.paper_additions = {self.paper_additions!r} cannot take effect with "
                f"reflex.strategy = {self.strategy!r}: it adds to the paper's planner "
                "(strategy paper or paper_literal)")
        if len(set(self.paper_additions)) != len(self.paper_additions):
            raise ConfigError(f"reflex.paper_additions = {self.paper_additions!r} names a "
                              "change twice")
        if self.strategy == "paper_literal":
            # A value other than the default and the literal one is a choice
            # the literal rule would silently ignore.
            default = PaperConfig()
            changed = [f.name for f in dataclasses.fields(PaperConfig)
                       if getattr(self.paper, f.name) != getattr(default, f.name)
                       and getattr(self.paper, f.name) != PAPER_LITERAL.get(f.name, object())]
            if changed:
                raise ConfigError(
                    f"reflex.paper.{changed[0]} cannot take effect with reflex.strategy "
                    "= 'paper_literal' (the literal rule fixes every reflex.paper "
                    "element): use reflex.strategy = 'paper'")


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


def _default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(time_step=2e-3, discrete_contact_approximation="sap",
                                contact_model="hydroelastic_with_fallback")


def _default_simulator_config() -> SimulatorConfig:
    return SimulatorConfig(integration_scheme="runge_kutta2", max_step_size=2e-3,
                           use_error_control=False, target_realtime_rate=0.0,
                           publish_every_time_step=False)


#: The ranges this package allows in Drake's own configs (the other fields
#: keep Drake's meaning and checks).
DRAKE_FIELDS = {
    "plant_config": {
        "time_step": dict(lo=1e-4, hi=1e-2, doc=(
            "discrete plant step (s); the convergence study (docs/RESULTS.md) "
            "finds 2 ms with SAP the fastest setting that agrees with 0.25 ms on "
            "every probe")),
        "discrete_contact_approximation": dict(choices=("sap", "similar", "lagged")),
        "contact_model": dict(choices=("hydroelastic_with_fallback", "hydroelastic",
                                       "point")),
    },
    "simulator_config": {
        "integration_scheme": dict(choices=("runge_kutta2",), doc=(
            "the block diagram integrates the Hopf network's continuous state "
            "with Drake's RK2, the fused controller with the same Heun steps")),
        "max_step_size": dict(lo=0.0, hi=1e-2, lo_open=True, doc=(
            "RK2 step of the Hopf network (s); steps never span a plant step")),
        "use_error_control": dict(choices=(False,), doc=(
            "fixed steps, so that both controller shells take the same ones")),
        "target_realtime_rate": dict(lo=0.0),
    },
}


@dataclass
class Scenario(_Section):
    """Everything one simulation needs."""
    cpg: CpgConfig = field(default_factory=CpgConfig)
    gait: GaitConfig = field(default_factory=GaitConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    ground: GroundConfig = field(default_factory=GroundConfig)
    plant_config: MultibodyPlantConfig = field(default_factory=_default_plant_config)
    simulator_config: SimulatorConfig = field(default_factory=_default_simulator_config)
    sensing: SensingConfig = field(default_factory=SensingConfig)
    reflex: ReflexConfig = field(default_factory=ReflexConfig)
    push: PushConfig = field(default_factory=PushConfig)
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    sweep: SweepConfig = field(default_factory=SweepConfig)

    def check(self) -> None:
        _check_model_file(self)
        if self.push.enabled and self.push.start >= self.simulation.sim_time:
            raise ConfigError(
                f"push.start = {self.push.start:g} s is not within the simulated time "
                f"(simulation.sim_time = {self.simulation.sim_time:g} s): the push "
                "would never happen")
        if (self.reflex.enabled and self.reflex.auto_threshold and self.push.enabled
                and self.push.start < self.simulation.settle_time):
            raise ConfigError(
                f"push.start = {self.push.start:g} s is before simulation.settle_time = "
                f"{self.simulation.settle_time:g} s: with reflex.paper.threshold = 'auto' "
                "the trigger is armed only once the trot has settled (set "
                "reflex.paper.threshold = 'fixed' to push earlier)")
        step = self.plant_config.time_step
        period = self.simulation.controller_period or step
        if common_step(step, period) < 1e-4 - 1e-12:
            raise ConfigError(
                f"simulation.controller_period = {period:g} s and "
                f"plant_config.time_step = {step:g} s have no common step of at "
                "least 0.1 ms: make the controller period a multiple of the plant step")
        if self.sensing.mode == "onboard" and \
                common_step(step, self.sensing.imu_period) < 1e-4 - 1e-12:
            raise ConfigError(
                f"sensing.imu_rate = {self.sensing.imu_rate:g} Hz and "
                f"plant_config.time_step = {step:g} s have no common step of at "
                "least 0.1 ms")

    # Drake's config structs neither compare nor pickle: a scenario does both
    # through its plain values (to_raw), which rebuild it exactly.
    def __eq__(self, other) -> bool:
        return isinstance(other, Scenario) and to_raw(self) == to_raw(other)

    def __reduce__(self):
        return (_scenario_from_raw, (to_raw(self),))


def flat_raw(raw: dict, prefix: str = "") -> dict:
    """A nested dict (to_raw's) as dotted name -> value."""
    out = {}
    for key, value in raw.items():
        if isinstance(value, dict):
            out.update(flat_raw(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def to_raw(config) -> dict:
    """The plain nested dict of a scenario or section (Drake's configs as
    dicts of their fields): what :func:`scenario_from_dict` takes."""
    if _is_drake_config(type(config)):
        return {f.name: getattr(config, f.name) for f in type(config).__fields__}
    out = {}
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value) or _is_drake_config(type(value)):
            value = to_raw(value)
        elif isinstance(value, list):
            value = _deepcopy(value)
        out[f.name] = value
    return out


def _scenario_from_raw(raw: dict) -> "Scenario":
    return _convert(Scenario, raw, "")


def set_overrides(items) -> dict:
    """key -> value of ``--set KEY=VALUE`` items (values read by
    :func:`parse_scalar`); an item without ``=`` is an error."""
    overrides = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set expects KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        overrides[key.strip()] = parse_scalar(value.strip())
    return overrides


def common_step(a: float, b: float) -> float:
    """The largest step (s) that divides both a and b (to 1 us)."""
    from fractions import Fraction
    fa, fb = (Fraction(x).limit_denominator(10 ** 6) for x in (a, b))
    return float(Fraction(math.gcd(fa.numerator * fb.denominator,
                                   fb.numerator * fa.denominator),
                          fa.denominator * fb.denominator))


def _check_model_file(scenario: Scenario) -> None:
    """robot.urdf exists, parses as XML, every joint names links it defines,
    and push.body is one of them (Drake's own parse errors come later, as
    ConfigErrors naming robot.urdf, from systems.model)."""
    path = scenario.robot.urdf_path
    if not path.is_file():
        raise ConfigError(f"robot.urdf = {str(path)!r} does not exist")
    try:
        root = ElementTree.parse(str(path)).getroot()
    except ElementTree.ParseError as e:
        raise ConfigError(f"robot.urdf = {str(path)!r} does not parse: {e}") from None
    links = {link.get("name") for link in root.findall("link")}
    for joint in root.findall("joint"):
        for end in ("parent", "child"):
            node = joint.find(end)
            name = node.get("link") if node is not None else None
            if name not in links:
                raise ConfigError(
                    f"robot.urdf = {str(path)!r}: joint {joint.get('name')!r} names "
                    f"an unknown {end} link {name!r}")
    if scenario.push.body not in links:
        raise ConfigError(
            f"push.body = {scenario.push.body!r} is not a link of {path.name}: "
            f"must be one of {', '.join(sorted(links))}")


# --------------------------------------------------------------------------
# Loading with field-named errors, and the validation pass.

def _is_drake_config(schema) -> bool:
    return schema in (MultibodyPlantConfig, SimulatorConfig)


def _convert_scalar(schema, data, name: str):
    if schema is bool:
        if not isinstance(data, bool):
            raise ConfigError(f"{name} must be true or false, got {data!r}")
        return data
    if schema is int:
        if isinstance(data, bool) or not isinstance(data, int):
            raise ConfigError(f"{name} must be an integer, got {data!r}")
        return data
    if schema is float:
        if isinstance(data, str):     # YAML 1.1 reads 1e3 as a string
            try:
                return float(data)
            except ValueError:
                pass
        if isinstance(data, bool) or not isinstance(data, (int, float)):
            raise ConfigError(f"{name} must be a number, got {data!r}")
        return float(data)
    if schema is str:
        if not isinstance(data, str):
            raise ConfigError(f"{name} must be a string, got {data!r}")
        return data
    raise ConfigError(f"{name}: unsupported type {schema!r}")


def _mapping(data, path: str, allowed) -> dict:
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path.rstrip('.') or 'scenario'} must be a mapping, got "
                          f"{type(data).__name__}")
    unknown = sorted(set(data) - set(allowed))
    if unknown:
        import difflib
        where = path.rstrip(".") or "scenario"
        near = [f"{path}{m}" for u in unknown
                for m in difflib.get_close_matches(str(u), list(allowed), n=2, cutoff=0.6)]
        hint = f" (did you mean {' or '.join(map(repr, near))}?)" if near else ""
        raise ConfigError(
            f"unknown key(s) {', '.join(repr(f'{path}{u}') for u in unknown)} "
            f"in {where}{hint}: allowed keys are {', '.join(sorted(allowed))}")
    return data


def _convert(schema, data, path: str, default=None):
    """Builds an instance of ``schema`` from untyped YAML data; the fields
    the data does not give keep ``default``'s (or the schema's) values."""
    if dataclasses.is_dataclass(schema):
        fields = {f.name: f for f in dataclasses.fields(schema)}
        data = _mapping(data, path, fields)
        hints = typing.get_type_hints(schema)
        kwargs = {}
        for name, value in data.items():
            sub_default = None
            if default is not None:
                sub_default = getattr(default, name)
            elif _is_drake_config(hints[name]):
                sub_default = fields[name].default_factory()
            if not (dataclasses.is_dataclass(hints[name]) or _is_drake_config(hints[name])):
                sub_default = None
            kwargs[name] = _convert(hints[name], value, f"{path}{name}.", sub_default)
        if default is not None:
            return dataclasses.replace(default, **kwargs)
        return schema(**kwargs)
    if _is_drake_config(schema):
        types = {f.name: f.type for f in schema.__fields__}
        data = _mapping(data, path, types)
        out = copy.deepcopy(default) if default is not None else schema()
        for name, value in data.items():
            setattr(out, name, _convert_scalar(types[name], value, f"{path}{name}"))
        return out
    if typing.get_origin(schema) is list:
        if not isinstance(data, list):
            raise ConfigError(f"{path.rstrip('.')} must be a list, got {data!r}")
        (item,) = typing.get_args(schema)
        return [_convert(item, v, path) for v in data]
    return _convert_scalar(schema, data, path.rstrip("."))


def _check_value(name: str, value, meta) -> None:
    if isinstance(value, list):
        flat = [v for row in value for v in row] if value and isinstance(value[0], list) \
            else value
        for v in flat:
            _check_scalar(name, v, meta)
    else:
        _check_scalar(name, value, meta)


def _section_paths(schema=None, path: str = "", out=None) -> dict:
    """section class -> its dotted prefix in a Scenario ("cpg.", "reflex.fast.")."""
    out = {} if out is None else out
    schema = schema or Scenario
    hints = typing.get_type_hints(schema)
    for f in dataclasses.fields(schema):
        if dataclasses.is_dataclass(hints[f.name]):
            out[hints[f.name]] = f"{path}{f.name}."
            _section_paths(hints[f.name], f"{path}{f.name}.", out)
    return out


def validate(config, path: str | None = None):
    """The validation pass: every field's range or choices, then each
    section's cross-field ``check``, depth first; returns ``config``.
    Raises ConfigError naming the first field that is wrong (by its dotted
    name in a Scenario, also when ``config`` is one section of it)."""
    if path is None:
        path = _section_paths().get(type(config), "")
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        name = f"{path}{f.name}"
        if dataclasses.is_dataclass(value):
            validate(value, f"{name}.")
        elif _is_drake_config(type(value)):
            for key, meta in DRAKE_FIELDS.get(f.name, {}).items():
                _check_value(f"{name}.{key}", getattr(value, key), meta)
        else:
            _check_value(name, value, f.metadata)
    config.check()
    return config


def load_scenario(filename: str | Path | None = None, *, data: str | None = None,
                  schema=Scenario, base=None):
    """Loads a scenario from a YAML file or string (parsed by
    pydrake.common.yaml) and validates it. The fields the YAML does not give
    keep ``base``'s values (default: the schema's defaults)."""
    if filename is not None:
        if not Path(filename).is_file():
            raise ConfigError(f"scenario file {str(filename)!r} does not exist")
    try:
        if filename is not None:
            raw = yaml_load(filename=str(filename))
        elif data is not None:
            raw = yaml_load(data=data)
        else:
            raw = {}
    except Exception as e:   # PyYAML's and pydrake's parse errors
        first = str(e).splitlines()[0] if str(e) else type(e).__name__
        mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        raise ConfigError(
            f"{filename or 'scenario'}: not valid YAML{where}: {first}") from None
    return validate(_convert(schema, raw, "", base))


def scenario_from_dict(raw: dict[str, Any], schema=Scenario):
    """Builds a scenario from a nested dict with the same checks as YAML."""
    return validate(_convert(schema, raw, ""))


def dump_scenario(scenario) -> str:
    """The scenario as YAML (round-trips through :func:`load_scenario`)."""
    return yaml_dump_typed(scenario)


def parse_scalar(text: str):
    """A command-line or CSV value: true/false (any case) as bool, then int,
    then float, else the string itself."""
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def with_overrides(config, **dotted: Any):
    """A copy of ``config`` (a Scenario or one of its sections) with fields
    replaced, e.g. ``with_overrides(s, **{"simulation.sim_time": 2.0})``;
    validated."""
    raw: dict = {}
    for key, value in dotted.items():
        node = raw
        parts = key.split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ConfigError(f"unknown key {key!r}")
        node[parts[-1]] = value
    try:
        return validate(_convert(type(config), raw, "", config))
    except ConfigError as e:
        if "unknown key" in str(e) or "must be a mapping" in str(e):
            raise ConfigError(f"{e} (in the override of {', '.join(dotted)})") from None
        raise


def _yaml_scalar(value) -> str:
    import json
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (int, list)):
        return json.dumps(value)
    return json.dumps(str(value))


def describe_scenario(scenario) -> str:
    """The whole scenario as YAML that loads back to it, each field with its
    meaning, unit and allowed range as a comment (``runner-drake config``)."""
    lines: list[str] = []

    def comment(meta) -> str:
        parts = [meta.get("doc", "")]
        if meta.get("choices") or meta.get("lo") is not None or meta.get("hi") is not None:
            parts.append(_range_text(meta))
        text = "; ".join(p for p in parts if p)
        return f"  # {text}" if text else ""

    def section(config, indent: str, name: str):
        if _is_drake_config(type(config)):
            lines.append(f"{indent}{name}:  # Drake's {type(config).__name__}")
            checks = DRAKE_FIELDS.get(name, {})
            for f in type(config).__fields__:
                value = getattr(config, f.name)
                lines.append(f"{indent}  {f.name}: {_yaml_scalar(value)}"
                             f"{comment(checks.get(f.name, {}))}")
            return
        doc = (type(config).__doc__ or "").strip().splitlines()[0]
        lines.append(f"{indent}{name}:  # {doc}" if name else f"# {doc}")
        inner = indent + "  " if name else indent
        for f in dataclasses.fields(config):
            value = getattr(config, f.name)
            if dataclasses.is_dataclass(value) or _is_drake_config(type(value)):
                section(value, inner, f.name)
            else:
                lines.append(f"{inner}{f.name}: {_yaml_scalar(value)}{comment(f.metadata)}")

    section(scenario, "", "")
    return "\n".join(lines) + "\n"
