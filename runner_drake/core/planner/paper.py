"""The paper's step planner (Section IV): the LIPM capture step on the LM
oscillators, changed only at their zero crossings; reflex.paper says how
loaded legs take the LM signal and how stepping ends."""

from __future__ import annotations

import math

import numpy as np

from ...frames import FORWARD_AXIS, LATERAL_AXIS
from ..lipm import capture_point, lipm_propagate
from ..block import Output
from ..compiled import compiled
from .base import (BODY_DROP, PLAN_OFFSET, PLAN_STEP, PLAN_STEPS, PLANNER_LAYOUT as L,
                   StepPlanner, at_rest, keep_lm_x, lm_moving)
from .crouch import crouch_drop
from .widen import IMPROVED_PARAMS, brace_hold, improved_params


class PaperPlanner(StepPlanner):
    """Section IV-B: the alteration of the step length "should be executed"
    when "the joint rotative angle is 0", so a new amplitude is continuous.

    At each zero crossing of a leg's LM oscillator, while the reflex is
    active, the planner

    1. predicts the CoM at the swing's touchdown with the LIPM, Eq. 17:
       [x_g, xd_g](t_r) = T(t_r) [x_g0, xd_g0] + (I - T(t_r)) [x_ZMP, 0],
       with the Eq. 15 ZMP and t_r the swing time left (from the hip
       oscillator's phase; a stance leg plans for its next swing, t_sw / 2);
    2. takes the foothold at the capture point xi = x_g + xd_g / q, the
       standard LIPM rule (the paper names no rule): a support line at xi
       stops the pendulum, so each stepping foot lands A = xd_g(t_r) / q
       beside its nominal position;
    3. keeps the step in the push direction (condition i), limits it to the
       foot reach (Eq. 1 of the slide travel), and converts it to the slide
       amplitude x_L = A / ratio (5.5 fore, 6.08 hind). A push larger than
       one step can catch is caught over several steps.

    The pendulum (``reflex.paper.foothold``): ``lateral`` (the literal
    rule) takes x_g, xd_g and x_ZMP on the lateral axis; ``diagonal`` takes
    them along the horizontal normal of the stance diagonal, the plane the
    paper's pendulum swings in, and divides the capture offset by the
    normal's lateral component, the "coordinate transformation" to the
    lateral foothold (pendulum_state).

    How the legs take the step (``reflex.paper.stance``):

    * ``sweep`` (the literal rule): every leg's LM joint follows A x_lm of
      its oscillator, so the swing pair steps toward the push in phase with
      the trot and the loaded pair sweeps back at ground level.
    * ``hold`` (Section II-B: the lateral swing phase follows the
      longitudinal one "to prevent the legs in stance swing from receiving
      the laterally moving signal"): a loaded leg keeps the lateral foot offset f_0 it
      landed with; a swing leg moves from f_0 to A along its oscillator's
      half wave, f = f_0 + (A - f_0) (p - p_0) / (1 - p_0) with the swing
      progress p = (1 + x_lm / sqrt(mu0)) / 2 and p_0 its value when the
      move started (lift-off, or a new A in mid-swing, so the command stays
      continuous). In the joint map's terms (foot = offset + ratio X_L x_lm /
      sqrt(mu0)) that is offset = f_0 + (A - f_0) (1/2 - p_0) / (1 - p_0)
      and X_L = (A - f_0) / (2 ratio (1 - p_0)).

    How stepping ends (``reflex.paper.release``): once the reflex is idle a
    leg's A returns to 0 at its next zero crossing; with ``zero_crossing``
    the LM oscillators run on (``lm_keep_running``) until every leg is back
    at 0, with ``relax`` (the literal rule) they relax to rest at once
    (cpg.lm_rest_rate) and take the LM joints with them.

    The LM drive is a lead screw (``reflex.paper.lead_screw_gain``): the
    LM joints track that many times stiffer than the trot's in-plant PD
    (reflex.lm_drive: ``compliant`` runs the default strategy's drive
    instead).

    ``reflex.paper_additions`` adds the default strategy's changes, none of
    them the paper's, to measure what each would do for its stepping:
    ``crouch`` lowers the body by reflex.crouch while the planner steps
    (crouch.py); ``widen`` replaces the LIPM step by the widen strategy's
    foothold (a push-side leg steps out to widen.fraction of its reach, a
    far-side leg steps to 0), taken at the same zero crossings;
    ``plant_yield`` runs the brace strategy's leg holds and LM force limits
    (widen.brace_hold) on every tick.
    """

    strategy = "paper"

    def __init__(self, config, geometry, swing_time: float, period: float,
                 mu0: float = 1.0):
        self.strategy = config.strategy
        rules = self.rules = config.paper_rules
        self.keep_running = rules.release == "zero_crossing"
        self.hold = rules.stance == "hold"
        super().__init__(config, geometry, swing_time, period, mu0)
        adds = set(config.paper_additions)
        self.widen_foothold = "widen" in adds
        self.plant_yield = "plant_yield" in adds
        crouch = config.crouch
        #: paper_commands' and paper_idle_step's constants (PAPER_PARAMS,
        #: then the improved planners' for the brace holds: improved_params).
        self.params = np.concatenate([np.array([
            self.unit, float(self.hold), float(self.keep_running), self.gain_idle,
            self.gain_stepping, *self.ratio,
            crouch.depth if "crouch" in adds else 0.0, crouch.speed, crouch.rise_speed,
            period, float(self.plant_yield)]),
            improved_params(self, config, brace=self.plant_yield)])

    @staticmethod
    def stepping(m) -> bool:
        """Stepping, for the LM gain: the LM joints carry a step or an
        amplitude (lm_moving)."""
        return lm_moving(m)

    def swing_time_left(self, x_hip: float, y_hip: float) -> float:
        """Time to touchdown (s) from the hip oscillator's phase: in swing
        (y < 0) the phase atan2(y, x) runs from -pi to 0 at w_sw."""
        theta = math.atan2(y_hip, x_hip)
        if theta < 0.0:
            return -theta / self.w_sw
        return 0.0

    def step_for(self, com: float, vel: float, zmp: float, t_left: float,
                 direction: float, reach: float, gain: float = 1.0) -> tuple:
        """The capture step (m, signed, limited) and the unlimited offset (m)
        of the pendulum state; ``gain`` turns it into a lateral step."""
        x_td, xd_td = lipm_propagate(com, vel, zmp, t_left, self.q)
        offset = (capture_point(x_td, xd_td, self.q) - x_td) * gain
        step = direction * min(max(direction * offset, 0.0), reach)
        return step, offset

    def pendulum_state(self, inputs, y) -> tuple:
        """(CoG, CoG velocity, ZMP, lateral gain) of the pendulum the step
        is planned with. ``lateral`` reads them on the lateral axis (gain 1).
        ``diagonal`` reads them along the horizontal unit normal n of the
        stance diagonal (the line through the two stance feet, legs 1-3 or
        2-4 by the hip oscillators' y > 0), oriented to the robot's right,
        measured from the line; the gain 1 / (n . lateral) turns an offset
        along n into the lateral step that moves a foot by it along n. With
        no diagonal in stance (both pairs or none) it falls back to lateral.
        """
        lateral = (float(inputs.get("com_lateral")[0]),
                   float(inputs.get("com_lateral_velocity")[0]),
                   float(inputs.get("zmp_lateral")[0]), 1.0)
        if self.rules.foothold != "diagonal":
            return lateral
        stance = y[:4] > 0.0
        if stance[0] and stance[2] and not (stance[1] or stance[3]):
            a, b = 0, 2
        elif stance[1] and stance[3] and not (stance[0] or stance[2]):
            a, b = 1, 3
        else:
            return lateral
        feet = inputs.get("feet_position").reshape(4, 3)
        # Horizontal plane in (lateral, forward) coordinates.
        def horizontal(v3):
            return np.array([LATERAL_AXIS @ v3, FORWARD_AXIS @ v3])
        pa, pb = horizontal(feet[a]), horizontal(feet[b])
        u = (pb - pa) / np.linalg.norm(pb - pa)
        n = np.array([u[1], -u[0]])
        if n[0] < 0.0:
            n = -n
        com, vel = horizontal(inputs.get("com")), horizontal(inputs.get("com_velocity"))
        zmp = np.array([float(inputs.get("zmp_lateral")[0]),
                        float(inputs.get("zmp_forward")[0])])
        return (float(n @ (com - pa)), float(n @ vel), float(n @ (zmp - pa)),
                1.0 / max(n[0], 1e-3))

    def plan(self, s, inputs, active, direction, x, y) -> None:
        crossed = np.where(lm_crossings(s, np.ascontiguousarray(x, dtype=float)))[0]
        if len(crossed) and active:
            com, vel, zmp, gain = self.pendulum_state(inputs, y)
        steps = {}
        for i in crossed:
            if not active:
                steps[i] = 0.0
                continue
            t_left = self.swing_time_left(x[i], y[i])
            if t_left <= 0.0:
                t_left = self.swing_time / 2.0
            step, offset = self.step_for(com, vel, zmp, t_left, direction, self.reach[i],
                                         gain)
            if self.widen_foothold:
                # The widen strategy's foothold (paper_additions: widen).
                out = self.right[i] == direction
                step = direction * self.config.widen.fraction * self.reach[i] if out else 0.0
            steps[i] = step
            s[PLAN_OFFSET], s[PLAN_STEP] = offset, step
            s[PLAN_STEPS] += 1.0 if t_left < self.swing_time else 0.0
        stepping = np.zeros(4, dtype=np.bool_)
        new_steps = np.zeros(4)
        for i, value in steps.items():
            stepping[i], new_steps[i] = True, value
        if self.plant_yield:
            feet = np.ascontiguousarray(inputs.get("feet_lateral"), dtype=float)
            com_lateral = float(inputs.get("com_lateral")[0])
        else:
            feet, com_lateral = np.zeros(4), 0.0
        paper_commands(s, active, direction, np.ascontiguousarray(x, dtype=float),
                       np.ascontiguousarray(y, dtype=float), stepping, new_steps, feet,
                       com_lateral, self.params)


#: PaperPlanner.params: [1 / sqrt(mu0), stance hold (1) or sweep (0), the
#: zero-crossing release (1), the LM gain factor at rest and while stepping
#: (reflex.lm_drive), the linkage ratio of each leg (4), the crouch's depth
#: (m, 0 without paper_additions: crouch), speed and rise speed (m/s), the
#: controller period (s), the brace holds on (1: paper_additions:
#: plant_yield)], then the improved planners' constants (improved_params).
PAPER_PARAMS = ("unit", "hold", "keep_running", "gain_idle", "gain_stepping", "ratio",
                "crouch_depth", "crouch_speed", "crouch_rise_speed", "period",
                "plant_yield")
_UNIT, _HOLD_MODE, _KEEP, _GAIN_IDLE, _GAIN_STEP, _RATIO = range(6)
_C_DEPTH = _RATIO + 4
_C_SPEED, _C_RISE, _C_PERIOD, _YIELD_ON = _C_DEPTH + 1, _C_DEPTH + 2, _C_DEPTH + 3, _C_DEPTH + 4
#: Where the improved planners' constants start in PaperPlanner.params.
PAPER_IMPROVED = _YIELD_ON + 1
_IMP_RIGHT = len(IMPROVED_PARAMS)
_LIMIT = L.lm_force_limit.start
_SLIDE, _OFF, _PREV_X = L.slide_amplitude.start, L.foot_offset.start, L.prev_lm_x.start
_STEP, _HELD, _P0, _PREV_Y = (L.lm_step.start, L.lm_held.start, L.lm_progress0.start,
                              L.prev_hip_y.start)


def paper_commands(s, active, direction, x, y, has_step, step, feet_lateral, com_lateral, P):
    """The legs' LM commands from this tick's steps, in place on the memory
    ``s`` (the class docstring: ``hold`` or ``sweep``): ``has_step[i]`` when
    leg i's LM oscillator crossed zero this tick, with its new step A
    ``step[i]`` (m). Then the hip oscillators' y for the next tick, and the
    paper_additions: the brace holds and LM force limits (``direction`` the
    reflex's, ``feet_lateral`` (4) and ``com_lateral`` (m) read for them
    only) and the crouch."""
    if P[_HOLD_MODE] > 0.5:
        unit = P[_UNIT]
        for i in range(4):
            ratio = P[_RATIO + i]
            x_lm = x[4 + i] * unit
            p = min(max(0.5 * (1.0 + x_lm), 0.0), 1.0)
            foot = s[_OFF + i] + s[_SLIDE + i] * ratio * x_lm
            swing, was_swing = y[i] <= 0.0, s[_PREV_Y + i] <= 0.0
            if was_swing and not swing:                      # touchdown
                s[_HELD + i] = foot
                if not active and s[_STEP + i] == 0.0 and abs(foot) < 1e-3:
                    s[_HELD + i] = 0.0                       # back home
            elif swing and not was_swing:                    # lift-off
                s[_P0 + i] = p
            if has_step[i]:
                if swing:                                    # a new A in mid-swing
                    s[_HELD + i] = foot
                    s[_P0 + i] = p
                s[_STEP + i] = step[i]
            if swing:
                p0 = s[_P0 + i]
                if p0 < 0.95:
                    gap = s[_STEP + i] - s[_HELD + i]
                    s[_OFF + i] = s[_HELD + i] + gap * (0.5 - p0) / (1.0 - p0)
                    s[_SLIDE + i] = gap / (2.0 * (1.0 - p0)) / ratio
                else:
                    s[_OFF + i] = s[_STEP + i]
                    s[_SLIDE + i] = 0.0
            else:
                s[_OFF + i] = s[_HELD + i]
                s[_SLIDE + i] = 0.0
    else:
        for i in range(4):
            if has_step[i]:
                s[_SLIDE + i] = step[i] / P[_RATIO + i]
    for i in range(4):
        s[_PREV_Y + i] = y[i]
    if P[_YIELD_ON] > 0.5:
        Q = P[PAPER_IMPROVED:]
        swinging = np.empty(4, dtype=np.bool_)
        push_side = np.empty(4, dtype=np.bool_)
        for i in range(4):
            swinging[i] = y[i] < 0.0
            push_side[i] = Q[_IMP_RIGHT + i] == direction
        limit = brace_hold(s, active, direction, swinging, push_side, feet_lateral,
                           com_lateral, Q)
        for i in range(4):
            s[_LIMIT + i] = limit[i]
    if P[_C_DEPTH] > 0.0 or s[BODY_DROP] != 0.0:
        s[BODY_DROP] = crouch_drop(s[BODY_DROP], active, P[_C_DEPTH], P[_C_SPEED], P[_C_RISE],
                                   P[_C_PERIOD])


paper_commands = compiled(paper_commands)


def lm_crossings(s, x):
    """Which legs' LM oscillators (``x[4:8]``) changed sign since the
    planner's memory ``s`` last kept them (a zero is a sign of its own):
    PaperPlanner.plan's zero-crossing test."""
    crossed = np.zeros(4, dtype=np.bool_)
    for i in range(4):
        crossed[i] = np.sign(x[4 + i]) != np.sign(s[_PREV_X + i])
    return crossed


lm_crossings = compiled(lm_crossings)


def lm_crossed(s, x) -> bool:
    """Some leg's LM oscillator crossed zero (lm_crossings)."""
    return lm_crossings(s, x).any()


lm_crossed = compiled(lm_crossed)


def paper_idle_step(s, active, direction, x, y, feet_lateral, com_lateral, P) -> int:
    """StepPlanner.step of PaperPlanner on the memory ``s``, in place, for a
    tick whose plan needs no pendulum (the reflex idle, or active with no LM
    zero crossing: the Python tick takes the others), coded as widen.WHAT:
    1 (at rest, only the LM oscillators' zero-crossing memory moved) or 2 (a
    plan: every output may change). Idle, a leg whose oscillator crossed
    zero steps back to 0."""
    if not active and at_rest(s):
        code = 1
    else:
        crossed = lm_crossings(s, x) if not active else np.zeros(4, dtype=np.bool_)
        paper_commands(s, active, direction, x, y, crossed, np.zeros(4), feet_lateral,
                       com_lateral, P)
        code = 2
    keep_lm_x(s, x)
    return code


paper_idle_step = compiled(paper_idle_step)
