"""The controller's blocks made from a Scenario: one home for what each takes.

Both controller implementations use these: the block diagram
(diagram.py) adds them as LeafSystems, and the fused controller
(controller.py) runs the same objects' ``step`` functions inside one system.
"""

from __future__ import annotations

from .amplitudes import HipAmplitude, KneeAmplitude
from .config import ConfigError, Scenario
from .lipm import LateralStepPlanner
from .reflex import ReflexTrigger
from .sensing import butterworth_lowpass


def controller_period(scenario: Scenario) -> float:
    """The period (s) of the discrete controller events; 0 means the plant step."""
    return scenario.simulation.controller_period or scenario.plant.time_step


def lateral_filter(scenario: Scenario):
    """The Butterworth low-pass of the lateral acceleration (Section V-C),
    discretised at the controller period."""
    return butterworth_lowpass(scenario.sensing.lateral_filter_cutoff_hz,
                               scenario.sensing.lateral_filter_order,
                               controller_period(scenario))


def reflex_blocks(scenario: Scenario, plant, model, geometry, mapping) -> dict:
    """name -> block of the lateral movement and amplitude modules.

    ``mapping`` is the joint mapping (its trot hip amplitude and scale feed
    Eqs. 10-13). The paper strategy uses Eqs. 9-13 as written; the improved
    ones may drop the hip minimum and cap the knee lift (ReflexConfig).
    """
    if not scenario.reflex.enabled:
        raise ConfigError("reflex_blocks needs reflex.enabled = true")
    dt = controller_period(scenario)
    reflex = scenario.reflex
    faithful = reflex.strategy == "paper"
    return {
        "reflex_trigger": ReflexTrigger(reflex, dt),
        "lateral_step_planner": LateralStepPlanner(
            reflex, geometry, scenario.cpg.swing_time, dt),
        "hip_amplitude": HipAmplitude(
            scenario.cpg.mu0, mapping.hip_amplitude0,
            scenario.gait.min_hip_amplitude if faithful or reflex.adapt_hip else 0.0,
            dt),
        "knee_amplitude": KneeAmplitude(
            plant, model, geometry, scenario.gait.knee_amplitude, mapping.hip_scale,
            scenario.cpg.swing_time, dt, 0.0 if faithful else reflex.max_knee_lift),
    }
