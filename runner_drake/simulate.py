"""Run one scenario: build, initialise, simulate, summarise."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from .config import Scenario
from .metrics import recovery_verdict_at, summarize
from .systems.diagram import RunnerDiagram, build_diagram
from .systems.model import start_pose


@dataclass
class RunResult:
    summary: dict
    logs: dict
    built: RunnerDiagram


def make_simulator(built: RunnerDiagram):
    """A Simulator set up by the scenario's ``simulator_config`` (fixed-step
    RK2 for the block diagram's continuous CPG state), the robot standing."""
    simulator = Simulator(built.diagram)
    ApplySimulatorConfig(built.scenario.simulator_config, simulator)
    context = simulator.get_mutable_context()
    if built.noise_sources:
        from .systems.sensors import seed_noise
        seed_noise(built.noise_sources, built.diagram, context, built.scenario.sensing.seed)
    plant = built.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    torso = plant.GetBodyByName("torso", built.model)
    plant.SetFreeBodyPose(plant_context, torso, start_pose(built.scenario, built.geometry))
    return simulator


def outcome_check_times(scenario: Scenario) -> np.ndarray:
    """When ``simulation.stop_on_outcome`` checks the recovery criteria: from
    the first time a verdict is possible (the push's end plus the recovery
    window) every ``outcome_check_period``, on the plant's step grid (k h,
    as Drake computes the plant's sample times, so that no check splits a
    step of the block diagram's continuous state), up to the run's end."""
    sim = scenario.simulation
    h = scenario.plant_config.time_step
    push = scenario.push
    if not (sim.stop_on_outcome and push.enabled) or h <= 0:
        return np.array([])
    first = push.start + push.duration + sim.recovery_window
    every = max(1, round(sim.outcome_check_period / h))
    k0 = int(math.ceil(first / h - 1e-9))
    ks = np.arange(k0, int(math.floor(sim.sim_time / h + 1e-9)), every)
    return ks * h


def _advance(simulator, built) -> str | None:
    """Advances to the run's end, or, with stop_on_outcome, until its
    outcome is known at a check time: returns 'recovered' when the run meets
    the recovery criteria there, 'fell' after a fall (with stop_on_fall the
    fall monitor has already ended the run at the fall), else None."""
    scenario = built.scenario
    context = simulator.get_context()
    monitor = built.systems["fall_monitor"]
    for t in outcome_check_times(scenario):
        simulator.AdvanceTo(float(t))
        if monitor.fall(context)["time"] is not None:
            return "fell"
        if recovery_verdict_at(built, built.logs(context), float(t))[0] is True:
            return "recovered"
    simulator.AdvanceTo(scenario.simulation.sim_time)
    return None


def simulate(scenario: Scenario, *, meshcat=None, progress=None,
             fused_class=None) -> RunResult:
    """Simulates ``scenario`` and returns the summary and the logs.

    A fall (|roll| or |pitch| over the limit, or the torso on the ground) is
    a result: the run stops there when ``simulation.stop_on_fall`` and the
    summary says ``fell: true``. A diverged simulation (non-finite state or
    a solver failure) is reported as ``diverged: true``. ``fused_class``
    replaces the fused controller's class (build_diagram).
    """
    built = build_diagram(scenario, meshcat=meshcat, progress=progress,
                          fused_class=fused_class)
    simulator = make_simulator(built)
    context = simulator.get_mutable_context()
    plant = built.plant
    plant_context = plant.GetMyContextFromRoot(context)
    monitor = built.systems["fall_monitor"]
    simulator.Initialize()
    diverged = None
    stopped = None
    wall0 = time.perf_counter()
    try:
        stopped = _advance(simulator, built)
    except RuntimeError as e:   # solver failure, non-finite state, ...
        diverged = str(e).splitlines()[0]
    wall = time.perf_counter() - wall0
    fall = monitor.fall(context)
    logs = built.logs(context)
    state = plant.GetPositionsAndVelocities(plant_context)
    if diverged is None and not np.all(np.isfinite(state)):
        diverged = "non-finite plant state"
    summary = summarize(built, logs, wall_time=wall, end_time=context.get_time(),
                        fall=fall, diverged=diverged, stopped_on=stopped)
    return RunResult(summary=summary, logs=logs, built=built)
