"""Run one scenario: build, initialise, simulate, summarise."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from .config import Scenario
from .metrics import summarize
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
    wall0 = time.perf_counter()
    try:
        simulator.AdvanceTo(scenario.simulation.sim_time)
    except RuntimeError as e:   # solver failure, non-finite state, ...
        diverged = str(e).splitlines()[0]
    wall = time.perf_counter() - wall0
    fall = monitor.fall(context)
    logs = built.logs(context)
    state = plant.GetPositionsAndVelocities(plant_context)
    if diverged is None and not np.all(np.isfinite(state)):
        diverged = "non-finite plant state"
    summary = summarize(built, logs, wall_time=wall,
                        end_time=context.get_time(), fall=fall, diverged=diverged)
    return RunResult(summary=summary, logs=logs, built=built)
