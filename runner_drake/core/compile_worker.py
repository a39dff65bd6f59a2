"""A helper process of core/compiled.py. Reads pickled (module, qualified
name, argument types) from stdin and compiles each kernel for those types,
which writes it into the kernel cache.

``python -m runner_drake.core.compile_worker``: one kernel
(:func:`~runner_drake.core.compiled.compile_side_by_side`); exit status 0
when it compiled.

``python -m runner_drake.core.compile_worker --queue``: the kernels sent
until stdin closes, one after another (the ``tiered`` mode's background
process); a kernel another process is compiling waits at the back of the
queue, and a kernel that fails to compile is skipped and makes the exit
status 1. Once stdin closes (the run has ended) the kernels are shared
with one more such process per spare core (``--queue --alone``).
"""

from __future__ import annotations

import importlib
import pickle
import sys


def _compile(module, qualname, types) -> None:
    _kernel(module, qualname).compile(tuple(types))


def _busy(item) -> bool:
    """Whether another process holds the compile lock of the kernel of
    ``item`` (it is compiling it; this one would wait)."""
    from . import compiled
    kernel = _kernel(*item[:2])
    return compiled.lock_is_held(compiled.key_of(kernel))


def _kernel(module, qualname):
    kernel = importlib.import_module(module)
    for part in qualname.split("."):
        kernel = getattr(kernel, part)
    return kernel


def _share(received) -> list:
    """Helpers for the kernels ``received`` once the run has ended (stdin
    closed) and left its core free: one more ``--queue --alone`` process
    per spare core, each sent every kernel received. A helper passes over
    what the cache holds already and, by the locks, what another process is
    compiling, so the kernels left compile side by side."""
    import os
    import subprocess
    from numba.core.serialize import dumps
    helpers = []
    for _ in range(min(max(0, (os.cpu_count() or 1) - 1), len(received) - 1)):
        try:
            proc = subprocess.Popen([sys.executable, "-m", "runner_drake.core.compile_worker",
                                     "--queue", "--alone"], stdin=subprocess.PIPE,
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            for item in received:
                proc.stdin.write(dumps(item))
            proc.stdin.close()
        except OSError:
            break
        helpers.append(proc)
    return helpers


def _queue(alone: bool = False) -> int:
    """Compiles the kernels sent on stdin until it closes and all are done;
    one that another process is compiling goes to the back of the queue
    (two runs starting together so compile different kernels first). When
    stdin closes, unless ``alone``, the kernels are shared with helpers on
    the spare cores (:func:`_share`). Exit status 1 if any kernel failed
    (here or in a helper)."""
    import queue
    import threading
    import time
    items: queue.Queue = queue.Queue()
    helpers = []

    def read():
        received = []
        while True:
            try:
                item = pickle.load(sys.stdin.buffer)
            except (EOFError, pickle.UnpicklingError, OSError):
                if not alone and len(received) > 1:
                    helpers.extend(_share(received))
                items.put(None)
                return
            received.append(item)
            items.put(item)

    threading.Thread(target=read, daemon=True).start()
    status, todo, closed = 0, [], False
    while not closed or todo:
        try:
            item = items.get(timeout=0.05 if todo else None)
            if item is None:
                closed = True
            else:
                todo.append(item)
            continue
        except queue.Empty:
            pass
        item = todo.pop(0)
        try:
            if len(todo) and _busy(item):
                todo.append(item)
                time.sleep(0.05)
                continue
            _compile(*item)
        except Exception:               # noqa: BLE001 - that kernel stays interpreted
            status = 1
    for proc in helpers:
        status = max(status, 1 if proc.wait() else 0)
    return status


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv in (["--queue"], ["--queue", "--alone"]):
        return _queue(alone="--alone" in argv)
    if argv:
        print(f"compile_worker: unknown arguments {argv}", file=sys.stderr)
        return 2
    _compile(*pickle.loads(sys.stdin.buffer.read()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
