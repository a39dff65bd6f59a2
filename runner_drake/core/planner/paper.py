"""The paper's step planner (Section IV): the LIPM capture step on the LM
oscillators, changed only at their zero crossings; reflex.paper says how
loaded legs take the LM signal and how stepping ends."""

from __future__ import annotations

import math

import numpy as np

from ...frames import FORWARD_AXIS, LATERAL_AXIS
from ..lipm import capture_point, lipm_propagate
from ..block import Output
from .base import PLAN_OFFSET, PLAN_STEP, PLAN_STEPS, PLANNER_LAYOUT as L, StepPlanner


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
    LM joints track that many times stiffer than the trot's in-plant PD.
    """

    strategy = "paper"

    def __init__(self, config, geometry, swing_time: float, period: float,
                 mu0: float = 1.0):
        self.strategy = config.strategy
        rules = self.rules = config.paper_rules
        self.keep_running = rules.release == "zero_crossing"
        self.hold = rules.stance == "hold"
        super().__init__(config, geometry, swing_time, period, mu0)
        gain = np.full(4, float(rules.lead_screw_gain))
        self.outputs["lm_gain"] = Output(4, lambda m: gain, "LM gain factor (lead screw)")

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
        crossed = np.where(np.sign(x[4:]) != np.sign(s[L.prev_lm_x]))[0]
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
            steps[i] = step
            s[PLAN_OFFSET], s[PLAN_STEP] = offset, step
            s[PLAN_STEPS] += 1.0 if t_left < self.swing_time else 0.0
        if self.hold:
            self._hold(s, active, x, y, steps)
        else:
            for i, step in steps.items():
                s[L.slide_amplitude][i] = step / self.ratio[i]
        s[L.prev_hip_y] = y[:4]

    def _hold(self, s, active, x, y, steps) -> None:
        """The stance hold's command per leg (the class docstring)."""
        amplitude, offset = s[L.slide_amplitude], s[L.foot_offset]
        target, held, p0 = s[L.lm_step], s[L.lm_held], s[L.lm_progress0]
        for i in range(4):
            x_lm = x[4 + i] * self.unit
            p = min(max(0.5 * (1.0 + x_lm), 0.0), 1.0)
            foot = offset[i] + amplitude[i] * self.ratio[i] * x_lm
            swing, was_swing = y[i] <= 0.0, s[L.prev_hip_y][i] <= 0.0
            if was_swing and not swing:                      # touchdown
                held[i] = foot
                if not active and target[i] == 0.0 and abs(foot) < 1e-3:
                    held[i] = 0.0                             # back home
            elif swing and not was_swing:                    # lift-off
                p0[i] = p
            if i in steps:
                if swing:                                    # a new A in mid-swing
                    held[i], p0[i] = foot, p
                target[i] = steps[i]
            if swing:
                if p0[i] < 0.95:
                    gap = target[i] - held[i]
                    offset[i] = held[i] + gap * (0.5 - p0[i]) / (1.0 - p0[i])
                    amplitude[i] = gap / (2.0 * (1.0 - p0[i])) / self.ratio[i]
                else:
                    offset[i], amplitude[i] = target[i], 0.0
            else:
                offset[i], amplitude[i] = held[i], 0.0
