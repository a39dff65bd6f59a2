"""The diagram factory: one function builds plant, controller and logs from a Scenario."""

from __future__ import annotations

from dataclasses import dataclass, field

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from .config import Scenario
from .cpg import HopfNetwork
from .joints import JointMapping
from .model import JointIndex, RunnerGeometry, make_runner
from .sensing import CenterOfMass, TorsoImu, butterworth_lowpass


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

    def logs(self, root_context) -> dict:
        """name -> (times, data[n_signals, n_samples]) for the finished run."""
        out = {}
        for name, logger in self.loggers.items():
            log = logger.FindLog(root_context)
            out[name] = (log.sample_times().copy(), log.data().copy())
        return out


def controller_period(scenario: Scenario) -> float:
    s = scenario.simulation
    return s.controller_period or scenario.plant.time_step


def build_diagram(scenario: Scenario, *, meshcat=None) -> RunnerDiagram:
    """Builds Runner + CPG controller + sensing + logs for ``scenario``.

    Data flow: plant state -> sensing (IMU, filter, CoM) ; HopfNetwork ->
    JointMapping -> plant desired state (in-plant PD).
    """
    builder = DiagramBuilder()
    plant, scene_graph, model, geometry, index = make_runner(builder, scenario.plant)
    torso = plant.GetBodyByName("torso", model)
    dt = controller_period(scenario)
    log_dt = scenario.simulation.log_period or scenario.plant.time_step

    cpg = builder.AddNamedSystem("hopf_network", HopfNetwork(scenario.cpg))
    mapping = builder.AddNamedSystem(
        "joint_mapping", JointMapping(scenario.cpg, scenario.gait, geometry, index))
    builder.Connect(cpg.GetOutputPort("x"), mapping.GetInputPort("x"))
    builder.Connect(cpg.GetOutputPort("y"), mapping.GetInputPort("y"))
    builder.Connect(cpg.GetOutputPort("state_derivative"),
                    mapping.GetInputPort("state_derivative"))
    builder.Connect(mapping.GetOutputPort("desired_state"),
                    plant.get_desired_state_input_port(model))

    imu = builder.AddNamedSystem("torso_imu", TorsoImu(plant, torso))
    builder.Connect(plant.get_state_output_port(), imu.GetInputPort("state"))
    builder.Connect(plant.get_body_spatial_accelerations_output_port(),
                    imu.GetInputPort("body_spatial_accelerations"))
    lat_filter = builder.AddNamedSystem(
        "lateral_acc_filter",
        butterworth_lowpass(scenario.sensing.lateral_filter_cutoff_hz,
                            scenario.sensing.lateral_filter_order, dt))
    builder.Connect(imu.GetOutputPort("lateral_acc"), lat_filter.get_input_port())
    com = builder.AddNamedSystem("center_of_mass", CenterOfMass(plant, model))
    builder.Connect(plant.get_state_output_port(), com.GetInputPort("state"))

    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)

    loggers = {}

    def log(name, port):
        logger = LogVectorOutput(port, builder, log_dt)
        logger.set_name(f"log_{name}")
        loggers[name] = logger

    log("plant_state", plant.get_state_output_port())
    log("cpg_x", cpg.GetOutputPort("x"))
    log("cpg_y", cpg.GetOutputPort("y"))
    log("desired_state", mapping.GetOutputPort("desired_state"))
    log("rpy", imu.GetOutputPort("rpy"))
    log("lateral_acc", imu.GetOutputPort("lateral_acc"))
    log("lateral_acc_filtered", lat_filter.get_output_port())
    log("com", com.GetOutputPort("com"))
    log("com_velocity", com.GetOutputPort("com_velocity"))

    diagram = builder.Build()
    diagram.set_name("runner")
    return RunnerDiagram(
        diagram=diagram, plant=plant, scene_graph=scene_graph, model=model,
        geometry=geometry, index=index, scenario=scenario, loggers=loggers,
        systems=dict(hopf_network=cpg, joint_mapping=mapping, torso_imu=imu,
                     lateral_acc_filter=lat_filter, center_of_mass=com))
