"""The linear inverted pendulum (Eqs. 16-19), the capture point, the
physical yardsticks, and the LateralStepPlanner."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from .config import ConfigError, ReflexConfig
from .frames import LEGS, SIDE
from .joints import linkage_ratio
from .state_ports import ALL, MEMORY, UNCHANGED, PortInputs, StateOutputs
from .zmp import GRAVITY


# ----------------------------------------------------------------------------
# Plain functions.

def lipm_frequency(com_height: float, g: float = GRAVITY) -> float:
    """q = sqrt(g / z_g) (1/s), Eq. 18."""
    return math.sqrt(g / com_height)


def lipm_transition(t: float, q: float) -> np.ndarray:
    """T(t) = [[cosh qt, sinh(qt)/q], [q sinh qt, cosh qt]] (Eq. 18)."""
    c, s = math.cosh(q * t), math.sinh(q * t)
    return np.array([[c, s / q], [q * s, c]])


def lipm_propagate(x0: float, xd0: float, x_zmp: float, t: float, q: float):
    """Eq. 17: D(t) = T(t) D(0) + (I - T(t)) C with C = [x_ZMP, 0]."""
    T = lipm_transition(t, q)
    D = T @ np.array([x0, xd0]) + (np.eye(2) - T) @ np.array([x_zmp, 0.0])
    return float(D[0]), float(D[1])


def capture_point(x: float, xd: float, q: float) -> float:
    """xi = x + xd / q: a ZMP (foothold) at xi brings the LIPM CoM to rest."""
    return x + xd / q


def tipping_impulse(mass: float, com_height: float, edge_distance: float,
                    roll_inertia: float, g: float = GRAVITY) -> float:
    """Largest lateral impulse J (N s) at the CoM that does not tip the body
    over a support edge at lateral distance r (NOTES.md yardstick):
    J_max = sqrt(2 I_e m g (sqrt(r^2 + z^2) - z)) / z, I_e = I_roll + m (r^2 + z^2)."""
    r, z = edge_distance, com_height
    I_e = roll_inertia + mass * (r * r + z * z)
    return math.sqrt(2.0 * I_e * mass * g * (math.hypot(r, z) - z)) / z


def capturability_distance(n_steps: int, max_step: float, step_time: float,
                           cop_reach: float, q: float) -> float:
    """N-step capture region radius (m) of Koolen et al. (IJRR 2012), in SI:
    d_0 = r_max, d_N = (l_max + d_(N-1) - r_max) exp(-q dt) + r_max.
    The largest capture point offset (xd / q) from which N steps stop the LIPM."""
    d = cop_reach
    for _ in range(n_steps):
        d = (max_step + d - cop_reach) * math.exp(-q * step_time) + cop_reach
    return d


def foot_reach(geometry, leg: str, slide_travel: float) -> float:
    """Lateral foot reach (m) of one leg: Eq. 1 of the slide travel, checked
    against the URDF's LM joint range (impossible geometry is an error)."""
    reach = linkage_ratio(leg) * slide_travel
    limit = geometry.lm_reach[leg]
    if reach > limit + 1e-9:
        raise ConfigError(
            f"reflex.slide_travel = {slide_travel:g} m gives a {leg} foot reach of "
            f"{reach:.3f} m, beyond the URDF's LM joint range ({limit:.3f} m): "
            f"must be <= {limit / linkage_ratio(leg):.4f} m")
    return reach


# ----------------------------------------------------------------------------
# The planner.

# Discrete state layout.
AMP, OFFSET, XPREV, HOLD, LIMIT, PLAN, DROP = 0, 4, 8, 12, 16, 20, 23
PLANNER_STATE = DROP + 1     # PLAN: [capture offset, step, steps]; DROP: crouch (m)
UNLIMITED = 1e9
_ALL_UNLIMITED = [UNLIMITED] * 4
_UNLIMITED4 = np.full(4, UNLIMITED)
_UNLIMITED4.flags.writeable = False


def _clip(v, lo, hi):
    """np.clip for small arrays (the same values; np.clip's dispatch costs
    more than the arithmetic here)."""
    return np.minimum(np.maximum(v, lo), hi)


class LateralStepPlanner(LeafSystem):
    """Chooses the lateral footholds and turns them into LM commands.

    At each zero crossing of a leg's LM oscillator (its LM target is zero
    there, so a new amplitude is continuous: paper Section IV-B), while the
    reflex is active, the planner

    1. predicts the CoM at the swing's touchdown with the LIPM, Eq. 17:
       [x_g, xd_g](t_r) = T(t_r) [x_g0, xd_g0] + (I - T(t_r)) [x_ZMP, 0],
       with the Eq. 15 ZMP and t_r the swing time left (from the hip
       oscillator's phase);
    2. takes the foothold at the capture point xi = x_g + xd_g / q, the
       standard LIPM rule (the paper names no rule): a support line at xi
       stops the pendulum. Relative to the predicted CoM the new support line
       must move by A = xd_g(t_r) / q, so each stepping foot lands A beside
       its nominal position under the hip;
    3. keeps the step in the push direction (condition i), limits it to the
       foot reach (Eq. 1 of the slide travel), and converts it to the slide
       amplitude x_L = A / ratio (5.5 fore, 6.08 hind). A push larger than
       one step can catch is caught over several steps: each step replans
       from the measured state.

    Strategies (``reflex.strategy``):
        paper: every leg's LM oscillator runs with the amplitude above: the
            swing pair steps toward the push in phase with the trot (both its
            feet, the far-side one inward), the stance pair sweeps back.
        widen: no LM oscillation; each push-side foot (the side the push
            drives the body towards) moves outward at ``brace_speed`` to
            ``brace_fraction`` of its reach while it swings, so it lands wide;
            a loaded foot is not moved (moving it would push the body sideways
            at ground level and roll it towards the push). The far-side feet
            stay where they are (moving them inward would narrow the support,
            FINDINGS.md). When the reflex ends the feet return at
            ``return_speed``, each only while it swings.
        brace: widen, and
            * a push-side leg that swings is put down at once (``leg_hold``
              to 1 within ``hold_time``: hip and knee to zero) and stays
              planted, wide, until the reflex ends; the far-side legs trot on;
            * every loaded LM joint yields: its lateral force is limited to
              its share of F_max = yield_gain m g r / z, the largest lateral
              ground force whose moment about the CoM (F z) the weight can
              balance about the outermost loaded push-side foot at lateral
              distance r (m g r). Braking harder than that is what rolls a
              trotting robot over (r is ~0 on a trot diagonal), so the body
              gives way until a wide foot is down, then brakes at the limit.

    Inputs:
        com_lateral (1, m), com_lateral_velocity (1, m/s), zmp_lateral (1, m):
            paper lateral coordinates (positive right).
        reflex_state (4): from ReflexTrigger.
        cpg_x (8), cpg_y (8): oscillator outputs.
        feet_lateral (4, m): measured foot lateral positions (for 'brace').

    State (discrete, 24, plus a copy of each output): slide amplitude (4),
        foot offset (4), previous LM oscillator x (4), leg hold (4), LM force
        limit (4), plan [capture offset (m), step A (m), steps], body drop (m).

    Outputs:
        lm_slide_amplitude (4, m): x_L amplitude per leg (JointMapping).
        lm_foot_offset (4, m): static lateral foot offset per leg, positive right.
        leg_hold (4): 0..1 per leg (JointMapping).
        lm_force_limit (4, N): LM force limit per leg (JointMapping); 1e9
            when unlimited.
        lm_gain (4): LM tracking gain factor per leg (JointMapping):
            ``lm_gain_boost`` while the reflex is active, else 1.
        plan (3): [capture offset xd/q at touchdown (m), last step A (m),
            number of steps planned].
        body_drop (1, m): how far the body is lowered ('widen' and 'brace':
            ramps to ``crouch_depth`` at ``crouch_speed`` while the reflex is
            active and back at ``rise_speed``; always 0 for 'paper').
    """

    def __init__(self, config: ReflexConfig, geometry, swing_time: float,
                 period: float):
        super().__init__()
        self.config = config
        self.strategy = config.strategy
        z = config.com_height or geometry.standing_com_height
        self.weight = geometry.total_mass * GRAVITY
        self.com_height = z
        self.q = lipm_frequency(z)
        self.swing_time = swing_time
        self.w_sw = math.pi / swing_time
        self.period = period
        self.ratio = np.array([linkage_ratio(leg) for leg in LEGS])
        self.reach = np.array([foot_reach(geometry, leg, config.slide_travel)
                               for leg in LEGS])
        # +1 for legs on the robot's right (the paper's +x side).
        self.right = np.array([-SIDE[leg] for leg in LEGS])
        self.com_port = self.DeclareVectorInputPort("com_lateral", 1)
        self.vel_port = self.DeclareVectorInputPort("com_lateral_velocity", 1)
        self.zmp_port = self.DeclareVectorInputPort("zmp_lateral", 1)
        self.reflex_port = self.DeclareVectorInputPort("reflex_state", 4)
        self.x_port = self.DeclareVectorInputPort("cpg_x", 8)
        self.y_port = self.DeclareVectorInputPort("cpg_y", 8)
        self.feet_port = self.DeclareVectorInputPort("feet_lateral", 4)
        x0 = np.zeros(PLANNER_STATE)
        x0[LIMIT:LIMIT + 4] = UNLIMITED
        self.state_index = self.DeclareDiscreteState(BasicVector(x0))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        boost = config.lm_gain_boost if self.strategy != "paper" else 1.0
        self.outputs = StateOutputs(self, self.state_index, {
            "lm_slide_amplitude": (4, lambda m: m[AMP:AMP + 4]),
            "lm_foot_offset": (4, lambda m: m[OFFSET:OFFSET + 4]),
            "leg_hold": (4, lambda m: m[HOLD:HOLD + 4]),
            "lm_force_limit": (4, lambda m: m[LIMIT:LIMIT + 4]),
            "plan": (3, lambda m: m[PLAN:PLAN + 3]),
            "lm_gain": (4, lambda m: np.full(4, boost if m[PLAN + 2] > 0 else 1.0)),
            "body_drop": (1, lambda m: m[DROP:DROP + 1]),
        }, x0)

    def _x(self, context):
        return context.get_discrete_state(self.state_index).get_value()

    def swing_time_left(self, x_hip: float, y_hip: float) -> float:
        """Time to touchdown (s) from the hip oscillator's phase: in swing
        (y < 0) the phase atan2(y, x) runs from -pi to 0 at w_sw."""
        theta = math.atan2(y_hip, x_hip)
        if theta < 0.0:
            return -theta / self.w_sw
        return 0.0

    def step_for(self, com: float, vel: float, zmp: float, t_left: float,
                 direction: float, reach: float) -> tuple:
        """The capture step (m, signed, limited) and the unlimited offset."""
        x_td, xd_td = lipm_propagate(com, vel, zmp, t_left, self.q)
        offset = capture_point(x_td, xd_td, self.q) - x_td
        step = direction * min(max(direction * offset, 0.0), reach)
        return step, offset

    @staticmethod
    def _at_rest(s) -> bool:
        """No step, offset, hold, force limit or plan left from stepping."""
        return (s[PLAN + 2] == 0.0 and s[DROP] == 0.0
                and not s[AMP:OFFSET + 4].any() and not s[HOLD:HOLD + 4].any()
                and s[LIMIT:LIMIT + 4].tolist() == _ALL_UNLIMITED)

    def _update(self, context, discrete_state):
        memory, what = self.step(self._x(context), context.get_time(),
                                 PortInputs(self, context))
        self.outputs.apply(discrete_state, memory, what)

    def step(self, memory, t: float, inputs):
        """One update: (new memory, UNCHANGED, MEMORY or ALL); see
        ReflexTrigger.step."""
        s = memory
        active, direction = inputs.get("reflex_state")[:2].tolist()
        active = active > 0.5
        if not active and self.strategy != "paper" and self._at_rest(s):
            return s, UNCHANGED         # idle brace / widen: nothing changes
        s = np.array(s, dtype=float)
        x = inputs.get("cpg_x")
        y = inputs.get("cpg_y")
        x_lm = x[4:]
        if not active and self._at_rest(s):
            # Paper strategy, idle and nothing to undo: only its zero-crossing
            # memory moves; the outputs keep their values.
            s[XPREV:XPREV + 4] = np.where(x_lm == 0.0, s[XPREV:XPREV + 4], x_lm)
            return s, MEMORY
        crossed = np.sign(x_lm) != np.sign(s[XPREV:XPREV + 4])
        if self.strategy == "paper":
            if np.any(crossed):
                com = float(inputs.get("com_lateral")[0])
                vel = float(inputs.get("com_lateral_velocity")[0])
                zmp = float(inputs.get("zmp_lateral")[0])
            for i in np.where(crossed)[0]:
                if active:
                    t_left = self.swing_time_left(x[i], y[i])
                    if t_left <= 0.0:     # a stance leg: plan for its next swing
                        t_left = self.swing_time / 2.0
                    step, offset = self.step_for(com, vel, zmp, t_left,
                                                 direction, self.reach[i])
                    s[AMP + i] = step / self.ratio[i]
                    s[PLAN], s[PLAN + 1] = offset, step
                    s[PLAN + 2] += 1.0 if t_left < self.swing_time else 0.0
                else:
                    s[AMP + i] = 0.0
        else:   # widen, brace
            self._step_brace(inputs, s, active, direction, y[:4])
        s[XPREV:XPREV + 4] = np.where(x_lm == 0.0, s[XPREV:XPREV + 4], x_lm)
        return s, ALL

    def _step_brace(self, inputs, s, active, direction, y_hip):
        cfg = self.config
        push_side = self.right == direction
        swinging = y_hip < 0.0
        offset = s[OFFSET:OFFSET + 4]
        hold = s[HOLD:HOLD + 4]
        out = push_side & active & (swinging | (hold > 0.0))
        target = np.where(out, direction * cfg.brace_fraction * self.reach, 0.0)
        step = np.where(out, cfg.brace_speed * self.period,
                        np.where(swinging, cfg.return_speed * self.period, 0.0))
        offset += _clip(target - offset, -step, step)
        limit = _UNLIMITED4
        if self.strategy == "brace":
            rate = self.period / cfg.hold_time if cfg.hold_time > 0 else 1.0
            far_enough = np.abs(offset) >= cfg.hold_reach * cfg.brace_fraction * self.reach
            down = (swinging & far_enough) | (hold > 0.0)
            if cfg.hold_stance:
                down = down | ~swinging
            hold_target = (push_side & active & down).astype(float)
            if cfg.hold_all and active:
                hold_target = np.where(push_side, hold_target, 1.0)
            hold += _clip(hold_target - hold, -rate, rate)
            if active:
                feet = inputs.get("feet_lateral")
                com = float(inputs.get("com_lateral")[0])
                loaded = ~swinging | (hold >= 1.0)
                edge = direction * (feet - com)
                r = max(0.0, float(np.where(loaded & push_side, edge, 0.0).max()))
                f_max = cfg.yield_gain * self.weight * r / self.com_height
                share = f_max / max(1, int(np.count_nonzero(loaded)))
                limit = np.where(loaded, share, UNLIMITED)
                if cfg.stiff_when_wide:
                    wide = np.abs(offset) >= 0.9 * cfg.brace_fraction * self.reach
                    limit = np.where(push_side & (hold >= 1.0) & wide, UNLIMITED, limit)
        s[LIMIT:LIMIT + 4] = limit
        # Crouch: down at crouch_speed while stepping, back at rise_speed.
        depth = cfg.crouch_depth if active else 0.0
        rate = (cfg.crouch_speed if depth > s[DROP] else cfg.rise_speed) * self.period
        s[DROP] += min(max(depth - s[DROP], -rate), rate)
        if abs(s[DROP]) < 1e-12:
            s[DROP] = 0.0
        if active and s[PLAN + 2] == 0.0:
            com = float(inputs.get("com_lateral")[0])
            vel = float(inputs.get("com_lateral_velocity")[0])
            s[PLAN] = capture_point(com, vel, self.q) - com
            s[PLAN + 1] = float(direction * cfg.brace_fraction * self.reach.max())
            s[PLAN + 2] = 1.0
        if not active:
            s[PLAN + 2] = 0.0


def yardsticks(geometry, config: ReflexConfig, push_duration: float,
               swing_time: float = 0.3) -> dict:
    """The NOTES.md physical yardsticks for this model: the largest push
    (N, held for ``push_duration``) the tipping-energy bound and the LIPM
    N-step capturability allow, without and with the LM reach.

    Tipping: support edge at the hips' half width r0, or r0 plus the foot
    reach (a fully spread push side). Capturability: CoP reach r0 (the
    push-side feet under the hips), steps of the swing time landing up to
    r0 + reach from the CoM. The push counts as an impulse J = F T, so
    v = J / m at the CoM and the LIPM capture offset is v / q.
    """
    m = geometry.total_mass
    z = config.com_height or geometry.standing_com_height
    q = lipm_frequency(z)
    r0 = geometry.half_stance_width
    reach = min(foot_reach(geometry, leg, config.slide_travel) for leg in LEGS)
    I = geometry.roll_inertia
    T = push_duration
    out = dict(mass=m, com_height=z, half_stance_width=r0, foot_reach=reach,
               lipm_q=q, push_duration=T)
    for name, r in (("narrow", r0), ("spread", r0 + reach)):
        J = tipping_impulse(m, z, r, I)
        out[f"tipping_impulse_{name}"] = J
        out[f"tipping_force_{name}"] = J / T
    if config.crouch_depth > 0.0:
        # The same bound with the CoM lowered by the crouch (the improved
        # strategies), push side spread: what the crouched stance allows.
        zc = z - config.crouch_depth
        J = tipping_impulse(m, zc, r0 + reach, I)
        out.update(crouched_com_height=zc, tipping_impulse_spread_crouched=J,
                   tipping_force_spread_crouched=J / T)
    for n in (0, 1, 2, 10):
        d = capturability_distance(n, r0 + reach, swing_time, r0, q)
        out[f"capture_force_{n}_steps"] = m * q * d / T
    return out
