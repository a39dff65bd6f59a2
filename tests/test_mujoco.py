"""The MuJoCo engine (simulation.engine: mujoco): the model built from the
URDF equals Drake's, its sensors read what Drake's read, its conversions of
state, acceleration and actuation are exact, the IMU chain is Drake's
sample for sample, and the same controller gives each controller's push
outcome."""

import inspect
import math

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, Sine

from runner_drake.config import ConfigError, Scenario, validate, with_overrides
from runner_drake.engines.imu_chain import ImuChain
from runner_drake.engines.mujoco_model import build_mujoco_robot, collision_filter_pairs
from runner_drake.engines.mujoco_sim import (MujocoRun, drake_acceleration, drake_state,
                                             set_mujoco_state)
from runner_drake.frames import LEGS
from runner_drake.simulate import simulate
from runner_drake.systems.model import make_runner
from runner_drake.systems.sensors import add_sample_and_delay

MUJOCO = {"simulation.engine": "mujoco"}


def _scenario(**overrides):
    return validate(with_overrides(Scenario(), **{**MUJOCO, **overrides}))


def _drake_world(scenario):
    builder = DiagramBuilder()
    plant, scene_graph, model, geometry, index = make_runner(builder, scenario)
    return builder, plant, scene_graph, model, geometry, index


@pytest.fixture(scope="module")
def robot():
    scenario = _scenario()
    _, plant, _, model, geometry, index = _drake_world(scenario)
    return scenario, plant, model, build_mujoco_robot(scenario, plant, model)


# --- the model ---------------------------------------------------------------
def test_masses_coms_and_inertias_equal_drakes(robot):
    _, plant, model, mj = robot
    m = mj.model
    assert sum(m.body_mass) == pytest.approx(22.0, abs=1e-12)
    for i in plant.GetBodyIndices(model):
        body = plant.get_body(i)
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body.name())
        assert m.body_mass[bid] == pytest.approx(body.default_mass(), abs=1e-12)
        np.testing.assert_allclose(
            m.body_ipos[bid], body.default_com(), atol=1e-12, err_msg=body.name())
        I = body.default_rotational_inertia().ShiftToCenterOfMass(
            body.default_mass(), body.default_com()).CopyToFullMatrix3()
        np.testing.assert_allclose(np.sort(m.body_inertia[bid]), np.sort(np.linalg.eigvalsh(I)),
                                   rtol=1e-9, atol=1e-15, err_msg=body.name())


def test_armature_is_drakes_reflected_inertia_and_pd_is_drakes(robot):
    _, plant, model, mj = robot
    m = mj.model
    for leg in LEGS:
        for kind, reflected, kp, kd, limit in (("lm", 1e-5 * 300 ** 2, 2000.0, 100.0, 600.0),
                                               ("hip", 1e-5 * 30 ** 2, 200.0, 5.0, 40.0),
                                               ("knee", 1e-5 * 30 ** 2, 200.0, 5.0, 40.0)):
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{leg}_{kind}_joint")
            assert m.dof_armature[m.jnt_dofadr[jid]] == pytest.approx(reflected)
            aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{leg}_{kind}_joint_pd")
            assert m.actuator_gainprm[aid, 0] == pytest.approx(kp)
            assert m.actuator_biasprm[aid, 2] == pytest.approx(-kd)
            np.testing.assert_allclose(m.actuator_forcerange[aid], [-limit, limit])


def test_pd_force_is_drakes_law_clamped_at_the_effort_limit(robot):
    scenario, plant, model, mj = robot
    m = mj.model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    x = plant.GetPositionsAndVelocities(plant.CreateDefaultContext())
    x[mj.nq:] = rng.normal(0.0, 0.3, mj.nv)
    set_mujoco_state(mj, d, x)
    builder, dplant, _, dmodel, _, index = _drake_world(scenario)
    na = index.num_actuators
    targets = rng.normal(0.0, 0.3, 2 * na)       # some beyond the effort limits
    d.ctrl[mj.actuator_of] = targets[:na] + mj.kd_over_kp[mj.actuator_of] * targets[na:]
    mujoco.mj_forward(m, d)
    for (leg, kind), a in index.actuator.items():
        kp, kd = index.gains[(leg, kind)]
        q = x[index.position[(leg, kind)]]
        v = x[mj.nq + index.velocity[(leg, kind)]]
        limit = 600.0 if kind == "lm" else 40.0
        u = np.clip(kp * (targets[a] - q) + kd * (targets[na + a] - v), -limit, limit)
        assert d.actuator_force[mj.actuator_of[a]] == pytest.approx(u, rel=1e-9, abs=1e-9)
    assert np.any(np.abs(d.actuator_force) == 600.0) or np.any(np.abs(d.actuator_force) == 40.0)


def test_state_round_trip_and_the_feet_where_drake_puts_them(robot):
    _, plant, model, mj = robot
    m = mj.model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(5)
    context = plant.CreateDefaultContext()
    X = RigidTransform(RollPitchYaw(0.3, -0.2, 1.1), [0.4, -0.3, 0.5])
    plant.SetFreeBodyPose(context, plant.GetBodyByName("torso", model), X)
    x = plant.GetPositionsAndVelocities(context)
    joints = [r for r in range(mj.nq) if r not in range(mj.drake_iq, mj.drake_iq + 7)]
    x[joints] = rng.uniform(-0.15, 0.15, len(joints))
    x[mj.nq:] = rng.normal(0.0, 1.0, mj.nv)
    set_mujoco_state(mj, d, x)
    np.testing.assert_allclose(drake_state(mj, d.qpos, d.qvel), x, atol=1e-14)
    mujoco.mj_kinematics(m, d)
    plant.SetPositionsAndVelocities(context, x)
    for leg in LEGS:
        body = plant.GetBodyByName(f"{leg}_foot", model)
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{leg}_foot")
        np.testing.assert_allclose(d.xpos[bid], plant.EvalBodyPoseInWorld(context, body)
                                   .translation(), atol=1e-12)
    # The torso's angular velocity: world in Drake, body frame in MuJoCo.
    R = X.rotation().matrix()
    w_W = x[mj.nq + mj.drake_iv:mj.nq + mj.drake_iv + 3]
    np.testing.assert_allclose(d.qvel[mj.free_v + 3:mj.free_v + 6], R.T @ w_W, atol=1e-12)


def test_acceleration_in_drakes_layout_is_the_velocity_change(robot):
    scenario, plant, model, _ = robot
    s = with_overrides(scenario, **{"mujoco.integrator": "euler"})
    mj = build_mujoco_robot(s, plant, model)
    m = mj.model
    m.dof_damping[:] = 0.0
    d = mujoco.MjData(m)
    x = plant.GetPositionsAndVelocities(plant.CreateDefaultContext())
    x[mj.drake_iq + 6] = 1.0          # in the air: no contact
    x[mj.nq:] = np.random.default_rng(2).normal(0.0, 0.5, mj.nv)
    set_mujoco_state(mj, d, x)
    mujoco.mj_step(m, d)              # Euler: v1 = v0 + h qacc (qacc at v0)
    vd = drake_acceleration(mj, d.qpos, d.qacc)
    h = m.opt.timestep
    v1 = drake_state(mj, d.qpos, d.qvel)[mj.nq:]
    # The joints' and the translation's change is exact; the angular
    # velocity's is the body-frame change rotated, to first order in h.
    lin = list(range(mj.drake_iv + 3, mj.drake_iv + 6)) + list(mj.drake_v)
    np.testing.assert_allclose((v1 - x[mj.nq:])[lin] / h, vd[lin], rtol=1e-6, atol=1e-6)
    ang = slice(mj.drake_iv, mj.drake_iv + 3)
    np.testing.assert_allclose((v1 - x[mj.nq:])[ang] / h, vd[ang], atol=0.05 * np.abs(vd[ang]).max())


def test_feet_meet_the_ground_at_ground_friction(robot):
    _, plant, model, _ = robot
    for mu in (0.4, 0.6, 1.6):
        s = _scenario(**{"ground.friction": mu})
        m = build_mujoco_robot(s, plant, model).model
        ground = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "ground")
        assert m.opt.fricmix == mujoco.mjtFricMix.mjFRICMIX_MAX
        for leg in LEGS:
            foot = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_foot_collision")
            assert max(m.geom_friction[foot, 0], m.geom_friction[ground, 0]) == mu
            assert m.geom_friction[foot, 0] == m.geom_friction[ground, 0]


def test_collision_filter_groups_become_exclude_pairs(robot):
    scenario, _, _, mj = robot
    pairs = collision_filter_pairs(scenario.robot.urdf_path)
    assert ("lf_thigh", "torso") in pairs and ("lf_foot", "lf_thigh") in pairs
    assert ("lf_foot", "rf_foot") not in pairs
    assert mj.model.nexclude == len(pairs)


def _robot_standing(scenario):
    """(MuJoCo robot, its data standing at Drake's start pose, the Drake
    world plant and model)."""
    _, plant, _, model, geometry, _ = _drake_world(scenario)
    mj = build_mujoco_robot(scenario, plant, model)
    d = mujoco.MjData(mj.model)
    context = plant.CreateDefaultContext()
    plant.SetFreeBodyPose(context, plant.GetBodyByName("torso", model),
                          RigidTransform([0, 0, geometry.standing_height]))
    set_mujoco_state(mj, d, plant.GetPositionsAndVelocities(context))
    return mj, d, plant, model


def _stand(scenario, seconds):
    """The torso's position after ``seconds`` holding the standing pose."""
    mj, d, _, _ = _robot_standing(scenario)
    for _ in range(int(round(seconds / mj.model.opt.timestep))):
        mujoco.mj_step(mj.model, d)
    return d.qpos[mj.free_q:mj.free_q + 3].copy()


def _slide(mu, force_over_weight, sign, seconds=0.8):
    """tests/test_friction.py's experiment on MuJoCo: the feet's mean lateral
    travel (m, positive right) of the standing robot under a horizontal
    force of ``force_over_weight`` times its weight at its CoG, after 0.3 s
    of settling."""
    from runner_drake.frames import GRAVITY, LATERAL_AXIS
    from runner_drake.systems.push import cog_in_body
    mj, d, plant, model = _robot_standing(_scenario(**{"ground.friction": mu}))
    m = mj.model
    p_cog = cog_in_body(plant, plant.GetBodyByName("torso", model))
    feet = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{leg}_foot") for leg in LEGS]
    force = sign * force_over_weight * 22.0 * GRAVITY * LATERAL_AXIS
    for _ in range(150):
        mujoco.mj_step(m, d)
    y0 = np.mean([LATERAL_AXIS @ d.xpos[b] for b in feet])
    torso = mj.torso
    for _ in range(int(round(seconds / m.opt.timestep))):
        p_W = d.xpos[torso] + d.xmat[torso].reshape(3, 3) @ p_cog
        d.xfrc_applied[torso, :3] = force
        d.xfrc_applied[torso, 3:] = np.cross(p_W - d.xipos[torso], force)
        mujoco.mj_step(m, d)
    roll = drake_state(mj, d.qpos, d.qvel)
    assert abs(_quat_rpy(roll[mj.drake_iq:mj.drake_iq + 4])[0]) < 0.3, "it tipped instead"
    return float(np.mean([LATERAL_AXIS @ d.xpos[b] for b in feet]) - y0)


def _quat_rpy(q):
    from runner_drake.systems.sensing import rpy_series
    return rpy_series(np.asarray(q).reshape(4, 1))[:, 0]


def test_standing_height_within_6_mm_of_drakes():
    from runner_drake.systems.model import RunnerGeometry, add_runner
    scenario = Scenario()
    builder = DiagramBuilder()
    plant, scene_graph, model = add_runner(builder, scenario)
    na = plant.num_actuated_dofs(model)
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(2 * na)))
    builder.Connect(zero.get_output_port(), plant.get_desired_state_input_port(model))
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    geometry = RunnerGeometry.from_plant(plant, scene_graph, model)
    plant.SetFreeBodyPose(ctx, plant.GetBodyByName("torso", model),
                          RigidTransform([0, 0, geometry.standing_height]))
    sim.AdvanceTo(1.0)
    drake_height = plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName("torso", model)
                                             ).translation()[2]
    assert abs(_stand(_scenario(), 1.0)[2] - drake_height) < 0.006


@pytest.mark.parametrize("sign", (1.0, -1.0))
def test_a_standing_robot_slides_just_above_the_configured_friction(sign):
    """tests/test_friction.py's check on MuJoCo: 0.45 times the weight at
    the CoG slides the feet on mu = 0.35 and not on 0.55, either way."""
    assert sign * _slide(0.35, 0.45, sign) > 0.2
    assert abs(_slide(0.55, 0.45, sign)) < 0.05


# --- the sensors ---------------------------------------------------------------
def _imu(mj, d):
    accel = mujoco.mj_name2id(mj.model, mujoco.mjtObj.mjOBJ_SENSOR, "imu_accelerometer")
    gyro = mujoco.mj_name2id(mj.model, mujoco.mjtObj.mjOBJ_SENSOR, "imu_gyro")
    a, g = mj.model.sensor_adr[accel], mj.model.sensor_adr[gyro]
    return d.sensordata[a:a + 3].copy(), d.sensordata[g:g + 3].copy()


def test_imu_reads_zero_in_free_fall_gravity_at_rest_and_the_body_rate(robot):
    _, plant, model, mj = robot
    d = mujoco.MjData(mj.model)
    context = plant.CreateDefaultContext()
    # Rolled 90 deg about x: the body's y axis is world z.
    plant.SetFreeBodyPose(context, plant.GetBodyByName("torso", model),
                          RigidTransform(RollPitchYaw(math.pi / 2, 0, 0), [0, 0, 3.0]))
    x = plant.GetPositionsAndVelocities(context)
    x[mj.nq + mj.drake_iv + 2] = 1.5          # spinning about world z
    set_mujoco_state(mj, d, x)
    mujoco.mj_forward(mj.model, d)
    f, w = _imu(mj, d)
    np.testing.assert_allclose(w, [0.0, 1.5, 0.0], atol=1e-12)
    # Free fall, the spin's centripetal acceleration of the torso origin
    # aside: the origin is off the spin axis by the legs' share of the CoM.
    x[mj.nq + mj.drake_iv + 2] = 0.0
    set_mujoco_state(mj, d, x)
    mujoco.mj_forward(mj.model, d)
    f, _ = _imu(mj, d)
    np.testing.assert_allclose(f, 0.0, atol=1e-9)
    # At rest on the ground, specific force is g up: +z of an upright torso.
    mj, d2, _, _ = _robot_standing(_scenario())
    for _ in range(300):
        mujoco.mj_step(mj.model, d2)
    f, w = _imu(mj, d2)
    np.testing.assert_allclose(f, [0.0, 0.0, 9.81], atol=0.05)
    np.testing.assert_allclose(w, 0.0, atol=1e-3)


class _Reader(LeafSystem):
    """What a controller ticking every ``h`` reads of its input: the value
    its update sees, recorded by the update."""

    def __init__(self, h):
        super().__init__()
        self.seen = []
        self.DeclareVectorInputPort("u", 3)
        self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(h, 0.0, self._tick)

    def _tick(self, context, state):
        self.seen.append(self.get_input_port().Eval(context).copy())


@pytest.mark.parametrize("period,latency", [(0.002, 0.0), (0.002, 0.001), (0.002, 0.005),
                                            (0.002, 0.004), (0.004, 0.006)])
def test_imu_chain_is_drakes_hold_and_delay_sample_for_sample(period, latency):
    """Drake's ZeroOrderHold and DiscreteTimeDelay (systems.sensors) on a
    sine, read at every 2 ms tick, equal the chain without Drake."""
    h = 0.002
    builder = DiagramBuilder()
    sine = builder.AddSystem(Sine(np.ones(3), np.array([7.0, 11.0, 13.0]), np.zeros(3), 3))
    port = add_sample_and_delay(builder, sine.get_output_port(0), "imu", period, latency)
    reader = builder.AddSystem(_Reader(h))
    builder.Connect(port, reader.get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(0.2)
    drake = np.array(reader.seen).T
    sensing = with_overrides(Scenario(), **{"sensing.imu_rate": 1.0 / period,
                                            "sensing.latency": latency,
                                            "sensing.accel_noise": 0.0,
                                            "sensing.gyro_noise": 0.0}).sensing
    chain = ImuChain(sensing)
    ours = []
    ratio = int(round(period / h))
    for k in range(drake.shape[1]):
        t = k * h
        ours.append(chain.read(t)[0])
        if k % ratio == 0:
            value = np.sin(np.array([7.0, 11.0, 13.0]) * t)
            chain.sample(t, value, value)
    np.testing.assert_allclose(np.array(ours).T, drake, atol=1e-12)


def test_imu_chain_noise_and_bias_have_the_configured_size():
    sensing = with_overrides(Scenario(), **{"sensing.accel_noise": 0.3, "sensing.gyro_noise": 0.02,
                                            "sensing.accel_bias": 0.5,
                                            "sensing.latency": 0.0}).sensing
    chain = ImuChain(sensing)
    f, w = [], []
    for k in range(6000):
        t = k * 0.002
        if k:
            a, b = chain.read(t)
            f.append(a)
            w.append(b)
        chain.sample(t, [1.0, -2.0, 9.81], [0.1, 0.0, -0.1])
    f, w = np.array(f), np.array(w)
    np.testing.assert_allclose(f.mean(0), [1.5, -1.5, 10.31], atol=0.02)
    np.testing.assert_allclose(f.std(0), 0.3, rtol=0.05)
    np.testing.assert_allclose(w.mean(0), [0.1, 0.0, -0.1], atol=0.002)
    np.testing.assert_allclose(w.std(0), 0.02, rtol=0.05)
    again, other = ImuChain(sensing), ImuChain(sensing)     # the same seed, the same noise
    for chain in (again, other):
        chain.sample(0.0, [0, 0, 0], [0, 0, 0])
    np.testing.assert_array_equal(again.read(0.002)[0], other.read(0.002)[0])


# --- the controller -------------------------------------------------------------
@pytest.mark.parametrize("overrides", [{}, {"sensing.mode": "truth"},
                                       {"reflex.strategy": "paper", "sensing.mode": "truth",
                                        "reflex.paper.threshold": "fixed"}])
def test_the_shells_compiled_tick_equals_the_controllers_own_update(overrides):
    """The MuJoCo loop's tick on arrays gives the FusedController's update
    on its Context with the same inputs, bit for bit (the paper planner's
    Python ticks included)."""
    run = MujocoRun(_scenario(**{"push.enabled": True, "push.start": 2.0, "push.magnitude": 300.0,
                                 **overrides}))
    for _ in range(950):
        run.observe()
        run.step()
    leaf = run.leaf
    for _ in range(400):
        run.observe()
        t = run.k * run.h
        old = run.x.copy()
        inputs = run._inputs(t)
        run._fix_inputs(t, inputs)
        run.ctx.SetDiscreteState(0, old)
        discrete = leaf.AllocateDiscreteVariables()
        discrete.set_value(0, old)
        imu = None if not run.onboard else int(run.imu.accel.counter[0])
        leaf._update(run.ctx, discrete)
        run.step()
        assert imu is None or imu + 1 >= run.imu.accel.counter[0]
        np.testing.assert_array_equal(run.x, discrete.get_vector(0).get_value())


@pytest.mark.parametrize("overrides", [
    {}, {"reflex.strategy": "paper", "sensing.mode": "truth", "reflex.paper.threshold": "fixed"},
    {"reflex.enabled": False, "push.magnitude": 400.0}])
def test_the_compiled_loop_is_the_python_loop_bit_for_bit(overrides):
    """run_until's compiled loop (mujoco_tick.run_steps) and the Python
    loop (observe, step) give the same logs, fall and end."""
    from runner_drake.engines.mujoco_sim import run_to_end
    s = _scenario(**{"push.enabled": True, "push.start": 1.0, "push.magnitude": 300.0,
                     "simulation.sim_time": 2.5, **overrides})
    runs = []
    for compiled_loop in (True, False):
        run = MujocoRun(s)
        run.compiled_loop = compiled_loop
        runs.append((run_to_end(run), run.logs(), run.fall, run.end_time))
    (end_a, logs_a, fall_a, t_a), (end_b, logs_b, fall_b, t_b) = runs
    assert (end_a, fall_a, t_a) == (end_b, fall_b, t_b)
    for name, (t, data) in logs_b.items():
        np.testing.assert_array_equal(logs_a[name][0], t, err_msg=name)
        np.testing.assert_array_equal(logs_a[name][1], data, err_msg=name)


def test_a_cold_compiled_loop_compiles_its_ticks_side_by_side_for_their_own_types(
        monkeypatch):
    """When run_steps must compile (here: as if the cache were empty) the
    loop hands its two ticks to compile_side_by_side first, with arguments
    of the types run_steps passes them through mujoco_tick: its own
    arguments (the state and its scratch copy, the tick's constants) and
    the step number (int64, from its counters) and the encoders' shafts,
    specific force and rate (float arrays it makes). The check runs once a
    process."""
    import numba
    import runner_drake.engines.mujoco_sim as mujoco_sim
    from runner_drake.core.compiled import argument_types
    from runner_drake.engines.mujoco_sim import run_to_end
    from runner_drake.systems.fused_tick import control_tick, sensing_tick
    seen = []
    monkeypatch.setattr(mujoco_sim, "_LOOP_CHECKED", False)
    monkeypatch.setattr(mujoco_sim, "needs_compiling", lambda kernel, args: True)
    monkeypatch.setattr(mujoco_sim, "compile_side_by_side", lambda calls: seen.append(
        [(kernel, argument_types(args)) for kernel, args in calls]))
    run = MujocoRun(_scenario(**{"simulation.sim_time": 0.05}))
    run_to_end(run)
    run_to_end(MujocoRun(_scenario(**{"simulation.sim_time": 0.05})))
    assert len(seen) == 1                                      # once a process
    (first, sensing), (second, control) = seen[0]
    assert first is sensing_tick and second is control_tick
    from runner_drake.engines.mujoco_tick import run_steps
    names = list(inspect.signature(run_steps.py_func).parameters)
    loop = dict(zip(names, (0, run._counters, *run._loop_args())))
    x, scratch, none = argument_types((loop["x"], loop["scratch"], loop["none"]))
    constants = argument_types([loop[name] for name in
                                ("index", "F", "f_table", "J", "j_table", "q_kin", "out")])
    floats = numba.typeof(np.empty(3))
    step = numba.typeof(run._counters).dtype
    assert sensing == (x, scratch, step, floats, floats, floats, *constants[:6])
    assert control == (x, scratch, numba.float64, step, none, none, *constants[:5],
                       constants[6])


def test_logs_carry_the_drake_engines_names():
    for overrides in ({}, {"simulation.log_signals": "all"}):
        common = {"simulation.sim_time": 0.3, "push.enabled": True, "push.start": 0.1,
                  "push.duration": 0.05, **overrides}
        drake = simulate(validate(with_overrides(Scenario(), **common)))
        ours = simulate(_scenario(**common))
        assert set(ours.logs) == set(drake.logs)
        for name, (t, data) in drake.logs.items():
            assert ours.logs[name][1].shape == data.shape, name
            np.testing.assert_allclose(ours.logs[name][0], t, atol=1e-12)
        assert set(ours.summary) == set(drake.summary)
        assert ours.summary["engine"] == "mujoco" and drake.summary["engine"] == "drake"


def test_a_reused_prefix_gives_the_same_run():
    common = {"push.enabled": True, "push.start": 1.0, "simulation.sim_time": 2.0}
    for magnitude in (150.0, 250.0):
        s = _scenario(**{**common, "push.magnitude": magnitude})
        fresh = simulate(s)
        reused = simulate(s, reuse_prefix=True)
        assert reused.summary["simulated_from"] == pytest.approx(1.0)
        for name, (t, data) in fresh.logs.items():
            np.testing.assert_array_equal(reused.logs[name][1], data, err_msg=name)


@pytest.mark.parametrize("controller,right,left", [
    ({}, {"recovered"}, {"recovered"}),
    ({"reflex.enabled": False}, {"fell"}, {"fell"}),
    ({"reflex.strategy": "paper"}, {"fell", "upright"}, {"fell", "upright"})])
def test_220_n_push_outcome_per_controller(controller, right, left):
    """The paper's 220 N, 0.2 s at 2.5 s: the default reflex recovers from
    both sides, no reflex falls from both; the paper's controller recovers
    from neither and falls from one (on Drake from the right, here from the
    left: the trot's phase at 2.5 s differs)."""
    from runner_drake.metrics import outcome as outcome_of
    outcomes = []
    for direction, allowed in ((0.0, right), (180.0, left)):
        s = _scenario(**{"push.enabled": True, "push.direction_deg": direction,
                         "simulation.stop_on_outcome": True, **controller})
        outcomes.append(outcome_of(simulate(s).summary))
        assert outcomes[-1] in allowed
    if controller.get("reflex.strategy") == "paper":
        assert "fell" in outcomes


# --- bad input ---------------------------------------------------------------------
@pytest.mark.parametrize("overrides,field", [
    ({"simulation.implementation": "diagram"}, "simulation.implementation"),
    ({"plant_config.contact_model": "point"}, "plant_config.contact_model"),
    ({"robot.foot_mesh_resolution": 0.01}, "robot.foot_mesh_resolution"),
    ({"simulation.controller_period": 0.003}, "controller tick"),
    ({"mujoco.contact_timeconst": 0.0015}, "mujoco.contact_timeconst"),
])
def test_what_mujoco_cannot_honour_is_a_config_error(overrides, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        _scenario(**overrides)


def test_mujoco_options_on_the_drake_engine_are_a_config_error():
    with pytest.raises(ConfigError, match="mujoco section"):
        validate(with_overrides(Scenario(), **{"mujoco.cone": "pyramidal"}))


# --- the world ----------------------------------------------------------------------
def test_the_world_conditions_reach_mujocos_model(robot):
    _, plant, model, _ = robot

    def built(**over):
        s = _scenario(**over)
        _, p, _, m_, _, _ = _drake_world(s)
        return build_mujoco_robot(s, p, m_).model

    assert sum(built(**{"robot.payload_mass": 4.0}).body_mass) == pytest.approx(26.0)
    half = math.radians(6.0) / 2
    ground = built(**{"ground.slope_deg": 6.0})
    gid = mujoco.mj_name2id(ground, mujoco.mjtObj.mjOBJ_GEOM, "ground")
    np.testing.assert_allclose(ground.geom_quat[gid], [math.cos(half), math.sin(half), 0, 0])
    rough = built(**{"ground.roughness": 0.01})
    from runner_drake.systems.model import tile_heights
    tiles = [i for i in range(rough.ngeom) if rough.geom(i).name.startswith("tile_")]
    heights = tile_heights(with_overrides(Scenario(), **{"ground.roughness": 0.01}).ground)
    assert len(tiles) == heights.size
    tops = sorted(rough.geom_pos[i][2] + rough.geom_size[i][2] for i in tiles)
    np.testing.assert_allclose(tops, np.sort(heights.ravel()), atol=1e-12)
    weak = built(**{"robot.effort_scale": 0.5})
    assert np.abs(weak.actuator_forcerange).max() == pytest.approx(300.0)


@pytest.mark.parametrize("overrides", [{"ground.slope_deg": 6.0}, {"ground.roughness": 0.01},
                                       {"robot.payload_mass": 4.4}])
def test_the_robot_trots_upright_in_each_world(overrides):
    s = _scenario(**{"simulation.sim_time": 3.0, **overrides})
    summary = simulate(s).summary
    assert summary["fell"] is False and summary["diverged"] is False
    assert summary["engine"] == "mujoco"


def test_the_trot_on_mujoco_in_the_trot_tests_bands():
    """tests/test_trot.py's bands on MuJoCo's 10 s trot: 1.67 Hz within 3 %,
    the filtered lateral acceleration under 2 m/s^2, the roll band under
    3 deg wide, the reflex never firing, the yaw drift under 5 deg, the
    speed within 20 % of Eq. 10's. (The pitch band is 3.0 deg wide here,
    2.7 on Drake: docs/RESULTS.md, "Two engines".)"""
    s = simulate(_scenario(**{"simulation.sim_time": 10.0})).summary
    assert not s["fell"] and s["sim_time"] == pytest.approx(10.0)
    assert s["gait_frequency_hz"] == pytest.approx(1.67, rel=0.03)
    assert s["peak_filtered_lateral_acc"] < 2.0
    assert s["roll_deg"][1] - s["roll_deg"][0] < 3.0
    assert s["reflex_firings"] == 0
    assert abs(s["yaw_drift_deg"]) < 5.0
    assert s["forward_speed"] == pytest.approx(s["expected_forward_speed"], rel=0.2)
