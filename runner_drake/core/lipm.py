"""The linear inverted pendulum (Eqs. 16-19), the capture point and the
physical yardsticks: plain functions of the model's numbers."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from ..frames import GRAVITY, LEGS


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
                    roll_inertia: float, g: float = GRAVITY, lever: float | None = None) -> float:
    """Largest lateral impulse J (N s) that does not tip the body over a
    support edge at lateral distance r (the tipping-energy yardstick,
    docs/PAPER.md), for an impulse whose line of action is ``lever`` (m)
    above the ground (default the CoM height z, a push at the CoM):
    J_max = sqrt(2 I_e m g (sqrt(r^2 + z^2) - z)) / H, I_e = I_roll + m (r^2 + z^2),
    H = lever: the impulse gives the body the angular momentum J H about
    the edge, and tips it once that rotation's energy lifts the CoM over it."""
    r, z = edge_distance, com_height
    H = z if lever is None else lever
    if H <= 0.0:
        raise ConfigError(f"the push acts {H:g} m above the ground: it must act above it")
    I_e = roll_inertia + mass * (r * r + z * z)
    return math.sqrt(2.0 * I_e * mass * g * (math.hypot(r, z) - z)) / H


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
    """Lateral foot reach (m) of one leg: Eq. 1 of the slide travel (the
    robot's linkage ratio times it), checked against the URDF's lateral
    joint range (impossible geometry is an error)."""
    ratio = geometry.legs[leg].linkage_ratio
    reach = ratio * slide_travel
    limit = geometry.lm_reach[leg]
    if reach > limit + 1e-9:
        raise ConfigError(
            f"reflex.slide_travel = {slide_travel:g} m gives a {leg} foot reach of "
            f"{reach:.3f} m, beyond the URDF's LM joint range ({limit:.3f} m): "
            f"must be <= {limit / ratio:.4f} m")
    return reach


def yardsticks(geometry, config, push_duration: float,
               swing_time: float = 0.3, push_height: float | None = None) -> dict:
    """The physical yardsticks for this model (docs/PAPER.md): the largest push
    (N, held for ``push_duration``) the tipping-energy bound and the LIPM
    N-step capturability allow, without and with the LM reach.

    Tipping: support edge at the hips' half width r0, or r0 plus the foot
    reach (a fully spread push side). Capturability: CoP reach r0 (the
    push-side feet under the hips), steps of the swing time landing up to
    r0 + reach from the CoM. The push counts as an impulse J = F T, so
    v = J / m at the CoM and the LIPM capture offset is v / q.
    ``push_height`` (m above the standing CoM, a push on the torso's side):
    the tipping bounds take the moment arm z + h of its line of action (the
    crouch lowers both), the LIPM bounds do not depend on it; None or 0 is
    a push at the CoM.
    """
    m = geometry.total_mass
    z = config.com_height or geometry.standing_com_height
    q = lipm_frequency(z)
    r0 = geometry.half_stance_width
    reach = min(foot_reach(geometry, leg, config.slide_travel) for leg in LEGS)
    I = geometry.roll_inertia
    T = push_duration
    h = push_height or 0.0
    out = dict(mass=m, com_height=z, half_stance_width=r0, foot_reach=reach,
               lipm_q=q, push_duration=T, push_height=h, push_lever=z + h)
    for name, r in (("narrow", r0), ("spread", r0 + reach)):
        J = tipping_impulse(m, z, r, I, lever=z + h)
        out[f"tipping_impulse_{name}"] = J
        out[f"tipping_force_{name}"] = J / T
    if config.crouch.depth > 0.0:
        # The same bound with the CoM lowered by the crouch (the improved
        # strategies), push side spread: what the crouched stance allows.
        zc = z - config.crouch.depth
        J = tipping_impulse(m, zc, r0 + reach, I, lever=zc + h)
        out.update(crouched_com_height=zc, tipping_impulse_spread_crouched=J,
                   tipping_force_spread_crouched=J / T)
    for n in (0, 1, 2, 10):
        d = capturability_distance(n, r0 + reach, swing_time, r0, q)
        out[f"capture_force_{n}_steps"] = m * q * d / T
    return out
