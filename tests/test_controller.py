"""The two shells over the same core blocks: the fused controller gives the
block diagram's run, signal for signal; a built diagram simulates twice the
same."""

import numpy as np
import pytest

from runner_drake.config import ConfigError, Scenario, common_step, with_overrides
from runner_drake.simulate import make_simulator, simulate
from runner_drake.systems.adapter import BlockSystem
from runner_drake.systems.diagram import build_diagram

PUSH = {"push.enabled": True, "push.magnitude": 220.0, "push.start": 2.5,
        "push.duration": 0.2}


def _runs(**overrides):
    """(block diagram, fused) runs of one scenario, logged at every plant
    step (the block diagram's RK2 steps split at publish times that fall
    between plant steps, so only then are the two integrations the same).
    The controller reads the simulator's truth unless ``overrides`` say
    otherwise, so the firing times below are the trigger's own (no sensor
    latency)."""
    base = with_overrides(Scenario(), **{"simulation.log_period": 0.0,
                                         "sensing.mode": "truth", **overrides})
    block = simulate(with_overrides(base, **{"simulation.implementation": "diagram"}))
    fused = simulate(with_overrides(base, **{"simulation.implementation": "fused"}))
    return block, fused


def _assert_same(block, fused, tol=1e-9):
    """Every summary event and logged signal the same. The shells run the
    same block rules; they differ only in the order of floating-point sums
    (Drake's RK2 integrator against the fused Heun steps: 1e-15 a step,
    tests/test_cpg.py). On runs that stay upright the closed loop keeps that
    difference near 3e-12 (measured through the 220 N recovery and the
    paper strategy's 150 N one); 1e-9 leaves a margin for another
    platform's libm. A fall's chaos would grow it exponentially, so no
    equality check runs through one."""
    for key in ("fell", "fall_time", "reflex_on_time", "reflex_off_time", "reflex_firings"):
        assert block.summary.get(key) == fused.summary.get(key), key
    assert set(block.logs) == set(fused.logs)
    for name, (t, data) in block.logs.items():
        tf, df = fused.logs[name]
        np.testing.assert_array_equal(t, tf)
        np.testing.assert_allclose(df, data, atol=tol, rtol=0, err_msg=name)


def test_fused_equals_the_block_diagram_through_a_220N_push_and_recovery():
    block, fused = _runs(**PUSH, **{"simulation.sim_time": 3.4})
    # The fast trigger's time (derived from the logged acceleration in
    # tests/test_push_experiment.py): the third 2 ms tick over its threshold,
    # the first being the tick after the push's first plant step.
    assert block.summary["reflex_on_time"] == pytest.approx(2.5 + 3 * 0.002)
    assert not fused.summary["fell"]
    _assert_same(block, fused)


def test_fused_equals_the_block_diagram_on_onboard_sensing():
    """The same sensors and estimator feed either shell: the same run. (A
    latency of 4 ms, two IMU samples: the default 5 ms delay line updates
    every 1 ms, between plant steps, which splits the block diagram's RK2
    steps as an off-step log period does.)"""
    block, fused = _runs(**PUSH, **{"simulation.sim_time": 3.0, "sensing.mode": "onboard",
                                    "sensing.latency": 0.004})
    # Later than the truth-fed 2.506 s by the latency and at most three
    # 2 ms samples: the IMU's hold, the estimator's tick, the controller's.
    assert 2.506 + 0.004 <= fused.summary["reflex_on_time"] <= 2.506 + 0.004 + 0.006 + 1e-9
    _assert_same(block, fused)


def test_fused_equals_the_block_diagram_for_the_paper_strategy_recovering():
    # The paper strategy plans with the Eq. 15 ZMP (body accelerations); at
    # 150 N its trigger fires late, on the filtered acceleration, and the
    # robot recovers.
    block, fused = _runs(**{**PUSH, "push.magnitude": 150.0, "simulation.sim_time": 5.0,
                            "reflex.strategy": "paper", "reflex.trigger": "paper"})
    assert fused.summary["recovered"] is True
    assert fused.summary["reflex_fired_by"] == "filtered acceleration"
    _assert_same(block, fused)


def test_fused_equals_the_block_diagram_for_the_paper_planner_with_the_default_s_changes():
    """The paper's planner with the crouch, the widen foothold, planting and
    yielding, the compliant LM drive and the fast trigger: the same run in
    either shell."""
    block, fused = _runs(**{**PUSH, "simulation.sim_time": 3.4, "reflex.strategy": "paper",
                            "reflex.trigger": "fast", "reflex.lm_drive": "compliant",
                            "reflex.paper_additions": ["crouch", "widen", "plant_yield"]})
    assert fused.summary["reflex_fired_by"] != "filtered acceleration"
    assert not fused.summary["fell"]
    _assert_same(block, fused)


def test_fused_equals_the_block_diagram_without_the_reflex():
    block, fused = _runs(**{"reflex.enabled": False, "simulation.sim_time": 1.0})
    _assert_same(block, fused)
    assert "reflex_state" not in fused.logs


def test_fused_runs_the_logic_at_a_slower_controller_period():
    # 4 ms logic, 2 ms plant and Hopf steps: as the block diagram.
    block, fused = _runs(**PUSH, **{"simulation.sim_time": 2.8,
                                    "simulation.controller_period": 0.004})
    # The ticks at 2.504 and 2.508 see the push (5 ms is two 4 ms ticks).
    assert fused.summary["reflex_on_time"] == pytest.approx(2.504 + 0.004)
    _assert_same(block, fused)


def test_fused_run_does_not_depend_on_the_log_period():
    base = with_overrides(Scenario(), **{"simulation.implementation": "fused",
                                         "simulation.sim_time": 1.0})
    every_step = simulate(with_overrides(base, **{"simulation.log_period": 0.002}))
    coarse = simulate(with_overrides(base, **{"simulation.log_period": 0.01}))
    t, x = every_step.logs["plant_state"]
    tc, xc = coarse.logs["plant_state"]
    np.testing.assert_array_equal(xc, x[:, ::5])


def test_fused_serves_every_signal_of_the_block_controller():
    for signals in ("cheap", "all"):
        runs = [simulate(with_overrides(Scenario(), **{
            "simulation.implementation": impl, "simulation.log_signals": signals,
            "simulation.sim_time": 0.02})) for impl in ("diagram", "fused")]
        assert set(runs[0].logs) == set(runs[1].logs)


def test_a_controller_period_that_is_no_multiple_of_the_plant_step_ticks_finer():
    assert common_step(0.005, 0.002) == pytest.approx(0.001)
    assert common_step(0.002, 0.002) == 0.002
    assert common_step(0.0005, 0.002) == pytest.approx(0.0005)
    # 5 ms plant, 2 ms controller: ticks of 1 ms, the logic every 2.
    built = build_diagram(with_overrides(Scenario(), **{"plant_config.time_step": 0.005}))
    leaf = built.systems["fused_controller"]
    assert (leaf.h, leaf.ratio) == (pytest.approx(0.001), 2)


def test_controller_period_and_plant_step_need_a_common_step():
    with pytest.raises(ConfigError, match="simulation.controller_period.*plant_config.time_step"):
        with_overrides(Scenario(), **{"plant_config.time_step": 0.00201,
                                      "simulation.controller_period": 0.002})


def test_both_shells_run_the_same_block_objects():
    """The block diagram has one BlockSystem per core block, named after it;
    the fused controller holds blocks of the same classes and names."""
    push = with_overrides(Scenario(), **PUSH)
    diagram = build_diagram(with_overrides(push, **{"simulation.implementation": "diagram"}))
    fused = build_diagram(push)
    names = {"hopf_network", "joint_mapping", "lateral_acc_filter", "reflex_trigger",
             "lateral_step_planner", "hip_amplitude", "knee_amplitude"}
    assert set(diagram.blocks) == set(fused.blocks) == names
    for name in names:
        assert type(diagram.blocks[name]) is type(fused.blocks[name])
        assert isinstance(diagram.systems[name], BlockSystem)
        assert diagram.systems[name].get_name() == name
    assert "fused_controller" not in diagram.systems


@pytest.mark.parametrize("implementation", ["fused", "diagram"])
def test_a_built_diagram_simulated_twice_gives_the_same_run(implementation):
    """Every piece of a run's memory (controller, fall record) lives in the
    Context: two simulations of one built diagram from its default state agree,
    and the second reports the first's fall."""
    scenario = with_overrides(Scenario(), **{
        **PUSH, "push.magnitude": 600.0, "push.offset": [0.0, 0.0, 0.2],
        "simulation.sim_time": 3.2,
        "simulation.implementation": implementation})
    built = build_diagram(scenario)
    runs = []
    for _ in range(2):
        simulator = make_simulator(built)
        simulator.Initialize()
        simulator.AdvanceTo(scenario.simulation.sim_time)
        context = simulator.get_context()
        runs.append((built.systems["fall_monitor"].fall(context), built.logs(context)))
    (fall_a, logs_a), (fall_b, logs_b) = runs
    assert fall_a == fall_b and fall_a["time"] is not None
    for name in logs_a:
        np.testing.assert_array_equal(logs_a[name][1], logs_b[name][1], err_msg=name)
