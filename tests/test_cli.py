"""The runner-drake command line."""

import json
import subprocess
import sys

import pytest

from runner_drake.cli import main


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "runner_drake.cli", *args],
                          capture_output=True, text=True, timeout=300)


def test_trot_json_summary(tmp_path):
    path = tmp_path / "trot.json"
    assert main(["trot", "--sim-time", "1.0", "--json", str(path), "--quiet"]) == 0
    summary = json.loads(path.read_text())
    for key in ("fell", "fall_time", "sim_time", "wall_time", "real_time_factor",
                "gait_frequency_hz", "forward_speed", "max_filtered_lateral_acc",
                "roll_deg", "pitch_deg", "yaw_drift_deg"):
        assert key in summary
    assert summary["sim_time"] == pytest.approx(1.0)


@pytest.mark.parametrize("args,message", [
    (["trot", "--sim-time", "-2"], "must be a finite number > 0"),
    (["trot", "--sim-time", "nan"], "must be a finite number > 0"),
    (["trot", "--bogus"], "unrecognized arguments: --bogus"),
    (["trot", "--set", "cpg.duty_ratio=1.5"], "cpg.duty_ratio = 1.5 is out of range"),
    (["trot", "--set", "cpg.nope=1"], "unknown key 'cpg.nope'"),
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
])
def test_bad_arguments_exit_2_with_a_message(args, message):
    r = run_cli(*args)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr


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
    import json
    import subprocess
    import sys
    out = tmp_path / "bench.json"
    done = subprocess.run([sys.executable, "-m", "runner_drake.cli", "bench", "--repeats", "1",
                           "--sim-time", "0.4", "--json", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    result = json.loads(out.read_text())
    for key in ("trot_rtf", "push_rtf", "plant_only_rtf", "overhead_ratio", "time_step",
                "contact_approximation", "controller_period"):
        assert key in result
    assert result["plant_only_rtf"] > 0 and result["overhead_ratio"] > 0
    # The floor: the diagram with a controller that does no work (fused).
    assert result["implementation"] == "fused"
    assert result["idle_controller_overhead_ratio"] > 0
