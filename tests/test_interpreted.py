"""The rules interpreted (core/compiled.py's jit_mode ``interpret``, and
the ``tiered`` mode's first calls) give the compiled rules' runs to the
bit: numba's code and the interpreter's do the same float operations in
the same order, so a first run on an empty kernel cache, a run that
switches from the one to the other halfway, and a run on a full cache
log the same numbers."""

import os
import pickle
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from runner_drake.config import Scenario, with_overrides
from runner_drake.simulate import simulate
from runner_drake.systems.fused import FusedController

#: One worker runs the module, so that its interpreted runs are made once.
pytestmark = pytest.mark.xdist_group("interpreted")

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

#: A 220 N push at 0.45 s, 0.9 s long, every signal logged, and the cases.
BASE = {"push.enabled": True, "push.start": 0.45, "simulation.sim_time": 0.9,
        "simulation.log_signals": "all"}
CASES = {
    "brace (default), onboard sensing": {},
    "paper strategy (its Python planner ticks too)": {"reflex.strategy": "paper",
                                                      "reflex.paper.threshold": "fixed"},
    "MuJoCo engine": {"simulation.engine": "mujoco"},
}
#: The case run interpreted up to this time, then compiled (s).
SWITCH_CASE, SWITCH_AT = "brace (default), onboard sensing", 0.6

#: Runs the cases interpreted in a process of its own (this one holds
#: compiled kernels already, which numba's dispatcher would call), and the
#: switch case up to SWITCH_AT, compiled from then on.
SCRIPT = textwrap.dedent("""
    import os, pickle, sys
    os.environ["RUNNER_DRAKE_JIT"] = "interpret"
    from runner_drake.config import Scenario, with_overrides
    from runner_drake.simulate import simulate
    from runner_drake.systems.fused import FusedController
    base, cases, switch_case, switch_at, out = pickle.loads(bytes.fromhex(sys.argv[1]))

    class Switching(FusedController):
        def _update(self, context, discrete_state):
            if context.get_time() >= switch_at - 1e-9:
                os.environ["RUNNER_DRAKE_JIT"] = "wait"
            return super()._update(context, discrete_state)

    def logs(result):
        return {k: (t.copy(), d.copy()) for k, (t, d) in result.logs.items()}

    runs = {case: logs(simulate(with_overrides(Scenario(), **base, **over)))
            for case, over in cases.items()}
    from runner_drake.systems.fused_tick import control_tick
    assert not control_tick.overloads, "a kernel compiled in interpret mode"
    runs["switch"] = logs(simulate(with_overrides(Scenario(), **base, **cases[switch_case]),
                                   fused_class=Switching))
    assert control_tick.overloads, "the switch case never ran the compiled tick"
    pickle.dump(runs, open(out, "wb"))
""")


@pytest.fixture(scope="module")
def interpreted_runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("interpreted") / "runs.pkl"
    arg = pickle.dumps((BASE, CASES, SWITCH_CASE, SWITCH_AT, str(out))).hex()
    subprocess.run([sys.executable, "-c", SCRIPT, arg], cwd=REPO, check=True, timeout=900,
                   env={**os.environ, "PYTHONPATH": REPO})
    with open(out, "rb") as f:
        return pickle.load(f)


def _assert_same_logs(compiled, interpreted):
    assert compiled.keys() == interpreted.keys()
    for name, (t, data) in compiled.items():
        np.testing.assert_array_equal(t, interpreted[name][0], err_msg=name)
        assert data.tobytes() == interpreted[name][1].tobytes(), name


class PlanningTicks(FusedController):
    """Counts the ticks on which the paper planner plans a step (the Python
    tick's: systems/fused.py)."""
    count = 0

    def _needs_pendulum(self, x):
        needs = super()._needs_pendulum(x)
        type(self).count += needs
        return needs


#: The compiled runs, by case (the switch case's is its case's).
_COMPILED: dict = {}


@pytest.mark.parametrize("case", [*CASES, "switch"])
def test_interpreted_rules_give_the_compiled_run_to_the_bit(case, interpreted_runs,
                                                             monkeypatch):
    monkeypatch.setenv("RUNNER_DRAKE_JIT", "wait")
    name = SWITCH_CASE if case == "switch" else case
    if name not in _COMPILED:
        PlanningTicks.count = 0
        result = simulate(with_overrides(Scenario(), **BASE, **CASES[name]),
                          **({"fused_class": PlanningTicks} if "paper" in name else {}))
        assert result.summary["reflex_firings"] >= 1
        if "paper" in name:
            assert PlanningTicks.count >= 1          # the Python tick planned steps
        _COMPILED[name] = {k: (t, d) for k, (t, d) in result.logs.items()}
    _assert_same_logs(_COMPILED[name], interpreted_runs[case])
