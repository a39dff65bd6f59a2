"""JointMapping: oscillator outputs to the plant's desired joint state (Eqs. 1, 10, 14)."""

from __future__ import annotations

import math

import numba
import numpy as np
from pydrake.systems.framework import BasicVector, Diagram, DiagramBuilder, LeafSystem

from .amplitudes import hip_amplitude
from .config import CpgConfig, GaitConfig
from .frames import IS_FORE, KNEE_SIGN, LEGS
from .model import JointIndex, RunnerGeometry

#: Eq. 1: lateral foot displacement per unit slide travel x_L.
FORE_LINKAGE_RATIO = 5.5
HIND_LINKAGE_RATIO = 6.08


def linkage_ratio(leg: str) -> float:
    """Eq. 1: foot = 5.5 x_L (fore legs), 6.08 x_L (hind legs)."""
    return FORE_LINKAGE_RATIO if IS_FORE[leg] else HIND_LINKAGE_RATIO


def limit_pd_force(q_d, v_d, q, v, kp, kd, limit):
    """Targets whose PD force kp (q_d - q) + kd (v_d - v) stays within +-limit.

    Where the force would exceed the limit, the target becomes
    q_d' = q + F' / kp, v_d' = v with F' the force clipped to the limit.
    """
    force = kp * (q_d - q) + kd * (v_d - v)
    over = np.abs(force) > limit
    clipped = np.clip(force, -limit, limit)
    return (np.where(over, q + clipped / kp, q_d), np.where(over, v, v_d))


class _FloatOps:
    """Float arithmetic: joint_targets and crouch_angles run the source's
    numba-compiled float variant (the operations are ``_FLOAT`` below)."""


class _SymbolicOps:
    """The operations on pydrake.symbolic expressions
    (CompiledJointMapping traces joint_targets with them)."""

    @staticmethod
    def sqrt(v):
        from pydrake.symbolic import sqrt
        return sqrt(v)

    @staticmethod
    def abs(v):
        from pydrake.symbolic import abs as sym_abs
        return sym_abs(v)

    @staticmethod
    def acos(v):
        from pydrake.symbolic import acos
        return acos(v)

    @staticmethod
    def select(cond, a, b):
        from pydrake.symbolic import if_then_else
        if isinstance(cond, bool):
            return a if cond else b
        return if_then_else(cond, a, b)

    @staticmethod
    def clip(v, lo, hi):
        from pydrake.symbolic import max as sym_max, min as sym_min
        return sym_min(sym_max(v, lo), hi)

    @staticmethod
    def between(v, lo, hi):
        from pydrake.symbolic import logical_and
        return logical_and(v > lo, v < hi)


class _CrouchLeg:
    """The leg geometry crouch_angles needs, with the leg's knee sign."""

    def __init__(self, leg, knee_sign):
        self.thigh_length, self.shank_length = leg.thigh_length, leg.shank_length
        self.thigh_angle, self.shank_angle = leg.thigh_angle, leg.shank_angle
        self.hip_to_foot = leg.hip_to_foot
        self.knee_sign = knee_sign
        l_h, l_k, d = self.thigh_length, self.shank_length, self.hip_to_foot
        self.rest_thigh_angle = math.acos((l_h * l_h + d * d - l_k * l_k) / (2.0 * l_h * d))
        self.rest_shank_angle = math.acos((l_k * l_k + d * d - l_h * l_h) / (2.0 * l_k * d))

    def row(self):
        """[l_h, l_k, d, rest theta, rest gamma, knee sign] (the kernels' form)."""
        return [self.thigh_length, self.shank_length, self.hip_to_foot,
                self.rest_thigh_angle, self.rest_shank_angle, self.knee_sign]


# ----------------------------------------------------------------------------
# The equations, once. ``_crouch_source`` and ``_targets_source`` are written
# with the operations select / clip / between / sqrt / fabs / acos / crouch
# as global names; ``_variant`` binds them to float functions (compiled by
# numba: the Python and fused controllers) or to pydrake.symbolic ones
# (CompiledJointMapping traces the same source).

def _unbound(*args):
    raise RuntimeError("an operation of the joint-map source: call a variant "
                       "(_targets_float, _targets_symbolic), not the source")


select = clip = between = sqrt = fabs = acos = crouch = _unbound


def _crouch_source(l_h, l_k, d, rest_theta, rest_gamma, knee_sign, drop):
    h = d - drop
    theta = acos((l_h * l_h + h * h - l_k * l_k) / (2.0 * l_h * h))
    gamma = acos((l_k * l_k + h * h - l_h * l_h) / (2.0 * l_k * h))
    dt = theta - rest_theta
    ds = gamma - rest_gamma
    return -knee_sign * dt, -knee_sign * (dt + ds)


def _targets_source(P, hip_scale, unit, x, y, dx, dy, mu, knee_amplitude,
                    lm_slide_amplitude, lm_foot_offset, leg_hold, lm_gain,
                    lm_force_limit, lm_joint_state, drop, has_hold, has_gain,
                    has_limit, has_drop, always_crouch, out):
    na = out.shape[0] // 2
    for k in range(2 * na):
        out[k] = 0.0
    n8 = x.shape[0] == 8
    for i in range(4):
        i_hip, i_knee, i_lm = int(P[i, 0]), int(P[i, 1]), int(P[i, 2])
        keep = 1.0
        if has_hold:
            keep = 1.0 - clip(leg_hold[i], 0.0, 1.0)
        # Hip, Eq. 10 scaling.
        q_hip = hip_scale * x[i] * keep
        v_hip = hip_scale * dx[i] * keep
        # Knee, Eq. 14 (second case fixed: 0 for y > 0, stance).
        gain = P[i, 3] * knee_amplitude[i] / sqrt(mu[i]) * keep
        swing = y[i] <= 0.0
        q_knee = select(swing, gain * y[i], 0.0)
        v_knee = select(swing, gain * dy[i], 0.0)
        if has_drop and (always_crouch or drop != 0.0):
            hip_off, knee_off = crouch(P[i, 9], P[i, 10], P[i, 11], P[i, 12], P[i, 13],
                                       P[i, 3], drop)
            q_hip = q_hip + hip_off
            q_knee = q_knee + knee_off
        # LM, Eq. 1: foot = ratio x_L, x_L = X_L x_{4+i} / sqrt(mu0).
        foot = lm_foot_offset[i]
        foot_rate = 0.0
        if n8:
            amp = lm_slide_amplitude[i] * P[i, 4] * unit
            foot = foot + amp * x[4 + i]
            foot_rate = amp * dx[4 + i]
        lo, hi = P[i, 5], P[i, 6]
        q_lm = clip(-foot, lo, hi)
        v_lm = select(between(-foot, lo, hi), -foot_rate, 0.0)
        q_meas, v_meas = lm_joint_state[i], lm_joint_state[4 + i]
        if has_gain:
            q_lm = q_meas + lm_gain[i] * (q_lm - q_meas)
            v_lm = v_meas + lm_gain[i] * (v_lm - v_meas)
        if has_limit:
            # limit_pd_force, one joint.
            limit = lm_force_limit[i]
            force = P[i, 7] * (q_lm - q_meas) + P[i, 8] * (v_lm - v_meas)
            over = fabs(force) > limit
            q_lm = select(over, q_meas + clip(force, -limit, limit) / P[i, 7], q_lm)
            v_lm = select(over, v_meas, v_lm)
        out[i_hip] = q_hip
        out[na + i_hip] = v_hip
        out[i_knee] = q_knee
        out[na + i_knee] = v_knee
        out[i_lm] = q_lm
        out[na + i_lm] = v_lm
    return out


def _variant(fn, names: dict):
    """``fn`` with its global names in ``names`` rebound."""
    import types
    space = dict(fn.__globals__)
    space.update(names)
    return types.FunctionType(fn.__code__, space, fn.__name__, fn.__defaults__,
                              fn.__closure__)


def _float_select(cond, a, b):
    return a if cond else b


def _float_clip(v, lo, hi):
    return min(max(v, lo), hi)


def _float_between(v, lo, hi):
    return lo < v < hi


_FLOAT = {"select": numba.njit(_float_select), "clip": numba.njit(_float_clip),
          "between": numba.njit(_float_between), "sqrt": math.sqrt, "fabs": abs,
          "acos": math.acos}
_crouch_float = numba.njit(cache=True)(_variant(_crouch_source, _FLOAT))
_targets_float = numba.njit(cache=True)(
    _variant(_targets_source, {**_FLOAT, "crouch": _crouch_float}))
_SYMBOLIC = {"select": _SymbolicOps.select, "clip": _SymbolicOps.clip,
             "between": _SymbolicOps.between, "sqrt": _SymbolicOps.sqrt,
             "fabs": _SymbolicOps.abs, "acos": _SymbolicOps.acos}
_crouch_symbolic = _variant(_crouch_source, _SYMBOLIC)
_targets_symbolic = _variant(_targets_source, {**_SYMBOLIC, "crouch": _crouch_symbolic})


def crouch_angles(leg, drop, ops=_FloatOps):
    """(hip, knee) offsets (rad) that lower the hip by ``drop`` (m) with the
    foot kept under it: two-link inverse kinematics of the leg (thigh l_h at
    theta, shank l_k at gamma from vertical, hip-foot distance d).

    With h = d - drop the thigh's angle from the hip-foot line becomes
    theta' = acos((l_h^2 + h^2 - l_k^2) / (2 l_h h)), the shank's gamma' =
    acos((l_k^2 + h^2 - l_h^2) / (2 l_k h)); both fold further by dt = theta'
    - theta and ds = gamma' - gamma (theta, gamma: the same formulas at
    drop = 0, so no drop gives exactly 0). The hip turns by -sign dt and the
    knee by -sign (dt + ds), sign = KNEE_SIGN (+1 elbow fore legs, -1 knee
    hind legs), so that drop > 0 flexes every leg the way its swing does.
    """
    fn = _crouch_symbolic if ops is _SymbolicOps else _crouch_float
    return fn(*leg.row(), drop)


def joint_targets(m, x, y, dx, dy, mu, knee_amplitude, lm_slide_amplitude,
                  lm_foot_offset, leg_hold, lm_gain, lm_force_limit,
                  lm_joint_state, ops=_FloatOps, body_drop=None):
    """[q_d; v_d] (2 na values) for mapping constants ``m`` (a JointMapping):
    the equations of the JointMapping docstring, leg by leg.

    Inputs are sequences (floats or symbolic expressions); ``leg_hold``,
    ``lm_gain``, ``lm_force_limit`` and ``body_drop`` (a 1-vector, m) may be
    None (not used), the others carry their defaults. The crouch of
    ``body_drop`` (:func:`crouch_angles`) adds to the hip and knee targets of
    every leg, held legs included. One source (``_targets_source``) for the
    Python, fused and compiled systems, so the equations have one home:
    floats run it compiled by numba, ``ops=_SymbolicOps`` traces it.
    """
    z4 = m._zero4
    args = [leg_hold, lm_gain, lm_force_limit]
    flags = [a is not None for a in args]
    has_drop = body_drop is not None
    if ops is _SymbolicOps:
        arr = lambda v: np.asarray(v, dtype=object)          # noqa: E731
        args = [arr(a) if a is not None else z4 for a in args]
        return _targets_symbolic(
            m.kernel_constants, m.hip_scale, m.unit, arr(x), arr(y), arr(dx), arr(dy),
            arr(mu), arr(knee_amplitude), arr(lm_slide_amplitude), arr(lm_foot_offset),
            *args, np.asarray(lm_joint_state), body_drop[0] if has_drop else 0.0,
            *flags, has_drop, True, np.empty(2 * m.na, dtype=object))
    def f(v):
        return np.ascontiguousarray(v, dtype=float)
    args = [f(a) if a is not None else z4 for a in args]
    return _targets_float(
        m.kernel_constants, m.hip_scale, m.unit, f(x), f(y), f(dx), f(dy), f(mu),
        f(knee_amplitude), f(lm_slide_amplitude), f(lm_foot_offset), *args,
        f(lm_joint_state), float(body_drop[0]) if has_drop else 0.0, *flags, has_drop,
        False, np.empty(2 * m.na))


class JointMapping(LeafSystem):
    """Maps the CPG outputs to joint targets [q_d; v_d] for the in-plant PD.

    Per leg i (1 LF, 2 RF, 3 RH, 4 LH):

    * hip (Eq. 10): q_hip = s_h x_i with s_h = A_h0 / sqrt(mu0) rad per
      oscillator unit, A_h0 = arctan((s/2)/d), s = v T / 2. An adapted mu
      (Eq. 10) scales the hip amplitude to A_h = s_h sqrt(mu).
    * knee (Eq. 14, misprint fixed): q_knee = sign (A_k / A_h) s_h y_i for
      y_i <= 0 (swing) and 0 for y_i > 0 (stance); sign = +1 for the elbow
      fore legs, -1 for the knee hind legs. With y scaled like x this is
      sign A_k y_i / sqrt(mu_i).
    * LM (Eq. 1): slide x_L = X_L x_{4+i} / sqrt(mu0), where X_L is the slide
      amplitude commanded for the leg; the foot moves laterally by
      foot = ratio x_L (ratio 5.5 fore, 6.08 hind). The prismatic joint that
      models the linkage moves the leg by the foot displacement itself:
      q_lm = -(foot + offset) (positive foot = the paper's +lateral, the
      robot's right; the joint's positive axis is the robot's left), limited
      to the joint's travel. With X_L > 0 a swing foot moves to the right, in
      phase with its hip (x rises in swing).

    Inputs:
        x (n), y (n), state_derivative (2n): from HopfNetwork (unitless, 1/s).
        mu (n, optional): current amplitude parameters; default mu0.
        knee_amplitude (4, rad, optional): A_k per leg; default gait.knee_amplitude.
        lm_slide_amplitude (4, m, optional): X_L per leg (signed); default 0.
        lm_foot_offset (4, m, optional): static lateral foot offset per leg
            (positive right), for strategies that widen the stance; default 0.
        leg_hold (4, optional): 0..1 per leg; 1 stops the leg's hip and knee
            at zero (foot down under the hip), for the 'brace' strategy;
            default 0.
        lm_force_limit (4, N, optional): largest lateral force the in-plant PD
            of each LM joint may exert; the target is moved towards the
            measured state so that kp (q_d - q) + kd (v_d - v) stays within
            it (compliant "yield"); default unlimited.
        lm_gain (4, optional): factor G per leg on the LM tracking error: the
            target becomes q + G (q_d - q), v + G (v_d - v), i.e. the in-plant
            PD acts G times stiffer (the trot keeps compliant lateral legs,
            the reflex asks for stiff ones); default 1.
        body_drop (1, m, optional): lower the body by this much, feet kept
            under the hips (crouch_angles); default 0.
        lm_joint_state (8, optional): measured LM positions (m) and
            velocities (m/s); needed with lm_force_limit and lm_gain.

    Output:
        desired_state (24): [q_d; v_d] in the plant's actuator order (rad, rad/s).
    """

    def __init__(self, cpg: CpgConfig, gait: GaitConfig,
                 geometry: RunnerGeometry, index: JointIndex,
                 num_oscillators: int = 8):
        super().__init__()
        n = self.n = num_oscillators
        self.mu0 = cpg.mu0
        self.hip_amplitude0 = hip_amplitude(
            gait.forward_speed, cpg.gait_period, geometry.hip_to_foot)
        self.hip_scale = self.hip_amplitude0 / np.sqrt(cpg.mu0)
        self.knee_amplitude0 = gait.knee_amplitude
        self.knee_sign = np.array([KNEE_SIGN[leg] for leg in LEGS])
        self.ratio = np.array([linkage_ratio(leg) for leg in LEGS])
        lm_lo = np.array([geometry.legs[leg].lm_limits[0] for leg in LEGS])
        lm_hi = np.array([geometry.legs[leg].lm_limits[1] for leg in LEGS])
        self.lm_limits = (lm_lo, lm_hi)
        na = index.num_actuators
        self.na = na
        self.i_lm = np.array([index.actuator[(leg, "lm")] for leg in LEGS])
        self.i_hip = np.array([index.actuator[(leg, "hip")] for leg in LEGS])
        self.i_knee = np.array([index.actuator[(leg, "knee")] for leg in LEGS])

        self.x_port = self.DeclareVectorInputPort("x", n)
        self.y_port = self.DeclareVectorInputPort("y", n)
        self.xdot_port = self.DeclareVectorInputPort("state_derivative", 2 * n)
        self.mu_port = self.DeclareVectorInputPort("mu", n)
        self.knee_port = self.DeclareVectorInputPort("knee_amplitude", 4)
        self.lm_amp_port = self.DeclareVectorInputPort("lm_slide_amplitude", 4)
        self.lm_offset_port = self.DeclareVectorInputPort("lm_foot_offset", 4)
        self.hold_port = self.DeclareVectorInputPort("leg_hold", 4)
        self.force_limit_port = self.DeclareVectorInputPort("lm_force_limit", 4)
        self.lm_gain_port = self.DeclareVectorInputPort("lm_gain", 4)
        self.lm_state_port = self.DeclareVectorInputPort("lm_joint_state", 8)
        self.body_drop_port = self.DeclareVectorInputPort("body_drop", 1)
        self.legs = [_CrouchLeg(geometry.legs[leg], KNEE_SIGN[leg]) for leg in LEGS]
        self.lm_kp = np.array([index.gains[(leg, "lm")][0] for leg in LEGS])
        self.lm_kd = np.array([index.gains[(leg, "lm")][1] for leg in LEGS])
        self.DeclareVectorOutputPort("desired_state", 2 * na, self._calc)
        # Per leg, the kernels' constants (_targets_source):
        # [i_hip, i_knee, i_lm, knee sign, ratio, lm lo, lm hi, lm kp, lm kd,
        #  l_h, l_k, d, rest theta, rest gamma].
        self.unit = 1.0 / math.sqrt(self.mu0)
        self.kernel_constants = np.array([
            [self.i_hip[i], self.i_knee[i], self.i_lm[i], self.knee_sign[i],
             self.ratio[i], lm_lo[i], lm_hi[i], self.lm_kp[i], self.lm_kd[i],
             *self.legs[i].row()[:5]] for i in range(4)], dtype=float)
        self._mu0 = np.full(n, self.mu0)
        self._a_k0 = np.full(4, self.knee_amplitude0)
        self._zero4 = np.zeros(4)
        self._qv = np.zeros(2 * na)        # [q_d; v_d], reused every call
        self._q, self._v = self._qv[:na], self._qv[na:]

    def _connected(self, context) -> dict:
        """Which optional inputs have values (connected or fixed)."""
        return {name: port.HasValue(context) for name, port in (
            ("mu", self.mu_port), ("knee", self.knee_port),
            ("lm_amp", self.lm_amp_port), ("offset", self.lm_offset_port),
            ("hold", self.hold_port), ("limit", self.force_limit_port),
            ("gain", self.lm_gain_port), ("drop", self.body_drop_port))}

    def _calc(self, context, output: BasicVector):
        n = self.n
        wired = self._connected(context)
        dxy = self.xdot_port.Eval(context)

        def value(key, port, default):
            return port.Eval(context) if wired[key] else default

        needs_meas = wired["gain"] or wired["limit"]
        out = joint_targets(
            self, self.x_port.Eval(context), self.y_port.Eval(context),
            dxy[:n], dxy[n:],
            value("mu", self.mu_port, self._mu0),
            value("knee", self.knee_port, self._a_k0),
            value("lm_amp", self.lm_amp_port, self._zero4),
            value("offset", self.lm_offset_port, self._zero4),
            value("hold", self.hold_port, None),
            value("gain", self.lm_gain_port, None),
            value("limit", self.force_limit_port, None),
            self.lm_state_port.Eval(context) if needs_meas else np.zeros(8),
            body_drop=value("drop", self.body_drop_port, None))
        output.SetFromVector(out)


class CompiledJointMapping(Diagram):
    """The same map as :class:`JointMapping`, evaluated in C++.

    :func:`joint_targets` traced once with pydrake.symbolic variables into a
    stateless ``SymbolicVectorSystem`` behind a Multiplexer: no Python runs
    when the plant reads its targets every step. Inputs named in
    ``optional_inputs`` become ports; the others take JointMapping's
    defaults, folded in at trace time. ``tests/test_joints.py`` checks it
    against the Python system.

    Ports: as JointMapping (x, y, state_derivative, then the optional ones
    that are enabled; lm_joint_state when lm_gain or lm_force_limit is),
    output desired_state (2 na).
    """

    OPTIONAL = ("mu", "knee_amplitude", "lm_slide_amplitude", "lm_foot_offset",
                "leg_hold", "lm_gain", "lm_force_limit", "body_drop")

    def __init__(self, cpg: CpgConfig, gait: GaitConfig, geometry: RunnerGeometry,
                 index: JointIndex, num_oscillators: int = 8, *,
                 optional_inputs=()):
        super().__init__()
        from pydrake.symbolic import MakeVectorVariable
        from pydrake.systems.primitives import Multiplexer, SymbolicVectorSystem
        unknown = set(optional_inputs) - set(self.OPTIONAL)
        if unknown:
            raise ValueError(f"unknown JointMapping inputs {sorted(unknown)}: "
                             f"must be among {self.OPTIONAL}")
        # The Python system holds the constants (and documents them).
        m = self.constants = JointMapping(cpg, gait, geometry, index, num_oscillators)
        n = num_oscillators
        sizes = {"x": n, "y": n, "state_derivative": 2 * n, "mu": n,
                 "knee_amplitude": 4, "lm_slide_amplitude": 4, "lm_foot_offset": 4,
                 "leg_hold": 4, "lm_gain": 4, "lm_force_limit": 4, "lm_joint_state": 8,
                 "body_drop": 1}
        ports = ["x", "y", "state_derivative"] + [
            k for k in self.OPTIONAL if k in optional_inputs]
        if "lm_gain" in optional_inputs or "lm_force_limit" in optional_inputs:
            ports.append("lm_joint_state")
        var = {k: MakeVectorVariable(sizes[k], k) for k in ports}
        defaults = {"mu": m._mu0, "knee_amplitude": m._a_k0,
                    "lm_slide_amplitude": m._zero4, "lm_foot_offset": m._zero4,
                    "leg_hold": None, "lm_gain": None, "lm_force_limit": None,
                    "lm_joint_state": np.zeros(8), "body_drop": None}
        arg = {k: var.get(k, defaults.get(k)) for k in sizes}
        dxy = arg["state_derivative"]
        with np.errstate(all="ignore"):
            out = joint_targets(
                m, arg["x"], arg["y"], dxy[:n], dxy[n:], arg["mu"],
                arg["knee_amplitude"], arg["lm_slide_amplitude"],
                arg["lm_foot_offset"], arg["leg_hold"], arg["lm_gain"],
                arg["lm_force_limit"], arg["lm_joint_state"], ops=_SymbolicOps,
                body_drop=arg["body_drop"])
        u = np.concatenate([var[k] for k in ports])
        builder = DiagramBuilder()
        # A stateless (or discrete) SymbolicVectorSystem fails in a diagram
        # with continuous state (Drake asks every leaf for derivatives): one
        # constant continuous state (dz/dt = 0) that nothing reads.
        z = MakeVectorVariable(1, "unused")
        system = builder.AddNamedSystem("joint_targets", SymbolicVectorSystem(
            state=z, input=u, dynamics=[0.0 * z[0]],
            output=np.array(out, dtype=object)))
        mux = builder.AddNamedSystem("inputs", Multiplexer([sizes[k] for k in ports]))
        builder.Connect(mux.get_output_port(), system.get_input_port())
        for i, k in enumerate(ports):
            builder.ExportInput(mux.get_input_port(i), k)
        builder.ExportOutput(system.get_output_port(), "desired_state")
        builder.BuildInto(self)
        self.set_name("joint_mapping")

    @property
    def hip_amplitude0(self) -> float:
        return self.constants.hip_amplitude0

    @property
    def hip_scale(self) -> float:
        return self.constants.hip_scale
