"""Typed config: YAML loading, Drake's embedded configs, the validation
pass and its field-named errors."""

import pickle

import pytest
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from runner_drake.config import (
    ConfigError,
    CpgConfig,
    Scenario,
    dump_scenario,
    load_scenario,
    validate,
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
    assert again == s and again != Scenario()
    assert again.cpg.coupling_lambda == 5.0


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
    ("plant_config: {discrete_contact_approximation: tamsi}",
     r"plant_config\.discrete_contact_approximation = 'tamsi' is not allowed"),
    ("plant_config: {time_step: 0.5}",
     r"plant_config\.time_step = 0\.5 is out of range: must be in \[0\.0001, 0\.01\]"),
    ("plant_config: {time_step: fast}", r"plant_config\.time_step must be a number"),
    ("plant_config: {bogus: 1}", r"unknown key\(s\) 'plant_config\.bogus'"),
    ("simulator_config: {integration_scheme: runge_kutta3}",
     r"simulator_config\.integration_scheme = 'runge_kutta3' is not allowed"),
    ("simulator_config: {use_error_control: true}",
     r"simulator_config\.use_error_control = True is not allowed"),
    ("reflex: {crouch: {depth: 0.5}}", r"reflex\.crouch\.depth = 0\.5 is out of range"),
    ("reflex: {fast: {raw_acc_time: -1}}", r"reflex\.fast\.raw_acc_time = -1\.0 is out of range"),
    ("reflex: {brace: {hold_all: 2}}", r"reflex\.brace\.hold_all must be true or false"),
    ("reflex: {crouch_depth: 0.1}", r"unknown key\(s\) 'reflex\.crouch_depth'"),
    ("simulation: {implementation: compiled}",
     r"simulation\.implementation = 'compiled' is not allowed: must be one of 'fused', 'diagram'"),
    ("gait: {forward_speed: -0.1}", r"gait\.forward_speed = -0\.1 is out of range"),
    ("simulation: {stop_on_fall: 3}", r"simulation\.stop_on_fall must be true or false"),
])
def test_bad_values_name_the_field(text, match):
    with pytest.raises(ConfigError, match=match):
        load_scenario(data=text)


def test_validation_is_an_explicit_pass():
    cfg = CpgConfig(duty_ratio=1.0)                   # constructing checks nothing
    with pytest.raises(ConfigError, match="cpg.duty_ratio"):
        validate(cfg)
    assert validate(Scenario()) == Scenario()


def test_override_of_unknown_key():
    with pytest.raises(ConfigError, match="unknown key.*'cpg.nope'"):
        with_overrides(Scenario(), **{"cpg.nope": 1})


def test_drakes_configs_are_embedded_with_this_packages_defaults():
    s = Scenario()
    assert isinstance(s.plant_config, MultibodyPlantConfig)
    assert isinstance(s.simulator_config, SimulatorConfig)
    assert s.plant_config.time_step == 0.002
    assert s.plant_config.discrete_contact_approximation == "sap"
    assert s.simulator_config.integration_scheme == "runge_kutta2"
    assert not s.simulator_config.use_error_control
    # A YAML file changes one field and keeps the others, Drake's included.
    t = load_scenario(data="plant_config: {time_step: 0.001}\n"
                           "simulator_config: {max_step_size: 0.0005}")
    assert t.plant_config.time_step == 0.001
    assert t.plant_config.discrete_contact_approximation == "sap"
    assert t.simulator_config.max_step_size == 0.0005
    assert t.simulator_config.integration_scheme == "runge_kutta2"


def test_overrides_change_only_the_named_fields():
    s = with_overrides(Scenario(), **{"simulation.sim_time": 3.0, "reflex.crouch.depth": 0.05})
    t = with_overrides(s, **{"simulation.log_period": 0.0, "reflex.crouch.speed": 1.0,
                             "plant_config.time_step": 0.001})
    assert (t.simulation.sim_time, t.simulation.log_period) == (3.0, 0.0)
    assert (t.reflex.crouch.depth, t.reflex.crouch.speed) == (0.05, 1.0)
    assert t.plant_config.time_step == 0.001 and s.plant_config.time_step == 0.002
    assert with_overrides(CpgConfig(), coupling_lambda=5).coupling_lambda == 5.0


def test_scenarios_pickle_and_compare_through_yaml():
    s = with_overrides(Scenario(), **{"plant_config.time_step": 0.001, "cpg.a": 40.0})
    again = pickle.loads(pickle.dumps(s))
    assert again == s
    assert again.plant_config.time_step == 0.001 and again.cpg.a == 40.0
    assert with_overrides(s, **{"cpg.a": 41.0}) != s


def test_yaml_exponents_are_numbers():
    assert load_scenario(data="cpg: {coupling_lambda: 1e1}").cpg.coupling_lambda == 10.0


@pytest.mark.parametrize("fields,match", [
    ({"push.enabled": True, "push.start": 12.0},
     r"push\.start = 12 s is not within the simulated time \(simulation\.sim_time = 10 s\)"),
    ({"simulation.controller_period": 0.00215},
     r"simulation\.controller_period = 0\.00215 s and plant_config\.time_step = 0\.002 s"),
    ({"robot.urdf": "/no/such/robot.urdf"}, r"robot\.urdf = '/no/such/robot\.urdf' does not exist"),
])
def test_cross_field_checks_name_the_fields(fields, match):
    with pytest.raises(ConfigError, match=match):
        with_overrides(Scenario(), **fields)


def test_a_disabled_push_may_start_after_the_run():
    s = with_overrides(Scenario(), **{"push.start": 12.0})
    assert not s.push.enabled


def test_shipped_scenarios_load():
    from pathlib import Path
    files = sorted((Path(__file__).parent.parent / "scenarios").glob("*.yaml"))
    assert len(files) >= 4
    for f in files:
        s = load_scenario(f)
        assert s.simulation.sim_time > 0


def test_yaml_syntax_errors_give_the_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("cpg:\n  a: 1\n    b: 2\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml: not valid YAML \(line 3, column 6\)"):
        load_scenario(path)
