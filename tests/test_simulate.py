"""simulate's reused prefixes: a batch's runs that differ only in the push's
magnitude and direction start from one stored Context taken just before the
push, and give the cold run's result to the bit."""

import numpy as np
import pytest

from runner_drake import simulate as sim_module
from runner_drake.config import Scenario, with_overrides
from runner_drake.simulate import prefix_key, simulate


def _pushed(**over):
    return with_overrides(Scenario(), **{
        "push.enabled": True, "push.start": 1.0, "simulation.sim_time": 3.4,
        "simulation.stop_on_outcome": True, **over})


def _assert_same_run(a, b):
    assert a.logs.keys() == b.logs.keys()
    for name, (t, data) in a.logs.items():
        np.testing.assert_array_equal(t, b.logs[name][0], err_msg=name)
        np.testing.assert_array_equal(data, b.logs[name][1], err_msg=name)
    for key, value in a.summary.items():
        if key not in ("wall_time", "compile_time", "real_time_factor", "simulated_from"):
            assert repr(b.summary[key]) == repr(value), key


@pytest.mark.parametrize("magnitude, direction, reflex", [
    (220.0, 0.0, True), (150.0, 180.0, True), (260.0, 0.0, False)])
def test_a_reused_prefix_gives_the_cold_run(magnitude, direction, reflex):
    """Onboard sensing with noise, runs ending at their outcome: the brace
    reflex's recoveries from either side, and a fall without the reflex."""
    sim_module._PREFIXES.clear()
    warm_up = simulate(_pushed(**{"push.magnitude": 90.0, "reflex.enabled": reflex}),
                       reuse_prefix=True)
    assert warm_up.summary["simulated_from"] == pytest.approx(1.0 - 0.001)
    scenario = _pushed(**{"push.magnitude": magnitude, "push.direction_deg": direction,
                          "reflex.enabled": reflex})
    warm = simulate(scenario, reuse_prefix=True)
    assert len(sim_module._PREFIXES) == 1 and warm.summary["simulated_from"] > 0.99
    cold = simulate(scenario)
    assert cold.summary["simulated_from"] == 0.0
    _assert_same_run(cold, warm)
    if not reflex:
        assert warm.summary["fell"]
    else:
        assert warm.summary["stopped_on_outcome"] == "recovered"


def test_the_prefix_depends_on_everything_but_the_push_s_force():
    base = _pushed()
    same = [with_overrides(base, **{"push.magnitude": 300.0}),
            with_overrides(base, **{"push.direction_deg": 180.0})]
    assert {prefix_key(s) for s in same} == {prefix_key(base)}
    other = [with_overrides(base, **{"push.start": 1.1}),
             with_overrides(base, **{"push.duration": 0.1}),
             with_overrides(base, **{"ground.friction": 0.5}),
             with_overrides(base, **{"reflex.enabled": False}),
             with_overrides(base, **{"sensing.seed": 3})]
    keys = {prefix_key(s) for s in other}
    assert len(keys) == len(other) and prefix_key(base) not in keys


def test_the_block_diagram_never_reuses_a_prefix():
    """Its Hopf state is continuous: a prefix ending between plant steps
    would split an integration step."""
    sim_module._PREFIXES.clear()
    scenario = _pushed(**{"simulation.implementation": "diagram",
                          "simulation.sim_time": 1.3})
    run = simulate(scenario, reuse_prefix=True)
    assert run.summary["simulated_from"] == 0.0 and not sim_module._PREFIXES
