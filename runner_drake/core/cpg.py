"""The extended CPG network: Hopf oscillators (Eq. 2), coupling (Eqs. 3-8)
and the HopfNetwork block."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from .block import Block, Output
from .compiled import compiled


def coupling_matrix(k_t, coupling_lambda: float, num_oscillators: int = 8):
    """The gait matrix K of Eq. 8.

    K = [[K_t, K_ct], [K_tc, K_cc]] = [[K_t, 0], [lambda I, 0]]:
    K_t (Eq. 6) sets the hip phases, K_tc = lambda I (Eq. 7) drags each LM
    oscillator to its own hip, K_ct = 0 (the lateral trot obeys the
    longitudinal one) and K_cc = 0 (the paper's text misprints this as
    "K_tc = 0"). With ``num_oscillators = 4`` only K_t remains.
    """
    k_t = np.asarray(k_t, dtype=float)
    if k_t.ndim != 2 or k_t.shape[0] != k_t.shape[1] or k_t.shape[0] != 4:
        raise ConfigError(
            f"cpg.coupling_trot must be a square 4x4 matrix, got shape {k_t.shape}")
    if num_oscillators == 4:
        return k_t.copy()
    if num_oscillators != 8:
        raise ConfigError(
            f"num_oscillators = {num_oscillators} is not allowed: must be 4 or 8")
    K = np.zeros((8, 8))
    K[:4, :4] = k_t
    K[4:, :4] = coupling_lambda * np.eye(4)
    return K


def hopf_rates(x, y, mu, K, a, b, tau, w_st, w_sw, lm_on, rate, out):
    """Right-hand side of Eq. 2 for all n oscillators, into ``out`` = [dx; dy]:

    dx_i = a (mu_i - r_i^2) x_i - w_i y_i
    dy_i = b (mu_i - r_i^2) y_i + w_i x_i + sum_j k_ij y_j
    w_i  = w_st / (exp(-tau y_i) + 1) + w_sw / (exp(tau y_i) + 1)

    The logistic functions are evaluated as 0.5 (1 +- tanh(tau y / 2)), the
    same function without overflow (``math.tanh``, the C library's, which
    numba's code calls too: numpy's own vectorised tanh may round the last
    bit differently, and the interpreted rule must give numba's numbers,
    core/compiled.py's jit_mode). For n = 8, oscillators 5-8 (the LM ones)
    follow Eq. 2 when ``lm_on`` is 1 and relax to rest, d/dt = -rate (x, y),
    when it is 0 (the blend is exact for floats: 1 a + 0 b = a).

    The one home of Eq. 2, compiled by numba (``_hopf_rates_jit``): both
    shells integrate the network with it.
    """
    n = x.shape[0]
    for i in range(n):
        xi, yi = x[i], y[i]
        r2 = xi * xi + yi * yi
        s = 0.5 * (1.0 + math.tanh(0.5 * tau * yi))   # 1 / (exp(-tau y) + 1)
        w = w_st * s + w_sw * (1.0 - s)
        grow = mu[i] - r2
        coupling = 0.0
        for j in range(n):
            if K[i, j] != 0.0:
                coupling = coupling + K[i, j] * y[j]
        dx = a * grow * xi - w * yi
        dy = b * grow * yi + w * xi + coupling
        if n == 8 and i >= 4:
            dx = lm_on * dx + (1.0 - lm_on) * (-rate * xi)
            dy = lm_on * dy + (1.0 - lm_on) * (-rate * yi)
        out[i] = dx
        out[n + i] = dy
    return out


_hopf_rates_jit = compiled(hopf_rates)


def heun_hopf_steps(s, k1, mu, K, a, b, tau, w_st, w_sw, lm_on, rate, steps):
    """Integrates the network from [x; y] = ``s`` over the step lengths
    ``steps`` (s) by Heun's RK2, Drake's RungeKutta2Integrator:
    k2 = f(s + h k1), s += h (k1 + k2) / 2; ``k1`` = f(s) on entry. Returns
    (s, f(s)) at the end (compiled: the fused controller runs it each tick)."""
    n = s.shape[0] // 2
    k2 = np.empty(2 * n)
    for m in range(steps.shape[0]):
        h = steps[m]
        if m > 0:
            k1 = _hopf_rates_jit(s[:n], s[n:], mu, K, a, b, tau, w_st, w_sw, lm_on, rate,
                                 np.empty(2 * n))
        trial = s + h * k1
        _hopf_rates_jit(trial[:n], trial[n:], mu, K, a, b, tau, w_st, w_sw, lm_on, rate, k2)
        s = s + (0.5 * h) * (k1 + k2)
    end = _hopf_rates_jit(s[:n], s[n:], mu, K, a, b, tau, w_st, w_sw, lm_on, rate,
                          np.empty(2 * n))
    return s, end


heun_hopf_steps = compiled(heun_hopf_steps)


def _floats(v, n):
    """v (a scalar or n values) as a contiguous float array of n (v itself
    when it is one: the integrators call this three times a derivative)."""
    if (type(v) is np.ndarray and v.dtype == np.float64 and v.shape == (n,)
            and v.flags.c_contiguous):
        return v
    return np.ascontiguousarray(np.broadcast_to(np.asarray(v, dtype=float), (n,)))


def hopf_derivatives(x, y, mu, K, a, b, tau, w_st, w_sw):
    """(dx, dy) of Eq. 2 for float arrays, every oscillator free (hopf_rates)."""
    x = np.ascontiguousarray(x, dtype=float)
    n = len(x)
    out = _hopf_rates_jit(x, _floats(y, n), _floats(mu, n),
                          np.ascontiguousarray(K, dtype=float), a, b, tau, w_st, w_sw,
                          1.0, 0.0, np.empty(2 * n))
    return out[:n], out[n:]


def network_derivatives(x, y, mu, enabled, config, K):
    """[dx; dy] of the whole network: Eq. 2 with coupling K, and, for n = 8
    with the LM oscillators disabled (``enabled`` false), their relaxation
    to rest (hopf_rates). ``config`` is a CpgConfig."""
    n = len(x)
    return _hopf_rates_jit(_floats(x, n), _floats(y, n), _floats(mu, n), K,
                           config.a, config.b, config.tau, config.stance_frequency,
                           config.swing_frequency, 1.0 if enabled else 0.0,
                           config.lm_rest_rate, np.empty(2 * n))


def initial_oscillator_state(config: CpgConfig, n: int) -> np.ndarray:
    """[x; y] at t = 0: the configured hip start, LM oscillators at rest."""
    x0 = np.zeros(2 * n)
    x0[0:4] = config.initial_state[0:4]
    x0[n:n + 4] = config.initial_state[4:8]
    return x0


class HopfNetwork(Block):
    """The CPG network of Eq. 2 as one continuous block (``kind: continuous``).

    n = 8 (the paper's extended network: oscillators 1-4 drive the hips of
    legs 1 LF, 2 RF, 3 RH, 4 LH, oscillators 5-8 their LM joints) or n = 4
    (the trot network without the reflex).

    Inputs:
        mu (n, unitless): amplitude parameter per oscillator (Eq. 10 adapts
            it); not given (None) means ``mu0`` for all.
        lm_enable (1, n = 8 only): > 0.5 enables oscillators 5-8. While
            disabled they relax to rest at the origin at ``cpg.lm_rest_rate``;
            once enabled they follow Eq. 2 and the coupling lambda y_hip
            (Eq. 7) starts them in phase with their own hip. None means
            disabled.
        lm_keep_running (1, n = 8 only): > 0.5 keeps oscillators 5-8
            running after lm_enable drops (the step planner's, while LM
            amplitudes are still to return to zero at their zero crossings).
            None means 0.

    State (2n, unitless): [x_1..x_n, y_1..y_n] (``layout``: x, y).

    Outputs:
        oscillator_state (2n): [x; y].
        state_derivative (2n, 1/s): [dx/dt; dy/dt], for joint velocity targets.
    """

    kind = "continuous"
    name = "hopf_network"
    state_output = "oscillator_state"

    def __init__(self, config, num_oscillators: int = 8):
        if num_oscillators not in (4, 8):
            raise ConfigError(
                f"num_oscillators = {num_oscillators} is not allowed: must be 4 or 8")
        from .layout import Layout
        n = self.n = num_oscillators
        self.config = config
        self.K = coupling_matrix(config.coupling_trot, config.coupling_lambda, n)
        self.layout = Layout(x=n, y=n)
        self.state0 = initial_oscillator_state(config, n)
        self.mu0 = np.full(n, config.mu0)
        self.inputs = {"mu": n, **({"lm_enable": 1, "lm_keep_running": 1} if n == 8 else {})}
        self.outputs = {
            "oscillator_state": Output(2 * n, lambda s, inputs: s, "[x; y], unitless"),
            "state_derivative": Output(2 * n, self.derivatives, "[dx/dt; dy/dt] (1/s)"),
        }
        #: Eq. 2's constants, in hopf_rates' argument order after K.
        self.rates_args = (config.a, config.b, config.tau, config.stance_frequency,
                           config.swing_frequency)

    def drive(self, inputs):
        """(mu, LM oscillators enabled) from the inputs."""
        mu = inputs.get("mu")
        enabled = False
        if self.n == 8:
            enable = inputs.get("lm_enable")
            keep = inputs.get("lm_keep_running")
            enabled = ((enable is not None and enable[0] > 0.5)
                       or (keep is not None and keep[0] > 0.5))
        return (self.mu0 if mu is None else mu, enabled)

    def derivatives(self, state, inputs):
        mu, enabled = self.drive(inputs)
        n = self.n
        return network_derivatives(state[:n], state[n:], mu, enabled, self.config, self.K)

    def heun(self, state, k1, mu, enabled: bool, steps):
        """(state, f(state)) after Heun steps of the lengths ``steps`` (s)
        from ``state`` with k1 = f(state) (heun_hopf_steps)."""
        return heun_hopf_steps(state, k1, np.ascontiguousarray(mu, dtype=float), self.K,
                               *self.rates_args, 1.0 if enabled else 0.0,
                               self.config.lm_rest_rate, steps)
