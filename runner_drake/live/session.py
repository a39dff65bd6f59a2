"""The live loop (:class:`LiveSession`): chunks of simulation paced to the
wall clock, the controls read between them, pushes armed and judged."""

from __future__ import annotations

import signal
import sys
import threading
import time

import numpy as np

from ..config import Scenario, with_overrides
from .controls import (Controls, PUSH_LEFT, PUSH_RIGHT, REFLEX, RESET, STOP,
                       STRATEGY_PREFIX, open_meshcat)
from .verdicts import (JUDGE_PERIOD, VERDICT_WAIT, _loggers, _side, felt_steps,
                       push_verdict, reflex_state)
from .meter import MAX_LAG, PushRecord, RealTimeMeter

#: Simulated time per chunk (s): one Meshcat frame (about 30 per second;
#: the robot is drawn every chunk).
CHUNK = 0.032
#: What the status label can say about the robot.
STATES = ("trotting", "pushed", "reflex active", "recovered", "not recovered", "fell")


class LiveSession:
    """One ``live`` run: the Meshcat page, the current diagram and simulator,
    the pushes, and the loop (:meth:`run`).

    ``sim_time`` (s) ends the run after that much simulated time (or at a
    fall); None runs until Stop or Ctrl-C. ``out`` prints one line.
    ``rate`` is the target real-time rate (1.0: real time)."""

    def __init__(self, scenario: Scenario, meshcat, *, sim_time: float | None = None,
                 out=None, rate: float = 1.0, clock=time.perf_counter, sleep=time.sleep):
        from ..config import STRATEGIES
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
        from ..scene import StatusLabel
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
        from ..simulate import acc_threshold
        from ..systems.diagram import build_diagram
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
        from ..scene import CAMERA_OFFSET, FollowCamera
        from ..simulate import make_simulator
        from ..visual import add_marker_objects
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
            from ..systems.push import push_direction_world
            from ..visual import push_arrow_pose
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
        from ..systems.push import push_direction_world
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
    if scenario.simulation.engine != "drake":
        from ..errors import ConfigError
        raise ConfigError(f"simulation.engine = {scenario.simulation.engine!r}: live runs "
                          "Drake's simulator, paced to real time (the engine is 'drake')")
    meshcat = open_meshcat(port)
    try:
        return LiveSession(scenario, meshcat, sim_time=sim_time, out=out).run()
    finally:
        sys.stdout.flush()
