"""runner-drake ablation: the rows, their scenarios, and the files it writes."""

import csv
import json

import numpy as np
import pytest

from test_cli import run_cli
from runner_drake.config import Scenario, with_overrides
from runner_drake.experiments.ablation import ELEMENTS, ablation_rows, row_scenario
from runner_drake.simulate import simulate


def test_the_rows_run_from_the_literal_rule_to_all_but_each():
    assert ablation_rows("ab") == [("literal", set()), ("+a", {"a"}), ("+b", {"b"}),
                                   ("all", {"a", "b"}), ("all-a", {"b"}), ("all-b", {"a"})]
    assert [r for r, _ in ablation_rows("c")] == ["literal", "+c", "all"]


def test_the_literal_row_is_paper_literal_and_all_is_the_paper_strategy():
    base = Scenario()
    literal = row_scenario(base, set(), "abcdef")
    full = row_scenario(base, set("abcdef"), "abcdef")
    assert full == with_overrides(base, **{"reflex.strategy": "paper"})
    assert literal.push.point == "body_com"
    for x in "abcdf":
        field = ELEMENTS[x].field.split(".")[-1]
        assert getattr(literal.reflex.paper_rules, field) == ELEMENTS[x].literal
    # The same run: the paper strategy with every element literal, and
    # paper_literal.
    push = {"push.enabled": True, "push.start": 1.0, "push.magnitude": 120.0,
            "push.point": "body_com", "simulation.sim_time": 2.0}
    a = simulate(with_overrides(literal, **push))
    b = simulate(with_overrides(base, **{**push, "reflex.strategy": "paper_literal"}))
    for name in ("plant_state", "reflex_state", "lm_slide_amplitude"):
        np.testing.assert_array_equal(a.logs[name][1], b.logs[name][1], err_msg=name)


def test_the_command_writes_its_table_figure_and_json(tmp_path):
    done = run_cli("ablation", "--elements", "a", "--max-force", "10", "--timings", "1",
                   "--force", "100", "--out", str(tmp_path), "--quiet",
                   "--set", "reflex.paper.threshold=fixed")
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(open(tmp_path / "ablation.csv")))
    assert [r["row"] for r in rows] == ["literal", "+a", "all"]
    data = json.loads((tmp_path / "ablation.json").read_text())
    assert data["no_reflex_paper_protocol_limit_n"] >= 10.0
    assert (tmp_path / "ablation.png").read_bytes()[:4] == b"\x89PNG"
    assert "+a" in done.stdout and "every timing" in done.stdout
    assert f"{data['simulations']} simulations in " in done.stdout
    assert data["runs_per_minute"] == pytest.approx(60 * data["simulations"] / data["wall_time"])
    bad = run_cli("ablation", "--elements", "az", "--quiet")
    assert bad.returncode == 2 and "--elements" in bad.stderr
