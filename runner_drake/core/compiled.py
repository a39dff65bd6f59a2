"""How the core's per-tick rules are compiled.

Each rule is a plain Python function, compiled by numba under its own name
right after its definition::

    def hip_update(...):
        ...

    hip_update = compiled(hip_update)

rather than by a decorator, so that the rule's source is an ordinary
function: mutation testing (``benchmarks/mutation.py``) mutates plain
functions only, and runs the tests with ``NUMBA_DISABLE_JIT=1``, under which
``compiled`` returns the Python function itself. A rule calls another
through the compiled name, as numba requires.

Compiled kernels are cached on disk (:data:`CACHE_DIR`, under
``$XDG_CACHE_HOME`` or ``~/.cache``; ``RUNNER_DRAKE_NUMBA_CACHE`` overrides
the parent), each under its own key (:func:`kernel_key`): a hash of the
rule's own code and of everything it reads when numba compiles it, the
values of the globals it loads (layout indices and other constants) and the
keys of the kernels it calls, so of its whole dependency closure, and of
nothing else. An edit of a module no kernel reads (the CLI, the live
viewer, a docstring elsewhere) leaves every kernel's key and its cache as
they were; an edit of one rule changes its key and the keys of the kernels
that call it, which alone compile afresh. (Numba's own cache would check
the whole file of the function it compiled, so an edit of any rule in a
module would recompile all of its kernels, and it would not see an edit of
a callee in another module.) Cache entries unused for 30 days are removed.

A kernel called from Python that neither the process nor the cache holds
for the arguments' types runs as :func:`jit_mode` says: by default
interpreted (:func:`interpreted`, the same numbers) while a background
process compiles it into the cache.

Compilation is timed (:func:`compile_seconds`: numba's outermost compile
events, so a kernel compiled inside its caller's compilation counts once),
and :func:`on_first_compile` registers what to do when a process starts
compiling (the CLI says so once).
"""

from __future__ import annotations

import atexit
import dis
import hashlib
import os
import shutil
import sys
import time
import types
from pathlib import Path

import numba
import numpy as np
from numba.core import caching, event
from numba.core.extending import overload
from numba.core.registry import CPUDispatcher
from numba.np import arrayobj

from ..errors import ConfigError

#: The package's root: the kernels cached under :func:`kernel_key` live here.
PACKAGE = Path(__file__).resolve().parent.parent


def _cache_parent() -> Path:
    override = os.environ.get("RUNNER_DRAKE_NUMBA_CACHE")
    if override:
        return Path(override)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "runner-drake" / "numba"


#: Where the compiled kernels are kept, one index file and one data file per
#: kernel key and signature.
CACHE_DIR = _cache_parent() / "kernels"

#: The attribute of a compiled kernel that holds its key.
KEY = "_runner_drake_key"


def _global_names(code: types.CodeType):
    """The global names ``code`` (and the code objects nested in it) loads."""
    for ins in dis.get_instructions(code):
        if ins.opname in ("LOAD_GLOBAL", "LOAD_NAME"):
            yield ins.argval
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            yield from _global_names(const)


def _value_token(name: str, value) -> bytes:
    """What a rule's global ``name`` contributes to its key: for a kernel its
    key, for a constant its value (numba freezes globals at compile time),
    for a module or a type its name and, for a named tuple, its fields."""
    if isinstance(value, CPUDispatcher):
        if isinstance(value._cache, _KeyedCache):
            return f"kernel {key_of(value)}".encode()
        py = value.py_func             # a kernel not made by compiled()
        return f"kernel {py.__module__}.{py.__qualname__}:{_code_token(py.__code__)}".encode()
    if isinstance(value, types.ModuleType):
        return f"module {value.__name__}".encode()
    if isinstance(value, np.ndarray):
        return b"array " + str((value.dtype.str, value.shape)).encode() + value.tobytes()
    if isinstance(value, (bool, int, float, complex, str, bytes, type(None), tuple,
                          frozenset, np.generic)):
        token = f"const {type(value).__name__} {value!r}"
        if " at 0x" in token:
            raise TypeError(f"compiled(): global {name!r} holds objects without a "
                            "stable value (a tuple of functions?); it has no cache key")
        return token.encode()
    if isinstance(value, type):
        fields = getattr(value, "_fields", None)
        return f"type {value.__module__}.{value.__qualname__} {fields!r}".encode()
    if callable(value):            # numpy / math functions, numba intrinsics
        module = getattr(value, "__module__", None)
        return f"callable {module}.{getattr(value, '__qualname__', name)}".encode()
    raise TypeError(f"compiled(): global {name!r} ({type(value).__name__}) has no "
                    "cache key; a kernel may read constants, modules, types and "
                    "other kernels")


def _code_token(code: types.CodeType) -> str:
    """A hash of a code object's instructions and constants (not its line
    numbers: moving a rule within its file leaves its key)."""
    digest = hashlib.sha256(code.co_code)
    for const in code.co_consts:
        digest.update(b"\0")
        digest.update(_code_token(const).encode() if isinstance(const, types.CodeType)
                      else repr(const).encode())
    digest.update(repr((code.co_names, code.co_varnames, code.co_argcount,
                        code.co_kwonlyargcount, code.co_flags)).encode())
    return digest.hexdigest()


def kernel_key(rule) -> str:
    """The key of ``rule``'s compiled kernel (the module docstring): its
    code, its default arguments, the tokens of the globals it loads, and
    numba's and Python's versions. A global it loads that is not defined
    when it compiles is an error."""
    digest = hashlib.sha256()
    digest.update(f"{numba.__version__} {sys.version_info[:2]} "
                  f"{rule.__module__}.{rule.__qualname__}".encode())
    digest.update(_code_token(rule.__code__).encode())
    digest.update(repr(rule.__defaults__).encode())
    builtins = rule.__globals__.get("__builtins__", {})
    if isinstance(builtins, types.ModuleType):
        builtins = vars(builtins)
    for name in sorted(set(_global_names(rule.__code__))):
        if name in rule.__globals__:
            value = rule.__globals__[name]
        elif name in builtins:
            value = builtins[name]
        else:
            raise NameError(f"compiled({rule.__qualname__}): the global {name!r} is not "
                            "defined")
        digest.update(name.encode() + b"=" + _value_token(name, value) + b"\0")
    return digest.hexdigest()[:20]


class KernelKeyLocator(caching._CacheLocator):
    """Numba's cache locator for the package's kernels: every one in
    :data:`CACHE_DIR`, told apart and checked for freshness by its key."""

    def __init__(self, py_func, py_file):
        self._key = getattr(py_func, KEY)
        self._py_file = py_file

    def get_cache_path(self):
        return str(CACHE_DIR)

    def get_source_stamp(self):
        return self._key

    def get_disambiguator(self):
        return self._key

    @classmethod
    def from_function(cls, py_func, py_file):
        if getattr(py_func, KEY, None) is None:
            return None
        self = cls(py_func, py_file)
        try:
            self.ensure_cache_path()
        except OSError:
            return None
        return self


if KernelKeyLocator not in caching.CacheImpl._locator_classes:
    caching.CacheImpl._locator_classes.insert(0, KernelKeyLocator)


class _CompileClock(event.Listener):
    """Sums the wall time of numba's outermost compilations in this process
    and calls the registered callbacks at the first."""

    def __init__(self):
        self.depth = 0
        self.start = 0.0
        self.seconds = 0.0
        self.callbacks = []
        self.background_callbacks = []

    def announce(self):
        """Calls the registered callbacks (once: they are then dropped)."""
        callbacks, self.callbacks = self.callbacks, []
        for callback in callbacks:
            callback()

    def announce_background(self):
        """Calls the callbacks registered for the first kernel sent to the
        background (once)."""
        callbacks, self.background_callbacks = self.background_callbacks, []
        for callback in callbacks:
            callback()

    def on_start(self, ev):
        if self.depth == 0:
            self.announce()
            self.start = time.perf_counter()
        self.depth += 1

    def on_end(self, ev):
        # A failed compilation saves nothing: its lock goes now. (Numba's
        # Event.is_failed reads the other way round, True when no exception
        # came; the exception itself is what tells.)
        if getattr(ev, "_exc_details", None) is not None:
            kernel = ev.data["dispatcher"]
            if getattr(kernel, KEY, None) is not None:
                _unlock(getattr(kernel, KEY))
        self.depth -= 1
        if self.depth == 0:
            self.seconds += time.perf_counter() - self.start


_CLOCK = _CompileClock()
event.register("numba:compile", _CLOCK)


def compile_seconds() -> float:
    """Wall seconds this process has spent compiling kernels (s)."""
    return _CLOCK.seconds


def on_first_compile(callback) -> None:
    """Calls ``callback()`` once, when this process next starts compiling a
    kernel (never, if it compiles none)."""
    _CLOCK.callbacks.append(callback)


def on_background_compile(callback) -> None:
    """Calls ``callback()`` once, when this process first sends a kernel to be
    compiled in the background (:func:`jit_mode` ``tiered``)."""
    _CLOCK.background_callbacks.append(callback)


def _prune(directory: Path, max_age_days: float = 30.0) -> None:
    """Removes the cache files not used (read or written) for ``max_age_days``
    (the kernels of keys no source has any more), and beside the directory
    the cache directories named by a hash of the package's sources left as
    long, and the compile locks (``locks`` beside it) of as old kernels."""
    cutoff = time.time() - max_age_days * 86400
    try:
        locks = directory.parent / "locks"
        for path in [*directory.iterdir(), *(locks.iterdir() if locks.is_dir() else ())]:
            st = path.stat()
            if max(st.st_atime, st.st_mtime) < cutoff:
                path.unlink(missing_ok=True)
        for other in directory.parent.iterdir():
            # Only cache directories named by a 16-digit hex hash of the
            # package's sources: nothing else in the parent is touched.
            if (other != directory and other.is_dir() and len(other.name) == 16
                    and all(ch in "0123456789abcdef" for ch in other.name)
                    and other.stat().st_mtime < cutoff):
                shutil.rmtree(other, ignore_errors=True)
    except OSError:
        pass


try:
    CACHE_DIR.mkdir(parents=True, exist_ok=True)
    _prune(CACHE_DIR)
except OSError:
    pass


#: The compile locks this process holds: kernel key -> the open lock file.
_HELD: dict = {}


def _lock_path(key: str) -> Path:
    """The compile lock file of the kernel ``key`` (``locks`` beside the
    cache directory)."""
    return CACHE_DIR.parent / "locks" / f"{key}.lock"


def _lock(key: str) -> bool:
    """Takes the compile lock of the kernel ``key`` (a file in ``locks``
    beside the cache directory, held by one process at a time), waiting for
    another process that holds it; True if it had to wait (the wait counts
    in :func:`compile_seconds`). A lock this process holds already (a
    kernel compiled again for another signature inside its own compilation)
    is taken as it is."""
    if key in _HELD:
        return False
    try:
        import fcntl
        path = _lock_path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        handle = open(path, "a")
    except (ImportError, OSError):
        return False
    waited = False
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        waited = True
        if _CLOCK.depth == 0:           # outside a compilation, which counts it
            _CLOCK.announce()
        start = time.perf_counter()
        fcntl.flock(handle, fcntl.LOCK_EX)
        if _CLOCK.depth == 0:
            _CLOCK.seconds += time.perf_counter() - start
    except OSError:
        handle.close()
        return False
    _HELD[key] = handle
    return waited


def lock_is_held(key: str) -> bool:
    """Whether another process holds the compile lock of the kernel ``key``
    (it is compiling that kernel)."""
    if key in _HELD:
        return False
    try:
        import fcntl
        path = _lock_path(key)
        if not path.exists():
            return False
        with open(path, "a") as handle:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                return True
            fcntl.flock(handle, fcntl.LOCK_UN)
    except (ImportError, OSError):
        pass
    return False


def _unlock(key: str) -> None:
    handle = _HELD.pop(key, None)
    if handle is not None:
        handle.close()                  # closing the file releases its lock


class _KeyedCache:
    """A kernel's numba cache, made at the kernel's first compilation, when
    every global its rule loads is defined (a rule may call a kernel its
    module defines further down).

    Processes compiling at once share the work: a process that finds a
    kernel missing from the cache takes its compile lock (:func:`_lock`)
    before it compiles it, and releases it once the kernel is saved (or its
    compilation failed); another process that finds it missing meanwhile
    waits for the lock, then loads what the first saved. Two processes
    starting on an empty cache (a batch's workers, the test suite's, a
    helper of :func:`compile_side_by_side`) so compile each kernel once.
    Locks are taken in the order of the calls, callers before callees, and
    kernels call each other without cycles, so no two processes wait for
    each other."""

    def __init__(self, kernel):
        self._kernel = kernel
        self._cache = None

    def load_overload(self, sig, target_context):
        cache = self._function_cache()
        found = cache.load_overload(sig, target_context)
        if found is None and _lock(key_of(self._kernel)):
            found = cache.load_overload(sig, target_context)
            if found is not None:
                _unlock(key_of(self._kernel))
        return found

    def save_overload(self, sig, data):
        try:
            self._function_cache().save_overload(sig, data)
        finally:
            _unlock(key_of(self._kernel))

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._function_cache(), name)

    def _function_cache(self):
        if self._cache is None:
            key_of(self._kernel)
            self._cache = caching.FunctionCache(self._kernel.py_func)
        return self._cache

    def holds(self, signature) -> bool:
        """Whether the cache on disk holds the kernel for ``signature`` (a
        tuple of numba types), without loading it."""
        cache = self._function_cache()
        key = cache._index_key(signature, self._kernel.targetctx.codegen())
        return key in cache._cache_file._load_index()


def key_of(kernel) -> str:
    """The key of a kernel made by :func:`compiled` (:func:`kernel_key` of its
    rule), computed once."""
    key = getattr(kernel, KEY, None)
    if key is None:
        key = kernel_key(kernel.py_func)
        setattr(kernel.py_func, KEY, key)
        setattr(kernel, KEY, key)
    return key


def plain_shape_mismatch(src_shapes, index_shape):
    """The error an array slice assignment raises in a kernel when the
    shapes differ (its compiled overload below): numba's CPU target formats
    both shapes into the message, which compiles its string machinery
    (``str`` of integers, ``join``, f-strings) into every kernel that
    assigns a slice and, since numba links each callee's code into its
    caller and optimises the whole again, into every caller of one: 7 of the
    46 s that compiling the push's first 0.2 s took (docs/RESULTS.md, "First
    use"). This is numba's own generic target's message; numba documents
    the hook (``raise_with_shape_context``) as the one a target replaces to
    specialise the message."""
    raise NotImplementedError


@overload(plain_shape_mismatch)
def _plain_shape_mismatch_overload(src_shapes, index_shape):
    def impl(src_shapes, index_shape):
        raise ValueError("cannot assign slice from input of different size")
    return impl


if hasattr(arrayobj, "raise_with_shape_context"):
    arrayobj.raise_with_shape_context = plain_shape_mismatch


def compiled(rule):
    """``rule`` compiled by numba in nopython mode, cached in :data:`CACHE_DIR`
    under its :func:`kernel_key` (computed at its first compilation). Called
    from Python, a kernel the cache does not hold for the arguments' types
    runs as :func:`jit_mode` says (``tiered``: interpreted, while a
    background process compiles it)."""
    kernel = numba.njit(rule)
    if not numba.config.DISABLE_JIT:
        kernel._cache = _KeyedCache(kernel)
        kernel._compile_for_args = _Tiered(kernel, kernel._compile_for_args)
    return kernel


# ----------------------------------------------------------------------
# Interpreted first, compiled in the background.

#: The environment variable that chooses :func:`jit_mode`, and its values.
JIT_MODE_VARIABLE = "RUNNER_DRAKE_JIT"
JIT_MODES = ("tiered", "wait", "interpret")


def jit_mode() -> str:
    """How a kernel runs, called from Python, when neither this process nor
    the kernel cache holds it for the arguments' types (the environment
    variable ``RUNNER_DRAKE_JIT``):

    ``tiered`` (the default)
        interpreted (:func:`interpreted`: the rule's Python code, calling
        its callees' Python code) while one background process per run
        (``python -m runner_drake.core.compile_worker --queue``) compiles
        it into the cache; the calls after it is there run the
        compiled kernel. The process does not wait for it, and it goes on
        compiling after the run has ended, so the next run finds it.
    ``wait``
        compiled in this process before the call returns (the first run's
        ticks side by side, :func:`compile_side_by_side`).
    ``interpret``
        interpreted, and nothing compiled.

    The numbers are the same each way: the rules are written so that
    numba's code and the interpreter's do the same float operations in the
    same order (tests/test_interpreted.py runs pushes each way). Without
    the variable the mode is ``tiered``, or what :func:`set_default_jit_mode`
    chose (the CLI's batch commands: ``wait``)."""
    mode = os.environ.get(JIT_MODE_VARIABLE, "").strip() or _DEFAULT_MODE[0]
    if mode not in JIT_MODES:
        raise ConfigError(f"{JIT_MODE_VARIABLE}={mode!r}: expected one of "
                         f"{', '.join(JIT_MODES)}")
    return mode


#: The mode without RUNNER_DRAKE_JIT (one element, set_default_jit_mode's).
_DEFAULT_MODE = ["tiered"]


def set_default_jit_mode(mode: str) -> None:
    """The :func:`jit_mode` of this process (and of the workers it forks)
    when ``RUNNER_DRAKE_JIT`` is not set: ``wait`` for a batch of runs,
    which gains more from compiled kernels than it loses waiting for them
    (a cold ``runner-drake limit`` on MuJoCo: 57 s waiting, 81 s tiered;
    docs/RESULTS.md, "First use")."""
    if mode not in JIT_MODES:
        raise ConfigError(f"jit mode {mode!r}: expected one of {', '.join(JIT_MODES)}")
    _DEFAULT_MODE[0] = mode


def interpreted(kernel):
    """The Python function ``kernel`` (made by :func:`compiled`) runs as, the
    kernels it calls replaced by theirs: the rule's own code on the
    interpreter, no compilation anywhere below it. Made once a kernel, when
    first asked for (all its globals are then defined)."""
    fn = _INTERPRETED.get(kernel)
    if fn is None:
        py = kernel.py_func
        scope = dict(py.__globals__)
        fn = types.FunctionType(py.__code__, scope, py.__name__, py.__defaults__,
                                py.__closure__)
        fn.__qualname__, fn.__doc__ = py.__qualname__, py.__doc__
        _INTERPRETED[kernel] = fn
        for name in set(_global_names(py.__code__)):
            value = scope.get(name)
            if isinstance(value, CPUDispatcher) and isinstance(
                    getattr(value, "_cache", None), _KeyedCache):
                scope[name] = interpreted(value)
    return fn


_INTERPRETED: dict = {}

#: How often (s) a kernel running interpreted looks whether the cache holds
#: it yet.
POLL_SECONDS = 0.25


class _Tiered:
    """A kernel's ``_compile_for_args``, which numba's dispatcher calls from
    Python on a call whose argument types it has no compiled code for, and
    whose returned callable it then calls with the arguments: numba's
    (which compiles, or loads from the cache), or, as :func:`jit_mode` says,
    the kernel's :func:`interpreted` function."""

    def __init__(self, kernel, compile_for_args):
        self.kernel, self.compile_for_args = kernel, compile_for_args
        #: argument types -> the wall time (perf_counter) to look again
        #: whether the cache holds the kernel for them.
        self.pending = {}

    def __call__(self, *args, **kws):
        mode = jit_mode()
        if mode == "wait" or kws:
            return self.compile_for_args(*args, **kws)
        if mode == "interpret":
            return interpreted(self.kernel)
        key = tuple(self.kernel.typeof_pyval(a) for a in args)
        again = self.pending.get(key)
        now = time.perf_counter()
        if again is not None and now < again:
            return interpreted(self.kernel)
        try:
            held = key in self.kernel.overloads or self.kernel._cache.holds(key)
        except Exception:               # noqa: BLE001 - no usable cache: numba's way
            held = True
        if held:
            self.pending.pop(key, None)
            return self.compile_for_args(*args)
        if again is None and not _BACKGROUND.request(self.kernel, key):
            return self.compile_for_args(*args)
        self.pending[key] = now + POLL_SECONDS
        return interpreted(self.kernel)


def _helper_env() -> dict:
    """The environment of a compiling helper process: this one's, with the
    package found as this process finds it, and compiling in ``wait``."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(PACKAGE.parent), *filter(None, [os.environ.get("PYTHONPATH")])]))
    env[JIT_MODE_VARIABLE] = "wait"
    return env


class _Background:
    """The background process of the ``tiered`` mode (:func:`jit_mode`):
    started at the first kernel this process asks it for, it compiles the
    kernels it is sent, one after another, into the cache; it goes on when
    this process ends (stdin closed), and then exits."""

    def __init__(self):
        import threading
        self.proc = None
        self.asked = set()
        self.failed = False
        self.lock = threading.Lock()

    def request(self, kernel, types) -> bool:
        """Sends ``kernel`` for ``types`` to the background process (started
        at the first); False if it cannot go there (it then compiles here:
        the caller's to do)."""
        from numba.core.serialize import dumps   # numba's pickler: its types all go
        py = kernel.py_func
        item = (py.__module__, py.__qualname__, tuple(types))
        try:
            message = dumps(item)
        except Exception:               # noqa: BLE001 - a type numba cannot pickle
            return False
        with self.lock:                 # one process, each kernel sent once
            return self._send(item, message)

    def _send(self, item, message) -> bool:
        import subprocess
        if item in self.asked:
            return True
        if self.failed:
            return False
        self.asked.add(item)
        _CLOCK.announce_background()
        try:
            if self.proc is None:
                self.proc = subprocess.Popen(
                    [sys.executable, "-m", "runner_drake.core.compile_worker", "--queue"],
                    env=_helper_env(), stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL, start_new_session=True)
            self.proc.stdin.write(message)
            self.proc.stdin.flush()
        except OSError:
            self.failed = True          # the kernels go on interpreted
        return True

    def close(self) -> None:
        """Closes the queue (the process finishes it, then exits)."""
        if self.proc is not None and self.proc.stdin and not self.proc.stdin.closed:
            try:
                self.proc.stdin.close()
            except OSError:
                pass


_BACKGROUND = _Background()


def _close_background():
    _BACKGROUND.close()


def _fresh_background():
    """A forked process (a batch's worker) starts its own background process
    if it needs one, never writing into its parent's."""
    global _BACKGROUND
    _BACKGROUND = _Background()


atexit.register(_close_background)
os.register_at_fork(after_in_child=_fresh_background)


#: How long (s) :func:`compile_side_by_side` waits for a helper before it
#: stops it and leaves its kernel to this process.
HELPER_TIMEOUT = 600.0


def argument_types(args) -> tuple:
    """The numba types a kernel called with ``args`` from Python is compiled
    for (numba's own typing of call arguments)."""
    from numba.core.typing.typeof import Purpose, typeof
    return tuple(typeof(a, Purpose.argument) for a in args)


def _needs_compiling(kernel, types) -> bool:
    return (not numba.config.DISABLE_JIT and isinstance(kernel._cache, _KeyedCache)
            and tuple(types) not in kernel.overloads and not kernel._cache.holds(tuple(types)))


def needs_compiling(kernel, args) -> bool:
    """Whether calling ``kernel`` (made by :func:`compiled`) with ``args``
    would compile it: neither this process nor the cache holds it for their
    types."""
    return _needs_compiling(kernel, argument_types(args))


def compile_side_by_side(calls) -> None:
    """Compiles the kernels of ``calls`` (pairs of a kernel made by
    :func:`compiled` and the arguments it is about to be called with) that
    neither this process nor the cache holds for those arguments' types:
    the last of them here, the others at the same time in helper processes
    (``python -m runner_drake.core.compile_worker``, at most one a core
    beyond this one), which write them into the cache this process then
    loads them from. Kernels that call none of each other's code gain the
    most: a first run's two ticks (systems/fused_tick.py) compile in the
    time of the larger. The results are the same kernels: the cache holds
    what this process would have compiled. A helper that fails leaves its
    kernel to this process. The wait for the helpers counts in
    :func:`compile_seconds`. Only in :func:`jit_mode` ``wait``: in the
    others the calls run interpreted until the background process has
    compiled them."""
    import pickle
    import subprocess
    if jit_mode() != "wait":
        return                          # the calls themselves see to it
    todo = [(kernel, argument_types(args)) for kernel, args in calls]
    todo = [(kernel, types) for kernel, types in todo if _needs_compiling(kernel, types)]
    if not todo:
        return
    here = todo[-1]
    env = _helper_env()
    helpers = []
    try:
        for kernel, types in todo[:-1][:max(0, (os.cpu_count() or 1) - 1)]:
            py = kernel.py_func
            try:
                proc = subprocess.Popen(
                    [sys.executable, "-m", "runner_drake.core.compile_worker"], env=env,
                    stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL)
                helpers.append(proc)
                proc.stdin.write(pickle.dumps((py.__module__, py.__qualname__, types)))
                proc.stdin.close()
            except OSError:
                continue
        _CLOCK.announce()
        kernel, types = here
        kernel.compile(types)
        start = time.perf_counter()
        for proc in helpers:
            try:
                proc.wait(timeout=HELPER_TIMEOUT)
            except subprocess.TimeoutExpired:
                pass
        if helpers:
            _CLOCK.seconds += time.perf_counter() - start
    finally:
        for proc in helpers:            # stopped if this process stops waiting
            if proc.poll() is None:
                proc.kill()
                proc.wait()
