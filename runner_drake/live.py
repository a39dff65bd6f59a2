"""``runner-drake live``: the trotting robot in the browser, paced to real
time, pushed from Meshcat's control panel.

The simulation advances in short chunks (:data:`CHUNK` of simulated time,
one Meshcat frame each) with ``Simulator.AdvanceTo``; between chunks the
loop reads the controls, arms or ends a push, moves the camera, the CoM
ball, the push arrow and the status label, and sleeps until the wall clock
catches up with the simulated time. A push is armed at run time by setting
the LateralPush system's state (``LateralPush.apply``) at a chunk boundary
and cleared at the boundary that ends it, so the plant's steps from the
push's start to its end feel it and no Python runs per plant step.

Each push gets the project's verdict (metrics.recovery_verdict_at on the logs
from the push on): recovered once the push and the reflex are over and the
last ``simulation.recovery_window`` seconds are in the trot's attitude band
with a calm filtered acceleration; fell when the fall monitor says so.
Turning the reflex on or off and choosing a strategy build the matching
diagram (kept for later switches) and restart the robot from its start
pose, as Reset does.

Everything that happens is printed as one line (``live: ...``) on stdout:
the URL, the pushes, the reflex firing and releasing, the verdicts, resets,
and on exit the real-time factors (:class:`RealTimeMeter`).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import signal
import sys
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from .config import ConfigError, Scenario, with_overrides

#: Simulated time per chunk (s): one Meshcat frame (about 30 per second;
#: the robot is drawn every chunk).
CHUNK = 0.032
#: A push not judged this long after it ends (s) is reported as not recovered.
VERDICT_WAIT = 6.0
#: How far behind the wall clock the loop may fall (s) before it stops
#: trying to catch up (a rebuild, a stall): the lag is then forgotten.
MAX_LAG = 0.25
#: How often a push's verdict is tried once it can be given (s, simulated).
JUDGE_PERIOD = 0.1
#: The sliders' ranges: force (N) and duration (s).
FORCE_RANGE = (0.0, 600.0, 10.0)
DURATION_RANGE = (0.05, 1.0, 0.05)

PUSH_LEFT, PUSH_RIGHT = "Push left", "Push right"
REFLEX = "Reflex on/off"
RESET, STOP = "Reset", "Stop"
FORCE, DURATION = "Push force (N)", "Push duration (s)"
STRATEGY_PREFIX = "Strategy: "
#: What the status label can say about the robot.
STATES = ("trotting", "pushed", "reflex active", "recovered", "not recovered", "fell")


def check_port(port: int | None) -> None:
    """A port Meshcat can listen on: None (Meshcat picks one from 7000) or
    1024..65535."""
    if port is not None and not 1024 <= port <= 65535:
        raise ConfigError(f"--port {port}: choose a port in 1024..65535")


def open_meshcat(port: int | None):
    """A Meshcat server on localhost (``port`` or the first free one from
    7000); a port in use is a ConfigError naming it."""
    from pydrake.geometry import Meshcat, MeshcatParams
    check_port(port)
    params = MeshcatParams()
    if port is not None:
        params.port = port
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.WARNING)      # live prints its own URL line
    try:
        return Meshcat(params)
    except RuntimeError as e:
        raise ConfigError(f"--port {port}: Meshcat could not listen there (in use?): "
                          f"{str(e).splitlines()[0]}")
    finally:
        drake_log.setLevel(level)


class Controls:
    """The live buttons and sliders in Meshcat's control panel; ``poll``
    returns the buttons clicked since the last poll."""

    def __init__(self, meshcat, force: float, duration: float, strategies):
        self.meshcat = meshcat
        self.strategies = list(strategies)
        self.buttons = [(PUSH_LEFT, "ArrowLeft"), (PUSH_RIGHT, "ArrowRight"),
                        (REFLEX, ""), *[(STRATEGY_PREFIX + s, "") for s in self.strategies],
                        (RESET, ""), (STOP, "")]
        for name, key in self.buttons:
            meshcat.AddButton(name, key)
        meshcat.AddSlider(FORCE, *FORCE_RANGE[:2], FORCE_RANGE[2],
                          float(np.clip(force, *FORCE_RANGE[:2])))
        meshcat.AddSlider(DURATION, *DURATION_RANGE[:2], DURATION_RANGE[2],
                          float(np.clip(duration, *DURATION_RANGE[:2])))
        self._seen = {name: 0 for name, _ in self.buttons}

    def poll(self) -> list[str]:
        clicked = []
        for name, _ in self.buttons:
            n = self.meshcat.GetButtonClicks(name)
            if n > self._seen[name]:
                clicked.append(name)
            self._seen[name] = n
        return clicked

    def force(self) -> float:
        return float(self.meshcat.GetSliderValue(FORCE))

    def duration(self) -> float:
        return float(self.meshcat.GetSliderValue(DURATION))

    def delete(self) -> None:
        self.meshcat.DeleteAddedControls()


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


def _slice_logs(logs: dict, t0: float) -> dict:
    """The logs from time ``t0`` on."""
    out = {}
    for name, (t, data) in logs.items():
        keep = t >= t0 - 1e-9
        out[name] = (t[keep], data[..., keep])
    return out


def _side(direction_deg: float) -> str:
    """How the lines name a push direction: right (0 deg), left (180 deg)
    or the angle (0 = right, 90 = forward)."""
    d = direction_deg % 360.0
    if math.isclose(d, 0.0, abs_tol=1e-9) or math.isclose(d, 360.0, abs_tol=1e-9):
        return "right"
    if math.isclose(d, 180.0, abs_tol=1e-9):
        return "left"
    return f"{direction_deg:g} deg"


def felt_steps(start: float, end: float, h: float) -> int:
    """How many of the discrete plant's steps feel a force set at context
    time ``start`` and cleared at ``end``, both between two AdvanceTo
    calls: the steps at the times k h (as Drake computes the plant's sample
    times) with start <= k h < end. A step at ``start`` is computed after
    the force was set, a step at ``end`` after it was cleared (the step is
    the first update of the AdvanceTo that follows), and a step time a
    rounding past ``end`` (350 x 0.002 = 0.7000000000000001) is after it."""
    k = np.arange(math.floor(start / h) - 1, math.ceil(end / h) + 2)
    times = k * h
    return int(np.count_nonzero((times >= start) & (times < end)))


def push_verdict(built, logs, push: PushRecord, now: float):
    """(recovered, note) for ``push`` by the project's rule
    (metrics.recovery_verdict_at) on ``logs`` from the push on, judged at
    ``now`` (s); the robot has not fallen (the fall monitor says so)."""
    from .metrics import recovery_verdict_at
    scenario = built.scenario
    pushed = dataclasses.replace(scenario, push=dataclasses.replace(
        scenario.push, enabled=True, start=push.start, magnitude=push.magnitude,
        duration=push.duration, direction_deg=push.direction_deg))
    judged = dataclasses.replace(built, scenario=pushed)
    return recovery_verdict_at(judged, _slice_logs(logs, push.start), now)


def reflex_state(built, context):
    """The trigger's reflex_state now: [active, direction, on time (s), off
    time (s)] (see core/trigger.py); None when the diagram has no reflex."""
    ctrl = built.systems["controller"]
    cctx = ctrl.GetMyContextFromRoot(context)
    if built.state_log is not None and "reflex_state" in built.state_log[1]:
        state = ctrl.GetOutputPort("controller_state").Eval(cctx)
        return np.asarray(state[built.state_log[1]["reflex_state"]], float)
    if ctrl.HasOutputPort("reflex_state"):
        return np.asarray(ctrl.GetOutputPort("reflex_state").Eval(cctx), float)
    return None


def _loggers(built):
    loggers = list(built.loggers.values())
    if built.state_log is not None:
        loggers.append(built.state_log[0])
    return loggers


class LiveSession:
    """One ``live`` run: the Meshcat page, the current diagram and simulator,
    the pushes, and the loop (:meth:`run`).

    ``sim_time`` (s) ends the run after that much simulated time (or at a
    fall); None runs until Stop or Ctrl-C. ``out`` prints one line.
    ``rate`` is the target real-time rate (1.0: real time)."""

    def __init__(self, scenario: Scenario, meshcat, *, sim_time: float | None = None,
                 out=None, rate: float = 1.0, clock=time.perf_counter, sleep=time.sleep):
        from .config import STRATEGIES
        self.meshcat = meshcat
        self.scenario = scenario
        self.sim_time = sim_time
        self.out = out or (lambda line: print(line, flush=True))
        self.rate = rate
        self.clock, self.sleep = clock, sleep
        self.reflex_enabled = scenario.reflex.enabled
        self.strategy = scenario.reflex.strategy
        self.strategies = STRATEGIES
        self.meter = RealTimeMeter()
        self._built = {}
        self.push: PushRecord | None = None       # the push acting or being judged
        self.last_push: PushRecord | None = None
        self.state = "trotting"
        self.stopped = False
        self.controls = None
        self.simulator = None
        # The scenario's own push (push.enabled), armed once at push.start.
        self._scheduled = scenario.push.enabled
        self._log_start = 0.0
        from .scene import StatusLabel
        self.label = StatusLabel(meshcat, "/live/status")
        self.push_label = StatusLabel(meshcat, "/live/last_push", above=0.30)

    # --- the diagram ----------------------------------------------------
    def _scenario_now(self) -> Scenario:
        """The scenario with the current reflex setting and no timed push
        (pushes are armed by the loop)."""
        return with_overrides(self.scenario, **{
            "reflex.enabled": self.reflex_enabled, "reflex.strategy": self.strategy,
            "push.enabled": False})

    def _diagram(self):
        from .simulate import acc_threshold
        from .systems.diagram import build_diagram
        key = (self.reflex_enabled, self.strategy if self.reflex_enabled else None)
        if key not in self._built:
            if self._built:
                what = f"the {self.strategy} reflex" if self.reflex_enabled else "no reflex"
                self.out(f"live: building the diagram with {what} (once)")
            scenario = self._scenario_now()
            self._built[key] = build_diagram(scenario, acc_threshold=acc_threshold(scenario),
                                             meshcat=self.meshcat, meshcat_period=self._chunk())
        return self._built[key]

    def start(self) -> None:
        """(Re)starts the robot standing at its start pose in the diagram
        of the current reflex setting."""
        from .scene import CAMERA_OFFSET, FollowCamera
        from .simulate import make_simulator
        from .visual import add_marker_objects
        self.built = self._diagram()
        self.simulator = make_simulator(self.built)
        self.simulator.Initialize()
        self.context = self.simulator.get_mutable_context()
        plant = self.built.plant
        self.plant_context = plant.GetMyContextFromRoot(self.context)
        self.iq = plant.GetBodyByName("torso", self.built.model).floating_positions_start()
        self.push_system = self.built.systems["lateral_push"]
        self.monitor = self.built.systems["fall_monitor"]
        if self.push is not None and self.push.verdict is None:
            self.push.verdict = "not judged (reset)"
        self.push = None
        self.reflex_was_active = False
        self.reflex_released_at = None
        self._next_judge = 0.0
        self.state = "trotting"
        add_marker_objects(self.meshcat, "/live")
        self.meshcat.SetProperty("/live/push", "visible", False)
        p = self.torso()
        # A restart keeps the user's turn of the camera.
        offset = self.camera.offset if getattr(self, "camera", None) else CAMERA_OFFSET
        self.camera = FollowCamera(self.meshcat, height=p[2], offset=offset)
        self._log_start = 0.0
        self._prepare_labels()
        self._show()
        self._anchor()
        self._warm = False

    def _anchor(self) -> None:
        """Restarts the pacing: the wall clock now matches the sim time now."""
        self.wall0 = self.clock()
        self.sim0 = self.context.get_time()
        self.last_wall = self.wall0

    def torso(self) -> np.ndarray:
        """The torso origin (m, world)."""
        q = self.built.plant.GetPositions(self.plant_context)
        return q[self.iq + 4:self.iq + 7].copy()

    # --- what the page shows ---------------------------------------------
    def status_text(self, state: str | None = None) -> str:
        """The status label's text: the state (``state`` or the current
        one) and the reflex setting."""
        reflex = f"reflex: {self.strategy}" if self.reflex_enabled else "reflex: off"
        return f"{state or self.state} | {reflex}"

    def push_text(self) -> str:
        """The second label's text: the last push."""
        p = self.last_push
        if p is None:
            return "no push yet: Push left / Push right"
        return f"last push: {p.magnitude:g} N {p.side} for {p.duration:g} s"

    def _prepare_labels(self) -> None:
        """Draws the status label of every state, ahead of its use (a new
        label shows once the page has loaded its texture)."""
        self.label.prepare(self.status_text(state) for state in STATES)

    def _show(self) -> None:
        """Moves the camera, the CoM ball, the arrow and the label."""
        from pydrake.math import RigidTransform
        p = self.torso()
        self.camera.update(p)
        self.label.set(self.status_text())
        self.label.move(p)
        self.push_label.set(self.push_text())
        self.push_label.move(p)
        com = self.built.plant.CalcCenterOfMassPositionInWorld(self.plant_context,
                                                               [self.built.model])
        self.meshcat.SetTransform("/live/com", RigidTransform(com))
        if self.push is not None and self.context.get_time() < self.push.end - 1e-9:
            from .systems.push import push_direction_world
            from .visual import push_arrow_pose
            self.meshcat.SetTransform("/live/push", push_arrow_pose(
                p, push_direction_world(self.push.direction_deg)))

    def _set_state(self, state: str) -> None:
        self.state = state

    # --- pushes -------------------------------------------------------------
    def arm(self, side: str, magnitude: float, duration: float,
            direction_deg: float | None = None) -> None:
        """Starts a push now: ``magnitude`` (N) for ``duration`` (s, rounded
        to whole plant steps) towards ``side`` (right: direction 0 deg, left:
        180 deg; or ``direction_deg``, named ``side`` in the lines)."""
        from .systems.push import push_direction_world
        t = self.context.get_time()
        step = self.scenario.plant_config.time_step
        duration = max(step, round(duration / step) * step)
        if self.push is not None and t < self.push.end - 1e-9:
            self.out(f"live: push {side} ignored: the push at t = {self.push.start:.3f} s "
                     "is still acting")
            return
        if self.push is not None and self.push.verdict is None:
            self.push.verdict = "not judged (another push came)"
            self.out(f"live: the push at t = {self.push.start:.3f} s is not judged: "
                     "another push came first")
        direction = direction_deg if direction_deg is not None else (
            0.0 if side == "right" else 180.0)
        self._clear_logs()          # the verdict reads the logs from the push on
        push = PushRecord(side=side, magnitude=magnitude, duration=duration, start=t,
                          direction_deg=direction)
        self.push_system.apply(self.context, magnitude * push_direction_world(direction))
        self.push = self.last_push = push
        self.meter.pushes.append(push)
        self._set_state("pushed")
        self.meshcat.SetProperty("/live/push", "visible", True)
        self.out(f"live: push applied: {side}, {magnitude:g} N for {duration:g} s "
                 f"at t = {t:.3f} s")

    def _end_push(self) -> None:
        """Clears the force at the push's end and reports the impulse the
        plant's steps took (felt_steps)."""
        push = self.push
        self.push_system.apply(self.context, np.zeros(3))
        self.meshcat.SetProperty("/live/push", "visible", False)
        h = self.built.scenario.plant_config.time_step
        steps = felt_steps(push.start, push.end, h)
        push.impulse = push.magnitude * steps * h
        self.out(f"live: push ended at t = {push.end:.3f} s: the simulation applied "
                 f"{push.impulse:.1f} N s over {steps} plant steps ({push.magnitude:g} N x "
                 f"{push.duration:g} s = {push.magnitude * push.duration:.1f} N s)")

    def _log(self, name):
        log = self.built.loggers[name].FindLog(self.context)
        return log.sample_times().copy(), log.data().copy()

    def _judge(self) -> None:
        """The push's verdict once the project's rule can give one: the
        reflex released (or off) and the recovery window over since the
        push or the reflex ended; checked every JUDGE_PERIOD."""
        push = self.push
        now = self.context.get_time()
        window = self.built.scenario.simulation.recovery_window
        quiet_since = max(push.end, self.reflex_released_at or 0.0)
        if (push.verdict is not None or self.reflex_was_active
                or now < quiet_since + window - 1e-9 or now < self._next_judge - 1e-9):
            return
        self._next_judge = now + JUDGE_PERIOD
        recovered, note = push_verdict(self.built, self.built.logs(self.context), push, now)
        if recovered:
            push.verdict = "recovered"
            self._set_state("recovered")
            self.out(f"live: recovered at t = {now:.3f} s from the {push.describe()} "
                     "(upright, attitude in the trot's band and calm for "
                     f"{self.built.scenario.simulation.recovery_window:g} s)")
        elif now > push.end + VERDICT_WAIT:
            push.verdict = "not recovered"
            why = note or "upright, but the attitude or acceleration stayed outside the band"
            self._set_state("not recovered")
            self.out(f"live: not recovered by t = {now:.3f} s from the {push.describe()}: "
                     f"{why}")
        if push.verdict is not None:
            self.push = None
            self._clear_logs()

    def _clear_logs(self) -> None:
        for logger in _loggers(self.built):
            logger.FindMutableLog(self.context).Clear()
        self._log_start = self.context.get_time()

    # --- the loop -------------------------------------------------------------
    def _handle(self, clicked: list[str]) -> None:
        for name in clicked:
            if name == STOP:
                self.stopped = True
                self.out("live: stop")
                return
            if name == RESET:
                self.out(f"live: reset at t = {self.context.get_time():.3f} s: the robot "
                         "stands at its start pose")
                self.start()
            elif name == REFLEX:
                self.reflex_enabled = not self.reflex_enabled
                self.out(f"live: reflex {'on' if self.reflex_enabled else 'off'}; "
                         "the robot restarts from its start pose")
                self.start()
            elif name.startswith(STRATEGY_PREFIX):
                self.strategy = name[len(STRATEGY_PREFIX):]
                self.reflex_enabled = True
                self.out(f"live: strategy {self.strategy} (reflex on); the robot restarts "
                         "from its start pose")
                self.start()
            elif name in (PUSH_LEFT, PUSH_RIGHT):
                if self.state in ("fell", "diverged"):
                    self.out(f"live: the robot {'is down' if self.state == 'fell' else 'diverged'}"
                             ": press Reset")
                    continue
                self.arm("left" if name == PUSH_LEFT else "right",
                         self.controls.force(), self.controls.duration())

    def _chunk(self) -> float:
        """CHUNK rounded to a whole number of plant steps (s)."""
        step = self.scenario.plant_config.time_step
        return max(step, round(CHUNK / step) * step)

    def _scheduled_start(self) -> float:
        """The scenario's push.start (s) on a plant step."""
        step = self.scenario.plant_config.time_step
        return round(self.scenario.push.start / step) * step

    def _next_time(self) -> float:
        t = self.context.get_time()
        t1 = t + self._chunk()
        if self.push is not None and t < self.push.end - 1e-9:
            t1 = min(t1, self.push.end)
        if self._scheduled and t < self._scheduled_start() - 1e-9:
            t1 = min(t1, self._scheduled_start())
        if self.sim_time is not None:
            t1 = min(t1, self.sim_time)
        return t1

    def _advance(self) -> None:
        """One chunk: simulate, then the push, the reflex, the fall and the
        verdict, the page, and the pacing."""
        t0 = self.context.get_time()
        t1 = self._next_time()
        w0 = self.clock()
        try:
            self.simulator.AdvanceTo(t1)
        except RuntimeError as e:
            self.out(f"live: the simulation diverged at t = {self.context.get_time():.3f} s:"
                     f" {str(e).splitlines()[0]}; press Reset")
            self._set_state("diverged")
            return
        work = self.clock() - w0
        t = self.context.get_time()
        push = self.push
        if push is not None and push.impulse is None and t >= push.end - 1e-9:
            self._end_push()
        self._reflex_edges(t)
        fall = self.monitor.fall(self.context)
        if fall["time"] is not None:
            self._set_state("fell")
            self.meshcat.SetProperty("/live/push", "visible", False)
            self.push_system.apply(self.context, np.zeros(3))
            what = f" after the {push.describe()}" if push is not None else ""
            if push is not None:
                push.verdict = "fell"
                self.push = None
            self.out(f"live: fell at t = {fall['time']:.3f} s{what} ({fall['reason']}); "
                     "press Reset")
        elif self.push is not None:
            self._judge()
        elif t - self._log_start > 10.0:
            self._clear_logs()          # nothing to judge: keep the logs short
        if self._scheduled and t >= self._scheduled_start() - 1e-9 and self.state != "fell":
            self._scheduled = False
            p = self.scenario.push
            self.arm(_side(p.direction_deg), p.magnitude, p.duration, p.direction_deg)
        self._show()
        self._pace(t - t0, work, push)

    def _reflex_edges(self, t: float) -> None:
        """Reports the reflex firing and releasing, at the trigger's own
        times (within the chunk that ends at ``t``)."""
        state = reflex_state(self.built, self.context)
        if state is None:
            return
        active = bool(state[0] > 0.5)
        if active == self.reflex_was_active:
            return
        self.reflex_was_active = active
        when = state[2] if active else state[3]
        when = float(when) if np.isfinite(when) and when <= t + 1e-9 else t
        if active:
            self._set_state("reflex active")
            self.out(f"live: reflex fired at t = {when:.3f} s")
        else:
            self.reflex_released_at = when
            t = when
            if self.state == "reflex active":
                self._set_state("trotting")
            self.out(f"live: reflex released at t = {t:.3f} s")

    def _pace(self, sim: float, work: float, push) -> None:
        """Sleeps until the wall clock reaches the simulated time (at
        ``rate``); records the chunk in the meter."""
        if not self._warm:
            # The first chunk after a (re)start carries the simulator's
            # one-time work (about 0.1 s): it is neither paced nor metered.
            self._warm = True
            self._anchor()
            return
        due = self.wall0 + (self.context.get_time() - self.sim0) / self.rate
        now = self.clock()
        if now < due:
            self.sleep(due - now)
        elif now - due > MAX_LAG:
            self.wall0 += now - due - MAX_LAG          # forget the excess lag
        end = self.clock()
        self.meter.add(sim, end - self.last_wall, work, push, lag=max(0.0, now - due))
        self.last_wall = end

    def done(self) -> bool:
        if self.stopped:
            return True
        if self.sim_time is not None:
            if self.context.get_time() >= self.sim_time - 1e-9:
                self.out(f"live: reached --sim-time {self.sim_time:g} s")
                return True
            if self.state in ("fell", "diverged"):
                self.out("live: the run ends at the fall (--sim-time was given)")
                return True
        return False

    def _interrupt(self, signum, frame) -> None:
        """SIGINT: end the loop at the end of the chunk in flight (the next
        Ctrl-C raises KeyboardInterrupt at once)."""
        self.interrupted = True
        signal.signal(signal.SIGINT, signal.default_int_handler)

    def run(self) -> int:
        """The loop until Stop, Ctrl-C or ``sim_time``; prints the real-time
        report and returns the exit code (0).

        Ctrl-C does not raise into the loop: the handler sets ``interrupted``
        and the loop ends at the end of the chunk it is simulating, so the
        interrupt cannot land inside a callback the simulator runs, or inside
        the handling of another exception, wherever the main thread is when
        the signal arrives."""
        self.controls = Controls(self.meshcat, self.scenario.push.magnitude,
                                 self.scenario.push.duration, self.strategies)
        self.interrupted = False
        previous = None
        if threading.current_thread() is threading.main_thread():
            previous = signal.signal(signal.SIGINT, self._interrupt)
        try:
            self.start()
            self.out(f"live: open {self.meshcat.web_url()}/?tracked_camera=on "
                     "(the camera follows the robot; drag to turn it)")
            self.out(f"live: {self.status_text()}")
            while not self.interrupted and not self.done():
                self._handle(self.controls.poll())
                if self.stopped:
                    break
                if self.state in ("fell", "diverged"):
                    self.sleep(0.05)
                    self._anchor()
                    continue
                self._advance()
        except KeyboardInterrupt:
            self.interrupted = True
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
            self.controls.delete()
        if self.interrupted:
            self.out("live: interrupted (Ctrl-C)")
        for line in self.meter.report(self.rate):
            self.out(line)
        return 0


def run_live(scenario: Scenario, *, port: int | None = None,
             sim_time: float | None = None, out=None) -> int:
    """``runner-drake live``: a Meshcat server at ``port``, the session's
    loop; returns the exit code."""
    meshcat = open_meshcat(port)
    try:
        return LiveSession(scenario, meshcat, sim_time=sim_time, out=out).run()
    finally:
        sys.stdout.flush()
