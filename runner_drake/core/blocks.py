"""The controller's blocks made from a Scenario: the one place that says
what each block takes. Both shells (systems.diagram's block diagram and
systems.fused) run these objects."""

from __future__ import annotations

from .amplitudes import HipAmplitude, KneeAmplitude
from .cpg import HopfNetwork
from .filter import LateralFilter
from .joints import JointMap
from .planner import make_planner
from .trigger import ReflexTrigger


def controller_period(scenario) -> float:
    """The period (s) of the controller's discrete blocks; 0 means the plant step."""
    return scenario.simulation.controller_period or scenario.plant_config.time_step


def lateral_filter(scenario) -> LateralFilter:
    """The Butterworth low-pass of the lateral acceleration (Section V-C) at
    the controller period."""
    return LateralFilter(scenario.sensing.lateral_filter_cutoff_hz,
                         scenario.sensing.lateral_filter_order, controller_period(scenario))


def trot_blocks(scenario, geometry, index) -> dict:
    """name -> block of the longitudinal trot control: the Hopf network (8
    oscillators with the reflex, 4 without) and the joint map."""
    n = 8 if scenario.reflex.enabled else 4
    network = HopfNetwork(scenario.cpg, n)
    mapping = JointMap(scenario.cpg, scenario.gait, geometry, index, n,
                       lm_damping_exponent=scenario.reflex.lm_damping_exponent)
    return {network.name: network, mapping.name: mapping}


def reflex_blocks(scenario, geometry, mapping: JointMap,
                  acc_threshold: float | None = None) -> dict:
    """name -> block of the lateral movement and amplitude modules, in the
    order a tick runs them.

    ``mapping`` is the joint map (its trot hip amplitude and scale feed
    Eqs. 10-13). The paper strategy uses Eqs. 9-13 as written; the improved
    ones may drop the hip minimum and cap the knee lift
    (reflex.amplitudes). ``acc_threshold`` (m/s^2) is the trigger threshold
    measured on the trot when reflex.paper.threshold is 'auto'
    (runner_drake.threshold); the trigger is then armed from
    simulation.settle_time, or from reflex.arm_time if that is later.
    """
    dt = controller_period(scenario)
    reflex = scenario.reflex
    faithful = reflex.paper_planner
    adapt_hip = faithful or reflex.amplitudes.adapt_hip
    if reflex.auto_threshold and acc_threshold is None:
        raise ValueError("reflex.paper.threshold = 'auto' needs the measured threshold")
    arm_time = max(reflex.arm_time,
                   scenario.simulation.settle_time if reflex.auto_threshold else 0.0)
    blocks = [
        ReflexTrigger(reflex, dt, acc_threshold if reflex.auto_threshold else None,
                      arm_time),
        make_planner(reflex, geometry, scenario.cpg.swing_time, dt, scenario.cpg.mu0),
        HipAmplitude(scenario.cpg.mu0, mapping.hip_amplitude0,
                     scenario.gait.min_hip_amplitude if adapt_hip else 0.0, dt),
        KneeAmplitude(geometry, scenario.gait.knee_amplitude, mapping.hip_scale,
                      scenario.cpg.swing_time, dt,
                      0.0 if faithful else reflex.amplitudes.max_knee_lift),
    ]
    return {block.name: block for block in blocks}
