"""A helper process of core/compiled.compile_side_by_side: reads one
pickled (module, qualified name, argument types) from stdin, compiles that
kernel for those types (which writes it into the kernel cache) and exits;
exit status 0 when it compiled."""

from __future__ import annotations

import importlib
import pickle
import sys


def main() -> int:
    module, qualname, types = pickle.loads(sys.stdin.buffer.read())
    kernel = importlib.import_module(module)
    for part in qualname.split("."):
        kernel = getattr(kernel, part)
    kernel.compile(tuple(types))
    return 0


if __name__ == "__main__":
    sys.exit(main())
