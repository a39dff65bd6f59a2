"""Run one scenario: build, initialise, simulate, summarise."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import (
    ApplySimulatorConfig,
    Simulator,
    SimulatorConfig,
)
from pydrake.systems.framework import EventStatus

from .config import Scenario
from .diagram import RunnerDiagram, build_diagram
from .metrics import fall_check, summarize


@dataclass
class RunResult:
    summary: dict
    logs: dict
    built: RunnerDiagram


def make_simulator(built: RunnerDiagram):
    """A Simulator with the fixed-step RK2 for the CPG state, the robot standing."""
    scenario = built.scenario
    simulator = Simulator(built.diagram)
    step = scenario.simulation.cpg_max_step or scenario.plant.time_step
    ApplySimulatorConfig(
        SimulatorConfig(integration_scheme="runge_kutta2", max_step_size=step,
                        use_error_control=False, target_realtime_rate=0.0,
                        publish_every_time_step=False),
        simulator)
    context = simulator.get_mutable_context()
    plant = built.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    torso = plant.GetBodyByName("torso", built.model)
    plant.SetFreeBodyPose(
        plant_context, torso,
        RigidTransform([0.0, 0.0, built.geometry.standing_height]))
    return simulator


def simulate(scenario: Scenario, *, meshcat=None, progress=None) -> RunResult:
    """Simulates ``scenario`` and returns the summary and the logs.

    A fall (|roll| or |pitch| over the limit, or the torso on the ground) is
    a result: the run stops there when ``simulation.stop_on_fall`` and the
    summary says ``fell: true``. A diverged simulation (non-finite state or
    a solver failure) is reported as ``diverged: true``.
    """
    built = build_diagram(scenario, meshcat=meshcat)
    simulator = make_simulator(built)
    context = simulator.get_mutable_context()
    plant = built.plant
    plant_context = plant.GetMyContextFromRoot(context)
    torso = plant.GetBodyByName("torso", built.model)
    iq = torso.floating_positions_start()
    sim_cfg = scenario.simulation
    fall = {"time": None, "reason": None}
    half = built.geometry.torso_size / 2.0

    ok = EventStatus.Succeeded()
    period = sim_cfg.fall_check_period
    next_check = [0.0]

    def monitor(root_context):
        # Called after every step; the fall check and the progress callback
        # run once per ``fall_check_period`` of simulated time.
        t = root_context.get_time()
        if t < next_check[0]:
            return ok
        next_check[0] = t + period - 1e-12
        q = plant.GetPositions(plant_context)
        reason = fall_check(q[iq:iq + 4], q[iq + 4:iq + 7], half,
                            sim_cfg.fall_angle_deg, sim_cfg.fall_torso_clearance)
        if reason and fall["time"] is None:
            fall["time"] = t
            fall["reason"] = reason
            if sim_cfg.stop_on_fall:
                return EventStatus.ReachedTermination(built.diagram, reason)
        if progress is not None:
            progress(t)
        return ok

    simulator.set_monitor(monitor)
    simulator.Initialize()
    diverged = None
    wall0 = time.perf_counter()
    try:
        simulator.AdvanceTo(sim_cfg.sim_time)
    except RuntimeError as e:   # solver failure, non-finite state, ...
        diverged = str(e).splitlines()[0]
    wall = time.perf_counter() - wall0
    logs = built.logs(context)
    state = plant.GetPositionsAndVelocities(plant_context)
    if diverged is None and not np.all(np.isfinite(state)):
        diverged = "non-finite plant state"
    summary = summarize(built, logs, wall_time=wall,
                        end_time=context.get_time(), fall=fall, diverged=diverged)
    return RunResult(summary=summary, logs=logs, built=built)
