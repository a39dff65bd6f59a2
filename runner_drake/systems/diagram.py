"""The diagram factory: one function builds plant, controller and logs from a Scenario.

The controller is one of two shells over the same core blocks
(``simulation.implementation``):

* ``diagram``: a sub-diagram shaped like the paper's Simulink model (Section
  V-B), one BlockSystem per block: ``state_estimation`` (IMU, Butterworth
  filter, CoM, ZMP, feet), ``longitudinal_trot_control`` (Hopf network +
  joint map), ``lateral_movement_signal_generation`` (reflex trigger + step
  planner) and ``amplitude_calculation`` (hip and knee amplitudes). With the
  reflex off only the first two exist, and the network has the 4 hip
  oscillators. Inside a module and between modules, ports are wired by
  signal name: each signal has one name, from the block that makes it to
  every block that reads it.
* ``fused`` (the default): systems.fused.FusedController.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pydrake.systems.framework import DiagramBuilder
import numpy as np
from pydrake.systems.primitives import LogVectorOutput, MatrixGain

from ..config import Scenario
from ..core.blocks import lateral_filter, reflex_blocks, trot_blocks
from .adapter import BlockSystem
from .fused import INTERNAL, PLANT_SIGNALS, REFLEX_PLANT_SIGNALS, fused_controller
from .model import ControllerModel, JointIndex, RunnerGeometry, controller_model, make_runner
from .monitor import FallMonitor
from .push import LateralPush
from .sensing import (CenterOfMass, FootKinematics, TorsoImu, lm_joint_state_selector,
                      rpy_series)
from .zmp import ZmpEstimator


#: Controller outputs computed by Python callbacks; logging them costs a
#: callback per sample, so they are logged only with log_signals: all.
PYTHON_SIGNALS = frozenset({**PLANT_SIGNALS, **REFLEX_PLANT_SIGNALS})
#: The plant's outputs the controller reads (its inputs in both shells).
PLANT_INPUTS = ("state", "body_spatial_accelerations", "contact_results")
#: Block-diagram signals used between blocks only (neither shell exports them).
_WIRING_ONLY = INTERNAL | {"lm_joint_state", "angular_velocity", "feet_position",
                           "oscillator_state", "state_derivative", "hip_y", "roll"}


@dataclass
class RunnerDiagram:
    """The built diagram and handles to its parts."""
    diagram: object
    plant: object
    scene_graph: object
    model: object
    geometry: RunnerGeometry
    index: JointIndex
    scenario: Scenario
    loggers: dict = field(default_factory=dict)   # signal name -> VectorLogSink
    systems: dict = field(default_factory=dict)   # name -> system
    blocks: dict = field(default_factory=dict)    # name -> core block (either shell)

    #: The fused controller's state is logged by one logger and split into
    #: the named signals here: (logger, {name: slice}).
    state_log: tuple | None = None
    #: The sensors' noise sources (onboard sensing), seeded by make_simulator.
    noise_sources: list = field(default_factory=list)
    #: The robot as the controller knows it (systems.model.controller_model).
    controller_model: ControllerModel | None = None

    def logs(self, root_context) -> dict:
        """name -> (times, data[n_signals, n_samples]) for the finished run."""
        out = {}
        for name, logger in self.loggers.items():
            log = logger.FindLog(root_context)
            out[name] = (log.sample_times().copy(), log.data().copy())
        if self.state_log is not None:
            logger, slices = self.state_log
            log = logger.FindLog(root_context)
            t, data = log.sample_times(), log.data()
            for name, rows in slices.items():
                out[name] = (t.copy(), data[rows].copy())
        return self.name_attitude(out)

    def name_attitude(self, out: dict) -> dict:
        """The logs' attitude names, on either engine: on onboard sensing the
        controller's logged attitude is its estimate (``rpy_estimated``),
        and ``rpy`` is the truth, from the plant-state log."""
        if self.scenario.sensing.mode == "onboard" and "rpy" in out:
            out["rpy_estimated"] = out.pop("rpy")
        if "rpy" not in out:
            out["rpy"] = self.rpy_from_state_log(*out["plant_state"])
        return out

    def rpy_from_state_log(self, t, x):
        """(t, rpy[3, n]): the IMU's attitude from a plant-state log (the same
        formula as TorsoImu, so it equals the logged IMU signal)."""
        iq = self.plant.GetBodyByName("torso", self.model).floating_positions_start()
        return t.copy(), rpy_series(x[iq:iq + 4])


class _Module:
    """A named sub-diagram under construction, wired by signal name: an
    input port is connected to the output of the same name inside the
    module, or else exported as the module's input of that name (shared by
    every block that reads it); every output is exported by its name."""

    def __init__(self, name):
        self.name = name
        self.builder = DiagramBuilder()
        self.named_inputs = []           # (name, input port)
        self.named_outputs = {}          # name -> output port

    def add(self, system, name=None, *, inputs=None, outputs=None):
        """Adds ``system`` (named ``name`` if given). A LeafSystem of this
        package names its ports itself; for a Drake primitive ``inputs`` and
        ``outputs`` give the signal name of each port it has (name -> port)."""
        if name is not None:
            system.set_name(name)
        self.builder.AddSystem(system)

        def ports(count, get):
            return {get(i).get_name(): get(i) for i in range(count)}

        if inputs is None:
            inputs = ports(system.num_input_ports(), system.get_input_port)
        if outputs is None:
            outputs = ports(system.num_output_ports(), system.get_output_port)
        self.named_inputs += list(inputs.items())
        for signal, port in outputs.items():
            if signal in self.named_outputs:
                raise ValueError(f"{self.name}: two outputs named {signal!r}")
            self.named_outputs[signal] = port
        return system

    def build(self):
        exported = {}
        for name, port in self.named_inputs:
            if name in self.named_outputs:
                self.builder.Connect(self.named_outputs[name], port)
            elif name in exported:
                self.builder.ConnectInput(exported[name], port)
            else:
                exported[name] = self.builder.ExportInput(port, name)
        for name, port in self.named_outputs.items():
            self.builder.ExportOutput(port, name)
        diagram = self.builder.Build()
        diagram.set_name(self.name)
        return diagram


def _selector(size: int, rows):
    """A compiled MatrixGain picking ``rows`` of a vector of ``size``."""
    return MatrixGain(np.eye(size)[rows])


def _block_controller(scenario, plant, model, geometry, index, systems, acc_threshold):
    """The controller as the block diagram of the paper's Simulink modules:
    (diagram, names of its exported signals)."""
    reflex_on = scenario.reflex.enabled
    torso = plant.GetBodyByName("torso", model)

    def block(module, core_block):
        system = systems[core_block.name] = module.add(BlockSystem(core_block))
        return system

    # --- state estimation -------------------------------------------------
    est = _Module("state_estimation")
    systems["torso_imu"] = est.add(TorsoImu(plant, torso), "torso_imu")
    block(est, lateral_filter(scenario))
    systems["center_of_mass"] = est.add(CenterOfMass(plant, model), "center_of_mass")
    if reflex_on:
        systems["zmp_estimator"] = est.add(ZmpEstimator(plant, model), "zmp_estimator")
        systems["foot_kinematics"] = est.add(FootKinematics(plant, model),
                                             "foot_kinematics")
        lm = lm_joint_state_selector(plant, index)
        est.add(lm, "lm_joint_state_select", inputs={"state": lm.get_input_port()},
                outputs={"lm_joint_state": lm.get_output_port()})
        roll = _selector(3, [0])
        est.add(roll, "roll_select", inputs={"rpy": roll.get_input_port()},
                outputs={"roll": roll.get_output_port()})

    # --- longitudinal trot control ----------------------------------------
    trot = _Module("longitudinal_trot_control")
    cores = trot_blocks(scenario, geometry, index)
    block(trot, cores["hopf_network"])
    block(trot, cores["joint_mapping"])
    n = cores["hopf_network"].n
    for name, rows in (("cpg_x", range(n)), ("cpg_y", range(n, 2 * n)),
                       ("hip_y", range(n, n + 4))):
        gain = _selector(2 * n, list(rows))
        trot.add(gain, f"{name}_select", inputs={"oscillator_state": gain.get_input_port()},
                 outputs={name: gain.get_output_port()})
    modules = [est, trot]

    if reflex_on:
        blocks = reflex_blocks(scenario, geometry, cores["joint_mapping"], acc_threshold)
        lat = _Module("lateral_movement_signal_generation")
        block(lat, blocks["reflex_trigger"])
        block(lat, blocks["lateral_step_planner"])
        amp = _Module("amplitude_calculation")
        block(amp, blocks["hip_amplitude"])
        block(amp, blocks["knee_amplitude"])
        modules += [lat, amp]

    # --- the modules, wired by signal name ----------------------------------
    ctrl = DiagramBuilder()
    built = {m.name: (m, ctrl.AddSystem(m.build())) for m in modules}
    made = {name: system.GetOutputPort(name) for m, system in built.values()
            for name in m.named_outputs}
    inputs = {}
    for m, system in built.values():
        for i in range(system.num_input_ports()):
            port = system.get_input_port(i)
            name = port.get_name()
            if name in made:
                ctrl.Connect(made[name], port)
            elif name in PLANT_INPUTS:
                if name in inputs:
                    ctrl.ConnectInput(inputs[name], port)
                else:
                    inputs[name] = ctrl.ExportInput(port, name)
            # else: an optional input no module makes (the block's default)
    exported = []
    for name, port in made.items():
        if name not in _WIRING_ONLY:
            ctrl.ExportOutput(port, name)
            exported.append(name)
    controller_diagram = ctrl.Build()
    controller_diagram.set_name("controller")
    return controller_diagram, [name for name in exported if name != "desired_state"]


def simulate_network(config, sim_time: float, *, n: int = 8, mu=None,
                     enable_at=None, dt: float = 5e-4):
    """Simulates the Hopf network block alone (error-controlled, accuracy
    1e-8, steps <= dt); returns (t, x, y) logged every dt. ``enable_at``
    switches the LM oscillators on at that time (n = 8). For tests and
    figures."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.primitives import ConstantVectorSource
    from ..core.cpg import HopfNetwork
    builder = DiagramBuilder()
    net = builder.AddSystem(BlockSystem(HopfNetwork(config, n)))
    if mu is not None:
        src = builder.AddSystem(ConstantVectorSource(np.full(n, mu)))
        builder.Connect(src.get_output_port(), net.GetInputPort("mu"))
    enable = None
    if n == 8:
        enable = builder.AddSystem(ConstantVectorSource([0.0]))
        builder.Connect(enable.get_output_port(), net.GetInputPort("lm_enable"))
    log = LogVectorOutput(net.GetOutputPort("oscillator_state"), builder, dt)
    sim = Simulator(builder.Build())
    sim.get_mutable_integrator().set_maximum_step_size(dt)
    sim.get_mutable_integrator().set_target_accuracy(1e-8)
    ctx = sim.get_mutable_context()
    if enable_at is not None:
        sim.AdvanceTo(enable_at)
        enable.get_mutable_source_value(
            enable.GetMyMutableContextFromRoot(ctx)).SetFromVector([1.0])
    sim.AdvanceTo(sim_time)
    data = log.FindLog(ctx)
    return data.sample_times(), data.data()[:n], data.data()[n:]


def _connect_estimator(builder, scenario, plant, model, known, controller, systems, force,
                       rate):
    """The block diagram's sensing: JointEncoders and OnboardEstimator, each a
    system of its own, and the encoders' alignment delay."""
    from .estimator import OnboardEstimator, encoder_lag, onboard_estimate
    from .sensors import JointEncoders
    sensing = scenario.sensing
    encoders = systems["joint_encoders"] = builder.AddNamedSystem(
        "joint_encoders", JointEncoders(plant, model, sensing.imu_period,
                                        sensing.encoder_resolution,
                                        sensing.linear_encoder_resolution))
    builder.Connect(plant.get_state_output_port(), encoders.get_input_port())
    estimator = systems["state_estimator"] = builder.AddNamedSystem(
        "state_estimator", OnboardEstimator(
            onboard_estimate(scenario, known.plant, known.model, known.geometry)))
    builder.Connect(force, estimator.GetInputPort("specific_force"))
    builder.Connect(rate, estimator.GetInputPort("body_rate"))
    builder.Connect(encoders.get_output_port(), estimator.GetInputPort("encoders"))
    lag = encoder_lag(sensing)
    if lag > 0:
        from pydrake.systems.primitives import DiscreteTimeDelay
        align = builder.AddNamedSystem("encoder_alignment", DiscreteTimeDelay(
            sensing.imu_period, lag, 2 * encoders.nj))
        builder.Connect(encoders.get_output_port(), align.get_input_port())
        builder.Connect(align.get_output_port(), estimator.GetInputPort("aligned_encoders"))
    else:
        builder.Connect(encoders.get_output_port(),
                        estimator.GetInputPort("aligned_encoders"))
    for name in ("state", "body_spatial_accelerations", "generalized_acceleration"):
        if controller.HasInputPort(name):
            builder.Connect(estimator.GetOutputPort(name), controller.GetInputPort(name))


def _connect_onboard(builder, scenario, plant, model, torso, known, controller, systems,
                     reflex_on):
    """Sensors -> estimator -> controller (sensing.mode: onboard); returns the
    noise sources. No plant output reaches the controller."""
    from pydrake.common.value import AbstractValue
    from pydrake.multibody.plant import ContactResults
    from pydrake.systems.primitives import ConstantValueSource
    from .sensors import add_encoder_shafts, add_imu
    from .zmp import CentreOfPressure
    sensing = scenario.sensing
    force, rate, sources = add_imu(builder, plant, torso, sensing)
    if controller.HasInputPort("joint_positions"):
        # The fused controller samples the encoders and runs the estimator
        # in its own tick, from the IMU and the encoders' shafts.
        builder.Connect(force, controller.GetInputPort("specific_force"))
        builder.Connect(rate, controller.GetInputPort("body_rate"))
        builder.Connect(add_encoder_shafts(builder, plant, model),
                        controller.GetInputPort("joint_positions"))
    else:
        _connect_estimator(builder, scenario, plant, model, known, controller, systems,
                           force, rate)
    if reflex_on:
        # The controller's own CoP output (a log signal) has no contact to
        # read; the measured CoP is logged from an observer outside it.
        empty = builder.AddNamedSystem("no_contact_results", ConstantValueSource(
            AbstractValue.Make(ContactResults())))
        builder.Connect(empty.get_output_port(), controller.GetInputPort("contact_results"))
        cop = systems["centre_of_pressure"] = builder.AddNamedSystem(
            "centre_of_pressure", CentreOfPressure())
        builder.Connect(plant.get_contact_results_output_port(), cop.get_input_port())
    return sources


def build_diagram(scenario: Scenario, *, acc_threshold: float | None = None,
                  meshcat=None, progress=None, fused_class=None,
                  meshcat_period: float | None = None) -> RunnerDiagram:
    """Builds Runner + controller + push + fall monitor + logs for ``scenario``
    (``progress(t)`` is called at every fall check). ``acc_threshold``
    (m/s^2): the trigger threshold measured on the trot, which the paper
    strategy's ``reflex.paper.threshold: auto`` needs and nothing else reads
    (runner_drake.simulate.acc_threshold measures it). ``fused_class``, a
    subclass of FusedController, replaces it (benchmarks). With ``meshcat``
    a MeshcatVisualizer draws the robot every ``meshcat_period`` seconds
    (default Drake's, 1/64 s)."""
    builder = DiagramBuilder()
    plant, scene_graph, model, geometry, index = make_runner(builder, scenario)
    torso = plant.GetBodyByName("torso", model)
    # The controller's blocks are built from the robot as the controller knows
    # it (the URDF's on flat ground), whatever the world's payload or ground.
    known = controller_model(scenario, plant, model, geometry, index)
    log_dt = scenario.simulation.log_period or scenario.plant_config.time_step
    reflex_on = scenario.reflex.enabled
    systems = {}
    if reflex_on and scenario.reflex.auto_threshold:
        if acc_threshold is None:
            raise ValueError(
                "reflex.paper.threshold = 'auto': build_diagram needs the threshold "
                "measured on the trot (acc_threshold=runner_drake.simulate."
                "acc_threshold(scenario))")
    else:
        acc_threshold = None

    if scenario.simulation.implementation == "fused":
        controller_diagram, leaf, exported = fused_controller(
            scenario, known.plant, known.model, known.geometry, known.index,
            leaf_class=fused_class, acc_threshold=acc_threshold)
        controller = builder.AddSystem(controller_diagram)
        systems["fused_controller"] = leaf
        blocks = {"hopf_network": leaf.network, "joint_mapping": leaf.mapping,
                  **leaf.blocks}
    else:
        controller_diagram, exported = _block_controller(
            scenario, known.plant, known.model, known.geometry, known.index, systems,
            acc_threshold)
        controller = builder.AddSystem(controller_diagram)
        blocks = {name: system.block for name, system in systems.items()
                  if isinstance(system, BlockSystem)}
    noise_sources = []
    if scenario.sensing.mode == "onboard":
        # The controller sees the robot's sensors through the estimator only.
        noise_sources = _connect_onboard(builder, scenario, plant, model, torso, known,
                                         controller, systems, reflex_on)
    else:
        builder.Connect(plant.get_state_output_port(), controller.GetInputPort("state"))
        builder.Connect(plant.get_body_spatial_accelerations_output_port(),
                        controller.GetInputPort("body_spatial_accelerations"))
        if controller.HasInputPort("generalized_acceleration"):
            builder.Connect(plant.get_generalized_acceleration_output_port(),
                            controller.GetInputPort("generalized_acceleration"))
        if reflex_on:
            builder.Connect(plant.get_contact_results_output_port(),
                            controller.GetInputPort("contact_results"))
    builder.Connect(controller.GetOutputPort("desired_state"),
                    plant.get_desired_state_input_port(model))
    systems["controller"] = controller

    push = systems["lateral_push"] = builder.AddNamedSystem(
        "lateral_push", LateralPush(plant, scenario.push, scene_graph))
    builder.Connect(push.GetOutputPort("spatial_forces"),
                    plant.get_applied_spatial_force_input_port())

    sim_cfg = scenario.simulation
    monitor = systems["fall_monitor"] = builder.AddNamedSystem("fall_monitor", FallMonitor(
        plant, torso, geometry.torso_size / 2.0, sim_cfg.fall_angle_deg,
        sim_cfg.fall_torso_clearance, sim_cfg.fall_check_period, sim_cfg.stop_on_fall,
        progress))
    builder.Connect(plant.get_state_output_port(), monitor.get_input_port())

    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams
        params = MeshcatVisualizerParams()
        if meshcat_period is not None:
            params.publish_period = meshcat_period
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)

    loggers = {}

    def log(name, port):
        logger = LogVectorOutput(port, builder, log_dt)
        logger.set_name(f"log_{name}")
        loggers[name] = logger

    log("plant_state", plant.get_state_output_port())
    if "desired_state" not in getattr(systems.get("fused_controller"), "layout", ()):
        log("desired_state", controller.GetOutputPort("desired_state"))
    log("push_force", push.GetOutputPort("force"))
    everything = scenario.simulation.log_signals == "all"
    state_log = None
    if "fused_controller" in systems:
        # One logger for every signal the fused controller keeps in state.
        leaf = systems["fused_controller"]
        logger = LogVectorOutput(controller.GetOutputPort("controller_state"), builder,
                                 log_dt)
        logger.set_name("log_controller_state")
        state_log = (logger, {name: leaf.layout[name] for name in exported
                              if name in leaf.layout})
        exported = [name for name in exported if name not in leaf.layout]
    for name in exported:
        if everything or name not in PYTHON_SIGNALS:
            if name == "cop_lateral" and "centre_of_pressure" in systems:
                continue        # measured outside the controller (onboard)
            log(name, controller.GetOutputPort(name))
    if "state_estimator" in systems:
        log("estimator_memory", systems["state_estimator"].GetOutputPort("estimator_memory"))
    if everything and "centre_of_pressure" in systems:
        log("cop_lateral", systems["centre_of_pressure"].get_output_port())

    diagram = builder.Build()
    diagram.set_name("runner")
    return RunnerDiagram(
        diagram=diagram, plant=plant, scene_graph=scene_graph, model=model,
        geometry=geometry, index=index, scenario=scenario, loggers=loggers,
        systems=systems, blocks=blocks, state_log=state_log, noise_sources=noise_sources,
        controller_model=known)
