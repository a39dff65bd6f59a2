"""The paper's step planner (Section IV): the LIPM capture step on the LM
oscillators, changed only at their zero crossings."""

from __future__ import annotations

import math

import numpy as np

from ..lipm import capture_point, lipm_propagate
from .base import PLAN_OFFSET, PLAN_STEP, PLAN_STEPS, PLANNER_LAYOUT as L, StepPlanner


class PaperPlanner(StepPlanner):
    """Section IV-B: "the amplitude of the LM joint changes only when the
    joint passes through zero", so a new amplitude is continuous.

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

    Every leg's LM oscillator runs with this amplitude: the swing pair steps
    toward the push in phase with the trot, the stance pair sweeps back.
    When the reflex is idle, a leg's amplitude returns to 0 at its next zero
    crossing.
    """

    strategy = "paper"

    def swing_time_left(self, x_hip: float, y_hip: float) -> float:
        """Time to touchdown (s) from the hip oscillator's phase: in swing
        (y < 0) the phase atan2(y, x) runs from -pi to 0 at w_sw."""
        theta = math.atan2(y_hip, x_hip)
        if theta < 0.0:
            return -theta / self.w_sw
        return 0.0

    def step_for(self, com: float, vel: float, zmp: float, t_left: float,
                 direction: float, reach: float) -> tuple:
        """The capture step (m, signed, limited) and the unlimited offset (m)."""
        x_td, xd_td = lipm_propagate(com, vel, zmp, t_left, self.q)
        offset = capture_point(x_td, xd_td, self.q) - x_td
        step = direction * min(max(direction * offset, 0.0), reach)
        return step, offset

    def plan(self, s, inputs, active, direction, x, y) -> None:
        crossed = np.where(np.sign(x[4:]) != np.sign(s[L.prev_lm_x]))[0]
        if len(crossed) and active:
            com = float(inputs.get("com_lateral")[0])
            vel = float(inputs.get("com_lateral_velocity")[0])
            zmp = float(inputs.get("zmp_lateral")[0])
        amplitude = s[L.slide_amplitude]
        for i in crossed:
            if not active:
                amplitude[i] = 0.0
                continue
            t_left = self.swing_time_left(x[i], y[i])
            if t_left <= 0.0:
                t_left = self.swing_time / 2.0
            step, offset = self.step_for(com, vel, zmp, t_left, direction, self.reach[i])
            amplitude[i] = step / self.ratio[i]
            s[PLAN_OFFSET], s[PLAN_STEP] = offset, step
            s[PLAN_STEPS] += 1.0 if t_left < self.swing_time else 0.0
