"""The ``runner-drake`` command line.

Exit codes: 0 for a finished simulation (a fall is a result, reported in the
summary), 2 for a bad argument or configuration (with a message naming it).
"""

from __future__ import annotations

import os
import sys

from ..config import ConfigError
from ..core.compiled import (jit_mode, on_background_compile, on_first_compile,
                             set_default_jit_mode)
from .parser import build_parser

COMPILING = ("runner-drake: compiling the controller's kernels, once per install "
             "(and after an edit of a rule); they are cached for the next runs")


COMPILING_BEHIND = ("runner-drake: compiling the controller's kernels in the background, "
                    "once per install (and after an edit of a rule); until they are ready "
                    "the rules run interpreted: the same numbers, more slowly")


def _say_compiling() -> None:
    print(COMPILING, file=sys.stderr, flush=True)


def _say_compiling_behind() -> None:
    print(COMPILING_BEHIND, file=sys.stderr, flush=True)

__all__ = ["build_parser", "main"]


#: The commands that run batches of simulations (or measure speed): their
#: kernels compile before the first run (core/compiled.jit_mode ``wait``)
#: rather than run interpreted meanwhile; the others start at once.
BATCH_COMMANDS = frozenset({"compare", "limit", "sweep", "map", "ablation", "crosscheck",
                            "robustness", "figures", "bench"})


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    on_first_compile(_say_compiling)
    on_background_compile(_say_compiling_behind)
    set_default_jit_mode("wait" if args.command in BATCH_COMMANDS else "tiered")
    try:
        jit_mode()                      # a bad RUNNER_DRAKE_JIT fails here
        return args.func(args)
    except ConfigError as e:
        parser.exit(2, f"runner-drake: error: {e}\n")
    except BrokenPipeError:
        # The reader closed the pipe (``runner-drake push | head -3``): end
        # quietly. stdout goes to devnull so the interpreter's final flush
        # cannot fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
