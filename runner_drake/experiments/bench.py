"""Speed: real-time factors of the closed loop and of the plant alone.

The plant-only baseline replays the joint targets of a closed-loop run
through a compiled Drake source (``TrajectorySource`` of a first-order-hold
``PiecewisePolynomial``), so no Python runs per step: the difference is the
controller's cost. The idle-controller run is the closed-loop diagram with a
controller that does no work: the floor of the overhead ratio. The
compiled floor is the plant with the onboard IMU chain and the closed
loop's logs, all compiled Drake systems: what no Python at all costs. The
callback floor is the compiled floor with the targets served from the state
of a Python system (TargetReplay) that one callback a tick updates: what
pydrake's one Python callback a tick costs, before the rest of the
closed-loop diagram. Timing belongs here, never in the tests.
"""

from __future__ import annotations

import statistics
import time

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from ..config import Scenario, with_overrides
from ..core.blocks import controller_period
from ..simulate import simulate
from ..systems.model import start_pose
from ..systems.fused import FusedController
from ..systems.model import make_runner
from ..systems.push import LateralPush


#: A yardstick: the same class of robot in MuJoCo with a Python controller
#: at every 1 ms step runs at about 39x real time on a machine like this one
#: (quoted, not measured here).
MUJOCO_REFERENCE_RTF = 39.0


def closed_loop(scenario: Scenario):
    """(wall time, summary, desired-state log) of one closed-loop run."""
    result = simulate(scenario)
    return result.summary["wall_time"], result.summary, result.logs["desired_state"]


def plant_only_wall_time(scenario: Scenario, desired_log, *, sensors: bool = False,
                         served: bool = False) -> float:
    """Wall time of the same plant, push and duration driven by a replay of
    ``desired_log`` (times, [q_d; v_d]). With ``sensors`` the diagram also
    has the onboard IMU chain (systems/sensors.add_imu: Drake's sensors,
    noise, sampling, latency) and the closed loop's plant-state and push
    logs: everything of the closed loop that is compiled, with no Python at
    all (on onboard sensing; the same as the plant alone on truth). With
    ``served`` the targets come from a TargetReplay instead of a compiled
    source: one Python callback a controller period, nothing else."""
    return replay(scenario, desired_log, sensors=sensors, served=served)[0]


class TargetReplay(LeafSystem):
    """The replayed targets served from this system's state, which one
    Python callback every ``period`` sets to the trajectory's value at the
    coming step, as the fused controller keeps its own: the plant sees at
    each step what a TrajectorySource would give it there.

    Output: desired_state (2 na: [q_d (rad, m); v_d (rad/s, m/s)]).
    State (discrete, 2 na): the targets of the coming plant step.
    """

    def __init__(self, trajectory, period: float):
        super().__init__()
        self.trajectory, self.period = trajectory, period
        index = self.DeclareDiscreteState(BasicVector(trajectory.value(0.0).ravel()))
        self.DeclareStateOutputPort("desired_state", index)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_value(0)[:] = \
            self.trajectory.value(context.get_time() + self.period).ravel()


def replay(scenario: Scenario, desired_log, *, sensors: bool = False,
           served: bool = False):
    """(wall time, the plant's final state) of the replay
    plant_only_wall_time describes."""
    builder = DiagramBuilder()
    plant, sg, model, geometry, index = make_runner(builder, scenario)
    t, data = desired_log
    traj = PiecewisePolynomial.FirstOrderHold(t, data)
    if served:
        source = builder.AddSystem(TargetReplay(traj, controller_period(scenario)))
    else:
        source = builder.AddSystem(TrajectorySource(traj))
    builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(model))
    push = builder.AddSystem(LateralPush(plant, scenario.push, sg))
    builder.Connect(push.GetOutputPort("spatial_forces"),
                    plant.get_applied_spatial_force_input_port())
    if sensors:
        from pydrake.systems.primitives import LogVectorOutput
        from ..systems.sensors import add_imu
        if scenario.sensing.mode == "onboard":
            add_imu(builder, plant, plant.GetBodyByName("torso", model), scenario.sensing)
        log_dt = scenario.simulation.log_period or scenario.plant_config.time_step
        LogVectorOutput(plant.get_state_output_port(), builder, log_dt)
        LogVectorOutput(push.GetOutputPort("force"), builder, log_dt)
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(ctx)
    plant.SetFreeBodyPose(plant_context, plant.GetBodyByName("torso", model),
                          start_pose(scenario, geometry))
    sim.Initialize()
    wall0 = time.perf_counter()
    sim.AdvanceTo(float(t[-1]))
    wall = time.perf_counter() - wall0
    return wall, plant.get_state_output_port().Eval(plant_context).copy()


class IdleController(FusedController):
    """The fused controller doing no work: its tick only writes into the
    state the replayed targets (``trajectory``, set before use) of the
    coming step, as the controller keeps its own: one Python callback per
    tick."""

    trajectory = None

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_value(0)[self.layout.desired_state] = \
            self.trajectory.value(context.get_time() + self.h).ravel()


def idle_controller_wall_time(scenario: Scenario, desired_log, *,
                              fell: bool = False) -> float | None:
    """Wall time of the closed-loop diagram (logs, fall check and all) with
    the fused controller doing no work (IdleController replaying
    ``desired_log``): what the diagram and one Python callback per tick
    cost before any controller arithmetic, the floor of the overhead ratio.
    The replay runs to the log's end, as the plant-alone replay does; when
    the closed loop ``fell`` there, its replay runs through the same fall
    (stop_on_fall off). None for the block diagram."""
    if scenario.simulation.implementation != "fused":
        return None
    t, data = desired_log
    trajectory = PiecewisePolynomial.FirstOrderHold(t, data)

    class Replay(IdleController):
        pass

    Replay.trajectory = trajectory
    replayed = with_overrides(scenario, **{"simulation.sim_time": float(t[-1]),
                                           "simulation.stop_on_fall": not fell})
    return idle_replay(replayed, Replay, falls=fell).summary["wall_time"]


def idle_replay(scenario: Scenario, replay_class, *, falls: bool = False):
    """The closed loop run with ``replay_class`` (an IdleController with its
    trajectory) as the controller. A replay that stopped early, diverged or
    fell (unless it replays a closed loop that ``falls``) measures nothing,
    and is refused."""
    result = simulate(scenario, fused_class=replay_class)
    s = result.summary
    if ((s["fell"] and not falls) or s["diverged"]
            or s["sim_time"] < s["requested_sim_time"] - 1e-9):
        raise RuntimeError(f"the idle controller's replay did not run to its end "
                           f"(fell: {s['fell']}, reached {s['sim_time']:g} s): "
                           "its floor would measure nothing")
    return result


def mujoco_plant_only_wall_time(scenario: Scenario, desired_log) -> float:
    """Wall time of MuJoCo's plant alone (the model of engines/mujoco_model,
    the push) replaying ``desired_log``'s targets, sampled at each step as
    Drake's first-order-hold replay gives them: MuJoCo's share of its
    closed loop."""
    import mujoco
    import numpy as np
    from ..engines.mujoco_sim import MujocoRun
    run = MujocoRun(with_overrides(scenario, **{"simulation.engine": "mujoco"}))
    robot, d = run.robot, run.data
    t, data = desired_log
    h = run.h
    steps = int(round(float(t[-1]) / h))
    times = np.arange(steps) * h
    targets = np.array([np.interp(times, t, row) for row in data]).T
    na = targets.shape[1] // 2
    ctrl = targets[:, :na] + robot.kd_over_kp[robot.actuator_of] * targets[:, na:]
    from ..engines.mujoco_tick import push_wrench
    m = robot.model
    k0, k1 = run.push_steps
    wall0 = time.perf_counter()
    for k in range(steps):
        d.ctrl[robot.actuator_of] = ctrl[k]
        push_wrench(d.xfrc_applied, d.xpos, d.xmat, d.xipos, run.push_body, k0 < k <= k1,
                    run.push_force, run._push_point)
        for _ in range(run.substeps):
            mujoco.mj_step(m, d)
    return time.perf_counter() - wall0


def _mujoco_available() -> bool:
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True


def _spread(values) -> float | None:
    """(max - min) / median: the relative spread of a figure's repeats."""
    values = [v for v in values if v is not None]
    if len(values) < 2:
        return None
    return (max(values) - min(values)) / statistics.median(values)


def benchmark(repeats: int = 5, sim_time: float = 8.0, base: Scenario | None = None) -> dict:
    """Medians over ``repeats`` rounds of the default trot and push
    experiments, the plant-only replay of the push, the idle controller,
    the compiled floor and the callback floor.
    Each round runs the six back to back, so that the ratios are paired:
    ``overhead_ratio`` is the median of each round's push over its plant
    replay, which cancels a drift of the machine's speed between rounds;
    ``spread`` gives each figure's (max - min) / median over the rounds."""
    base = with_overrides(base or Scenario(), **{"simulation.sim_time": sim_time})
    trot = base
    push = with_overrides(base, **{"push.enabled": True})
    # The replay needs the targets at every plant step: one untimed run.
    _, summary, desired = closed_loop(
        with_overrides(push, **{"simulation.log_period": 0.0}))
    trot_walls, push_walls, plant_walls, idle_walls, sensor_walls, served_walls = \
        [], [], [], [], [], []
    engines = _mujoco_available() and base.simulation.implementation == "fused"
    mj_push = with_overrides(push, **{"simulation.engine": "mujoco"}) if engines else None
    mj_push_walls, mj_plant_walls = [], []
    for _ in range(repeats):
        trot_walls.append(closed_loop(trot)[0])
        push_walls.append(closed_loop(push)[0])
        plant_walls.append(plant_only_wall_time(push, desired))
        idle_walls.append(idle_controller_wall_time(push, desired, fell=summary["fell"]))
        sensor_walls.append(plant_only_wall_time(push, desired, sensors=True))
        served_walls.append(plant_only_wall_time(push, desired, sensors=True, served=True))
        if engines:
            mj_push_walls.append(closed_loop(mj_push)[0])
            mj_plant_walls.append(mujoco_plant_only_wall_time(push, desired))
    push_sim_time = float(desired[0][-1])
    med = statistics.median
    overhead = [p / q for p, q in zip(push_walls, plant_walls)]
    idle = ([i / q for i, q in zip(idle_walls, plant_walls)]
            if idle_walls[0] is not None else None)
    compiled_floor = [c / q for c, q in zip(sensor_walls, plant_walls)]
    callback_floor = [c / q for c, q in zip(served_walls, plant_walls)]
    mj = {}
    if engines:
        engine_ratio = [p / q for p, q in zip(push_walls, mj_push_walls)]
        plant_ratio = [p / q for p, q in zip(plant_walls, mj_plant_walls)]
        mj = dict(
            mujoco_push_rtf=push_sim_time / med(mj_push_walls),
            mujoco_plant_only_rtf=push_sim_time / med(mj_plant_walls),
            # Paired: each round's Drake push wall time over MuJoCo's.
            mujoco_over_drake_push=med(engine_ratio),
            mujoco_over_drake_plant_only=med(plant_ratio),
            mujoco_spread=dict(push=_spread(mj_push_walls), plant_only=_spread(mj_plant_walls),
                               over_drake_push=_spread(engine_ratio),
                               over_drake_plant_only=_spread(plant_ratio)),
            mujoco_wall_times=dict(push=mj_push_walls, plant_only=mj_plant_walls))
    return dict(
        **mj,
        trot_rtf=sim_time / med(trot_walls),
        push_rtf=push_sim_time / med(push_walls),
        plant_only_rtf=push_sim_time / med(plant_walls),
        overhead_ratio=med(overhead),
        # The same diagram with a controller that does no work (fused only).
        idle_controller_overhead_ratio=med(idle) if idle else None,
        # The plant with the sensors and logs: no Python at all.
        compiled_floor_ratio=med(compiled_floor),
        # The compiled floor with the targets served by one Python callback
        # a tick: what a pydrake callback costs, without the rest of the loop.
        callback_floor_ratio=med(callback_floor),
        spread=dict(trot=_spread(trot_walls), push=_spread(push_walls),
                    plant_only=_spread(plant_walls), overhead_ratio=_spread(overhead),
                    idle_controller_overhead_ratio=_spread(idle) if idle else None,
                    compiled_floor_ratio=_spread(compiled_floor),
                    callback_floor_ratio=_spread(callback_floor)),
        time_step=base.plant_config.time_step,
        controller_period=controller_period(base),
        implementation=base.simulation.implementation,
        contact_approximation=base.plant_config.discrete_contact_approximation,
        mujoco_reference_rtf=MUJOCO_REFERENCE_RTF,
        push_rtf_over_mujoco=(push_sim_time / med(push_walls)) / MUJOCO_REFERENCE_RTF,
        sim_time=sim_time,
        push_sim_time=push_sim_time,
        push_fell=summary["fell"],
        repeats=repeats,
        wall_times=dict(trot=trot_walls, push=push_walls, plant_only=plant_walls,
                        idle_controller=idle_walls, compiled_floor=sensor_walls,
                        callback_floor=served_walls),
    )
