"""The progress bar of the commands: a tqdm bar on stderr, or nothing when
--quiet is given or stderr is not a terminal."""

from __future__ import annotations

import sys


class Progress:
    """A bar counting ``unit``; a context manager that closes it.

    ``reach(done, total=None)`` moves it to ``done`` (and a new ``total``):
    for callers that report how far they are (simulated seconds, rows of a
    sweep). ``add(n)`` moves it on by ``n``: for callers that report each
    finished simulation. A float ``total`` (seconds) is shown to 0.1.
    """

    def __init__(self, args, unit: str, total: float | None = None,
                 desc: str | None = None):
        self._bar = None
        if args.quiet or not sys.stderr.isatty():
            return
        from tqdm import tqdm
        # No monitor thread: a local pool forks its workers only from a
        # process with no thread but its main one (experiments/runs.py).
        tqdm.monitor_interval = 0
        fmt = None
        if isinstance(total, float):
            total = round(total, 3)
            fmt = f"{{l_bar}}{{bar}}| {{n:.1f}}/{{total:.1f}} {unit} [{{elapsed}}<{{remaining}}]"
        self._bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, bar_format=fmt)

    def reach(self, done, total=None) -> None:
        if self._bar is None:
            return
        if total is not None:
            self._bar.total = total
        self._bar.update(done - self._bar.n)

    def add(self, n=1) -> None:
        if self._bar is not None:
            self._bar.update(n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
