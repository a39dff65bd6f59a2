"""How the core's per-tick rules are compiled.

Each rule is a plain Python function, compiled by numba under its own name
right after its definition::

    def hip_update(...):
        ...

    hip_update = compiled(hip_update)

rather than by a decorator, so that the rule's source is an ordinary
function: mutation testing (``benchmarks/mutation.py``) mutates plain
functions only, and runs the tests with ``NUMBA_DISABLE_JIT=1``, under which
``compiled`` returns the Python function itself. Compiled kernels are
cached in ``__pycache__`` (``cache=True``); a rule calls another through the
compiled name, as numba requires.
"""

from __future__ import annotations

import numba


def compiled(rule):
    """``rule`` compiled by numba in nopython mode, cached on disk."""
    return numba.njit(cache=True)(rule)
