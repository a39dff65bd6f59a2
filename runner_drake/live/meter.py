"""The live loop's real-time meter: simulated, wall and work time per
chunk, for the trot and for each push (:class:`RealTimeMeter`)."""

from __future__ import annotations

from dataclasses import dataclass, field

#: How far behind the wall clock the loop may fall (s) before it stops
#: trying to catch up (a rebuild, a stall): the lag is then forgotten.
MAX_LAG = 0.25


@dataclass
class Window:
    """Simulated time, wall time and the simulation's own work time (s) of
    a stretch of the run."""
    sim: float = 0.0
    wall: float = 0.0
    work: float = 0.0
    lag: float = 0.0        # s, the most the simulation was behind the wall clock

    def add(self, sim: float, wall: float, work: float, lag: float = 0.0) -> None:
        self.sim += sim
        self.wall += wall
        self.work += work
        self.lag = max(self.lag, lag)

    def paced(self) -> float | None:
        """The achieved real-time factor: simulated over wall time."""
        return self.sim / self.wall if self.wall > 0 else None

    def headroom(self) -> float | None:
        """Simulated time over the time the simulation itself took (the
        factor it could run at unpaced)."""
        return self.sim / self.work if self.work > 0 else None


@dataclass
class PushRecord:
    """One push armed at run time and what became of it."""
    side: str
    magnitude: float        # N
    duration: float         # s
    start: float            # s, simulated
    direction_deg: float
    impulse: float | None = None          # N s, over the plant steps that felt it
    verdict: str | None = None            # recovered | fell | not recovered | ...
    window: Window = field(default_factory=Window)

    @property
    def end(self) -> float:
        return self.start + self.duration

    def describe(self) -> str:
        return (f"{self.magnitude:g} N {self.side} for {self.duration:g} s at "
                f"t = {self.start:.3f} s")


class RealTimeMeter:
    """The real-time factors of a live run: over trotting (no push being
    judged) and through each push (from its start to its verdict)."""

    def __init__(self):
        self.trot = Window()
        self.pushes: list[PushRecord] = []

    def add(self, sim, wall, work, push: PushRecord | None, lag: float = 0.0) -> None:
        (push.window if push is not None else self.trot).add(sim, wall, work, lag)

    def report(self, rate: float = 1.0) -> list[str]:
        """The lines printed on exit."""
        parts = [(f"trotting, {self.trot.sim:.1f} s simulated", self.trot)]
        parts += [(f"through the {p.describe()}", p.window) for p in self.pushes
                  if p.window.sim > 0]
        shown = [(what, w) for what, w in parts if w.sim > 0]
        if not shown:
            return ["live: real-time factor: nothing was simulated"]
        paced = ", ".join(f"{w.paced():.2f} ({what})" for what, w in shown)
        work = ", ".join(f"{w.headroom():.2f}x ({what.split(',')[0]})" for what, w in shown)
        lag = ", ".join(f"{w.lag:.3f} s ({what.split(',')[0]})" for what, w in shown)
        lines = [f"live: real-time factor {paced}",
                 f"live: the simulation's own work ran at {work} real time (headroom)",
                 f"live: most behind the wall clock: {lag}"]
        slow = [what for what, w in shown if w.paced() < 0.99 * rate or w.lag > MAX_LAG]
        if slow:
            lines.append("live: could not keep real time: " + "; ".join(slow))
        return lines
