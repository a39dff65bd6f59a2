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

Compiled kernels are cached on disk, in a directory named by a hash of the
package's sources (:data:`CACHE_DIR`, under ``$XDG_CACHE_HOME`` or
``~/.cache``; ``RUNNER_DRAKE_NUMBA_CACHE`` overrides the parent). Numba's own
cache checks only the file of the function it compiled, so a kernel that
calls a rule of another module would keep running the rule's old code after
an edit; with the hash, any edit of the package compiles afresh. Cache
directories of other sources unused for 30 days are removed.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import time
from pathlib import Path

import numba

#: The package's root: every .py under it goes into the hash.
PACKAGE = Path(__file__).resolve().parent.parent


def source_hash(root: Path = PACKAGE) -> str:
    """A hash of every .py file under ``root``, by relative path and content."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _cache_parent() -> Path:
    override = os.environ.get("RUNNER_DRAKE_NUMBA_CACHE")
    if override:
        return Path(override)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "runner-drake" / "numba"


#: Where this version of the sources keeps its compiled kernels.
CACHE_DIR = _cache_parent() / source_hash()


def _prune(keep: Path, max_age_days: float = 30.0) -> None:
    """Removes the other sources' cache directories unused for ``max_age_days``."""
    try:
        now = time.time()
        for other in keep.parent.iterdir():
            if other != keep and other.is_dir() and \
                    now - other.stat().st_mtime > max_age_days * 86400:
                shutil.rmtree(other, ignore_errors=True)
    except OSError:
        pass


try:
    CACHE_DIR.mkdir(parents=True, exist_ok=True)
    os.utime(CACHE_DIR)
    _prune(CACHE_DIR)
except OSError:
    pass


def compiled(rule):
    """``rule`` compiled by numba in nopython mode, cached in :data:`CACHE_DIR`."""
    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(CACHE_DIR)
    try:
        return numba.njit(cache=True)(rule)
    finally:
        numba.config.CACHE_DIR = previous
