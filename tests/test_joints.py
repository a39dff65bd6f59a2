"""The joint map block (Eqs. 1, 10, 14, the LM tracking rules and the
crouch) against hand-computed values."""

import math

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from runner_drake.config import CpgConfig, GaitConfig
from runner_drake.core.block import Inputs
from runner_drake.core.joints import JointMap
from runner_drake.core.joints import crouch_angles, limit_pd_force
from runner_drake.frames import LEGS
from runner_drake.robots.runner import RUNNER
from runner_drake.systems.adapter import BlockSystem
from runner_drake.systems.model import make_runner


@pytest.fixture(scope="module")
def parts():
    _, _, _, geo, index = make_runner(DiagramBuilder())
    return geo, index


def evaluate(mapping, x, y, dxy, **optional):
    out = mapping.outputs["desired_state"].fn(
        Inputs(cpg_x=x, cpg_y=y, state_derivative=dxy, **optional))
    na = len(out) // 2
    return out[:na], out[na:]


def test_hip_knee_lm_by_hand(parts):
    geo, index = parts
    cpg, gait = CpgConfig(), GaitConfig(forward_speed=0.3, knee_amplitude=0.4)
    m = JointMap(cpg, gait, geo, index)
    d = geo.hip_to_foot
    # Eq. 10: s = v T / 2, A_h = arctan((s / 2) / d).
    a_h = math.atan((0.3 * 0.6 / 2 / 2) / d)
    assert m.hip_amplitude0 == pytest.approx(a_h)
    x = np.array([0.5, -0.5, 0.9, -1.0, 0.5, -0.2, 0.0, 1.0])
    y = np.array([0.8, -0.8, -0.3, 0.2, 0.1, 0.1, 0.1, 0.1])
    dxy = np.arange(16) * 0.1 - 0.8
    q, v = evaluate(m, x, y, dxy, lm_slide_amplitude=np.array([0.01, 0.02, -0.01, 0.0]))
    for i, leg in enumerate(LEGS):
        assert q[index.actuator[(leg, "hip")]] == pytest.approx(a_h * x[i])
        assert v[index.actuator[(leg, "hip")]] == pytest.approx(a_h * dxy[i])
        # Eq. 14: sign (A_k / A_h) y in swing (y <= 0), 0 in stance.
        sign = +1 if leg in ("lf", "rf") else -1
        expect = sign * 0.4 * y[i] if y[i] <= 0 else 0.0
        assert q[index.actuator[(leg, "knee")]] == pytest.approx(expect)
    # Leg 2 (RF, elbow) in swing: knee flexes negative; leg 3 (RH, knee) positive.
    assert q[index.actuator[("rf", "knee")]] < 0
    assert q[index.actuator[("rh", "knee")]] > 0
    # Eq. 1: foot = 5.5 x_L fore, 6.08 x_L hind; positive foot = robot's right
    # = the prismatic LM joint towards -y.
    amps = [0.01, 0.02, -0.01, 0.0]
    for i, leg in enumerate(LEGS):
        foot = RUNNER.linkage_ratio[leg] * amps[i] * x[4 + i]
        assert q[index.actuator[(leg, "lm")]] == pytest.approx(-foot)
        assert v[index.actuator[(leg, "lm")]] == pytest.approx(
            -RUNNER.linkage_ratio[leg] * amps[i] * dxy[4 + i])
    assert RUNNER.linkage_ratio["lf"] == 5.5 and RUNNER.linkage_ratio["rh"] == 6.08


def test_adapted_mu_scales_hip_and_keeps_knee_amplitude(parts):
    geo, index = parts
    m = JointMap(CpgConfig(), GaitConfig(), geo, index)
    mu = np.full(8, 2.25)           # sqrt(mu) = 1.5
    x = np.full(8, 1.5)
    y = np.array([-1.5, 0.2, -1.5, 0.2, 0, 0, 0, 0])
    q, _ = evaluate(m, x, y, np.zeros(16), mu=mu)
    i_hip = index.actuator[("lf", "hip")]
    assert q[i_hip] == pytest.approx(1.5 * m.hip_amplitude0)
    # At the bottom of the swing (y = -sqrt(mu)) the knee reaches A_k.
    assert q[index.actuator[("lf", "knee")]] == pytest.approx(-GaitConfig().knee_amplitude)
    assert q[index.actuator[("rh", "knee")]] == pytest.approx(GaitConfig().knee_amplitude)
    assert q[index.actuator[("lh", "knee")]] == 0.0     # stance


def test_lm_targets_stay_in_joint_limits(parts):
    geo, index = parts
    m = JointMap(CpgConfig(), GaitConfig(), geo, index)
    q, _ = evaluate(m, np.ones(8), np.zeros(8), np.zeros(16),
                    lm_slide_amplitude=np.full(4, 1.0))
    for leg in LEGS:
        lo, hi = geo.legs[leg].lm_limits
        assert lo <= q[index.actuator[(leg, "lm")]] <= hi


def test_four_oscillator_mapping_holds_lm_at_zero(parts):
    geo, index = parts
    m = JointMap(CpgConfig(), GaitConfig(), geo, index, num_oscillators=4)
    q, v = evaluate(m, np.ones(4), -np.ones(4), np.ones(8))
    for leg in LEGS:
        assert q[index.actuator[(leg, "lm")]] == 0.0
        assert v[index.actuator[(leg, "lm")]] == 0.0


def test_lm_gain_and_force_limit(parts):
    geo, index = parts
    m = JointMap(CpgConfig(), GaitConfig(), geo, index)
    kp, kd = index.gains[("lf", "lm")]
    meas = np.array([0.01, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0])
    offset = np.array([0.05, 0.0, 0.0, 0.0])      # foot 5 cm right: q_lm = -0.05
    q, v = evaluate(m, np.zeros(8), np.zeros(8), np.zeros(16), lm_foot_offset=offset,
                    lm_joint_state=meas, lm_gain=np.full(4, 3.0))
    i = index.actuator[("lf", "lm")]
    # q + G (q_d - q), v + G (v_d - v)
    assert q[i] == pytest.approx(0.01 + 3.0 * (-0.05 - 0.01))
    assert v[i] == pytest.approx(0.1 + 3.0 * (0.0 - 0.1))
    # With a 20 N limit the PD force kp (q_d - q) + kd (v_d - v) is 20 N at most.
    q, v = evaluate(m, np.zeros(8), np.zeros(8), np.zeros(16), lm_foot_offset=offset,
                    lm_joint_state=meas, lm_force_limit=np.full(4, 20.0))
    force = kp * (q[i] - 0.01) + kd * (v[i] - 0.1)
    assert abs(force) == pytest.approx(20.0)
    qd, vd = limit_pd_force(np.array([0.0]), np.array([0.0]), np.array([0.0]),
                            np.array([0.0]), np.array([kp]), np.array([kd]), np.array([5.0]))
    assert qd[0] == 0.0 and vd[0] == 0.0           # inside the limit: unchanged


@pytest.mark.parametrize("gain", [2.0, 7.0])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_lm_damping_exponent_keeps_the_damping_ratio(parts, gain, sign):
    """With exponent 0.5 the boosted LM joint acts G times stiffer and
    sqrt(G) times more damped: the damping ratio kd' / (2 sqrt(kp' m)) of the
    in-plant PD stays what it is. With 1 (the default) both scale by G. For
    a foot moving either way, on a fore and a hind leg."""
    geo, index = parts
    q0, v0 = 0.02 * sign, 0.3 * sign
    offset = np.full(4, 0.04 * sign)              # target q_lm = -0.04 sign
    forces = {}
    for e in (1.0, 0.5):
        m = JointMap(CpgConfig(), GaitConfig(), geo, index, lm_damping_exponent=e)
        meas = np.array([q0] * 4 + [v0] * 4)
        q, v = evaluate(m, np.zeros(8), np.zeros(8), np.zeros(16), lm_foot_offset=offset,
                        lm_joint_state=meas, lm_gain=np.full(4, gain))
        for leg in ("lf", "rh"):
            i = index.actuator[(leg, "lm")]
            kp, kd = index.gains[(leg, "lm")]
            # The PD force is kp G (q_t - q) + kd G^e (0 - v).
            assert q[i] == pytest.approx(q0 + gain * (-0.04 * sign - q0))
            assert v[i] == pytest.approx(v0 - gain ** e * v0)
            forces[(e, leg)] = (kp * (q[i] - q0), kd * (v[i] - v0))
    for leg in ("lf", "rh"):
        kd = index.gains[(leg, "lm")][1]
        spring1, damp1 = forces[(1.0, leg)]
        spring5, damp5 = forces[(0.5, leg)]
        assert spring5 == pytest.approx(spring1)                  # stiffness: G either way
        assert damp1 == pytest.approx(-gain * kd * v0)
        assert damp5 == pytest.approx(-math.sqrt(gain) * kd * v0)


def test_lm_damping_exponent_outside_its_range_is_refused(parts):
    geo, index = parts
    with pytest.raises(ValueError, match="lm_damping_exponent"):
        JointMap(CpgConfig(), GaitConfig(), geo, index, lm_damping_exponent=1.5)


@pytest.mark.parametrize("n", [4, 8])
def test_the_leaf_system_gives_the_blocks_targets(parts, n):
    """The block diagram's joint_mapping system (the adapter over the block)
    gives the block's own targets at random inputs, with every reflex input
    wired, including clipped LM travel and force-limited legs."""
    geo, index = parts
    block = JointMap(CpgConfig(), GaitConfig(), geo, index, n)
    system = BlockSystem(block)
    rng = np.random.default_rng(7)
    for _ in range(10):
        inputs = dict(
            cpg_x=rng.normal(size=n), cpg_y=rng.normal(size=n),
            state_derivative=rng.normal(scale=10, size=2 * n),
            mu=rng.uniform(0.5, 2, n), knee_amplitude=rng.uniform(0.2, 0.6, 4),
            lm_slide_amplitude=rng.normal(scale=0.05, size=4),
            lm_foot_offset=rng.normal(scale=0.1, size=4),
            leg_hold=rng.uniform(-0.2, 1.2, 4), lm_gain=rng.uniform(1, 5, 4),
            lm_force_limit=rng.uniform(10, 400, 4),
            lm_joint_state=rng.normal(scale=0.1, size=8),
            body_drop=rng.uniform(0.0, 0.12, 1))
        ctx = system.CreateDefaultContext()
        for name, value in inputs.items():
            system.GetInputPort(name).FixValue(ctx, value)
        want = block.outputs["desired_state"].fn(Inputs(**inputs))
        np.testing.assert_array_equal(system.GetOutputPort("desired_state").Eval(ctx), want)


def test_leg_hold_stops_hip_and_knee_and_keeps_lm(parts):
    geo, index = parts
    m = JointMap(CpgConfig(), GaitConfig(), geo, index)
    x = np.full(8, 0.8)
    y = np.full(8, -0.5)
    offset = np.array([0.02, 0.0, 0.0, 0.0])
    free, _ = evaluate(m, x, y, np.ones(16), lm_foot_offset=offset)
    half, _ = evaluate(m, x, y, np.ones(16), lm_foot_offset=offset,
                       leg_hold=np.array([0.5, 1.0, 0.0, 2.0]))
    for i, leg in enumerate(LEGS):
        keep = 1.0 - min(max([0.5, 1.0, 0.0, 2.0][i], 0.0), 1.0)
        for kind in ("hip", "knee"):
            k = index.actuator[(leg, kind)]
            assert half[k] == pytest.approx(keep * free[k])
        assert half[index.actuator[(leg, "lm")]] == free[index.actuator[(leg, "lm")]]


def test_crouch_lowers_the_hips_with_the_feet_under_them(parts):
    """body_drop: the crouch angles put each foot straight under its hip,
    lower by the drop (forward kinematics of the plant), and bend every leg
    the way its swing does (elbows back on the fore legs, knees forward on the
    hind legs)."""
    builder = DiagramBuilder()
    plant, _, model, geo, index = make_runner(builder)
    ctx = plant.CreateDefaultContext()
    q = plant.GetPositions(ctx)
    for drop in (0.0, 0.05, 0.10):
        for leg in LEGS:
            g = geo.legs[leg]
            hip, knee = crouch_angles(g, RUNNER.knee_sign[leg], drop)
            q[index.position[(leg, "hip")]] = hip
            q[index.position[(leg, "knee")]] = knee
            if drop > 0:
                assert np.sign(knee) == -RUNNER.knee_sign[leg]
        plant.SetPositions(ctx, q)
        for leg in LEGS:
            foot = plant.GetBodyByName(f"{leg}_foot", model).EvalPoseInWorld(ctx).translation()
            hip_frame = plant.GetBodyByName(f"{leg}_thigh", model).EvalPoseInWorld(ctx).translation()
            assert foot[0] - hip_frame[0] == pytest.approx(0.0, abs=1e-9)
            assert hip_frame[2] - foot[2] == pytest.approx(geo.legs[leg].hip_to_foot - drop,
                                                           abs=1e-9)


@pytest.mark.parametrize("n", [4, 8])
def test_velocity_targets_are_the_derivative_of_the_position_targets(parts, n):
    """Along a Hopf trajectory (the network block's own derivative), every
    v_d equals the finite difference of q_d, knees in swing included: the
    knee, hip and LM velocity targets have the position targets' signs and
    scales. The knee's swing/stance switch makes its q_d kink at y = 0, so
    samples where a y crosses zero are left out."""
    from runner_drake.core.cpg import HopfNetwork
    geo, index = parts
    cpg = CpgConfig()
    network = HopfNetwork(cpg, n)
    m = JointMap(cpg, GaitConfig(), geo, index, n)
    slide = np.array([0.01, -0.02, 0.015, 0.005])
    drive = Inputs(lm_enable=1.0)
    s = network.state0.copy()
    s[:n] = [0.9, -0.9, 0.9, -0.9, 0.3, -0.3, 0.3, -0.3][:n]
    s[n:] = [-0.4, 0.4, -0.4, 0.4, 0.2, -0.2, 0.2, -0.2][:n]
    h = 1e-6
    checked = 0
    knee_speed = 0.0
    knees = [index.actuator[(leg, "knee")] for leg in LEGS]
    for _ in range(300):
        ds = network.derivatives(s, drive)
        q0, v0 = evaluate(m, s[:n], s[n:], ds, lm_slide_amplitude=slide)
        s1 = s + h * ds
        q1, _ = evaluate(m, s1[:n], s1[n:], network.derivatives(s1, drive),
                         lm_slide_amplitude=slide)
        if np.all(np.sign(s[n:n + 4]) == np.sign(s1[n:n + 4])):
            np.testing.assert_allclose((q1 - q0) / h, v0, rtol=1e-3, atol=1e-4)
            checked += 1
            knee_speed = max(knee_speed, float(np.max(np.abs(v0[knees]))))
        s = s + 2e-3 * ds                      # walk along the trajectory
    assert checked > 250
    assert knee_speed > 1.0                    # swinging knees were checked (rad/s)


def test_limit_pd_force_by_hand():
    from runner_drake.core.joints import limit_pd_force
    kp, kd, limit = 1000.0, 20.0, 50.0
    q_d = np.array([0.01, 0.2, -0.2, 0.03])
    v_d = np.array([0.5, 0.0, 0.0, -1.0])
    q = np.array([0.0, 0.1, -0.1, 0.0])
    v = np.array([0.0, 0.5, -0.5, 0.0])
    q2, v2 = limit_pd_force(q_d, v_d, q, v, kp, kd, limit)
    force = kp * (q_d - q) + kd * (v_d - v)                 # 20, 90, -90, 10 N
    np.testing.assert_allclose(force, [20.0, 90.0, -90.0, 10.0])
    # Within the limit: unchanged; over it: q + F_lim / kp with the measured v.
    np.testing.assert_allclose(q2, [0.01, 0.1 + 0.05, -0.1 - 0.05, 0.03])
    np.testing.assert_allclose(v2, [0.5, 0.5, -0.5, -1.0])
    # The damping term counts: 40 N of spring alone is within 50 N, with
    # kd (v_d - v) = 20 N it is over: q + 50 / kp and the measured v.
    q4, v4 = limit_pd_force(np.array([0.04]), np.array([0.5]), np.array([0.0]),
                            np.array([-0.5]), kp, kd, limit)
    assert (q4[0], v4[0]) == pytest.approx((0.05, -0.5))
    q5, v5 = limit_pd_force(np.array([-0.04]), np.array([-0.5]), np.array([0.0]),
                            np.array([0.5]), kp, kd, limit)
    assert (q5[0], v5[0]) == pytest.approx((-0.05, 0.5))
    # Exactly at the limit is within it.
    q3, v3 = limit_pd_force(np.array([0.05]), np.array([0.0]), np.array([0.0]),
                            np.array([0.0]), kp, 0.0, limit)
    assert (q3[0], v3[0]) == (0.05, 0.0)


def test_the_map_adds_the_crouch_offsets_and_limits_each_lm_force_both_ways(parts):
    """q_d with body_drop = the trot's q_d plus crouch_offsets (hip and knee,
    each leg, swing or stance); an LM joint over its force limit gets
    q + F_lim / kp and the measured v (limit_pd_force's rule), pushed
    either way; exactly at the limit the target stands."""
    geo, index = parts
    m = JointMap(CpgConfig(), GaitConfig(), geo, index)
    x = np.array([0.5, -0.3, 0.2, -0.6, 0.0, 0.0, 0.0, 0.0])
    y = np.array([0.4, -0.7, -0.2, 0.6, 0.0, 0.0, 0.0, 0.0])   # two swing, two stance
    dxy = np.linspace(-1.0, 1.0, 16)
    trot, _ = evaluate(m, x, y, dxy)
    crouched, _ = evaluate(m, x, y, dxy, body_drop=np.array([0.06]))
    for leg in LEGS:
        hip, knee = crouch_angles(geo.legs[leg], RUNNER.knee_sign[leg], 0.06)
        assert hip != 0.0 and knee != 0.0
        for kind, off in (("hip", hip), ("knee", knee)):
            k = index.actuator[(leg, kind)]
            assert crouched[k] == pytest.approx(trot[k] + off, abs=1e-12), (leg, kind)
    kp, kd = index.gains[("lf", "lm")]
    meas = np.array([0.01, -0.02, 0.0, 0.005, 0.1, -0.2, 0.05, 0.0])
    offset = np.array([0.05, -0.04, 0.03, -0.06])
    free_q, free_v = evaluate(m, np.zeros(8), np.zeros(8), np.zeros(16), lm_foot_offset=offset,
                              lm_joint_state=meas)
    limits = np.array([20.0, 30.0, 1e9, 25.0])
    q, v = evaluate(m, np.zeros(8), np.zeros(8), np.zeros(16), lm_foot_offset=offset,
                    lm_joint_state=meas, lm_force_limit=limits)
    for i, leg in enumerate(LEGS):
        k = index.actuator[(leg, "lm")]
        want_q, want_v = limit_pd_force(np.array([free_q[k]]), np.array([free_v[k]]),
                                        np.array([meas[i]]), np.array([meas[4 + i]]),
                                        kp, kd, limits[i])
        assert (q[k], v[k]) == pytest.approx((want_q[0], want_v[0]), abs=1e-12), leg
    signs = [np.sign(kp * (free_q[index.actuator[(leg, "lm")]] - meas[i])
                     + kd * (free_v[index.actuator[(leg, "lm")]] - meas[4 + i]))
             for i, leg in enumerate(LEGS)]
    assert {1.0, -1.0} <= set(signs)              # pushed both ways
    # Exactly at the limit: the force is within it, the target stands.
    k = index.actuator[("lf", "lm")]
    force = abs(kp * (free_q[k] - meas[0]) + kd * (free_v[k] - meas[4]))
    q_at, _ = evaluate(m, np.zeros(8), np.zeros(8), np.zeros(16), lm_foot_offset=offset,
                       lm_joint_state=meas, lm_force_limit=np.array([force, 1e9, 1e9, 1e9]))
    assert q_at[k] == free_q[k]
