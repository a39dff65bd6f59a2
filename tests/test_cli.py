"""The runner-drake command line."""

import argparse
import io
import json
import subprocess
import sys
import types
from pathlib import Path

import pytest

from runner_drake.cli import build_parser, main
from runner_drake.errors import ConfigError
from runner_drake.cli.progress import Progress
from runner_drake.cli.scenarios import _push_overrides, _push_scenario, _sweep_scenario


def run_cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "runner_drake.cli", *args],
                          capture_output=True, text=True, timeout=timeout)


def test_trot_json_summary(tmp_path):
    path = tmp_path / "trot.json"
    assert main(["trot", "--sim-time", "1.0", "--json", str(path), "--quiet"]) == 0
    summary = json.loads(path.read_text())
    for key in ("fell", "fall_time", "sim_time", "wall_time", "real_time_factor",
                "gait_frequency_hz", "forward_speed", "peak_filtered_lateral_acc",
                "roll_deg", "pitch_deg", "yaw_drift_deg"):
        assert key in summary
    assert summary["sim_time"] == pytest.approx(1.0)


@pytest.mark.parametrize("args,message", [
    (["trot", "--sim-time", "-2"], "must be a finite number > 0"),
    (["trot", "--sim-time", "nan"], "must be a finite number > 0"),
    (["trot", "--bogus"], "unrecognized arguments: --bogus"),
    (["trot", "--set", "cpg.duty_ratio=1.5"], "cpg.duty_ratio = 1.5 is out of range"),
    (["trot", "--set", "cpg.nope=1"], ("unknown key", "'cpg.nope'")),
    (["trot", "--scenario", "/nonexistent.yaml"], "nonexistent.yaml"),
    (["fly"], "invalid choice"),
    (["push", "--direction", "up"], "is not a direction"),
    (["push", "--force", "-5"], "must be a finite number >= 0"),
    (["push", "--strategy", "jump"], "invalid choice: 'jump'"),
    (["push", "--duration", "0"], "must be a finite number > 0"),
    (["limit", "--timings", "0"], "must be an integer >= 1"),
    (["sweep", "--forces", "50:340"], "start:stop:count"),
    (["sweep", "--reflex", "maybe"], "--reflex takes on, off or on,off"),
    (["sweep", "--strategies", "foo"], "sweep.strategies: 'foo' is not allowed"),
    (["sweep", "--sim-time", "3"], "--sim-time does not apply to sweeps"),
    (["map", "--phases", "1.5"], "sweep.phases = 1.5 is out of range"),
    (["map", "--directions", "up"], "is not a direction"),
    (["figures", "--force", "-1"], "must be a finite number >= 0"),
    (["diagram", "--out", "d.txt"], "suffix must be .svg"),
    (["compare", "--jobs", "x"], "is not an integer"),
    (["push", "--set", "sensing.latency=0.00505"], "sensing.latency = 0.00505 s is not a "
                                                  "multiple of 0.1 ms"),
    (["trot", "--set", "sensing.imu_rate=333"], "sensing.imu_rate = 333 Hz"),
    (["trot", "--set", "sensing.mode=perfect"], "sensing.mode = 'perfect' is not allowed"),
    (["trot", "--set", "ground.roughness=0.2"], "ground.roughness = 0.2 is out of range"),
    (["trot", "--set", "robot.effort_scale=0"], "robot.effort_scale = 0.0 is out of range"),
    (["robustness", "--conditions", "latency_7ms"], "neither a condition nor a group"),
    (["push", "--strategy", "paper", "--set", "reflex.widen.lm_damping=ratio"],
     "reflex.widen.lm_damping = 'ratio' cannot take effect with the lead_screw LM drive"),
    (["push", "--set", "reflex.widen.lm_damping=critical"],
     "reflex.widen.lm_damping = 'critical' is not allowed"),
    (["live", "--port", "80"], "'80' must be a port in 1024..65535"),
    (["live", "--port", "x"], "'x' is not an integer"),
    (["live", "--sim-time", "0"], "must be a finite number > 0"),
])
def test_bad_arguments_exit_2_with_a_message(args, message):
    r = run_cli(*args)
    assert r.returncode == 2, r.stderr
    for part in (message,) if isinstance(message, str) else message:
        assert part in r.stderr


def test_push_without_reflex_reports_the_fall_as_a_result(tmp_path):
    path = tmp_path / "push.json"
    assert main(["push", "--no-reflex", "--sim-time", "3.5", "--json", str(path),
                 "--quiet"]) == 0
    s = json.loads(path.read_text())
    assert s["fell"] is True and s["fall_time"] > 2.5
    assert s["recovered"] is False
    assert s["push_force"] == 220.0 and s["push_start"] == 2.5
    for key in ("peak_filtered_lateral_acc", "reflex_on_time", "reflex_off_time",
                "lateral_steps", "roll_deg", "pitch_deg"):
        assert key in s
    assert s["reflex_on_time"] is None


def test_bench_reports_the_speed_keys(tmp_path):
    """The benchmark's JSON has its keys (timing itself is not tested)."""
    out = tmp_path / "bench.json"
    done = run_cli("bench", "--repeats", "1", "--sim-time", "0.4", "--set", "push.start=0.2",
                   "--json", str(out), timeout=600)
    assert done.returncode == 0, done.stderr
    result = json.loads(out.read_text())
    for key in ("trot_rtf", "push_rtf", "plant_only_rtf", "overhead_ratio", "time_step",
                "contact_approximation", "controller_period"):
        assert key in result
    assert result["plant_only_rtf"] > 0 and result["overhead_ratio"] > 0
    # The floor: the diagram with a controller that does no work (fused).
    assert result["implementation"] == "fused"
    assert result["idle_controller_overhead_ratio"] > 0
    # The compiled floor: the plant, the IMU chain and the logs, no Python.
    assert result["compiled_floor_ratio"] > 0
    # The callback floor: the compiled floor and one Python callback a tick.
    assert result["callback_floor_ratio"] > 0


COMMON = {"--scenario", "--set", "--sim-time", "--json", "--quiet"}
PUSH = {"--force", "--start", "--duration", "--direction"}
GRID = {"--out", "--forces", "--directions", "--phases", "--durations", "--reflex",
        "--strategies", "--replicas", "--jobs", "--scheduler", "--resume"}
FLAGS = {
    "trot": COMMON | {"--replay"},
    "push": COMMON | PUSH | {"--no-reflex", "--strategy", "--replay"},
    "compare": COMMON | PUSH | {"--jobs"},
    "limit": COMMON | {"--no-reflex", "--strategy", "--duration", "--direction",
                       "--timings", "--max-force", "--protocol", "--jobs"},
    "sweep": COMMON | GRID,
    "map": COMMON | GRID,
    "figures": COMMON | {"--out", "--force", "--quick", "--jobs"},
    "ablation": COMMON | {"--out", "--elements", "--force", "--timings", "--max-force",
                          "--from", "--add", "--remove", "--grid", "--protocol",
                          "--jobs", "--scheduler"},
    "diagram": {"--scenario", "--set", "--out", "--max-depth", "--no-reflex", "--fused"},
    "crosscheck": COMMON | {"--out", "--force", "--timings", "--grid", "--max-force",
                            "--trot-time", "--no-rows", "--protocol", "--jobs", "--scheduler"},
    "robustness": COMMON | {"--out", "--conditions", "--controllers", "--force",
                            "--timings", "--no-limits", "--limit-grid", "--max-force",
                            "--resume", "--list", "--jobs", "--scheduler"},
    "bench": COMMON | {"--repeats"},
    "config": {"--scenario", "--set"},
    "live": {"--scenario", "--set", "--port", "--sim-time"},
}


def _subparsers() -> dict:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def _args(*argv):
    return build_parser().parse_args(list(argv))


@pytest.mark.parametrize("command", sorted(FLAGS))
def test_each_command_has_its_flags(command):
    sub = _subparsers()
    assert set(sub) == set(FLAGS)
    flags = {o for a in sub[command]._actions for o in a.option_strings} - {"-h", "--help"}
    assert flags == FLAGS[command]


@pytest.mark.parametrize("argv", [[], *([c] for c in FLAGS)], ids=lambda a: " ".join(a) or "-")
def test_every_help_exits_0(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main([*argv, "--help"])
    assert e.value.code == 0
    assert capsys.readouterr().out.startswith("usage: runner-drake")


@pytest.mark.parametrize("command", ["compare", "limit", "sweep", "map", "figures"])
def test_jobs_defaults_to_2(command):
    assert _args(command).jobs == 2
    assert _args(command, "--jobs", "3").jobs == 3


def test_diagram_help_lists_the_scenario_options(capsys):
    with pytest.raises(SystemExit):
        main(["diagram", "--help"])
    out = capsys.readouterr().out
    assert "--scenario FILE" in out and "--set KEY=VALUE" in out


@pytest.mark.parametrize("command", sorted(FLAGS))
def test_bad_set_value_exits_2_naming_the_key(command, capsys):
    with pytest.raises(SystemExit) as e:
        main([command, "--set", "cpg.duty_ratio=1.5"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("runner-drake: error: ") and "cpg.duty_ratio" in err


def test_push_flags_write_the_push_and_reflex_fields():
    s = _push_scenario(_args("push", "--force", "100", "--start", "3", "--duration", "0.3",
                             "--direction", "left", "--strategy", "paper"))
    assert s.push.enabled
    assert (s.push.magnitude, s.push.start, s.push.duration, s.push.direction_deg) == (
        100.0, 3.0, 0.3, 180.0)
    assert (s.reflex.enabled, s.reflex.strategy, s.reflex.trigger_rule) == (
        True, "paper", "paper")
    # The paper's threshold is measured on the settled trot: no push before it.
    with pytest.raises(ConfigError, match="push.start.*settle_time"):
        _push_scenario(_args("push", "--start", "1", "--strategy", "paper"))
    assert _push_scenario(_args("push", "--start", "1", "--strategy", "paper_literal",
                                "--set", "simulation.sim_time=3")).push.start == 1.0
    assert s.simulation.sim_time == 8.0
    assert _push_scenario(_args("push", "--sim-time", "3")).simulation.sim_time == 3.0
    assert _push_scenario(_args("compare")).reflex.enabled is True


def test_limit_takes_the_push_shape_and_the_reflex_flags():
    over = _push_overrides(_args("limit", "--duration", "0.3", "--direction", "90",
                                 "--no-reflex"))
    assert over == {"push.duration": 0.3, "push.direction_deg": 90.0, "reflex.enabled": False}


def test_grid_flags_write_the_sweep_fields():
    s = _sweep_scenario(_args("map", "--forces", "60,200", "--directions", "left,0",
                              "--phases", "2", "--durations", "0.1", "--reflex", "on",
                              "--strategies", "widen", "--replicas", "2"))
    w = s.sweep
    assert (w.forces, w.directions_deg, w.phases, w.durations) == (
        [60.0, 200.0], [180.0, 0.0], [0.0, 0.5], [0.1])
    assert (w.reflex, w.strategies, w.replicas) == ([True], ["widen"], 2)


@pytest.mark.parametrize("argv,implementation,reflex", [
    ([], "diagram", True),
    (["--fused"], "fused", True),
    (["--no-reflex"], "diagram", False),
])
def test_diagram_draws_the_block_diagram_unless_fused(argv, implementation, reflex,
                                                      monkeypatch, capsys):
    drawn = []
    visual = types.SimpleNamespace(
        render_diagram=lambda scenario, out, max_depth: drawn.append(scenario) or out)
    monkeypatch.setitem(sys.modules, "runner_drake.visual", visual)
    assert main(["diagram", "--out", "d.svg", *argv]) == 0
    assert capsys.readouterr().out == "d.svg\n"
    assert drawn[0].simulation.implementation == implementation
    assert drawn[0].reflex.enabled is reflex


class _Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.mark.parametrize("quiet,stderr", [(True, _Terminal), (False, io.StringIO)])
def test_progress_is_a_no_op_when_quiet_or_not_on_a_terminal(quiet, stderr, monkeypatch):
    import tqdm
    monkeypatch.setattr(sys, "stderr", stderr())
    monkeypatch.setattr(tqdm, "tqdm", None)          # a bar would fail to start
    with Progress(types.SimpleNamespace(quiet=quiet), "sim s", total=1.0) as bar:
        bar.reach(0.5)
        bar.reach(3, total=4)
        bar.add(2)
    assert sys.stderr.getvalue() == ""


def test_progress_counts_seconds_runs_and_simulations(monkeypatch):
    def shown(unit, total=None, desc=None, *calls):
        monkeypatch.setattr(sys, "stderr", _Terminal())
        with Progress(types.SimpleNamespace(quiet=False), unit, total, desc) as bar:
            for method, *values in calls:
                getattr(bar, method)(*values)
        return sys.stderr.getvalue()

    assert "1.0/1.0 sim s" in shown("sim s", 1.0, None, ("reach", 0.45), ("reach", 1.0))
    assert "4/5" in shown("run", None, "sweep", ("reach", 1, 4), ("reach", 4, 5))
    assert "limit: 3sim" in shown("sim", None, "limit", ("add", 1), ("add", 2))


def test_a_mistyped_key_suggests_the_nearest_one():
    done = run_cli("trot", "--set", "cpg.coupling_lamda=5")
    assert done.returncode == 2
    assert "did you mean 'cpg.coupling_lambda'" in done.stderr


@pytest.mark.parametrize("args,field", [
    (["push", "--force", "100", "--set", "push.magnitude=300"], "push.magnitude"),
    (["push", "--start", "1", "--set", "push.start=2"], "push.start"),
    (["trot", "--sim-time", "2", "--set", "simulation.sim_time=3"], "simulation.sim_time"),
])
def test_a_flag_and_a_set_of_the_same_field_are_an_error_naming_both(args, field):
    done = run_cli(*args)
    assert done.returncode == 2, done.stderr
    assert f"--set {field}" in done.stderr and "both set" in done.stderr


def test_a_set_of_the_run_length_is_not_replaced_by_the_push_default():
    args = types.SimpleNamespace(scenario=None, set=["simulation.sim_time=3.5"],
                                 sim_time=None, force=None, start=1.0, duration=None,
                                 direction=None, no_reflex=False, strategy=None)
    assert _push_scenario(args).simulation.sim_time == 3.5


def test_headline_values_are_rounded():
    from runner_drake.cli.tables import headline_value
    assert headline_value(2.5060000000000002) == "2.506"
    assert headline_value(None) == "-"
    assert headline_value([-7.136978976596775, 10.822360897184186]) == "[-7.137, 10.82]"
    assert headline_value({"2.5000": 310.0}) == "2.5000: 310"
    assert headline_value(True) == "true"


def test_output_into_a_closed_pipe_ends_quietly():
    """The reader goes away before the summary is written (as
    ``runner-drake push | head -1`` does): no traceback."""
    proc = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, runner_drake.cli as c; "
         "sys.exit(c.main(['trot', '--sim-time', '0.2', '--json', '-', '--quiet']))"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()                       # the reader is gone
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert "Traceback" not in err and "BrokenPipe" not in err, err
    assert proc.returncode == 1


def test_a_scenario_file_starts_from_the_push_commands_defaults(tmp_path):
    """push simulates 8 s; a file that does not set the time keeps that."""
    def scenario(text):
        path = tmp_path / "s.yaml"
        path.write_text(text)
        args = types.SimpleNamespace(scenario=str(path), set=[], sim_time=None, force=None,
                                     start=None, duration=None, direction=None,
                                     no_reflex=False, strategy=None)
        return _push_scenario(args)
    assert scenario("cpg: {coupling_lambda: 5}\n").simulation.sim_time == 8.0
    assert scenario("cpg: {coupling_lambda: 5}\n").cpg.coupling_lambda == 5.0
    assert scenario("simulation: {sim_time: 6}\n").simulation.sim_time == 6.0


def test_a_replay_does_not_announce_a_server_that_ends_with_the_command(tmp_path):
    done = run_cli("trot", "--sim-time", "0.2", "--replay", str(tmp_path / "r.html"),
                   "--quiet")
    assert done.returncode == 0, done.stderr
    assert "listening" not in (done.stdout + done.stderr).lower()
    assert (tmp_path / "r.html").stat().st_size > 0


def test_config_prints_the_resolved_scenario_that_loads_back(tmp_path):
    from runner_drake.config import Scenario, load_scenario, with_overrides
    done = run_cli("config", "--set", "cpg.coupling_lambda=5", "--set", "reflex.crouch.depth=0.05")
    assert done.returncode == 0, done.stderr
    assert "coupling_lambda: 5.0  # lambda of Eq. 7" in done.stdout
    assert "time_step: 0.002  # discrete plant step (s)" in done.stdout
    path = tmp_path / "resolved.yaml"
    path.write_text(done.stdout)
    assert load_scenario(path) == with_overrides(
        Scenario(), **{"cpg.coupling_lambda": 5.0, "reflex.crouch.depth": 0.05})



def _documented_summary_keys() -> set[str]:
    """The keys in the first column of docs/USAGE.md's "Summary keys" table."""
    import re
    text = (Path(__file__).parents[1] / "docs" / "USAGE.md").read_text()
    table = text.split("## Summary keys", 1)[1].split("\n## ", 1)[0]
    keys = set()
    for line in table.splitlines():
        if line.startswith("| `"):
            keys.update(re.findall(r"`([a-z_0-9]+)`", line.split("|")[1]))
    return keys


def test_every_summary_key_is_documented_and_the_headline_gives_units(tmp_path, capsys):
    """One name per quantity, each in the documented schema; the terminal
    headline prints each value with its unit."""
    from runner_drake.cli.tables import PUSH_HEADLINE, TROT_HEADLINE, UNITS
    documented = _documented_summary_keys()
    summaries = []
    for argv in (["trot", "--sim-time", "1.0"], ["push", "--sim-time", "3.0"]):
        path = tmp_path / f"{argv[0]}.json"
        assert main([*argv, "--json", str(path), "--quiet"]) == 0
        summaries.append(json.loads(path.read_text()))
    for summary in summaries:
        assert set(summary) - {"replay"} <= documented, set(summary) - documented
    assert "max_filtered_lateral_acc" not in documented | set(summaries[0])
    assert not any(k.startswith("steady_") for k in summaries[1])
    assert set(PUSH_HEADLINE) | set(TROT_HEADLINE) <= set(UNITS)
    capsys.readouterr()
    assert main(["push", "--sim-time", "3.0", "--quiet"]) == 0
    lines = {line.split()[0]: line.split(None, 1)[1] for line in
             capsys.readouterr().out.splitlines() if line.strip()}
    assert lines["push_force"] == "220 N"
    assert lines["push_start"] == "2.5 s"
    assert lines["peak_filtered_lateral_acc"].endswith(" m/s^2")
    assert lines["roll_deg"].startswith("[") and lines["roll_deg"].endswith("] deg")
    assert lines["fall_time"] == "-"
