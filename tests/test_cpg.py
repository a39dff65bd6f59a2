"""The Hopf network block (Eq. 2) and the coupling matrix (Eqs. 3-8)
against numbers."""

import functools
import math

import numpy as np
import pytest

from runner_drake.config import PAPER_K_T, ConfigError, CpgConfig, validate
from runner_drake.core.block import Inputs
from runner_drake.core.cpg import (HopfNetwork, coupling_matrix, heun_hopf_steps,
                                   hopf_derivatives, initial_oscillator_state,
                                   network_derivatives)
from runner_drake.systems.adapter import BlockSystem
from runner_drake.systems.diagram import simulate_network


run_network = simulate_network


def phase(x, y):
    return np.arctan2(y, x)


def phase_diff_deg(p, q):
    return np.degrees(np.angle(np.exp(1j * (p - q))))


def uncoupled(**kw):
    return CpgConfig(coupling_trot=np.zeros((4, 4)).tolist(),
                     initial_state=[0.3, 0.2, -0.1, 0.05, 0.1, -0.2, 0.3, -0.1], **kw)


@pytest.mark.parametrize("mu", [1.0, 0.25, 2.0])
def test_uncoupled_limit_cycle_amplitude_is_sqrt_mu(mu):
    t, x, y = run_network(uncoupled(), 4.0, n=4, mu=mu)
    late = t > 2.0
    r = np.hypot(x[:, late], y[:, late])
    np.testing.assert_allclose(r, math.sqrt(mu), rtol=0.01)
    np.testing.assert_allclose(x[:, late].max(axis=1), math.sqrt(mu), rtol=0.01)


@pytest.mark.parametrize("beta,t_sw", [(0.5, 0.3), (0.6, 0.3), (0.75, 0.2)])
def test_period_and_stance_fraction_as_configured(beta, t_sw):
    cfg = uncoupled(duty_ratio=beta, swing_time=t_sw)
    t, x, y = run_network(cfg, 6.0, n=4)
    late = t > 2.0
    tt, xx, yy = t[late], x[0, late], y[0, late]
    # Period from upward zero crossings of x (x rises in swing).
    i = np.where((xx[:-1] < 0) & (xx[1:] >= 0))[0]
    tc = tt[i] - xx[i] * (tt[i + 1] - tt[i]) / (xx[i + 1] - xx[i])
    period = np.mean(np.diff(tc))
    assert period == pytest.approx(cfg.gait_period, rel=0.02)
    assert cfg.gait_period == pytest.approx(t_sw / (1 - beta))
    # Stance (y > 0) fraction over whole cycles.
    window = (tt >= tc[0]) & (tt < tc[-1])
    stance = np.mean(yy[window] > 0)
    assert stance == pytest.approx(beta, rel=0.02)


def test_paper_gait_is_1_67_hz():
    cfg = CpgConfig()
    assert cfg.swing_frequency == pytest.approx(math.pi / 0.3)
    assert cfg.stance_frequency == pytest.approx(cfg.swing_frequency)
    assert 1.0 / cfg.gait_period == pytest.approx(1.6667, rel=1e-3)


def test_trot_phase_locking_from_perturbed_start():
    cfg = CpgConfig(initial_state=[0.5, -0.3, -0.4, 0.2, 0.1, 0.6, -0.2, -0.5])
    t, x, y = run_network(cfg, 8.0, n=4)
    late = t > 6.0
    p = phase(x[:, late], y[:, late])
    # Legs 1-3 and 2-4 in phase, the pairs in anti-phase: within 5 deg.
    assert np.max(np.abs(phase_diff_deg(p[0], p[2]))) < 5
    assert np.max(np.abs(phase_diff_deg(p[1], p[3]))) < 5
    anti = np.abs(phase_diff_deg(p[0], p[1]))
    assert np.min(anti) > 175
    # The coupling raises the limit cycle (r^2 ~ mu + 3/b), but the x
    # amplitude that drives the hips stays sqrt(mu0) within 1%.
    assert x[:, late].max() == pytest.approx(1.0, rel=0.01)
    r = np.hypot(x[:, late], y[:, late])
    assert 1.0 < r.max() < 1.0 + 3.0 / cfg.b


@functools.lru_cache(maxsize=None)
def _lm_run(coupling_lambda, t_on):
    """The 8-oscillator network with its LM oscillators enabled at t_on
    (one run per lambda, shared by the tolerances: the tests that use it
    are one xdist group, so on one worker)."""
    return run_network(CpgConfig(coupling_lambda=coupling_lambda), 8.0, enable_at=t_on)


def lm_sync_time(coupling_lambda, tolerance_deg=30.0):
    """Time after enabling until every LM oscillator stays within
    ``tolerance_deg`` of its hip's phase, with at least half its amplitude."""
    t_on = 2.5
    t, x, y = _lm_run(coupling_lambda, t_on)
    after = t >= t_on
    worst = 0.0
    for leg in range(4):
        err = np.abs(phase_diff_deg(phase(x[4 + leg], y[4 + leg]),
                                    phase(x[leg], y[leg])))
        amp = np.hypot(x[4 + leg], y[4 + leg])
        ok = (err < tolerance_deg) & (amp > 0.5 * np.hypot(x[leg], y[leg]))
        bad = np.where(~ok & after)[0]
        worst = max(worst, t[bad[-1]] - t_on if len(bad) else 0.0)
    # Before enabling, the LM oscillators rest.
    assert np.abs(x[4:, ~after]).max() < 1e-9
    return worst


@pytest.mark.xdist_group("lm_locking")
def test_lm_oscillators_lock_to_their_hip_within_a_quarter_cycle():
    """The paper's Fig. 7, measured. "In phase" within 30 deg: lambda = 4 and
    5 lock in about 0.065 s (< T/4 = 0.15 s), lambda = 1 needs about 0.58 s,
    9x longer."""
    period = CpgConfig().gait_period
    t4, t5, t1 = lm_sync_time(4.0), lm_sync_time(5.0), lm_sync_time(1.0)
    assert t5 <= period / 4, t5
    assert t4 <= period / 4, t4
    assert t1 > 5 * max(t4, t5), (t1, t4, t5)


@pytest.mark.xdist_group("lm_locking")
def test_lm_locking_with_a_tight_tolerance_reproduces_fig7():
    """Within 20 deg the equations give the paper's picture: lambda = 5 in a
    quarter cycle (0.14 s), lambda = 1 only after several cycles (2.4 s, 4
    cycles). lambda = 4 needs 0.19 s, a little over a quarter cycle."""
    period = CpgConfig().gait_period
    t5, t1 = lm_sync_time(5.0, 20.0), lm_sync_time(1.0, 20.0)
    assert t5 <= period / 4, t5
    assert t1 > 3 * period, t1
    assert lm_sync_time(4.0, 20.0) < 0.4 * period


def test_coupling_matrix_structure():
    K = coupling_matrix(PAPER_K_T, 4.0, 8)
    np.testing.assert_array_equal(K[:4, :4], PAPER_K_T)
    np.testing.assert_array_equal(K[4:, :4], 4.0 * np.eye(4))   # K_tc = lambda I
    np.testing.assert_array_equal(K[:4, 4:], 0.0)               # K_ct = 0
    np.testing.assert_array_equal(K[4:, 4:], 0.0)               # K_cc = 0
    np.testing.assert_array_equal(np.diag(K), 0.0)
    np.testing.assert_array_equal(coupling_matrix(PAPER_K_T, 4.0, 4), PAPER_K_T)


def test_non_square_coupling_is_rejected_naming_the_field():
    with pytest.raises(ConfigError, match="cpg.coupling_trot"):
        coupling_matrix([[0, 1, 1], [1, 0, 1]], 4.0)
    with pytest.raises(ConfigError, match="cpg.coupling_trot"):
        validate(CpgConfig(coupling_trot=[[0, 1, 1], [1, 0, 1], [1, 1, 0]]))


def test_derivatives_match_eq2_by_hand():
    x = np.array([0.5, -0.2])
    y = np.array([0.3, -0.4])
    K = np.array([[0.0, -1.0], [-1.0, 0.0]])
    a, b, tau, w_st, w_sw, mu = 2.0, 3.0, 10.0, 5.0, 7.0, 1.0
    dx, dy = hopf_derivatives(x, y, mu, K, a, b, tau, w_st, w_sw)
    for i in range(2):
        r2 = x[i] ** 2 + y[i] ** 2
        w = w_st / (math.exp(-tau * y[i]) + 1) + w_sw / (math.exp(tau * y[i]) + 1)
        assert dx[i] == pytest.approx(a * (mu - r2) * x[i] - w * y[i])
        assert dy[i] == pytest.approx(
            b * (mu - r2) * y[i] + w * x[i] + K[i] @ y)


def test_four_oscillator_network_has_no_lm_input():
    net = BlockSystem(HopfNetwork(CpgConfig(), 4))
    assert net.num_continuous_states() == 8
    assert not net.HasInputPort("lm_enable")
    net8 = BlockSystem(HopfNetwork(CpgConfig()))
    assert net8.num_continuous_states() == 16
    assert net8.HasInputPort("lm_enable")


def test_the_block_gives_eq2_with_its_inputs_and_defaults():
    """The block's derivatives are network_derivatives of its inputs; no mu
    means mu0 and no lm_enable means the LM oscillators relax."""
    cfg = CpgConfig()
    block = HopfNetwork(cfg, 8)
    rng = np.random.default_rng(1)
    s = rng.normal(scale=0.5, size=16)
    mu = rng.uniform(0.5, 2.0, size=8)
    np.testing.assert_array_equal(
        block.derivatives(s, Inputs(mu=mu, lm_enable=[1.0])),
        network_derivatives(s[:8], s[8:], mu, True, cfg, block.K))
    np.testing.assert_array_equal(
        block.derivatives(s, Inputs()),
        network_derivatives(s[:8], s[8:], np.full(8, cfg.mu0), False, cfg, block.K))
    # lm_enable is a threshold at 0.5.
    np.testing.assert_array_equal(block.derivatives(s, Inputs(lm_enable=[0.4])),
                                  block.derivatives(s, Inputs(lm_enable=[0.0])))


def test_disabled_lm_oscillators_relax_exactly_and_hips_are_unchanged():
    cfg = CpgConfig()
    K = coupling_matrix(cfg.coupling_trot, cfg.coupling_lambda, 8)
    rng = np.random.default_rng(0)
    x, y, mu = rng.normal(size=8) * 0.3, rng.normal(size=8) * 0.3, np.full(8, cfg.mu0)
    on = network_derivatives(x, y, mu, True, cfg, K)
    off = network_derivatives(x, y, mu, False, cfg, K)
    np.testing.assert_array_equal(off[4:8], -cfg.lm_rest_rate * x[4:])
    np.testing.assert_array_equal(off[12:], -cfg.lm_rest_rate * y[4:])
    np.testing.assert_array_equal(off[:4], on[:4])
    np.testing.assert_array_equal(off[8:12], on[8:12])


def test_heun_steps_are_drakes_rk2():
    """cpg.heun_hopf_steps (the fused controller's integrator) against
    Drake's RungeKutta2Integrator on the block diagram's network, one 2 ms step."""
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
    cfg = CpgConfig()
    net = BlockSystem(HopfNetwork(cfg, 4))
    sim = Simulator(net)
    ApplySimulatorConfig(SimulatorConfig(integration_scheme="runge_kutta2",
                                         max_step_size=0.002, use_error_control=False), sim)
    ctx = sim.get_mutable_context()
    net.GetInputPort("mu").FixValue(ctx, np.full(4, cfg.mu0))
    s0 = ctx.get_continuous_state_vector().CopyToVector()
    sim.AdvanceTo(0.002)
    K = coupling_matrix(cfg.coupling_trot, cfg.coupling_lambda, 4)
    k1 = network_derivatives(s0[:4], s0[4:], np.full(4, cfg.mu0), False, cfg, K)
    s, end = heun_hopf_steps(s0, k1, np.full(4, cfg.mu0), K, cfg.a, cfg.b, cfg.tau,
                             cfg.stance_frequency, cfg.swing_frequency, 0.0,
                             cfg.lm_rest_rate, np.array([0.002]))
    np.testing.assert_allclose(s, ctx.get_continuous_state_vector().CopyToVector(),
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(end, network_derivatives(s[:4], s[4:], np.full(4, cfg.mu0),
                                                        False, cfg, K), rtol=0, atol=0)


def test_heun_steps_over_several_lengths_are_the_single_steps_chained():
    """Over steps (1, 1, 2) ms, heun_hopf_steps equals three one-step calls
    chained (each re-evaluating k1 = f(s) at its start), and Drake's RK2 over
    the same steps; ``end`` is f at the final state."""
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
    cfg = CpgConfig()
    K = coupling_matrix(cfg.coupling_trot, cfg.coupling_lambda, 8)
    mu = np.full(8, cfg.mu0)
    s0 = initial_oscillator_state(cfg, 8)
    args = (mu, K, cfg.a, cfg.b, cfg.tau, cfg.stance_frequency, cfg.swing_frequency, 1.0,
            cfg.lm_rest_rate)
    k1 = network_derivatives(s0[:8], s0[8:], mu, True, cfg, K)
    s, end = heun_hopf_steps(s0, k1, *args, np.array([0.001, 0.001, 0.002]))
    chained, f = s0, k1
    for h in (0.001, 0.001, 0.002):
        chained, f = heun_hopf_steps(chained, f, *args, np.array([h]))
    np.testing.assert_allclose(s, chained, rtol=0, atol=1e-15)
    np.testing.assert_allclose(end, f, rtol=0, atol=1e-15)
    assert np.max(np.abs(s - s0)) > 1e-3                  # it moved
    net = BlockSystem(HopfNetwork(cfg, 8))
    sim = Simulator(net)
    ApplySimulatorConfig(SimulatorConfig(integration_scheme="runge_kutta2",
                                         max_step_size=0.002, use_error_control=False), sim)
    ctx = sim.get_mutable_context()
    net.GetInputPort("mu").FixValue(ctx, mu)
    net.GetInputPort("lm_enable").FixValue(ctx, [1.0])
    net.GetInputPort("lm_keep_running").FixValue(ctx, [0.0])
    ctx.SetContinuousState(s0)
    for t in (0.001, 0.002, 0.004):
        sim.AdvanceTo(t)
    np.testing.assert_allclose(s, ctx.get_continuous_state_vector().CopyToVector(),
                               rtol=0, atol=1e-14)


@pytest.mark.parametrize("enabled", [False, True])
def test_the_blocks_heun_is_the_rule_with_its_parameters(enabled):
    cfg = CpgConfig()
    net = HopfNetwork(cfg, 8)
    K = coupling_matrix(cfg.coupling_trot, cfg.coupling_lambda, 8)
    s0 = initial_oscillator_state(cfg, 8)
    s0[4:8] = [0.2, -0.1, 0.05, 0.3]                 # LM oscillators off rest
    mu = np.array([1.0, 0.9, 1.1, 1.0, 1.0, 1.0, 1.0, 1.0])
    k1 = network_derivatives(s0[:8], s0[8:], mu, enabled, cfg, K)
    steps = np.array([0.002, 0.002])
    s, end = net.heun(s0, k1, mu, enabled, steps)
    expected, f = heun_hopf_steps(s0, k1, mu, K, cfg.a, cfg.b, cfg.tau, cfg.stance_frequency,
                                  cfg.swing_frequency, 1.0 if enabled else 0.0,
                                  cfg.lm_rest_rate, steps)
    np.testing.assert_array_equal(s, expected)
    np.testing.assert_array_equal(end, f)
    # Disabled LM oscillators relax at lm_rest_rate: Heun's factor
    # 1 - r h + (r h)^2 / 2 a step on dx = -r x.
    if not enabled:
        rh = cfg.lm_rest_rate * 0.002
        np.testing.assert_allclose(s[4:8], s0[4:8] * (1 - rh + rh ** 2 / 2) ** 2, rtol=1e-12)


@pytest.mark.parametrize("lm_on", [0.0, 1.0])
def test_eight_oscillator_rates_by_hand(lm_on):
    """hopf_rates for n = 8: Eq. 2 for every oscillator with lm_on = 1; with
    lm_on = 0 the LM oscillators (5-8) relax, d/dt = -rate (x, y), and the
    hips are unchanged."""
    from runner_drake.core.cpg import hopf_rates
    cfg = CpgConfig()
    K = coupling_matrix(cfg.coupling_trot, cfg.coupling_lambda, 8)
    rng = np.random.default_rng(3)
    x, y = rng.normal(scale=0.6, size=8), rng.normal(scale=0.6, size=8)
    mu = rng.uniform(0.5, 1.5, 8)
    rate = 7.0
    out = hopf_rates(x, y, mu, K, cfg.a, cfg.b, cfg.tau, cfg.stance_frequency,
                     cfg.swing_frequency, lm_on, rate, np.empty(16))
    for i in range(8):
        r2 = x[i] ** 2 + y[i] ** 2
        w = (cfg.stance_frequency / (math.exp(-cfg.tau * y[i]) + 1)
             + cfg.swing_frequency / (math.exp(cfg.tau * y[i]) + 1))
        dx = cfg.a * (mu[i] - r2) * x[i] - w * y[i]
        dy = cfg.b * (mu[i] - r2) * y[i] + w * x[i] + K[i] @ y
        if i >= 4 and lm_on == 0.0:
            dx, dy = -rate * x[i], -rate * y[i]
        assert out[i] == pytest.approx(dx, rel=1e-12, abs=1e-12), i
        assert out[8 + i] == pytest.approx(dy, rel=1e-12, abs=1e-12), i
