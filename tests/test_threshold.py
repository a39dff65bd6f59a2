"""The trigger threshold measured on the trot (reflex.paper.threshold: auto)."""

import numpy as np
import pytest

from runner_drake.config import Scenario, with_overrides
from runner_drake.errors import ConfigError
from runner_drake.simulate import acc_threshold, simulate
from runner_drake.systems.diagram import build_diagram
from runner_drake.threshold import trot_scenario, trot_threshold

SHORT = {"reflex.strategy": "paper", "simulation.settle_time": 1.0,
         "reflex.paper.threshold_window": 0.6}


def test_the_auto_threshold_scales_the_settled_trots_peak():
    base = with_overrides(Scenario(), **SHORT)
    measured = trot_threshold(base, simulate)
    # An independent run of the same trot: the largest |filtered lateral
    # acceleration| after settle_time, times the paper's 2500 / 2000.
    run = simulate(with_overrides(base, **{
        "reflex.paper.threshold": "fixed", "reflex.acc_threshold": 1e9,
        "simulation.sim_time": 1.6}))
    t, acc = run.logs["lateral_acc_filtered"]
    peak = np.max(np.abs(acc[0, t >= 1.0]))
    assert measured.trot_peak == pytest.approx(peak, rel=1e-12)
    assert measured.threshold == pytest.approx(1.25 * peak, rel=1e-12)
    assert trot_threshold(base, simulate) is measured        # measured once
    assert acc_threshold(base) == measured.threshold
    assert trot_scenario(base).push.enabled is False


def test_a_run_reports_the_threshold_it_used():
    base = with_overrides(Scenario(), **{**SHORT, "simulation.sim_time": 1.6})
    s = simulate(base).summary
    assert s["acc_threshold"] == pytest.approx(trot_threshold(base, simulate).threshold)
    fixed = simulate(with_overrides(base, **{"reflex.paper.threshold": "fixed"})).summary
    assert fixed["acc_threshold"] == 2.5


def test_the_diagram_receives_the_threshold_as_a_number():
    """build_diagram measures nothing: the auto threshold comes in as
    acc_threshold, and the trigger reads that number; without it the build
    refuses; a rule that reads no measured threshold needs none."""
    base = with_overrides(Scenario(), **SHORT)
    with pytest.raises(ValueError, match="acc_threshold"):
        build_diagram(base)
    built = build_diagram(base, acc_threshold=3.7)
    assert built.blocks["reflex_trigger"].acc_threshold == 3.7
    assert acc_threshold(Scenario()) is None                 # brace: its own rule
    assert acc_threshold(with_overrides(base, **{"reflex.enabled": False})) is None
    assert acc_threshold(with_overrides(base, **{"reflex.paper.threshold": "fixed"})) is None


def test_a_push_before_the_trot_settles_is_refused_with_the_auto_threshold():
    with pytest.raises(ConfigError, match="push.start = 1 s is before simulation.settle_time"):
        with_overrides(Scenario(), **{"reflex.strategy": "paper", "push.enabled": True,
                                      "push.start": 1.0})
    s = with_overrides(Scenario(), **{"reflex.strategy": "paper_literal",
                                      "push.enabled": True, "push.start": 1.0})
    assert s.reflex.trigger_rule == "paper" and not s.reflex.auto_threshold


def test_paper_literal_refuses_paper_fields_it_cannot_use():
    for field, value in (("lead_screw_gain", 3.0), ("threshold_scale", 2.0)):
        with pytest.raises(ConfigError, match=f"reflex.paper.{field} cannot take effect"):
            with_overrides(Scenario(), **{"reflex.strategy": "paper_literal",
                                          f"reflex.paper.{field}": value})
    # The literal value itself is no conflict.
    s = with_overrides(Scenario(), **{"reflex.strategy": "paper_literal",
                                      "reflex.paper.stance": "sweep"})
    assert s.reflex.paper_rules.stance == "sweep"
