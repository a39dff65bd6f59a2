"""The extended CPG network: Hopf oscillators (Eq. 2) and coupling (Eqs. 3-8)."""

from __future__ import annotations

import numba
import numpy as np
from pydrake.systems.framework import (BasicVector, ContinuousStateIndex, Diagram,
                                       DiagramBuilder, LeafSystem)

from .config import ConfigError, CpgConfig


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
    same function without overflow. For n = 8, oscillators 5-8 (the LM ones)
    follow Eq. 2 when ``lm_on`` is 1 and relax to rest, d/dt = -rate (x, y),
    when it is 0 (the blend is exact for floats: 1 a + 0 b = a).

    The one home of Eq. 2, written one oscillator at a time so that the same
    source runs compiled by numba on float arrays (network_derivatives, the
    fused controller) and in Python on arrays of pydrake.symbolic
    expressions (CompiledHopfNetwork traces it; ``out`` then has dtype
    object and ``lm_on`` is an expression).
    """
    n = x.shape[0]
    for i in range(n):
        xi, yi = x[i], y[i]
        r2 = xi * xi + yi * yi
        s = 0.5 * (1.0 + np.tanh(0.5 * tau * yi))   # 1 / (exp(-tau y) + 1)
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


_hopf_rates_jit = numba.njit(cache=True)(hopf_rates)


@numba.njit(cache=True)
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


def _floats(v, n):
    """v (a scalar or n values) as a contiguous float array of n."""
    return np.ascontiguousarray(np.broadcast_to(np.asarray(v, dtype=float), (n,)))


def hopf_derivatives(x, y, mu, K, a, b, tau, w_st, w_sw):
    """(dx, dy) of Eq. 2 for float arrays, every oscillator free (hopf_rates)."""
    x = np.ascontiguousarray(x, dtype=float)
    n = len(x)
    out = _hopf_rates_jit(x, _floats(y, n), _floats(mu, n),
                          np.ascontiguousarray(K, dtype=float), a, b, tau, w_st, w_sw,
                          1.0, 0.0, np.empty(2 * n))
    return out[:n], out[n:]


class HopfNetwork(LeafSystem):
    """The CPG network of Eq. 2 as one vectorised system.

    n = 8 (the paper's extended network: oscillators 1-4 drive the hips of
    legs 1 LF, 2 RF, 3 RH, 4 LH, oscillators 5-8 their LM joints) or n = 4
    (the classic trot network).

    Inputs:
        mu (n, unitless, optional): amplitude parameter per oscillator (Eq. 10
            adapts it); unconnected means ``mu0`` for all.
        lm_enable (1, optional, only for n = 8): > 0.5 enables oscillators
            5-8. While disabled they relax to rest at the origin at
            ``lm_rest_rate``; once enabled they follow Eq. 2 and the coupling
            lambda y_hip (Eq. 7) starts them in phase with their own hip.
            Unconnected means disabled.

    State (continuous, 2n): [x_1..x_n, y_1..y_n], unitless.

    Outputs:
        oscillator_state (2n): [x; y], served from C++ (the diagram splits it
            with gains; no Python per read).
        x (n): oscillator x (drives the hips, LM joints).
        y (n): oscillator y (> 0 stance, < 0 swing; drives the knees).
        state_derivative (2n, 1/s): [dx/dt; dy/dt], for joint velocity targets.
    """

    def __init__(self, config: CpgConfig, num_oscillators: int = 8):
        super().__init__()
        self.config = config
        if num_oscillators not in (4, 8):
            raise ConfigError(
                f"num_oscillators = {num_oscillators} is not allowed: must be 4 or 8")
        n = self.n = num_oscillators
        self.K = coupling_matrix(config.coupling_trot, config.coupling_lambda, n)
        self.a, self.b, self.tau = config.a, config.b, config.tau
        self.w_sw = config.swing_frequency
        self.w_st = config.stance_frequency
        self._mu0 = np.full(n, config.mu0)
        x0 = self._x0 = initial_oscillator_state(config, n)
        self.DeclareContinuousState(BasicVector(x0))
        self.DeclareStateOutputPort("oscillator_state", ContinuousStateIndex(0))
        self.mu_port = self.DeclareVectorInputPort("mu", n)
        self.lm_enable_port = (
            self.DeclareVectorInputPort("lm_enable", 1) if n == 8 else None)
        xc = {self.xc_ticket()}
        self.DeclareVectorOutputPort(
            "x", n, lambda c, o: o.SetFromVector(
                c.get_continuous_state_vector().CopyToVector()[:n]),
            prerequisites_of_calc=xc)
        self.DeclareVectorOutputPort(
            "y", n, lambda c, o: o.SetFromVector(
                c.get_continuous_state_vector().CopyToVector()[n:]),
            prerequisites_of_calc=xc)
        self.DeclareVectorOutputPort(
            "state_derivative", 2 * n, self._calc_derivative_output,
            prerequisites_of_calc={self.xc_ticket(), self.all_input_ports_ticket()})

    def _inputs(self, context):
        mu = (self.mu_port.Eval(context) if self.mu_port.HasValue(context)
              else self._mu0)
        enabled = False
        if self.lm_enable_port is not None and self.lm_enable_port.HasValue(context):
            enabled = self.lm_enable_port.Eval(context)[0] > 0.5
        return mu, enabled

    def _derivatives(self, context):
        n = self.n
        s = context.get_continuous_state_vector().CopyToVector()
        mu, enabled = self._inputs(context)
        return network_derivatives(s[:n], s[n:], mu, enabled, self.config, self.K)

    def DoCalcTimeDerivatives(self, context, derivatives):
        derivatives.get_mutable_vector().SetFromVector(self._derivatives(context))

    def _calc_derivative_output(self, context, output: BasicVector):
        output.SetFromVector(self._derivatives(context))


def network_derivatives(x, y, mu, enabled, config: CpgConfig, K):
    """[dx; dy] of the whole network: Eq. 2 with coupling K, and, for n = 8
    with the LM oscillators disabled, their relaxation to rest (hopf_rates).

    Float arrays (``enabled`` a bool) run the numba-compiled kernel; arrays of
    pydrake.symbolic expressions (``enabled`` a bool or a symbolic Formula)
    are traced through the same source (``CompiledHopfNetwork``).
    """
    n = len(x)
    args = (config.a, config.b, config.tau, config.stance_frequency,
            config.swing_frequency)
    if np.asarray(x).dtype != object:
        return _hopf_rates_jit(_floats(x, n), _floats(y, n), _floats(mu, n), K, *args,
                               1.0 if enabled else 0.0, config.lm_rest_rate,
                               np.empty(2 * n))
    from pydrake.symbolic import Expression, Formula, if_then_else
    lm_on = (if_then_else(enabled, Expression(1.0), Expression(0.0))
             if isinstance(enabled, Formula) else (1.0 if enabled else 0.0))
    return hopf_rates(np.asarray(x), np.asarray(y), np.asarray(mu), K, *args, lm_on,
                      config.lm_rest_rate, np.empty(2 * n, dtype=object))


def initial_oscillator_state(config: CpgConfig, n: int) -> np.ndarray:
    """[x; y] at t = 0: the configured hip start, LM oscillators at rest."""
    x0 = np.zeros(2 * n)
    x0[0:4] = config.initial_state[0:4]
    x0[n:n + 4] = config.initial_state[4:8]
    return x0


class CompiledHopfNetwork(Diagram):
    """The same network as :class:`HopfNetwork`, evaluated in C++.

    The right-hand side is :func:`network_derivatives` itself, traced once
    with pydrake.symbolic variables into a ``SymbolicVectorSystem``, so there
    is one home for the equations and no Python runs while it is simulated
    (the Python system costs three callbacks per plant step: the two RK2
    stages and the velocity targets). ``tests/test_cpg.py`` checks the two
    against each other.

    The continuous state is the deviation from the initial state,
    xi = s - s0 (so a default context starts at s0); the ports carry s itself.

    Inputs (as HopfNetwork): mu (n; exported only when ``mu_input``, else
        mu0), lm_enable (1, n = 8 only).
    State (continuous, 2n): xi = [x; y] - s0.
    Outputs: oscillator_state (2n), x (n), y (n), state_derivative (2n, 1/s).
    """

    def __init__(self, config: CpgConfig, num_oscillators: int = 8, *,
                 mu_input: bool = True):
        super().__init__()
        from pydrake.symbolic import MakeVectorVariable
        from pydrake.systems.primitives import (ConstantVectorSource, MatrixGain,
                                                Multiplexer, SymbolicVectorSystem)
        if num_oscillators not in (4, 8):
            raise ConfigError(
                f"num_oscillators = {num_oscillators} is not allowed: must be 4 or 8")
        n = self.n = num_oscillators
        self.config = config
        self.K = coupling_matrix(config.coupling_trot, config.coupling_lambda, n)
        s0 = self.initial_state = initial_oscillator_state(config, n)
        xi = MakeVectorVariable(2 * n, "xi")
        n_in = n + (1 if n == 8 else 0)
        u = MakeVectorVariable(n_in, "u")
        with np.errstate(all="ignore"):
            state = xi + s0
        enabled = (u[n] > 0.5) if n == 8 else True
        # numpy raises floating-point "invalid" flags while it applies ufuncs
        # to object arrays of expressions; nothing is evaluated here.
        with np.errstate(all="ignore"):
            f = network_derivatives(state[:n], state[n:], u[:n], enabled, config,
                                    self.K)
        builder = DiagramBuilder()
        dynamics = builder.AddNamedSystem("hopf_dynamics", SymbolicVectorSystem(
            state=xi, input=u, dynamics=f, output=np.concatenate([state, f])))
        if n == 8:
            mux = builder.AddNamedSystem("inputs", Multiplexer([n, 1]))
            builder.Connect(mux.get_output_port(), dynamics.get_input_port())
            mu_sink, enable_sink = mux.get_input_port(0), mux.get_input_port(1)
        else:
            mu_sink, enable_sink = dynamics.get_input_port(), None
        if mu_input:
            builder.ExportInput(mu_sink, "mu")
        else:
            mu0 = builder.AddNamedSystem(
                "mu0", ConstantVectorSource(np.full(n, config.mu0)))
            builder.Connect(mu0.get_output_port(), mu_sink)
        if enable_sink is not None:
            builder.ExportInput(enable_sink, "lm_enable")
        eye = np.eye(4 * n)
        for name, rows in (("oscillator_state", slice(0, 2 * n)), ("x", slice(0, n)),
                           ("y", slice(n, 2 * n)),
                           ("state_derivative", slice(2 * n, 4 * n))):
            gain = builder.AddNamedSystem(f"select_{name}", MatrixGain(eye[rows]))
            builder.Connect(dynamics.get_output_port(), gain.get_input_port())
            builder.ExportOutput(gain.get_output_port(), name)
        builder.BuildInto(self)
        self.set_name("hopf_network")


def simulate_network(config: CpgConfig, sim_time: float, *, n: int = 8, mu=None,
                     enable_at=None, dt: float = 5e-4):
    """Simulates the Python network alone (error-controlled, accuracy 1e-8,
    steps <= dt); returns (t, x, y) logged every dt. ``enable_at`` switches
    the LM oscillators on at that time (n = 8). For tests and figures."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput
    builder = DiagramBuilder()
    net = builder.AddSystem(HopfNetwork(config, n))
    if mu is not None:
        src = builder.AddSystem(ConstantVectorSource(np.full(net.n, mu)))
        builder.Connect(src.get_output_port(), net.GetInputPort("mu"))
    enable = None
    if n == 8:
        enable = builder.AddSystem(ConstantVectorSource([0.0]))
        builder.Connect(enable.get_output_port(), net.GetInputPort("lm_enable"))
    lx = LogVectorOutput(net.GetOutputPort("x"), builder, dt)
    ly = LogVectorOutput(net.GetOutputPort("y"), builder, dt)
    sim = Simulator(builder.Build())
    sim.get_mutable_integrator().set_maximum_step_size(dt)
    sim.get_mutable_integrator().set_target_accuracy(1e-8)
    ctx = sim.get_mutable_context()
    if enable_at is not None:
        sim.AdvanceTo(enable_at)
        enable.get_mutable_source_value(
            enable.GetMyMutableContextFromRoot(ctx)).SetFromVector([1.0])
    sim.AdvanceTo(sim_time)
    t = lx.FindLog(ctx).sample_times()
    return t, lx.FindLog(ctx).data(), ly.FindLog(ctx).data()
