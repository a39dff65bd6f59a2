"""LIPM (Eqs. 16-19), capture point and the physical yardsticks."""

import math

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from runner_drake.config import ConfigError, ReflexConfig, with_overrides
from runner_drake.core.lipm import (
    capturability_distance,
    capture_point,
    foot_reach,
    lipm_frequency,
    lipm_propagate,
    lipm_transition,
    tipping_impulse,
    yardsticks,
)
from runner_drake.systems.model import make_runner


def integrate_lipm(x, xd, p, t, q, n=20000):
    """RK4 of xdd = q^2 (x - p)."""
    h = t / n
    f = lambda s: np.array([s[1], q * q * (s[0] - p)])
    s = np.array([x, xd], float)
    for _ in range(n):
        k1 = f(s); k2 = f(s + h / 2 * k1); k3 = f(s + h / 2 * k2); k4 = f(s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s


@pytest.mark.parametrize("x0,xd0,p,t", [(0.0, 0.8, 0.05, 0.3), (0.02, -0.4, -0.1, 0.5),
                                        (0.1, 0.0, 0.0, 0.2)])
def test_transition_matches_numerical_integration(x0, xd0, p, t):
    q = lipm_frequency(0.31)
    assert q == pytest.approx(math.sqrt(9.81 / 0.31))
    np.testing.assert_allclose(lipm_propagate(x0, xd0, p, t, q),
                               integrate_lipm(x0, xd0, p, t, q), rtol=1e-7, atol=1e-9)


def test_transition_matrix_form():
    q, t = 5.0, 0.2
    T = lipm_transition(t, q)
    np.testing.assert_allclose(T, [[math.cosh(1.0), math.sinh(1.0) / 5],
                                   [5 * math.sinh(1.0), math.cosh(1.0)]])
    # Composition: T(a) T(b) = T(a + b).
    np.testing.assert_allclose(lipm_transition(0.1, q) @ lipm_transition(0.15, q),
                               lipm_transition(0.25, q))


def test_step_at_the_capture_point_brings_the_com_to_rest():
    q = lipm_frequency(0.31)
    x0, xd0 = 0.0, 1.2
    xi = capture_point(x0, xd0, q)
    assert xi == pytest.approx(1.2 / q)
    x, xd = lipm_propagate(x0, xd0, xi, 3.0, q)
    assert xd == pytest.approx(0.0, abs=1e-6)
    assert x == pytest.approx(xi, abs=1e-6)
    # A shorter step lets it fall on, a longer one sends it back.
    assert lipm_propagate(x0, xd0, 0.9 * xi, 1.0, q)[1] > 0.1
    assert lipm_propagate(x0, xd0, 1.1 * xi, 1.0, q)[1] < -0.1


def test_tipping_yardstick_by_hand():
    # 22 kg at z = 0.34 m: r = 0.15 m about 20 N s, r = 0.30 m about 45 N s.
    I_roll = 0.44
    assert tipping_impulse(22.0, 0.34, 0.15, I_roll) == pytest.approx(20.0, rel=0.05)
    assert tipping_impulse(22.0, 0.34, 0.30, I_roll) == pytest.approx(45.0, rel=0.05)


def test_capturability_recursion():
    q, dt = 5.6, 0.3
    assert capturability_distance(0, 0.2, dt, 0.05, q) == pytest.approx(0.05)
    d1 = (0.2 + 0.05 - 0.05) * math.exp(-q * dt) + 0.05
    assert capturability_distance(1, 0.2, dt, 0.05, q) == pytest.approx(d1)
    assert capturability_distance(2, 0.2, dt, 0.05, q) > d1


@pytest.fixture(scope="module")
def geometry():
    return make_runner(DiagramBuilder())[3]


def test_slide_travel_beyond_the_joint_range_is_an_error(geometry):
    with pytest.raises(ConfigError, match="reflex.slide_travel"):
        foot_reach(geometry, "rh", 0.05)
    assert foot_reach(geometry, "lf", 0.03) == pytest.approx(5.5 * 0.03)
    assert foot_reach(geometry, "rh", 0.03) == pytest.approx(6.08 * 0.03)


def test_yardsticks_include_the_crouched_stance(geometry):
    from runner_drake.core.lipm import yardsticks
    cfg = with_overrides(ReflexConfig(), **{"crouch.depth": 0.1})
    y = yardsticks(geometry, cfg, 0.2, 0.3)
    zc = geometry.standing_com_height - 0.1
    assert y["crouched_com_height"] == pytest.approx(zc)
    want = tipping_impulse(geometry.total_mass, zc, y["half_stance_width"] + y["foot_reach"],
                           geometry.roll_inertia) / 0.2
    assert y["tipping_force_spread_crouched"] == pytest.approx(want)
    assert y["tipping_force_spread_crouched"] > y["tipping_force_spread"]
    assert "tipping_force_spread_crouched" not in yardsticks(
        geometry, with_overrides(ReflexConfig(), **{"crouch.depth": 0.0}), 0.2, 0.3)


def test_tipping_yardstick_with_the_push_above_the_com():
    """An impulse whose line of action is H above the ground gives J H of
    angular momentum about the edge: the bound scales as z / H."""
    z, r, I = 0.34, 0.22, 0.44
    at_com = tipping_impulse(22.0, z, r, I)
    assert tipping_impulse(22.0, z, r, I, lever=z) == at_com
    assert tipping_impulse(22.0, z, r, I, lever=z + 0.1) == pytest.approx(at_com * z / (z + 0.1))
    # By hand: sqrt(2 I_e m g (sqrt(r^2 + z^2) - z)) / H.
    I_e = I + 22.0 * (r * r + z * z)
    assert tipping_impulse(22.0, z, r, I, lever=0.5) == pytest.approx(
        np.sqrt(2 * I_e * 22.0 * 9.81 * (np.hypot(r, z) - z)) / 0.5)
    with pytest.raises(ConfigError, match="above the ground"):
        tipping_impulse(22.0, z, r, I, lever=0.0)


def test_yardsticks_take_the_push_height_for_tipping_only(geometry):
    reflex = ReflexConfig()
    cog = yardsticks(geometry, reflex, 0.1)
    top = yardsticks(geometry, reflex, 0.1, push_height=0.1)
    z = cog["com_height"]
    assert top["push_lever"] == pytest.approx(z + 0.1)
    for name in ("narrow", "spread"):
        assert top[f"tipping_impulse_{name}"] == pytest.approx(
            cog[f"tipping_impulse_{name}"] * z / (z + 0.1))
    zc = cog["crouched_com_height"]
    assert top["tipping_impulse_spread_crouched"] == pytest.approx(
        cog["tipping_impulse_spread_crouched"] * zc / (zc + 0.1))
    assert top["capture_force_1_steps"] == cog["capture_force_1_steps"]
