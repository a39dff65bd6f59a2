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
status 1.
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


def _queue() -> int:
    """Compiles the kernels sent on stdin until it closes and all are done;
    one that another process is compiling goes to the back of the queue
    (two runs starting together so compile different kernels first)."""
    import queue
    import threading
    import time
    items: queue.Queue = queue.Queue()

    def read():
        while True:
            try:
                items.put(pickle.load(sys.stdin.buffer))
            except (EOFError, pickle.UnpicklingError, OSError):
                items.put(None)
                return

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
    return status


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv == ["--queue"]:
        return _queue()
    if argv:
        print(f"compile_worker: unknown arguments {argv}", file=sys.stderr)
        return 2
    _compile(*pickle.loads(sys.stdin.buffer.read()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
