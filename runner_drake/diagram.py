"""The diagram factory: one function builds plant, controller and logs from a Scenario.

The controller is a sub-diagram shaped like the paper's Simulink model
(Section V-B): ``state_estimation`` (IMU, Butterworth filter, CoM, ZMP),
``longitudinal_trot_control`` (HopfNetwork + JointMapping),
``lateral_movement_signal_generation`` (ReflexTrigger + LateralStepPlanner)
and ``amplitude_calculation`` (HipAmplitude + KneeAmplitude). With the reflex
off only the first two exist, and the network has the 4 hip oscillators.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pydrake.systems.framework import DiagramBuilder
import numpy as np
from pydrake.systems.primitives import LogVectorOutput, MatrixGain

from .blocks import lateral_filter, reflex_blocks
from .config import Scenario
from .controller import fused_controller
from .cpg import CompiledHopfNetwork, HopfNetwork
from .joints import CompiledJointMapping, JointMapping
from .monitor import FallMonitor
from .model import JointIndex, RunnerGeometry, make_runner
from .push import LateralPush
from .sensing import (CenterOfMass, FootKinematics, TorsoImu, lm_joint_state_selector,
                      rpy_from_quaternion)
from .zmp import ZmpEstimator


#: Controller outputs computed by Python callbacks; logging them costs a
#: callback per sample, so they are logged only with log_signals: all.
PYTHON_SIGNALS = frozenset({
    "lateral_acc", "rpy", "roll_acc", "com", "com_velocity", "zmp_lateral",
    "cop_lateral", "com_lateral", "com_lateral_velocity", "feet_lateral"})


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

    #: The fused controller's state is logged by one logger and split into
    #: the named signals here: (logger, {name: slice}).
    state_log: tuple | None = None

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
        if "rpy" not in out:
            out["rpy"] = self.rpy_from_state_log(*out["plant_state"])
        return out

    def rpy_from_state_log(self, t, x):
        """(t, rpy[3, n]): the IMU's attitude from a plant-state log (the same
        formula as TorsoImu, so it equals the logged IMU signal)."""
        iq = self.plant.GetBodyByName("torso", self.model).floating_positions_start()
        rpy = np.array([rpy_from_quaternion(*q) for q in x[iq:iq + 4].T]).reshape(-1, 3).T
        return t.copy(), rpy


class _Module:
    """A named sub-diagram under construction."""

    def __init__(self, name):
        self.name = name
        self.builder = DiagramBuilder()
        self.inputs = {}

    def add(self, name, system):
        return self.builder.AddNamedSystem(name, system)

    def input(self, name, port):
        """Exports ``port`` as input ``name`` (several ports may share one)."""
        if name in self.inputs:
            self.builder.ConnectInput(self.inputs[name], port)
        else:
            self.inputs[name] = self.builder.ExportInput(port, name)

    def output(self, name, port):
        self.builder.ExportOutput(port, name)

    def build(self):
        diagram = self.builder.Build()
        diagram.set_name(self.name)
        return diagram


def _block_controller(scenario, plant, model, geometry, index, systems):
    """The controller as the block diagram of the paper's Simulink modules:
    (diagram, names of its exported signals)."""
    reflex_on = scenario.reflex.enabled
    n_osc = 8 if reflex_on else 4
    torso = plant.GetBodyByName("torso", model)
    # --- state estimation -------------------------------------------------
    est = _Module("state_estimation")
    imu = systems["torso_imu"] = est.add("torso_imu", TorsoImu(plant, torso))
    lat_filter = systems["lateral_acc_filter"] = est.add(
        "lateral_acc_filter", lateral_filter(scenario))
    est.builder.Connect(imu.GetOutputPort("lateral_acc"), lat_filter.get_input_port())
    com = systems["center_of_mass"] = est.add("center_of_mass", CenterOfMass(plant, model))
    est.input("state", imu.GetInputPort("state"))
    est.input("state", com.GetInputPort("state"))
    est.input("body_spatial_accelerations", imu.GetInputPort("body_spatial_accelerations"))
    for name in ("lateral_acc", "rpy", "roll_acc", "angular_velocity"):
        est.output(name, imu.GetOutputPort(name))
    est.output("lateral_acc_filtered", lat_filter.get_output_port())
    for name in ("com", "com_velocity", "com_lateral", "com_lateral_velocity"):
        est.output(name, com.GetOutputPort(name))
    if reflex_on:
        zmp = systems["zmp_estimator"] = est.add("zmp_estimator", ZmpEstimator(plant, model))
        est.input("state", zmp.GetInputPort("state"))
        est.input("body_spatial_accelerations", zmp.GetInputPort("body_spatial_accelerations"))
        est.input("contact_results", zmp.GetInputPort("contact_results"))
        est.output("zmp_lateral", zmp.GetOutputPort("zmp_lateral"))
        est.output("cop_lateral", zmp.GetOutputPort("cop_lateral"))
        feet = systems["foot_kinematics"] = est.add(
            "foot_kinematics", FootKinematics(plant, model))
        est.input("state", feet.GetInputPort("state"))
        est.output("feet_lateral", feet.GetOutputPort("feet_lateral"))
        lm = est.add("lm_joint_state_select", lm_joint_state_selector(plant, index))
        est.input("state", lm.get_input_port())
        est.output("lm_joint_state", lm.get_output_port())

    # --- longitudinal trot control ----------------------------------------
    trot = _Module("longitudinal_trot_control")
    compiled = scenario.simulation.implementation == "compiled"
    if compiled:
        network = CompiledHopfNetwork(scenario.cpg, n_osc, mu_input=reflex_on)
        mapping_system = CompiledJointMapping(
            scenario.cpg, scenario.gait, geometry, index, n_osc,
            optional_inputs=CompiledJointMapping.OPTIONAL if reflex_on else ())
    else:
        network = HopfNetwork(scenario.cpg, n_osc)
        mapping_system = JointMapping(scenario.cpg, scenario.gait, geometry, index, n_osc)
    cpg = systems["hopf_network"] = trot.add("hopf_network", network)
    mapping = systems["joint_mapping"] = trot.add("joint_mapping", mapping_system)
    # x and y split off the oscillator state by compiled gains (no Python).
    split = {}
    for name, rows in (("x", slice(0, n_osc)), ("y", slice(n_osc, 2 * n_osc))):
        split[name] = trot.add(f"cpg_{name}_select",
                               MatrixGain(np.eye(2 * n_osc)[rows]))
        trot.builder.Connect(cpg.GetOutputPort("oscillator_state"),
                             split[name].get_input_port())
        trot.builder.Connect(split[name].get_output_port(), mapping.GetInputPort(name))
    trot.builder.Connect(cpg.GetOutputPort("state_derivative"),
                         mapping.GetInputPort("state_derivative"))
    trot.output("desired_state", mapping.GetOutputPort("desired_state"))
    trot.output("cpg_x", split["x"].get_output_port())
    trot.output("cpg_y", split["y"].get_output_port())
    if reflex_on:
        trot.input("mu", cpg.GetInputPort("mu"))
        trot.input("mu", mapping.GetInputPort("mu"))
        trot.input("lm_enable", cpg.GetInputPort("lm_enable"))
        for name in ("knee_amplitude", "lm_slide_amplitude", "lm_foot_offset",
                     "leg_hold", "lm_force_limit", "lm_gain", "lm_joint_state",
                     "body_drop"):
            trot.input(name, mapping.GetInputPort(name))

    ctrl = DiagramBuilder()
    est_d = ctrl.AddSystem(est.build())
    trot_d = ctrl.AddSystem(trot.build())
    ctrl.ExportInput(est_d.GetInputPort("state"), "state")
    ctrl.ExportInput(est_d.GetInputPort("body_spatial_accelerations"),
                     "body_spatial_accelerations")
    ctrl.ExportOutput(trot_d.GetOutputPort("desired_state"), "desired_state")
    exported = {}

    def export(name, port):
        ctrl.ExportOutput(port, name)
        exported[name] = True

    for name in ("lateral_acc", "lateral_acc_filtered", "rpy", "roll_acc", "com",
                 "com_velocity"):
        export(name, est_d.GetOutputPort(name))
    export("cpg_x", trot_d.GetOutputPort("cpg_x"))
    export("cpg_y", trot_d.GetOutputPort("cpg_y"))

    if reflex_on:
        ctrl.ExportInput(est_d.GetInputPort("contact_results"), "contact_results")
        # --- lateral movement signal generation ---------------------------
        blocks = reflex_blocks(scenario, plant, model, geometry, mapping)
        lat = _Module("lateral_movement_signal_generation")
        trigger = systems["reflex_trigger"] = lat.add(
            "reflex_trigger", blocks["reflex_trigger"])
        planner = systems["lateral_step_planner"] = lat.add(
            "lateral_step_planner", blocks["lateral_step_planner"])
        lat.builder.Connect(trigger.GetOutputPort("reflex_state"),
                            planner.GetInputPort("reflex_state"))
        lat.input("lateral_acc_filtered", trigger.GetInputPort("lateral_acc_filtered"))
        lat.input("lateral_acc", trigger.GetInputPort("lateral_acc"))
        lat.input("roll", trigger.GetInputPort("roll"))
        lat.input("com_lateral_velocity", trigger.GetInputPort("lateral_velocity"))
        lat.input("com_lateral_velocity", planner.GetInputPort("com_lateral_velocity"))
        lat.input("com_lateral", planner.GetInputPort("com_lateral"))
        lat.input("zmp_lateral", planner.GetInputPort("zmp_lateral"))
        lat.input("hip_y", trigger.GetInputPort("hip_y"))
        lat.input("cpg_x", planner.GetInputPort("cpg_x"))
        lat.input("cpg_y", planner.GetInputPort("cpg_y"))
        lat.input("feet_lateral", planner.GetInputPort("feet_lateral"))
        lat.output("lm_enable", trigger.GetOutputPort("lm_enable"))
        lat.output("reflex_state", trigger.GetOutputPort("reflex_state"))
        for name in ("lm_slide_amplitude", "lm_foot_offset", "leg_hold",
                     "lm_force_limit", "lm_gain", "plan", "body_drop"):
            lat.output(name, planner.GetOutputPort(name))

        # --- amplitude calculation ----------------------------------------
        amp = _Module("amplitude_calculation")
        hip = systems["hip_amplitude"] = amp.add("hip_amplitude", blocks["hip_amplitude"])
        knee = systems["knee_amplitude"] = amp.add(
            "knee_amplitude", blocks["knee_amplitude"])
        amp.builder.Connect(hip.GetOutputPort("mu"), knee.GetInputPort("mu"))
        amp.input("reflex_state", hip.GetInputPort("reflex_state"))
        amp.input("reflex_state", knee.GetInputPort("reflex_state"))
        amp.input("cpg_x", hip.GetInputPort("cpg_x"))
        amp.input("cpg_y", knee.GetInputPort("cpg_y"))
        amp.input("roll_acc", knee.GetInputPort("roll_acc"))
        amp.input("state", knee.GetInputPort("state"))
        amp.output("mu", hip.GetOutputPort("mu"))
        amp.output("knee_amplitude", knee.GetOutputPort("knee_amplitude"))
        amp.output("knee_lift", knee.GetOutputPort("knee_lift"))

        lat_d = ctrl.AddSystem(lat.build())
        amp_d = ctrl.AddSystem(amp.build())
        for name in ("lateral_acc_filtered", "lateral_acc", "com_lateral",
                     "com_lateral_velocity", "zmp_lateral", "feet_lateral"):
            ctrl.Connect(est_d.GetOutputPort(name), lat_d.GetInputPort(name))
        ctrl.Connect(trot_d.GetOutputPort("cpg_x"), lat_d.GetInputPort("cpg_x"))
        ctrl.Connect(trot_d.GetOutputPort("cpg_y"), lat_d.GetInputPort("cpg_y"))
        # hip_y: the first four y; a gain selects them (and roll from rpy).
        select = ctrl.AddNamedSystem("hip_y_select", MatrixGain(np.eye(4, 8)))
        roll = ctrl.AddNamedSystem("roll_select", MatrixGain(np.eye(1, 3)))
        ctrl.Connect(est_d.GetOutputPort("rpy"), roll.get_input_port())
        ctrl.Connect(roll.get_output_port(), lat_d.GetInputPort("roll"))
        ctrl.Connect(trot_d.GetOutputPort("cpg_y"), select.get_input_port())
        ctrl.Connect(select.get_output_port(), lat_d.GetInputPort("hip_y"))
        ctrl.Connect(lat_d.GetOutputPort("reflex_state"), amp_d.GetInputPort("reflex_state"))
        ctrl.Connect(trot_d.GetOutputPort("cpg_x"), amp_d.GetInputPort("cpg_x"))
        ctrl.Connect(trot_d.GetOutputPort("cpg_y"), amp_d.GetInputPort("cpg_y"))
        ctrl.Connect(est_d.GetOutputPort("roll_acc"), amp_d.GetInputPort("roll_acc"))
        ctrl.ConnectInput("state", amp_d.GetInputPort("state"))
        ctrl.Connect(lat_d.GetOutputPort("lm_enable"), trot_d.GetInputPort("lm_enable"))
        ctrl.Connect(amp_d.GetOutputPort("mu"), trot_d.GetInputPort("mu"))
        ctrl.Connect(amp_d.GetOutputPort("knee_amplitude"),
                     trot_d.GetInputPort("knee_amplitude"))
        for name in ("lm_slide_amplitude", "lm_foot_offset", "leg_hold",
                     "lm_force_limit", "lm_gain", "body_drop"):
            ctrl.Connect(lat_d.GetOutputPort(name), trot_d.GetInputPort(name))
        ctrl.Connect(est_d.GetOutputPort("lm_joint_state"),
                     trot_d.GetInputPort("lm_joint_state"))
        for name in ("zmp_lateral", "cop_lateral", "com_lateral", "com_lateral_velocity",
                     "feet_lateral"):
            export(name, est_d.GetOutputPort(name))
        for name in ("reflex_state", "lm_slide_amplitude", "lm_foot_offset", "leg_hold",
                     "lm_force_limit", "plan", "body_drop"):
            export(name, lat_d.GetOutputPort(name))
        for name in ("mu", "knee_amplitude", "knee_lift"):
            export(name, amp_d.GetOutputPort(name))

    controller_diagram = ctrl.Build()
    controller_diagram.set_name("controller")
    return controller_diagram, list(exported)


def build_diagram(scenario: Scenario, *, meshcat=None, progress=None) -> RunnerDiagram:
    """Builds Runner + controller + push + fall monitor + logs for ``scenario``
    (``progress(t)`` is called at every fall check)."""
    builder = DiagramBuilder()
    plant, scene_graph, model, geometry, index = make_runner(builder, scenario.plant)
    torso = plant.GetBodyByName("torso", model)
    log_dt = scenario.simulation.log_period or scenario.plant.time_step
    reflex_on = scenario.reflex.enabled
    systems = {}

    if scenario.simulation.implementation == "fused":
        controller_diagram, leaf, exported = fused_controller(
            scenario, plant, model, geometry, index)
        controller = builder.AddSystem(controller_diagram)
        builder.Connect(plant.get_generalized_acceleration_output_port(),
                        controller.GetInputPort("generalized_acceleration"))
        systems["fused_controller"] = leaf
        systems["joint_mapping"] = leaf.mapping
    else:
        controller_diagram, exported = _block_controller(
            scenario, plant, model, geometry, index, systems)
        controller = builder.AddSystem(controller_diagram)
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("state"))
    builder.Connect(plant.get_body_spatial_accelerations_output_port(),
                    controller.GetInputPort("body_spatial_accelerations"))
    if reflex_on:
        builder.Connect(plant.get_contact_results_output_port(),
                        controller.GetInputPort("contact_results"))
    builder.Connect(controller.GetOutputPort("desired_state"),
                    plant.get_desired_state_input_port(model))
    systems["controller"] = controller

    push = systems["lateral_push"] = builder.AddNamedSystem(
        "lateral_push", LateralPush(plant, scenario.push))
    builder.Connect(push.GetOutputPort("spatial_forces"),
                    plant.get_applied_spatial_force_input_port())

    sim_cfg = scenario.simulation
    monitor = systems["fall_monitor"] = builder.AddNamedSystem("fall_monitor", FallMonitor(
        plant, torso, geometry.torso_size / 2.0, sim_cfg.fall_angle_deg,
        sim_cfg.fall_torso_clearance, sim_cfg.fall_check_period, sim_cfg.stop_on_fall,
        progress))
    builder.Connect(plant.get_state_output_port(), monitor.get_input_port())

    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)

    loggers = {}

    def log(name, port):
        logger = LogVectorOutput(port, builder, log_dt)
        logger.set_name(f"log_{name}")
        loggers[name] = logger

    log("plant_state", plant.get_state_output_port())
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
            log(name, controller.GetOutputPort(name))

    diagram = builder.Build()
    diagram.set_name("runner")
    return RunnerDiagram(
        diagram=diagram, plant=plant, scene_graph=scene_graph, model=model,
        geometry=geometry, index=index, scenario=scenario, loggers=loggers,
        systems=systems, state_log=state_log)
