"""Run one scenario: build, initialise, simulate, summarise."""

from __future__ import annotations

import dataclasses
import time
from collections import OrderedDict

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, InitializeParams, Simulator

from .config import ConfigError, Scenario
from .core.compiled import compile_seconds
from .metrics import recovery_verdict_at, summarize
from .systems.diagram import RunnerDiagram, build_diagram
from .systems.model import start_pose
from .systems.push import push_direction_world
from .threshold import trot_threshold
# What a run is on either engine (its result, when its outcome is checked,
# what its course before the push depends on), re-exported here.
from .runs import PREFIX_CACHE_SIZE, RunResult, outcome_check_times, prefix_key  # noqa: F401


def acc_threshold(scenario: Scenario) -> float | None:
    """The trigger threshold ``scenario``'s diagram receives (m/s^2): measured
    on its trot for the paper strategy's ``reflex.paper.threshold: auto``
    (runner_drake.threshold, once per distinct trot in a process), None
    where nothing reads it."""
    if scenario.reflex.enabled and scenario.reflex.auto_threshold:
        return trot_threshold(scenario, simulate).threshold
    return None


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


#: Diagrams simulated up to their push, for the runs that differ from them
#: only in the push's magnitude and direction (``reuse_prefix``): prefix key
#: -> (the built diagram, its Context just before the push), most recent last.
_PREFIXES: OrderedDict = OrderedDict()
def can_reuse_prefix(built: RunnerDiagram) -> bool:
    """A run may start from a stored prefix when it has a timed push and no
    continuous state: the prefix ends between two plant steps, which would
    split a step of a continuous state (the block diagram's Hopf network)."""
    scenario = built.scenario
    return (scenario.push.enabled and scenario.plant_config.time_step > 0
            and built.diagram.num_continuous_states() == 0
            and scenario.push.start > scenario.plant_config.time_step)


def _prefix(scenario: Scenario, fused_class):
    """(built, context) of ``scenario``'s prefix: simulated from the start to
    half a plant step before the push's first switch, kept for reuse."""
    key = prefix_key(scenario) + repr(fused_class)
    if key in _PREFIXES:
        _PREFIXES.move_to_end(key)
        return _PREFIXES[key]
    built = build_diagram(scenario, acc_threshold=acc_threshold(scenario),
                          fused_class=fused_class)
    if not can_reuse_prefix(built):
        return built, None
    simulator = make_simulator(built)
    simulator.Initialize()
    push = built.systems["lateral_push"]
    simulator.AdvanceTo(push.switch_times[0] - 0.5 * scenario.plant_config.time_step)
    _PREFIXES[key] = (built, simulator.get_context().Clone())
    while len(_PREFIXES) > PREFIX_CACHE_SIZE:
        _PREFIXES.popitem(last=False)
    return _PREFIXES[key]


def simulate(scenario: Scenario, *, meshcat=None, progress=None,
             fused_class=None, reuse_prefix: bool = False) -> RunResult:
    """Simulates ``scenario`` and returns the summary and the logs.

    A fall (|roll| or |pitch| over the limit, or the torso on the ground) is
    a result: the run stops there when ``simulation.stop_on_fall`` and the
    summary says ``fell: true``. A diverged simulation (non-finite state or
    a solver failure) is reported as ``diverged: true``. ``fused_class``
    replaces the fused controller's class (build_diagram).

    ``reuse_prefix`` (batches of pushes): the run starts from a copy of a
    stored Context of the same scenario but for the push's magnitude and
    direction, taken just before the push (made by the first such run in
    the process), with this run's push force set. The run is the same to
    the bit (tests/test_simulate.py): the robot's course before the push
    does not depend on the push, and every state (the noise generators',
    the logs', the fall record) is in the Context. Only where the prefix
    can be reused (can_reuse_prefix); the summary's ``wall_time`` is the
    run's own after the prefix.
    """
    if scenario.simulation.engine == "mujoco":
        if fused_class is not None:
            raise ConfigError("simulation.engine = 'mujoco' runs the FusedController "
                              "itself: a replacement controller class needs the Drake engine")
        from .engines.mujoco_sim import simulate_mujoco
        return simulate_mujoco(scenario, acc_threshold=acc_threshold(scenario),
                               progress=progress, reuse_prefix=reuse_prefix and meshcat is None,
                               meshcat=meshcat)
    snapshot = None
    if reuse_prefix and meshcat is None and progress is None:
        built, snapshot = _prefix(scenario, fused_class)
        if snapshot is not None:
            built = dataclasses.replace(built, scenario=scenario)
    else:
        built = build_diagram(scenario, acc_threshold=acc_threshold(scenario),
                              meshcat=meshcat, progress=progress, fused_class=fused_class)
    if snapshot is None:
        simulator = make_simulator(built)
        simulator.Initialize()
    else:
        simulator = Simulator(built.diagram, snapshot.Clone())
        ApplySimulatorConfig(scenario.simulator_config, simulator)
        context = simulator.get_mutable_context()
        context.SetTime(snapshot.get_time())       # ApplySimulatorConfig resets it
        built.systems["lateral_push"].set_force(
            context, scenario.push.magnitude * push_direction_world(scenario.push.direction_deg))
        params = InitializeParams()
        params.suppress_initialization_events = True
        simulator.Initialize(params)
    context = simulator.get_mutable_context()
    plant = built.plant
    plant_context = plant.GetMyContextFromRoot(context)
    monitor = built.systems["fall_monitor"]
    diverged = None
    stopped = None
    wall0 = time.perf_counter()
    compile0 = compile_seconds()
    try:
        stopped = _advance(simulator, built)
    except RuntimeError as e:   # solver failure, non-finite state, ...
        diverged = str(e).splitlines()[0]
    wall = time.perf_counter() - wall0
    compile_time = compile_seconds() - compile0
    fall = monitor.fall(context)
    logs = built.logs(context)
    state = plant.GetPositionsAndVelocities(plant_context)
    if diverged is None and not np.all(np.isfinite(state)):
        diverged = "non-finite plant state"
    summary = summarize(built, logs, wall_time=wall, end_time=context.get_time(),
                        fall=fall, diverged=diverged, stopped_on=stopped,
                        compile_time=compile_time,
                        start_time=snapshot.get_time() if snapshot is not None else 0.0)
    return RunResult(summary=summary, logs=logs, built=built)
