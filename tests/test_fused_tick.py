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


def test_the_paper_planner_runs_the_python_tick():
    built = build_diagram(with_overrides(Scenario(), **{"reflex.strategy": "paper"}))
    assert built.systems["fused_controller"]._tick_args is None
    built = build_diagram(Scenario())
    assert built.systems["fused_controller"]._tick_args is not None


def test_truth_sensing_runs_the_compiled_tick():
    built = build_diagram(with_overrides(Scenario(), **{"sensing.mode": "truth"}))
    assert built.systems["fused_controller"]._tick_args is not None
