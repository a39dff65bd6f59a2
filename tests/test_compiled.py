"""Where compiled kernels are cached: each under the key of its own
dependency closure (core/compiled.py)."""

import importlib
import json
import os
import subprocess
import sys
import textwrap
import time
import types

import numba
import numpy as np
import pytest

from runner_drake.core import compiled as c

REPO = c.PACKAGE.parent


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """The kernels compiled in this test go to a fresh cache of their own."""
    monkeypatch.setattr(c, "CACHE_DIR", tmp_path)
    return tmp_path


#: Three kernels: a callee reading a constant, its caller, one beside them.
RULES = textwrap.dedent("""
    from runner_drake.core.compiled import compiled
    SCALE = 2.0
    UNUSED = 1
    def inner(x):
        return SCALE * x
    inner = compiled(inner)
    def outer(x):
        return inner(x) + 1.0
    outer = compiled(outer)
    def alone(x):
        return x - 1.0
    alone = compiled(alone)
""")


def _module(name, source):
    """A module made from ``source`` (its functions' globals are its own)."""
    module = types.ModuleType(name)
    exec(compile(textwrap.dedent(source), f"<{name}>", "exec"), vars(module))
    return module


def test_a_key_follows_the_rule_its_callees_and_its_constants(cache):
    base = RULES
    a = _module("rules_a", base)
    keys = {name: c.key_of(getattr(a, name)) for name in ("inner", "outer", "alone")}
    assert len(set(keys.values())) == 3
    # The same sources: the same keys, in another module object.
    same = _module("rules_a", base)
    assert {n: c.key_of(getattr(same, n)) for n in keys} == keys
    # A global no kernel reads, and the rule moved down its file: no change.
    moved = _module("rules_a", "\n\n\n" + base.replace("UNUSED = 1", "UNUSED = 5"))
    assert {n: c.key_of(getattr(moved, n)) for n in keys} == keys
    # A constant the callee reads: the callee and its caller, not the other.
    scaled = _module("rules_a", base.replace("SCALE = 2.0", "SCALE = 3.0"))
    changed = {n for n in keys if c.key_of(getattr(scaled, n)) != keys[n]}
    assert changed == {"inner", "outer"}
    # The callee's code: again the callee and its caller alone.
    edited = _module("rules_a", base.replace("return SCALE * x", "return SCALE * x * x"))
    assert {n for n in keys if c.key_of(getattr(edited, n)) != keys[n]} == {"inner", "outer"}
    # The caller's own code: the caller alone.
    caller = _module("rules_a", base.replace("inner(x) + 1.0", "inner(x) + 2.0"))
    assert {n for n in keys if c.key_of(getattr(caller, n)) != keys[n]} == {"outer"}
    assert scaled.outer(1.0) == 4.0 and edited.outer(2.0) == 9.0


def test_a_global_without_a_stable_value_has_no_key():
    m = _module("rules_b", """
        from runner_drake.core.compiled import compiled
        MISSING_LATER = None
        def f(x):
            return x + UNDEFINED
        f = compiled(f)
        def g(x):
            return x
        FUNCS = (g,)
        def h(x):
            return len(FUNCS)
        h = compiled(h)
    """)
    with pytest.raises(NameError, match="'UNDEFINED' is not defined"):
        c.key_of(m.f)
    with pytest.raises(TypeError, match="'FUNCS'"):
        c.key_of(m.h)


def test_every_kernel_of_the_package_has_a_key_that_reads_no_file(tmp_path):
    """The package's kernels (those the fused tick and the blocks call) all
    have keys, the same in another process under another hash seed: the key
    is the rule's code and values, not a file's bytes or a memory address."""
    script = textwrap.dedent("""
        import json, sys
        import runner_drake.systems.fused, runner_drake.metrics
        from numba.core.registry import CPUDispatcher
        from runner_drake.core.compiled import _KeyedCache, key_of
        keys = {}
        for name, module in list(sys.modules.items()):
            if name.startswith("runner_drake"):
                for value in vars(module).values():
                    if isinstance(value, CPUDispatcher) and isinstance(value._cache, _KeyedCache):
                        py = value.py_func
                        keys[py.__module__ + "." + py.__qualname__] = key_of(value)
        print(json.dumps(keys))
    """)
    runs = [json.loads(subprocess.run(
        [sys.executable, "-c", script], cwd=REPO, capture_output=True, text=True, check=True,
        env={"PYTHONHASHSEED": seed, "PATH": "/usr/bin:/bin", "PYTHONPATH": str(REPO),
             "HOME": str(tmp_path), "RUNNER_DRAKE_NUMBA_CACHE": str(tmp_path / "cache")}
    ).stdout) for seed in ("1", "2")]
    assert runs[0] == runs[1]
    assert len(runs[0]) > 50
    assert "runner_drake.systems.fused_tick.control_tick" in runs[0]
    assert "runner_drake.systems.fused_tick.sensing_tick" in runs[0]


CACHE_SCRIPT = """
import json, sys
sys.path.insert(0, sys.argv[1])
import rules, other
print(json.dumps({"value": rules.outer(2.0) + rules.alone(1.0),
                  "misses": {n: sum(getattr(rules, n).stats.cache_misses.values())
                             for n in ("inner", "outer", "alone")}}))
"""


def test_an_edit_recompiles_only_the_kernels_that_read_it(tmp_path):
    """Cold: every kernel compiles; warm: none; an edit of a module no kernel
    reads: none; an edit of one rule: that rule and its caller, not the
    rule beside them in the same file (numba's own cache would recompile
    the whole file's kernels)."""
    src = tmp_path / "src"
    src.mkdir()
    rules = RULES
    (src / "rules.py").write_text(rules)
    (src / "other.py").write_text('"""A module no kernel reads."""\n')
    env = {"PATH": "/usr/bin:/bin", "PYTHONPATH": str(REPO), "HOME": str(tmp_path),
           "RUNNER_DRAKE_NUMBA_CACHE": str(tmp_path / "cache"), "RUNNER_DRAKE_JIT": "wait"}

    def run():
        out = subprocess.run([sys.executable, "-c", CACHE_SCRIPT, str(src)], env=env,
                             capture_output=True, text=True, check=True).stdout
        return json.loads(out)

    cold = run()
    assert cold == {"value": 5.0, "misses": {"inner": 1, "outer": 1, "alone": 1}}
    assert run()["misses"] == {"inner": 0, "outer": 0, "alone": 0}
    (src / "other.py").write_text('"""A module no kernel reads, edited."""\nX = 1\n')
    (src / "rules.py").write_text("# a comment that moves every rule down\n\n" + rules)
    assert run()["misses"] == {"inner": 0, "outer": 0, "alone": 0}
    (src / "rules.py").write_text(rules.replace("return SCALE * x", "return 1.5 * SCALE * x"))
    edited = run()
    assert edited == {"value": 7.0, "misses": {"inner": 1, "outer": 1, "alone": 0}}


def test_compilation_is_timed_and_announced_once(cache):
    calls = []
    c.on_first_compile(lambda: calls.append("first"))
    before = c.compile_seconds()

    def fresh(a, b):
        return a * b + 0.5

    kernel = c.compiled(fresh)
    assert kernel(2.0, 3.0) == 6.5
    assert kernel(2, 3) == 6.5              # a second signature, a second compile
    assert calls == ["first"]
    assert c.compile_seconds() > before
    assert sorted(p.suffix for p in cache.iterdir()) == [".nbc", ".nbc", ".nbi"]


def test_the_cli_says_once_that_it_compiles(cache, capsys, monkeypatch):
    from runner_drake import cli
    monkeypatch.setattr(c._CLOCK, "callbacks", [])
    assert cli.main(["config"]) == 0
    capsys.readouterr()

    def scaled(a):
        return 3.0 * a + 0.25

    kernel = c.compiled(scaled)
    assert kernel(1.0) == 3.25 and kernel(2) == 6.25
    assert capsys.readouterr().err.count(cli.COMPILING) == 1


def test_a_run_s_compilation_is_left_out_of_its_real_time_factor(monkeypatch):
    import runner_drake.simulate as sim
    from runner_drake.config import Scenario, with_overrides
    seconds = iter([10.0, 10.05])        # 0.05 s compiled during the run
    monkeypatch.setattr(sim, "compile_seconds", lambda: next(seconds))
    summary = sim.simulate(with_overrides(Scenario(), **{"simulation.sim_time": 0.3})).summary
    assert summary["compile_time"] == pytest.approx(0.05)
    assert summary["real_time_factor"] == pytest.approx(
        summary["sim_time"] / (summary["wall_time"] - 0.05))


def test_compiling_leaves_numba_s_own_setting_alone(cache):
    before = numba.config.CACHE_DIR

    def add(a, b):
        return a + b

    assert c.compiled(add)(2, 3) == 5
    assert numba.config.CACHE_DIR == before


def test_a_slice_of_another_shape_is_refused_with_numba_s_plain_message(cache):
    """Kernels raise numba's generic message for a slice assignment of the
    wrong shape, which compiles no string formatting into them."""
    from numba.np import arrayobj
    assert arrayobj.raise_with_shape_context is c.plain_shape_mismatch

    def assign(a, b):
        a[0:3] = b
        return a

    kernel = c.compiled(assign)
    np.testing.assert_array_equal(kernel(np.zeros(4), np.ones(3)), [1.0, 1.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="^cannot assign slice from input of different size$"):
        kernel(np.zeros(4), np.ones(2))


#: Two kernels that call nothing of each other's, in a module a helper
#: process can import.
SIDE_RULES = textwrap.dedent("""
    from runner_drake.core.compiled import compiled
    def scale(x, k):
        return k * x
    scale = compiled(scale)
    def shift(x, d):
        return x + d
    shift = compiled(shift)
""")


@pytest.fixture
def side_rules(tmp_path, monkeypatch):
    """SIDE_RULES as an importable module whose kernels, here and in a
    helper process, go to one fresh cache."""
    src = tmp_path / "src"
    src.mkdir()
    name = f"side_rules_{tmp_path.name}"
    (src / f"{name}.py").write_text(SIDE_RULES)
    monkeypatch.syspath_prepend(str(src))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(src), str(REPO)]))
    monkeypatch.setenv("RUNNER_DRAKE_NUMBA_CACHE", str(tmp_path / "cache"))
    kernels = tmp_path / "cache" / "kernels"
    kernels.mkdir(parents=True)
    monkeypatch.setattr(c, "CACHE_DIR", kernels)
    return importlib.import_module(name)


def test_kernels_side_by_side_compile_in_a_helper_then_load_from_the_cache(side_rules,
                                                                            monkeypatch):
    """The last kernel compiles here, the other in a helper process, which
    leaves it in the cache: here it loads, never compiles; the wait counts as
    compile time. Once all are held nothing starts."""
    monkeypatch.setattr(os, "cpu_count", lambda: 2)     # one core for a helper
    x = np.arange(3.0)
    calls = [(side_rules.scale, (x, 2.0)), (side_rules.shift, (x, 1))]
    types = [c.argument_types(args) for _, args in calls]
    assert not side_rules.scale._cache.holds(types[0])
    before = c.compile_seconds()
    c.compile_side_by_side(calls)
    assert c.compile_seconds() > before
    assert types[1] in side_rules.shift.overloads            # compiled here
    assert not side_rules.scale.overloads                     # not here,
    assert side_rules.scale._cache.holds(types[0])            # by the helper
    np.testing.assert_array_equal(side_rules.scale(x, 2.0), [0.0, 2.0, 4.0])
    assert sum(side_rules.scale.stats.cache_hits.values()) == 1
    assert sum(side_rules.scale.stats.cache_misses.values()) == 0
    np.testing.assert_array_equal(side_rules.shift(x, 1), [1.0, 2.0, 3.0])

    def no_helper(*args, **kwargs):
        raise AssertionError("a helper started for kernels the cache holds")

    monkeypatch.setattr(subprocess, "Popen", no_helper)
    c.compile_side_by_side(calls)


def test_a_helper_that_fails_leaves_its_kernel_to_this_process(cache):
    """A kernel no helper can import (its module is not on a path): the
    helper fails, the kernel compiles here when called."""
    rules = _module("not_importable_rules", SIDE_RULES)
    x = np.arange(2.0)
    c.compile_side_by_side([(rules.scale, (x, 3.0)), (rules.shift, (x, 1.0))])
    assert not rules.scale.overloads
    np.testing.assert_array_equal(rules.scale(x, 3.0), [0.0, 3.0])
    assert sum(rules.scale.stats.cache_misses.values()) == 1


WAITER = """
import json, sys
import numpy as np
from runner_drake.core.compiled import compile_seconds
rules = __import__(sys.argv[1])
print("calling", flush=True)
rules.scale(np.arange(3.0), 2.0)
print(json.dumps([sum(rules.scale.stats.cache_hits.values()),
                  sum(rules.scale.stats.cache_misses.values()), compile_seconds()]))
"""


def test_a_process_waits_for_another_compiling_the_kernel_then_loads_it(side_rules):
    """While this process holds a kernel's compile lock, another that needs
    the kernel waits, then loads what this one compiled: one compilation
    for the two. The wait counts as the other's compile time."""
    key = c.key_of(side_rules.scale)
    assert c._lock(key) is False                   # free: taken at once
    proc = subprocess.Popen([sys.executable, "-c", WAITER, side_rules.__name__],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "calling"
        time.sleep(2.0)
        assert proc.poll() is None                 # waiting for the lock
        np.testing.assert_array_equal(side_rules.scale(np.arange(3.0), 2.0), [0.0, 2.0, 4.0])
        assert key not in c._HELD                  # released once saved
        out, _ = proc.communicate(timeout=120)
    finally:
        proc.kill()
    hits, misses, waited = json.loads(out)
    assert (hits, misses) == (1, 0)                # loaded, not compiled
    assert waited >= 0.5                           # of the 2 s this one held it


def test_a_failed_compilation_releases_its_lock(cache):
    def broken(x):
        return x + "text"

    kernel = c.compiled(broken)
    with pytest.raises(numba.core.errors.TypingError):
        kernel(1.0)
    assert c.key_of(kernel) not in c._HELD


def test_on_one_core_no_helper_starts(side_rules, monkeypatch):
    """With no core to spare the last kernel compiles here and the others
    are left to their first call."""
    monkeypatch.setattr(os, "cpu_count", lambda: 1)

    def no_helper(*args, **kwargs):
        raise AssertionError("a helper started on one core")

    monkeypatch.setattr(subprocess, "Popen", no_helper)
    x = np.arange(3.0)
    c.compile_side_by_side([(side_rules.scale, (x, 2.0)), (side_rules.shift, (x, 1))])
    assert c.argument_types((x, 1)) in side_rules.shift.overloads
    assert not side_rules.scale.overloads
    assert not side_rules.scale._cache.holds(c.argument_types((x, 2.0)))


# ----------------------------------------------------------------------
# jit_mode: interpreted first, compiled in the background.

def test_the_jit_mode_is_read_from_its_variable_and_a_bad_one_is_refused(monkeypatch, capsys):
    monkeypatch.setattr(c, "_DEFAULT_MODE", ["tiered"])
    monkeypatch.delenv(c.JIT_MODE_VARIABLE, raising=False)
    assert c.jit_mode() == "tiered"
    for mode in c.JIT_MODES:
        monkeypatch.setenv(c.JIT_MODE_VARIABLE, mode)
        assert c.jit_mode() == mode
    monkeypatch.setenv(c.JIT_MODE_VARIABLE, "fast")
    with pytest.raises(c.ConfigError, match="RUNNER_DRAKE_JIT='fast'.*tiered, wait, interpret"):
        c.jit_mode()
    from runner_drake import cli
    with pytest.raises(SystemExit) as exit_:
        cli.main(["trot", "--sim-time", "0.1"])
    assert exit_.value.code == 2
    assert "RUNNER_DRAKE_JIT='fast'" in capsys.readouterr().err


@pytest.mark.parametrize("command, mode", [("push", "tiered"), ("live", "tiered"),
                                           ("compare", "wait"), ("limit", "wait"),
                                           ("robustness", "wait"),
                                           ("bench", "wait")])
def test_batch_commands_compile_first_and_single_runs_start_at_once(command, mode,
                                                                    monkeypatch):
    """Without RUNNER_DRAKE_JIT a command's process takes the CLI's choice;
    with it, the variable's."""
    from runner_drake import cli
    monkeypatch.setattr(c, "_DEFAULT_MODE", ["tiered"])
    monkeypatch.delenv(c.JIT_MODE_VARIABLE, raising=False)
    build = cli.build_parser

    def parser_with_stub():
        parser = build()
        parser.set_defaults(func=lambda args: seen.append(c.jit_mode()) or 0)
        for action in parser._subparsers._group_actions:
            for sub in action.choices.values():
                sub.set_defaults(func=lambda args: seen.append(c.jit_mode()) or 0)
        return parser

    monkeypatch.setattr(cli, "build_parser", parser_with_stub)
    seen = []
    assert cli.main([command]) == 0
    monkeypatch.setenv(c.JIT_MODE_VARIABLE, "interpret")
    assert cli.main([command]) == 0
    assert seen == [mode, "interpret"]


def test_an_interpreted_kernel_runs_its_rule_and_its_callees_python_code(cache, monkeypatch):
    """interpreted(outer) calls interpreted(inner): nothing compiles, here or
    in the cache, and the numbers are the kernels'."""
    monkeypatch.setenv(c.JIT_MODE_VARIABLE, "interpret")
    rules = _module("rules_interpreted", RULES)
    fn = c.interpreted(rules.outer)
    assert fn is c.interpreted(rules.outer)
    assert fn.__globals__["inner"] is c.interpreted(rules.inner)
    assert fn(2.0) == 5.0
    assert rules.outer(2.0) == 5.0                     # through the dispatcher
    assert not rules.outer.overloads and not rules.inner.overloads
    assert not list(cache.iterdir())
    assert rules.outer.py_func.__globals__["inner"] is rules.inner   # the module's own


@pytest.fixture
def background(monkeypatch):
    """A fresh background compiler for this test, its queue closed and its
    process waited for at the end."""
    queue = c._Background()
    monkeypatch.setattr(c, "_BACKGROUND", queue)
    monkeypatch.setattr(c, "POLL_SECONDS", 0.0)
    monkeypatch.setenv(c.JIT_MODE_VARIABLE, "tiered")
    yield queue
    queue.close()
    if queue.proc is not None:
        queue.proc.wait(timeout=300)


def test_tiered_runs_a_kernel_interpreted_until_the_background_has_compiled_it(
        side_rules, background):
    """On an empty cache the first call is interpreted (nothing compiles in
    this process) and sends the kernel to the background process, which
    compiles it into the cache; a call after that loads it from there."""
    said = []
    c.on_background_compile(lambda: said.append(1))
    x = np.arange(3.0)
    before = c.compile_seconds()
    np.testing.assert_array_equal(side_rules.scale(x, 2.0), [0.0, 2.0, 4.0])
    np.testing.assert_array_equal(side_rules.scale(x, 2.0), [0.0, 2.0, 4.0])
    assert not side_rules.scale.overloads
    assert c.compile_seconds() == before
    assert said == [1]                                  # once
    assert background.proc is not None
    background.close()
    assert background.proc.wait(timeout=300) == 0
    types = c.argument_types((x, 2.0))
    assert side_rules.scale._cache.holds(types)
    np.testing.assert_array_equal(side_rules.scale(x, 2.0), [0.0, 2.0, 4.0])
    assert types in side_rules.scale.overloads          # loaded,
    assert sum(side_rules.scale.stats.cache_misses.values()) == 0   # not compiled here
    assert c.compile_seconds() == before
    assert said == [1]


def test_tiered_keeps_a_kernel_the_background_cannot_compile_interpreted(cache, background):
    """A kernel the background process cannot import: it exits 1, the calls
    go on interpreted with the right numbers, nothing compiles here."""
    rules = _module("rules_nowhere", SIDE_RULES)
    x = np.arange(2.0)
    np.testing.assert_array_equal(rules.shift(x, 1.0), [1.0, 2.0])
    background.close()
    assert background.proc.wait(timeout=300) == 1
    np.testing.assert_array_equal(rules.shift(x, 1.0), [1.0, 2.0])
    assert not rules.shift.overloads
    assert sum(rules.shift.stats.cache_misses.values()) == 0


def test_the_background_compiles_first_what_no_other_process_is_compiling(side_rules):
    """The queue [scale, shift] while this process holds scale's compile
    lock: the background process (alone: no helper on a spare core)
    compiles shift, then, once the lock is free, scale."""
    x = np.arange(3.0)
    scale_types, shift_types = c.argument_types((x, 2.0)), c.argument_types((x, 1))
    key = c.key_of(side_rules.scale)
    assert c._lock(key) is False
    import pickle
    proc = subprocess.Popen([sys.executable, "-m", "runner_drake.core.compile_worker",
                             "--queue", "--alone"], stdin=subprocess.PIPE)
    try:
        for kernel, types in ((side_rules.scale, scale_types), (side_rules.shift, shift_types)):
            proc.stdin.write(pickle.dumps((kernel.py_func.__module__,
                                           kernel.py_func.__qualname__, types)))
        proc.stdin.close()
        end = time.time() + 300
        while not side_rules.shift._cache.holds(shift_types) and time.time() < end:
            time.sleep(0.1)
        assert side_rules.shift._cache.holds(shift_types)
        assert not side_rules.scale._cache.holds(scale_types)
        assert proc.poll() is None                      # scale still to do
        assert c.lock_is_held(key) is False             # this process's own lock
    finally:
        c._unlock(key)
    assert proc.wait(timeout=300) == 0
    assert side_rules.scale._cache.holds(scale_types)


def test_once_the_run_has_ended_the_background_shares_its_kernels_with_the_spare_cores(
        side_rules, monkeypatch):
    """_share: one helper per spare core (never more than kernels less one),
    each sent every kernel; between them they compile all."""
    from runner_drake.core import compile_worker
    x = np.arange(3.0)
    received = [(k.py_func.__module__, k.py_func.__qualname__, c.argument_types(args))
                for k, args in ((side_rules.scale, (x, 2.0)), (side_rules.shift, (x, 1)))]
    monkeypatch.setattr(os, "cpu_count", lambda: 1)
    assert compile_worker._share(received) == []
    monkeypatch.setattr(os, "cpu_count", lambda: 8)
    assert compile_worker._share(received[:1]) == []
    helpers = compile_worker._share(received)
    assert len(helpers) == 1
    assert helpers[0].wait(timeout=300) == 0
    assert side_rules.scale._cache.holds(received[0][2])
    assert side_rules.shift._cache.holds(received[1][2])
