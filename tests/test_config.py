"""Typed config: YAML loading and field-named errors."""

import dataclasses

import pytest

from runner_drake.config import (
    ConfigError,
    CpgConfig,
    Scenario,
    dump_scenario,
    load_scenario,
    with_overrides,
)


def test_defaults_are_the_papers_values():
    s = Scenario()
    assert s.cpg.duty_ratio == 0.5
    assert s.cpg.swing_time == 0.3
    assert s.cpg.coupling_lambda == 4.0
    assert s.gait.min_hip_amplitude == 0.174
    assert s.sensing.lateral_filter_cutoff_hz == 1.67


def test_yaml_round_trip():
    s = with_overrides(Scenario(), **{"cpg.coupling_lambda": 5.0,
                                      "simulation.sim_time": 3.0})
    again = load_scenario(data=dump_scenario(s))
    assert dataclasses.asdict(again) == dataclasses.asdict(s)


def test_partial_yaml_keeps_defaults(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("cpg:\n  coupling_lambda: 3\nsimulation:\n  sim_time: 2.5\n")
    s = load_scenario(path)
    assert s.cpg.coupling_lambda == 3.0
    assert s.simulation.sim_time == 2.5
    assert s.cpg.duty_ratio == 0.5


@pytest.mark.parametrize("text,match", [
    ("cpg: {duty_ratio: 1.2}", r"cpg\.duty_ratio = 1\.2 is out of range: must be in \(0, 1\)"),
    ("cpg: {duty_ratio: 0}", r"cpg\.duty_ratio = 0\.0 is out of range"),
    ("cpg: {bogus: 1}", r"unknown key\(s\) 'cpg\.bogus' in cpg: allowed keys are a, b,"),
    ("bogus: 1", r"unknown key\(s\) 'bogus'"),
    ("cpg: {a: fast}", r"cpg\.a must be a number, got 'fast'"),
    ("cpg: {a: .nan}", r"cpg\.a = nan is not finite"),
    ("cpg: {a: -1}", r"cpg\.a = -1\.0 is out of range: must be in \(0, inf\)"),
    ("cpg: {coupling_trot: [[0, 1], [1, 0]]}", r"cpg\.coupling_trot must be a square 4x4"),
    ("reflex: {strategy: jump}", r"reflex\.strategy = 'jump' is not allowed: must be one of 'paper'"),
    ("push: {duration: 0}", r"push\.duration = 0\.0 is out of range: must be in \(0, 10\]"),
    ("plant: {discrete_contact_approximation: tamsi}",
     r"plant\.discrete_contact_approximation = 'tamsi' is not allowed"),
    ("plant: {time_step: 0.5}", r"plant\.time_step = 0\.5 is out of range: must be in \[0\.0001, 0\.01\]"),
    ("gait: {forward_speed: -0.1}", r"gait\.forward_speed = -0\.1 is out of range"),
    ("simulation: {stop_on_fall: 3}", r"simulation\.stop_on_fall must be true or false"),
])
def test_bad_values_name_the_field(text, match):
    with pytest.raises(ConfigError, match=match):
        load_scenario(data=text)


def test_constructor_validates_too():
    with pytest.raises(ConfigError, match="cpg.duty_ratio"):
        CpgConfig(duty_ratio=1.0)


def test_override_of_unknown_key():
    with pytest.raises(ConfigError, match="unknown key 'cpg.nope'"):
        with_overrides(Scenario(), **{"cpg.nope": 1})


def test_shipped_scenarios_load():
    from pathlib import Path
    files = sorted((Path(__file__).parent.parent / "scenarios").glob("*.yaml"))
    assert len(files) >= 4
    for f in files:
        s = load_scenario(f)
        assert s.simulation.sim_time > 0
