"""runner-drake crosscheck: the tolerances, the verdict, and a small run of
the command on both engines; the batch commands on MuJoCo."""

import json
import subprocess
import sys

import pytest

pytest.importorskip("mujoco")

from runner_drake.experiments.crosscheck import RAISE, TOLERANCES, agree, holds


def test_agree_uses_the_larger_of_the_relative_and_the_absolute_tolerance():
    rel, absolute = TOLERANCES["limit_n"]
    small = 50.0                      # rel * 70 N < the absolute 20 N
    assert agree(small, small + absolute, "limit_n")
    assert not agree(small, small + absolute + 0.5, "limit_n")
    big = 1000.0
    assert agree(big, big * (1 - rel) + 1e-9, "limit_n")
    assert not agree(big, big * (1 - rel) - 1.0, "limit_n")
    # Symmetric, and None when a number is missing.
    assert agree(120.0, 100.0, "limit_n") == agree(100.0, 120.0, "limit_n")
    assert agree(None, 1.0, "limit_n") is None
    f = 1.65
    assert agree(f, f * 1.019, "gait_frequency_hz")
    assert not agree(f, f * 1.03, "gait_frequency_hz")


@pytest.mark.parametrize("limits,expected", [
    ({"none": 160, "paper": 165, "default": 605}, True),       # within a grid step
    ({"none": 160, "paper": 175, "default": 605}, False),      # paper raises it
    ({"none": 160, "paper": 120, "default": 190}, False),      # default not 1.25x
    ({"none": 160, "paper": 120, "default": RAISE * 160}, True),
    ({"none": 160, "paper": None, "default": 400}, None),
])
def test_the_verdict_on_one_engine(limits, expected):
    assert holds(limits, grid=10.0) is expected


def _cli(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "runner_drake.cli", *args],
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.xdist_group("crosscheck")
def test_crosscheck_runs_both_engines_and_writes_its_table(tmp_path):
    out = tmp_path / "cc"
    r = _cli("crosscheck", "--timings", "1", "--grid", "120", "--max-force", "120",
             "--trot-time", "4", "--no-rows", "--quiet", "--out", str(out), "--json",
             str(tmp_path / "cc.json"))
    assert r.returncode == 0, r.stderr
    result = json.loads((tmp_path / "cc.json").read_text())
    assert set(result["engines"]) == {"drake", "mujoco"}
    for engine, e in result["engines"].items():
        assert set(e["limits"]) == {"none", "paper", "default"}
        assert set(e["pushes"]) == {f"{c} {s}" for c in ("none", "paper", "default")
                                    for s in ("right", "left")}
        assert e["pushes"]["default right"] == "recovered", engine
        assert e["pushes"]["none right"] == "fell", engine
        assert 1.6 < e["trot"]["gait_frequency_hz"] < 1.7
        # The verdict is holds() of the engine's own robust limits.
        assert result["verdict_by_engine"][engine] == holds(
            {k: v["robust"] for k, v in e["limits"].items()}, result["grid_n"])
    assert len(result["pairs"]) == 4 + 6 + 6
    assert result["agree"] + result["differ"] == len(result["pairs"])
    for name in ("crosscheck.json", "crosscheck.csv", "crosscheck.png"):
        assert (out / name).stat().st_size > 0


def test_limit_runs_on_mujoco_on_local_processes():
    r = _cli("limit", "--set", "simulation.engine=mujoco", "--timings", "2",
             "--max-force", "240", "--quiet", "--json")
    assert r.returncode == 0, r.stderr
    result = json.loads(r.stdout)
    assert result["simulations"] > 10
    assert 220.0 <= result["max_force"] <= 245.0        # the default withstands 220 N


@pytest.mark.parametrize("args,field", [
    (["live", "--set", "simulation.engine=mujoco", "--sim-time", "1"], "simulation.engine"),
    (["diagram", "--set", "simulation.engine=mujoco"], "simulation.engine"),
    (["trot", "--set", "simulation.engine=mujoco", "--set",
      "simulation.implementation=diagram"], "simulation.implementation"),
    (["trot", "--set", "mujoco.impratio=5"], "mujoco section"),
])
def test_what_mujoco_cannot_do_exits_2_naming_the_field(args, field):
    r = _cli(*args, timeout=120)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert field in r.stderr
