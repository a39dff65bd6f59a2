"""The trigger threshold measured on the trot (``reflex.paper.threshold: auto``).

The paper (Section V-C) measured its robot's filtered lateral acceleration
in normal walking (within 2000 mm/s^2) and set the trigger threshold above
it (2500 mm/s^2). :func:`trot_threshold` does the same for any scenario: it
simulates the scenario's trot without a push and with a trigger that cannot
fire, takes the largest |filtered lateral acceleration| after
``simulation.settle_time`` over ``reflex.paper.threshold_window`` and scales
it by ``reflex.paper.threshold_scale`` (2500 / 2000 by default).

The threshold is measured before a diagram is built: the diagram receives a
number (``build_diagram(..., acc_threshold=)``), and the run that measures
it is handed in (``simulate``), so that this module imports neither.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Callable

from .config import Scenario, to_raw, with_overrides
from .errors import ConfigError

_CACHE: dict[str, "TrotThreshold"] = {}


@dataclass(frozen=True)
class TrotThreshold:
    """The measured threshold (m/s^2) and the trot peak it scales (m/s^2)."""
    threshold: float
    trot_peak: float


def trot_scenario(scenario: Scenario) -> Scenario:
    """The scenario's trot, no push, its trigger unable to fire, run for
    the settling time and the measuring window."""
    paper = scenario.reflex.paper
    return with_overrides(scenario, **{
        "push.enabled": False, "reflex.paper.threshold": "fixed",
        "reflex.acc_threshold": 1e9,
        "simulation.sim_time": scenario.simulation.settle_time + paper.threshold_window,
        "simulation.log_signals": "cheap"})


def trot_threshold(scenario: Scenario, simulate: Callable) -> TrotThreshold:
    """The 'auto' threshold of ``scenario`` (the module docstring), measured by
    ``simulate(trot)`` (runner_drake.simulate.simulate: a scenario to a run
    with a ``summary``); one simulation per distinct trot in a process.
    Raises ConfigError when the trot itself falls (there is no normal walking
    to measure)."""
    trot = trot_scenario(scenario)
    raw = to_raw(trot)
    raw.pop("sweep")                     # a grid's settings never change one run
    key = json.dumps(raw, sort_keys=True, default=str)
    if key not in _CACHE:
        summary = simulate(trot).summary
        if summary["fell"] or summary["diverged"]:
            raise ConfigError(
                "reflex.paper.threshold = 'auto': the trot without a push "
                f"{'fell' if summary['fell'] else 'diverged'} at "
                f"{summary['sim_time']:.3f} s, so there is no normal walking to set "
                "the threshold above (use reflex.paper.threshold = 'fixed')")
        peak = float(summary["peak_filtered_lateral_acc"])
        _CACHE[key] = TrotThreshold(peak * scenario.reflex.paper.threshold_scale, peak)
    return _CACHE[key]
