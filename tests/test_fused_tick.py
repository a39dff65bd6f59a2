"""The fused controller's compiled tick (systems/fused_tick.py) against its
Python tick: the same rules in the same order, so the same run to the bit."""

import numpy as np
import pytest

from runner_drake.config import Scenario, with_overrides
from runner_drake.simulate import simulate
from runner_drake.systems.diagram import build_diagram
from runner_drake.systems.fused import FusedController


class PythonTick(FusedController):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, python_tick=True, **kwargs)


CASES = {
    "brace (default)": {},
    "widen": {"reflex.strategy": "widen"},
    "paper trigger rule": {"reflex.trigger": "paper"},
    "no reflex": {"reflex.enabled": False},
    "truth sensing": {"sensing.mode": "truth"},
    "truth sensing, no reflex": {"sensing.mode": "truth", "reflex.enabled": False},
    "controller at twice the plant step, IMU at 250 Hz": {
        "simulation.controller_period": 0.004, "sensing.imu_rate": 250.0},
    "paper strategy (compiled at rest)": {"reflex.strategy": "paper",
                                          "reflex.paper.threshold": "fixed"},
    "paper strategy, its literal rules": {"reflex.strategy": "paper_literal"},
    "paper strategy, truth sensing": {"reflex.strategy": "paper", "sensing.mode": "truth",
                                      "reflex.paper.threshold": "fixed"},
    "paper strategy with the default's changes": {
        "reflex.strategy": "paper", "reflex.paper.threshold": "fixed",
        "reflex.paper_additions": ["crouch", "widen", "plant_yield"],
        "reflex.lm_drive": "compliant", "reflex.trigger": "fast"},
    "brace with the lead screw": {"reflex.lm_drive": "lead_screw"},
}


@pytest.mark.parametrize("case", CASES)
def test_the_compiled_tick_gives_the_python_tick_s_run(case):
    """A 220 N push at 0.6 s, 1.6 s long, every signal logged: every log
    equal to the bit, the reflex firing in the runs that have it."""
    scenario = with_overrides(Scenario(), **{
        "push.enabled": True, "push.start": 0.6, "simulation.sim_time": 1.6,
        "simulation.log_signals": "all", **CASES[case]})
    compiled, python = simulate(scenario), simulate(scenario, fused_class=PythonTick)
    assert compiled.logs.keys() == python.logs.keys()
    for name, (t, data) in compiled.logs.items():
        np.testing.assert_array_equal(t, python.logs[name][0], err_msg=name)
        np.testing.assert_array_equal(data, python.logs[name][1], err_msg=name)
    if scenario.reflex.enabled:
        assert compiled.summary["reflex_firings"] >= 1
    assert compiled.summary["reflex_firings"] == python.summary["reflex_firings"]


class CountingTicks(FusedController):
    """Counts the paper planner's ticks by the tick that runs them."""
    compiled = 0
    python = 0

    def _needs_pendulum(self, x):
        needs = super()._needs_pendulum(x)
        if needs:
            type(self).python += 1
        else:
            type(self).compiled += 1
        return needs


def test_the_paper_planner_takes_the_python_tick_only_to_plan_a_step():
    """With the paper strategy the Python tick runs only on the ticks where
    the planner plans a step (the reflex active and an LM oscillator
    crossing zero): a handful of the 800 in a 1.6 s pushed run, the
    compiled tick the rest."""
    built = build_diagram(with_overrides(Scenario(), **{"reflex.strategy": "paper"}),
                          acc_threshold=2.5)
    assert built.systems["fused_controller"]._paper_ticks is not None
    assert build_diagram(Scenario()).systems["fused_controller"]._paper_ticks is None
    scenario = with_overrides(Scenario(), **{
        "reflex.strategy": "paper", "reflex.paper.threshold": "fixed", "push.enabled": True,
        "push.start": 0.6, "simulation.sim_time": 1.6})
    CountingTicks.compiled = CountingTicks.python = 0
    result = simulate(scenario, fused_class=CountingTicks)
    assert result.summary["reflex_firings"] >= 1
    assert CountingTicks.compiled > 700 and 1 <= CountingTicks.python < 10


def test_truth_sensing_runs_the_compiled_tick():
    built = build_diagram(with_overrides(Scenario(), **{"sensing.mode": "truth"}))
    assert built.systems["fused_controller"]._tick_args is not None


@pytest.mark.parametrize("mode", ["onboard", "truth"])
def test_the_first_compiled_tick_compiles_both_ticks_side_by_side(mode, monkeypatch):
    """On onboard sensing the first compiled tick hands both ticks, with the
    arguments it calls them with, to compile_side_by_side (so that a cold
    cache compiles them in two processes): the types it gives are those
    the calls are then compiled for. Once a run; on truth sensing, never
    (one tick to compile)."""
    import runner_drake.systems.fused as fused
    from runner_drake.core.compiled import argument_types
    from runner_drake.systems.fused_tick import control_tick, sensing_tick
    seen = []
    monkeypatch.setattr(fused, "compile_side_by_side", lambda calls: seen.append(
        [(kernel, argument_types(args)) for kernel, args in calls]))
    simulate(with_overrides(Scenario(), **{"sensing.mode": mode,
                                           "simulation.sim_time": 0.05}))
    if mode == "truth":
        assert seen == []
        return
    assert len(seen) == 1
    (first, first_types), (second, second_types) = seen[0]
    assert first is sensing_tick and second is control_tick
    assert first_types in sensing_tick.overloads
    assert second_types in control_tick.overloads
