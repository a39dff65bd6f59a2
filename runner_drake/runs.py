"""What a run is, on either engine: its result, when ``stop_on_outcome``
checks its outcome, and what its course before the push depends on (the key
under which batches reuse it). runner_drake.simulate (Drake) and
runner_drake.engines.mujoco_sim (MuJoCo) both run by these."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from .config import Scenario, to_raw


@dataclass
class RunResult:
    """A run's summary (metrics.summarize), its logs (name -> (times,
    data[n, samples])) and what was built for it."""
    summary: dict
    logs: dict
    #: The RunnerDiagram (systems.diagram); on MuJoCo one with no diagram.
    built: object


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


#: How many prefixes a process keeps (a limit search has one per timing).
PREFIX_CACHE_SIZE = 8


def prefix_key(scenario: Scenario) -> str:
    """What a run's course before its push depends on: the whole scenario
    but the push's magnitude and direction (the scenario's plain values
    with those two set to zero)."""
    raw = to_raw(scenario)
    raw["push"] = dict(raw["push"], magnitude=0.0, direction_deg=0.0)
    return json.dumps(raw, sort_keys=True, default=str)


