"""Every script under benchmarks/ runs, in a tiny configuration, so none can
rot (the figures they measure are benchmarks, not tests)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


def run(script, *args, timeout=600):
    return subprocess.run([sys.executable, str(BENCHMARKS / script), *args],
                          capture_output=True, text=True, timeout=timeout)


def test_every_script_is_covered_here():
    assert {p.name for p in BENCHMARKS.glob("*.py")} == {
        "bench.py", "convergence.py", "engines.py", "estimator_accuracy.py", "first_use.py",
        "live_rtf.py", "mutation.py", "profile_push.py", "sweep_scaling.py"}


def test_engines_script(tmp_path):
    pytest.importorskip("mujoco")
    out = tmp_path / "engines.json"
    done = run("engines.py", "--quick", "--jobs", "1", "--json", str(out))
    assert done.returncode == 0, done.stderr
    result = json.loads(out.read_text())
    for engine in ("drake", "mujoco"):
        assert result[engine]["limit"]["simulations"] >= 4
        assert result[engine]["sweep"]["runs"] == 2
    assert result["drake_over_mujoco"]["sweep"] == pytest.approx(
        result["drake"]["sweep"]["wall_time"] / result["mujoco"]["sweep"]["wall_time"])


def test_first_use_script_on_the_warm_cache(tmp_path):
    """On the suite's own (warm) cache the 'cold' run compiles nothing: the
    script's plumbing, not the 100 s of a really cold cache."""
    from runner_drake.core.compiled import CACHE_DIR
    out = tmp_path / "first_use.json"
    done = run("first_use.py", "--repeats", "1", "--sim-time", "0.05", "--no-profile",
               "--cache", str(CACHE_DIR.parent), "--json", str(out))
    assert done.returncode == 0, done.stderr
    result = json.loads(out.read_text())
    (r,) = result["rounds"]
    for run_ in (r["cold"], r["warm"]):
        assert run_["wall"] > 0 and run_["said_compiling"] == (run_["compile_time"] > 0)
    assert r["warm"]["compile_time"] == 0.0
    assert result["cold_over_warm"]["median"] == pytest.approx(r["cold"]["wall"] / r["warm"]["wall"])


def test_estimator_accuracy_script(tmp_path):
    out = tmp_path / "accuracy.json"
    done = run("estimator_accuracy.py", "--sim-time", "1.0", "--set", "push.start=0.6",
               "--set", "push.duration=0.1", "--json", str(out))
    assert done.returncode == 0, done.stderr
    result = json.loads(out.read_text())
    assert set(result) == {"trot", "push", "push_window", "sensing"}
    assert result["trot"]["roll_deg"]["rms"] < 1.0
    assert "push:" in done.stdout


def test_profile_push_help_and_summary(tmp_path):
    done = run("profile_push.py", "--help")
    assert done.returncode == 0 and "py-spy record" in done.stdout
    raw = tmp_path / "push.txt"
    raw.write_text(
        "main;SapDriver::Step 60\n"
        "main;FusedController._update (runner_drake/systems/fused.py:190) 30\n"
        "main;VectorLogSink 10\n")
    done = run("profile_push.py", "--summarise", str(raw))
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert " 60.0%  plant step (SAP)" in lines
    assert " 30.0%  fused controller tick (FusedController._update)" in lines
    assert " 10.0%  logging" in lines


def test_bench_script(tmp_path):
    out = tmp_path / "bench.json"
    done = run("bench.py", "--repeats", "2", "--sim-time", "0.4", "--set", "push.start=0.2",
               "--json", str(out), "--quiet")
    assert done.returncode == 0, done.stderr
    result = json.loads(out.read_text())
    assert result["repeats"] == 2 and result["push_rtf"] > 0
    # Paired: the overhead ratio is the median of each round's own ratio.
    walls = result["wall_times"]
    ratios = sorted(p / q for p, q in zip(walls["push"], walls["plant_only"]))
    assert result["overhead_ratio"] == pytest.approx(sum(ratios) / 2)
    spread = result["spread"]["overhead_ratio"]
    assert spread == pytest.approx((ratios[1] - ratios[0]) / (sum(ratios) / 2))
    if "mujoco_wall_times" in result:             # the MuJoCo extra is installed
        mj = sorted(p / q for p, q in zip(walls["push"], result["mujoco_wall_times"]["push"]))
        assert result["mujoco_over_drake_push"] == pytest.approx(sum(mj) / 2)


def test_convergence_script_at_one_coarse_setting(tmp_path):
    out = tmp_path / "conv.json"
    done = run("convergence.py", "--time-steps", "0.005", "--approximations", "sap",
               "--jobs", "2", "--json", str(out))
    assert done.returncode == 0, done.stderr
    study = json.loads(out.read_text())
    (row,) = study["rows"].values()
    assert set(row["probes"]) == {"trot", "push_220N", "push_220N_no_reflex", "push_150N",
                                  "push_120N_left"}
    assert study["finest"] == "5ms/sap/mesh=urdf"
    assert "| 5ms/sap/mesh=urdf |" in done.stdout


def test_sweep_scaling_script_on_a_small_grid(tmp_path):
    out = tmp_path / "scaling.json"
    done = run("sweep_scaling.py", "--forces", "60", "--repeats", "1", "--json", str(out))
    assert done.returncode == 0, done.stderr
    result = json.loads(out.read_text())
    assert result["runs"] == 4 and result["jobs1_wall"] > 0    # 1 force x 2 phases x 2


def test_mutation_script_on_one_rule(tmp_path):
    """mutmut over Eq. 18's pendulum frequency q = sqrt(g / z) against its
    own test module: every mutant is killed and the report names the rule."""
    out = tmp_path / "mutation.json"
    done = run("mutation.py", "--only", "runner_drake.core.lipm.x_lipm_frequency__mutmut_*",
               "--tests", "tests/test_lipm.py", "--jobs", "1", "--json", str(out))
    assert done.returncode == 0, done.stderr[-2000:]
    report = json.loads(out.read_text())
    assert report["mutants"] >= 2
    assert report["killed"] == report["mutants"] and report["score"] == 1.0
    assert report["survivors"] == []
    assert set(report["by_function"]) == {"core.lipm.lipm_frequency"}


def test_live_rtf_script_without_a_browser(tmp_path):
    """runner-drake live paced to real time for 1.5 s with a push at 0.5 s:
    the script parses the command's real-time report."""
    out = tmp_path / "live.json"
    done = run("live_rtf.py", "--sim-time", "1.5", "--push-at", "0.5", "--json", str(out))
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(out.read_text())
    assert result["browser"] is False
    assert result["trot_rtf"] > 0 and result["push_rtf"] > 0
    assert "live: push applied: right, 220 N for 0.2 s at t = 0.500 s" in done.stdout


def test_a_named_mutation_is_caught_by_its_rules_unit_test(tmp_path):
    out = tmp_path / "named.json"
    done = run("mutation.py", "--named", "trigger persistence one tick longer",
               "--json", str(out))
    assert done.returncode == 0, done.stdout + done.stderr[-2000:]
    (m,) = json.loads(out.read_text())["named"]
    assert m["caught"] and m["failed"].startswith("tests/test_reflex.py::")
    bad = run("mutation.py", "--named", "no such bug")
    assert bad.returncode == 2 and "unknown" in bad.stderr
