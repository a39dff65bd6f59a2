"""Mutation testing of the controller's rules, as a measurement.

    python benchmarks/mutation.py [--json PATH] [--only PATTERN ...]
                                  [--tests FILE ...] [--jobs N] [--keep DIR]
    python benchmarks/mutation.py --named [NAME ...] [--json PATH]

runs mutmut over the rules (the paper's equations in the Hopf network, the
filter, the trigger, the amplitude calculators, the joint map, the LIPM and
the step planners, the roll-pitch-yaw of the IMU, and the metrics' and the
convergence study's verdicts) against the fast unit tests, and reports
``mutants``, ``killed``, ``survived``, ``timeout``, ``no_tests`` and
``score`` (killed / mutants), with every surviving mutant listed (its name,
function and diff).

mutmut works on a copy of the repository (in a temporary directory, or
``--keep DIR``, where ``mutmut browse`` can then show the results). It
mutates plain functions only, so the compiled rules are written as plain
functions and compiled by name (``runner_drake/core/compiled.py``); the
tests run with ``NUMBA_DISABLE_JIT=1``, so that every rule, compiled or
not, runs as the mutated Python. ``--only`` limits the run to mutants whose
names match a pattern (mutmut's, e.g. ``runner_drake.core.lipm.*``).

``--named`` runs the hand-written plausible bugs of ``NAMED`` instead (a
filter's order, a sign, a swapped constant, a verdict without one of its
conditions, ...), each alone on a copy, against the unit tests of the rule
it breaks: every one must be caught by those, not only by whole-run tests.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# The rules, by module: the functions (methods as ``Class.method``) that
# compute the controller's and the verdicts' numbers. Constructors, which
# only pass parameters and describe ports, and the summary's assembly
# (metrics.summarize, reflex_summary) are not among them.
RULES: dict[str, tuple[str, ...]] = {
    "runner_drake/core/cpg.py": (
        "coupling_matrix", "hopf_rates", "heun_hopf_steps", "hopf_derivatives",
        "network_derivatives", "HopfNetwork.drive", "HopfNetwork.derivatives",
        "HopfNetwork.heun"),
    "runner_drake/core/filter.py": (
        "butterworth_state_space", "discrete_butterworth", "filter_step", "LateralFilter.step"),
    "runner_drake/core/trigger.py": ("trigger_update", "ReflexTrigger.step"),
    "runner_drake/core/amplitudes.py": (
        "hip_amplitude", "speed_from_hip_amplitude", "adapted_mu", "knee_lift_drop",
        "min_knee_amplitude", "hip_update", "knee_update", "HipAmplitude.step",
        "KneeAmplitude.amplitude_for", "KneeAmplitude.step", "foot_lifts", "knee_amplitude_for",
        "knee_lift_amplitudes", "support_line_distances"),
    "runner_drake/core/joints.py": (
        "linkage_ratio", "limit_pd_force", "crouch_offsets", "joint_targets", "crouch_angles",
        "JointMap._desired", "JointMap.targets"),
    "runner_drake/core/lipm.py": (
        "lipm_frequency", "lipm_transition", "lipm_propagate", "capture_point",
        "tipping_impulse", "capturability_distance", "foot_reach"),
    "runner_drake/core/planner/base.py": (
        "lm_moving", "at_rest", "keep_lm_x", "StepPlanner.step", "StepPlanner.plan"),
    "runner_drake/core/planner/paper.py": (
        "PaperPlanner.swing_time_left", "PaperPlanner.step_for", "PaperPlanner.pendulum_state",
        "PaperPlanner.plan", "paper_commands", "lm_crossings", "lm_crossed",
        "paper_idle_step"),
    "runner_drake/core/planner/widen.py": ("brace_hold", "widen_plan",
                                           "improved_planner_step", "WidenPlanner.step"),
    "runner_drake/core/planner/crouch.py": ("crouch_drop",),
    "runner_drake/systems/sensing.py": ("_rpy_tuple", "imu_signals", "_imu_jit"),
    "runner_drake/metrics.py": ("_lowest_point", "torso_lowest_point", "fall_code",
                                "fall_check", "upward_zero_crossings",
                                "_band", "outcome", "recovery_verdict"),
    "runner_drake/experiments/convergence.py": ("compare",),
}

# The fast unit tests (about a minute with NUMBA_DISABLE_JIT=1): one module
# a block, none of them simulating the robot. The two Fig. 7 locking tests
# integrate the network for seconds (20 s each without numba) and are left
# out; the other network tests see the same coupling.
TESTS = [
    "tests/test_cpg.py", "tests/test_filter.py", "tests/test_reflex.py",
    "tests/test_amplitudes.py", "tests/test_joints.py", "tests/test_lipm.py",
    "tests/test_planner.py", "tests/test_sensing.py", "tests/test_metrics.py",
    "tests/test_convergence.py", "tests/test_zmp.py", "tests/test_core.py",
]
SLOW = [
    "tests/test_cpg.py::test_lm_oscillators_lock_to_their_hip_within_a_quarter_cycle",
    "tests/test_cpg.py::test_lm_locking_with_a_tight_tolerance_reproduces_fig7",
]

COPIED = ["runner_drake", "tests", "models", "pyproject.toml"]

# Plausible bugs, each by hand: (name, file, the text, its mutation, the unit
# tests of the rule it breaks). ``--named`` applies each alone to a copy
# and runs those tests.
NAMED = [
    ('Butterworth order 2 -> 1 (default)', 'runner_drake/config/sections.py',
     'lateral_filter_order: int = _param(2,',
     'lateral_filter_order: int = _param(1,',
     'tests/test_filter.py'),
    ('filter cut-off doubled (default)', 'runner_drake/config/sections.py',
     'lateral_filter_cutoff_hz: float = _param(1.67,',
     'lateral_filter_cutoff_hz: float = _param(3.34,',
     'tests/test_filter.py'),
    ('hip mu never back to mu0', 'runner_drake/core/amplitudes.py',
     'target = mu_stepping if active else mu0',
     'target = mu_stepping',
     'tests/test_amplitudes.py'),
    ('recovered without the attitude band', 'runner_drake/metrics.py',
     'return bool(upright_band and quiet), None',
     'return bool(quiet), None',
     'tests/test_metrics.py'),
    ('recovered = not fell', 'runner_drake/metrics.py',
     '    if fell or diverged or not ran_long_enough:\n        return False, None',
     '    return not fell, None\n'
     '    if fell or diverged or not ran_long_enough:\n        return False, None',
     'tests/test_metrics.py'),
    ('convergence ignores recovered', 'runner_drake/experiments/convergence.py',
     'for key in ("fell", "recovered", "diverged"):',
     'for key in ("fell", "diverged"):',
     'tests/test_convergence.py'),
    ('pitch sign flipped in roll-pitch-yaw', 'runner_drake/systems/sensing.py',
     'min(1.0, 2.0 * (w * y - z * x))',
     'min(1.0, -2.0 * (w * y - z * x))',
     'tests/test_sensing.py'),
    ('knee velocity target sign', 'runner_drake/core/joints.py',
     'v_knee = gain * dy[i] if swing else 0.0',
     'v_knee = -gain * dy[i] if swing else 0.0',
     'tests/test_joints.py'),
    ('knee position target sign', 'runner_drake/core/joints.py',
     'q_knee = gain * y[i] if swing else 0.0',
     'q_knee = -gain * y[i] if swing else 0.0',
     'tests/test_joints.py'),
    ('knee lift also at touchdowns (upward crossings)', 'runner_drake/core/amplitudes.py',
     'return previous_y > 0.0 and y <= 0.0',
     'return (previous_y > 0.0) != (y > 0.0)',
     'tests/test_amplitudes.py'),
    ('LM linkage ratios swapped', 'runner_drake/robots/runner.py',
     'FORE_LINKAGE_RATIO = 5.5\nHIND_LINKAGE_RATIO = 6.08',
     'FORE_LINKAGE_RATIO = 6.08\nHIND_LINKAGE_RATIO = 5.5',
     'tests/test_joints.py'),
    ('trigger persistence one tick longer', 'runner_drake/core/trigger.py',
     'abs(raw_time) >= p.raw_acc_time - 1e-12',
     'abs(raw_time) >= p.raw_acc_time + p.period - 1e-12',
     'tests/test_reflex.py'),
]


def module_name(path: str) -> str:
    return path[:-3].replace("/", ".")


def mutant_patterns(rules=RULES) -> list[str]:
    """mutmut's names for the rules' mutants: ``module.x_function__mutmut_N``
    for a function, ``module.xǁClassǁmethod__mutmut_N`` for a method."""
    patterns = []
    for path, functions in rules.items():
        module = module_name(path)
        for name in functions:
            if "." in name:
                cls, method = name.split(".")
                patterns.append(f"{module}.xǁ{cls}ǁ{method}__mutmut_*")
            else:
                patterns.append(f"{module}.x_{name}__mutmut_*")
    return patterns


def function_of(mutant: str) -> str:
    """``runner_drake.core.cpg.x_hopf_rates__mutmut_3`` -> ``core.cpg.hopf_rates``."""
    module, _, tail = mutant.rpartition(".")
    tail = re.sub(r"__mutmut_\d+$", "", tail)
    tail = tail[2:] if tail.startswith("x_") else tail.lstrip("x").replace("ǁ", ".").strip(".")
    return f"{module.removeprefix('runner_drake.')}.{tail}"


def rule_files(patterns) -> list[str]:
    """The rules' files that mutants matching ``patterns`` can come from."""
    return sorted(path for path in RULES
                  if any(p.startswith(module_name(path) + ".") or p == "*" for p in patterns))


def make_copy(work: Path, tests=TESTS, files=tuple(RULES)) -> None:
    """The repository's tracked sources and tests, without caches, and the
    mutmut configuration, in ``work``."""
    for name in COPIED:
        src = ROOT / name
        dst = work / name
        if src.is_dir():
            shutil.copytree(src, dst, ignore=shutil.ignore_patterns(
                "__pycache__", "*.pyc", "*.nbi", "*.nbc", ".pytest_cache"))
        else:
            shutil.copy2(src, dst)
    config = "\n".join([
        "", "[tool.mutmut]",
        'source_paths = ["runner_drake"]',
        "only_mutate = " + json.dumps(sorted(files)),
        'also_copy = ["models"]',
        "pytest_add_cli_args = " + json.dumps(
            ["-p", "no:cacheprovider", "-n", "0", *(f"--deselect={t}" for t in SLOW if t.split("::")[0] in tests)]),
        "pytest_add_cli_args_test_selection = " + json.dumps(list(tests)),
        "",
    ])
    with open(work / "pyproject.toml", "a") as f:
        f.write(config)


def run_mutmut(work: Path, *args: str, capture=True) -> subprocess.CompletedProcess:
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONDONTWRITEBYTECODE="1")
    return subprocess.run([sys.executable, "-m", "mutmut", *args], cwd=work, env=env,
                          text=True, capture_output=capture)


def statuses(work: Path) -> dict[str, str]:
    """Every mutant's status, from ``mutmut results --all true``."""
    out = run_mutmut(work, "results", "--all", "true").stdout
    result = {}
    for line in out.splitlines():
        name, sep, status = line.strip().rpartition(": ")
        if sep and name.startswith("runner_drake."):
            result[name] = status.strip()
    return result


# Prints {name: diff} for the mutant names on stdin, in one process (mutmut
# show costs a second a mutant).
_DIFFS = """
import json, sys
from mutmut.mutation.diff_apply import get_diff_for_mutant
out = {}
for name in sys.stdin.read().split():
    try:
        text = get_diff_for_mutant(name)
    except Exception as e:
        text = f"(no diff: {e})"
    out[name] = "\\n".join(ln for ln in text.splitlines() if ln.startswith(("+", "-"))
                           and not ln.startswith(("+++", "---")))
print(json.dumps(out))
"""


def diffs_of(work: Path, mutants: list[str]) -> dict[str, str]:
    """The source change of each mutant (its - and + lines)."""
    if not mutants:
        return {}
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONDONTWRITEBYTECODE="1")
    done = subprocess.run([sys.executable, "-c", _DIFFS], cwd=work, env=env, text=True,
                          input="\n".join(mutants), capture_output=True)
    if done.returncode != 0:
        return {m: f"(no diff: {done.stderr.strip().splitlines()[-1:]})" for m in mutants}
    return json.loads(done.stdout)


# Why a survivor survives, by the shape of its change: (pattern on the
# removed line, pattern on the added line, class, reason). The first match
# names it; a survivor no rule names is "not caught".
_KINDS = [
    (r"dtype=float|astype\(float\)", r"dtype=None|astype\(None\)|\(\s*[^()]*, \)|, \)",
     "equivalent", "the value is already a float array: the dtype changes nothing"),
    (r"[<>] 0\.5", r"[<>]= 0\.5|[<>] 1\.5",
     "equivalent", "a 0/1 flag compared with 0.5: either comparison reads it the same"),
    (r"= False\b", r"= None\b",
     "equivalent", "None is falsy, as False is"),
    (r"= math\.nan", r"= None",
     "equivalent", "numpy stores None in a float array as NaN"),
    (r"ALL if changed else MEMORY|MEMORY if what == KNEE_IDLE else ALL",
     r"or True|and False",
     "equivalent in results", "the block rewrites outputs that did not change"),
    (r"f\"|ConfigError\(", r".",
     "message", "an error message's text or its arguments"),
]
_BOUNDARY = [("<=", "<"), (">=", ">"), ("<", "<="), (">", ">=")]


def survivor_kind(diff: str) -> tuple[str, str]:
    """(class, reason) of a surviving mutant from its diff."""
    minus = " ".join(ln[1:] for ln in diff.splitlines() if ln.startswith("-"))
    plus = " ".join(ln[1:] for ln in diff.splitlines() if ln.startswith("+"))
    for removed, added, kind, reason in _KINDS:
        if re.search(removed, minus) and re.search(added, plus):
            return kind, reason
    for a, b in _BOUNDARY:
        if minus.replace(f" {a} ", f" {b} ", 1) == plus and f" {a} " in minus:
            return ("boundary", "a comparison at its threshold: the two differ only where the "
                    "signal equals the threshold exactly")
    return "not caught", "no unit test sees this change"


def summarise(status: dict[str, str], selected) -> dict:
    chosen = {k: v for k, v in status.items() if selected(k)}
    count = {s: sum(1 for v in chosen.values() if v == s) for s in set(chosen.values())}
    killed = count.get("killed", 0) + count.get("caught by type check", 0)
    mutants = len(chosen)
    by_function: dict[str, dict[str, int]] = {}
    for name, s in chosen.items():
        f = by_function.setdefault(function_of(name), {"mutants": 0, "killed": 0})
        f["mutants"] += 1
        f["killed"] += s in ("killed", "caught by type check")
    return dict(
        mutants=mutants, killed=killed, survived=count.get("survived", 0),
        timeout=count.get("timeout", 0), no_tests=count.get("no tests", 0),
        other={k: v for k, v in count.items()
               if k not in ("killed", "caught by type check", "survived", "timeout", "no tests")},
        score=round(killed / mutants, 4) if mutants else None,
        by_function=dict(sorted(by_function.items())),
    )


def run_named(names=None) -> list[dict]:
    """Each NAMED mutation (or those in ``names``) alone on a copy of the
    package, against the unit tests of its rule: caught or not, and the
    first failing test."""
    out = []
    for name, path, old, new, test in NAMED:
        if names and name not in names:
            continue
        with tempfile.TemporaryDirectory(prefix="runner-drake-named-") as d:
            work = Path(d)
            make_copy(work)
            f = work / path
            text = f.read_text()
            if text.count(old) != 1:
                raise SystemExit(f"mutation.py: {name!r}: its text is not in {path} once")
            f.write_text(text.replace(old, new))
            env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=str(work),
                       PYTHONDONTWRITEBYTECODE="1")
            done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-n", "0",
                                   "-p", "no:cacheprovider", test], cwd=work, env=env,
                                  capture_output=True, text=True)
            failed = [ln.split()[1] for ln in done.stdout.splitlines()
                      if ln.startswith("FAILED")]
            out.append(dict(name=name, file=path, tests=test, caught=done.returncode != 0,
                            failed=failed[0] if failed else None))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", metavar="PATH", help="write the report here")
    parser.add_argument("--only", nargs="+", metavar="PATTERN", help=(
        "run only the mutants whose names match (mutmut's names, e.g. "
        "'runner_drake.core.lipm.*'); default every rule's"))
    parser.add_argument("--tests", nargs="+", metavar="FILE", default=TESTS, help=(
        "the test modules run against the mutants (default the fast unit tests)"))
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                        help="mutants tested at once (default: the cores)")
    parser.add_argument("--named", nargs="*", metavar="NAME", help=(
        "instead of mutmut, apply each hand-written plausible bug (or those "
        "named) alone and run the unit tests of its rule"))
    parser.add_argument("--keep", metavar="DIR", help=(
        "work in DIR (made, must not exist) and keep it for mutmut browse"))
    args = parser.parse_args(argv)
    if args.named is not None:
        unknown = [n for n in args.named if n not in {m[0] for m in NAMED}]
        if unknown:
            parser.exit(2, f"mutation.py: --named: unknown {unknown}; known: "
                           f"{[m[0] for m in NAMED]}\n")
        named = run_named(args.named)
        for m in named:
            print(f"{'caught' if m['caught'] else 'NOT CAUGHT'}: {m['name']} ({m['failed']})")
        if args.json:
            Path(args.json).parent.mkdir(parents=True, exist_ok=True)
            Path(args.json).write_text(json.dumps(dict(named=named), indent=2) + "\n")
        return 0 if all(m["caught"] for m in named) else 1
    try:
        import mutmut
    except ImportError:
        parser.exit(2, "mutation.py: mutmut is not installed (pip install -e '.[test]')\n")

    if args.keep:
        work = Path(args.keep).resolve()
        if work.exists():
            parser.exit(2, f"mutation.py: --keep {work}: already exists\n")
        work.mkdir(parents=True)
        cleanup = None
    else:
        cleanup = tempfile.TemporaryDirectory(prefix="runner-drake-mutation-")
        work = Path(cleanup.name)
    patterns = args.only or mutant_patterns()
    try:
        make_copy(work, args.tests, rule_files(patterns) or sorted(RULES))
        t0 = time.perf_counter()
        run = run_mutmut(work, "run", "--max-children", str(args.jobs), *patterns, capture=False)
        wall = time.perf_counter() - t0
        status = statuses(work)
        import fnmatch

        def selected(name):
            return any(fnmatch.fnmatch(name, p) for p in patterns)

        report = summarise(status, selected)
        left = [name for name, s in sorted(status.items())
                if selected(name) and s not in ("killed", "caught by type check")]
        diffs = diffs_of(work, left)
        report["survivors"] = []
        for name in left:
            diff = diffs.get(name, "")
            kind, reason = survivor_kind(diff)
            report["survivors"].append(dict(name=name, function=function_of(name),
                                            status=status[name], kind=kind, reason=reason,
                                            diff=diff))
        kinds: dict[str, int] = {}
        for entry in report["survivors"]:
            kinds[entry["kind"]] = kinds.get(entry["kind"], 0) + 1
        report["survivor_kinds"] = kinds
        report.update(wall_time_s=round(wall, 1), patterns=patterns, tests=args.tests,
                      mutmut_exit=run.returncode)
        report["mutmut_version"] = getattr(mutmut, "__version__", None)
    finally:
        if cleanup is not None:
            cleanup.cleanup()
    head = {k: report[k] for k in ("mutants", "killed", "survived", "timeout", "no_tests",
                                   "score", "wall_time_s")}
    print(json.dumps(head, indent=2))
    for s in report["survivors"]:
        print(f"\n{s['status']} ({s['kind']}): {s['name']}\n{s['diff']}")
    print(json.dumps(report["survivor_kinds"]))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    return 0 if run.returncode == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
