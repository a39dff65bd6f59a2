"""The Scenario (every section, and Drake's own plant and simulator configs
with the ranges this package allows in them) and its validation pass."""

import dataclasses
import functools
import math
import typing
from dataclasses import dataclass, field
from xml.etree import ElementTree

from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from ..errors import ConfigError
from .fields import _Section, _check_value, _convert, _is_drake_config, to_raw
from .reflex import ReflexConfig
from .sections import (CpgConfig, GaitConfig, GroundConfig, MujocoConfig, PushConfig,
                       RobotConfig, SensingConfig, SimulationConfig, SweepConfig)

def _default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(time_step=2e-3, discrete_contact_approximation="sap",
                                contact_model="hydroelastic_with_fallback")


def _default_simulator_config() -> SimulatorConfig:
    return SimulatorConfig(integration_scheme="runge_kutta2", max_step_size=2e-3,
                           use_error_control=False, target_realtime_rate=0.0,
                           publish_every_time_step=False)


#: The ranges this package allows in Drake's own configs (the other fields
#: keep Drake's meaning and checks).
DRAKE_FIELDS = {
    "plant_config": {
        "time_step": dict(lo=1e-4, hi=1e-2, doc=(
            "discrete plant step (s); the convergence study (docs/RESULTS.md) "
            "finds 2 ms with SAP the fastest setting that agrees with 0.25 ms on "
            "every probe")),
        "discrete_contact_approximation": dict(choices=("sap", "similar", "lagged")),
        "contact_model": dict(choices=("hydroelastic_with_fallback", "hydroelastic",
                                       "point")),
    },
    "simulator_config": {
        "integration_scheme": dict(choices=("runge_kutta2",), doc=(
            "the block diagram integrates the Hopf network's continuous state "
            "with Drake's RK2, the fused controller with the same Heun steps")),
        "max_step_size": dict(lo=0.0, hi=1e-2, lo_open=True, doc=(
            "RK2 step of the Hopf network (s); steps never span a plant step")),
        "use_error_control": dict(choices=(False,), doc=(
            "fixed steps, so that both controller shells take the same ones")),
        "target_realtime_rate": dict(lo=0.0),
    },
}


@dataclass
class Scenario(_Section):
    """Everything one simulation needs."""
    cpg: CpgConfig = field(default_factory=CpgConfig)
    gait: GaitConfig = field(default_factory=GaitConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    ground: GroundConfig = field(default_factory=GroundConfig)
    plant_config: MultibodyPlantConfig = field(default_factory=_default_plant_config)
    simulator_config: SimulatorConfig = field(default_factory=_default_simulator_config)
    sensing: SensingConfig = field(default_factory=SensingConfig)
    reflex: ReflexConfig = field(default_factory=ReflexConfig)
    push: PushConfig = field(default_factory=PushConfig)
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    mujoco: MujocoConfig = field(default_factory=MujocoConfig)
    sweep: SweepConfig = field(default_factory=SweepConfig)

    def check(self) -> None:
        _check_model_file(self)
        if self.simulation.engine == "mujoco":
            _check_mujoco(self)
        elif to_raw(self.mujoco) != to_raw(MujocoConfig()):
            raise ConfigError(
                "the mujoco section has no effect on simulation.engine = 'drake': "
                "set simulation.engine = 'mujoco'")
        if self.push.enabled and self.push.start >= self.simulation.sim_time:
            raise ConfigError(
                f"push.start = {self.push.start:g} s is not within the simulated time "
                f"(simulation.sim_time = {self.simulation.sim_time:g} s): the push "
                "would never happen")
        if (self.reflex.enabled and self.reflex.auto_threshold and self.push.enabled
                and self.push.start < self.simulation.settle_time):
            raise ConfigError(
                f"push.start = {self.push.start:g} s is before simulation.settle_time = "
                f"{self.simulation.settle_time:g} s: with reflex.paper.threshold = 'auto' "
                "the trigger is armed only once the trot has settled (set "
                "reflex.paper.threshold = 'fixed' to push earlier)")
        if (self.reflex.enabled and self.push.enabled
                and self.push.start < self.reflex.arm_time):
            raise ConfigError(
                f"push.start = {self.push.start:g} s is before reflex.arm_time = "
                f"{self.reflex.arm_time:g} s: the trigger would not be armed for the push")
        step = self.plant_config.time_step
        period = self.simulation.controller_period or step
        if common_step(step, period) < 1e-4 - 1e-12:
            raise ConfigError(
                f"simulation.controller_period = {period:g} s and "
                f"plant_config.time_step = {step:g} s have no common step of at "
                "least 0.1 ms: make the controller period a multiple of the plant step")
        if self.sensing.mode == "onboard" and \
                common_step(step, self.sensing.imu_period) < 1e-4 - 1e-12:
            raise ConfigError(
                f"sensing.imu_rate = {self.sensing.imu_rate:g} Hz and "
                f"plant_config.time_step = {step:g} s have no common step of at "
                "least 0.1 ms")

    # Drake's config structs neither compare nor pickle: a scenario does both
    # through its plain values (to_raw), which rebuild it exactly.
    def __eq__(self, other) -> bool:
        return isinstance(other, Scenario) and to_raw(self) == to_raw(other)

    def __reduce__(self):
        return (_scenario_from_raw, (to_raw(self),))


def _check_mujoco(scenario: Scenario) -> None:
    """What the MuJoCo engine cannot honour, as a ConfigError naming the
    field: no mujoco package, the block-diagram controller, Drake's contact
    options, the foot mesh's resolution, a controller tick shorter than the
    plant step (engines/mujoco_sim.py ticks at the plant step)."""
    import importlib.util
    if importlib.util.find_spec("mujoco") is None:
        raise ConfigError("simulation.engine = 'mujoco' needs the mujoco package: "
                          "pip install -e \".[mujoco]\"")
    sim = scenario.simulation
    if scenario.robot.model != "runner":
        raise ConfigError(
            f"robot.model = {scenario.robot.model!r} runs on simulation.engine = 'drake': "
            "the MuJoCo model is checked against Drake's for Runner only")
    if sim.implementation != "fused":
        raise ConfigError(
            "simulation.implementation = 'diagram' runs on Drake only: "
            "simulation.engine = 'mujoco' runs the fused controller")
    default = _default_plant_config()
    for key in ("discrete_contact_approximation", "contact_model"):
        if getattr(scenario.plant_config, key) != getattr(default, key):
            raise ConfigError(
                f"plant_config.{key} is Drake's contact option and has no effect on "
                "simulation.engine = 'mujoco' (its contact is the mujoco section's)")
    if scenario.robot.foot_mesh_resolution > 0:
        raise ConfigError(
            "robot.foot_mesh_resolution sets Drake's hydroelastic foot mesh and has "
            "no effect on simulation.engine = 'mujoco' (point contact)")
    h = scenario.plant_config.time_step
    step = h / scenario.mujoco.substeps
    if scenario.mujoco.contact_timeconst < 2.0 * step - 1e-12:
        raise ConfigError(
            f"mujoco.contact_timeconst = {scenario.mujoco.contact_timeconst:g} s is under "
            f"twice MuJoCo's step ({step * 1e3:g} ms = plant_config.time_step / "
            "mujoco.substeps): MuJoCo would clamp it, so it cannot take effect")
    tick = common_step(h, sim.controller_period or h)
    if scenario.sensing.mode == "onboard":
        tick = common_step(tick, scenario.sensing.imu_period)
    if tick < h - 1e-12:
        raise ConfigError(
            f"simulation.controller_period and sensing.imu_rate need a controller tick "
            f"of {tick * 1e3:g} ms, shorter than plant_config.time_step = {h * 1e3:g} ms: "
            "on simulation.engine = 'mujoco' the controller ticks at the plant step")


def _scenario_from_raw(raw: dict) -> "Scenario":
    return _convert(Scenario, raw, "")


def common_step(a: float, b: float) -> float:
    """The largest step (s) that divides both a and b (to 1 us)."""
    from fractions import Fraction
    fa, fb = (Fraction(x).limit_denominator(10 ** 6) for x in (a, b))
    return float(Fraction(math.gcd(fa.numerator * fb.denominator,
                                   fb.numerator * fa.denominator),
                          fa.denominator * fb.denominator))


@functools.lru_cache(maxsize=16)
def _urdf_links(path: str, mtime_ns: int, size: int) -> tuple:
    """(the link names, or None; the first problem, or None) of the URDF at
    ``path`` as it is at ``mtime_ns`` and ``size`` (a batch validates one
    file hundreds of times: it is read once while it is unchanged)."""
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as e:
        return None, f"robot.urdf = {path!r} does not parse: {e}"
    links = frozenset(link.get("name") for link in root.findall("link"))
    for joint in root.findall("joint"):
        for end in ("parent", "child"):
            node = joint.find(end)
            name = node.get("link") if node is not None else None
            if name not in links:
                return None, (f"robot.urdf = {path!r}: joint {joint.get('name')!r} names "
                              f"an unknown {end} link {name!r}")
    return links, None


def _check_model_file(scenario: Scenario) -> None:
    """robot.urdf exists, parses as XML, every joint names links it defines,
    and push.body is one of them (Drake's own parse errors come later, as
    ConfigErrors naming robot.urdf, from systems.model)."""
    path = scenario.robot.urdf_path
    if not path.is_file():
        raise ConfigError(f"robot.urdf = {str(path)!r} does not exist")
    stat = path.stat()
    links, problem = _urdf_links(str(path), stat.st_mtime_ns, stat.st_size)
    if problem:
        raise ConfigError(problem)
    if scenario.push.body not in links:
        raise ConfigError(
            f"push.body = {scenario.push.body!r} is not a link of {path.name}: "
            f"must be one of {', '.join(sorted(links))}")


def _section_paths(schema=None, path: str = "", out=None) -> dict:
    """section class -> its dotted prefix in a Scenario ("cpg.", "reflex.fast.")."""
    out = {} if out is None else out
    schema = schema or Scenario
    hints = typing.get_type_hints(schema)
    for f in dataclasses.fields(schema):
        if dataclasses.is_dataclass(hints[f.name]):
            out[hints[f.name]] = f"{path}{f.name}."
            _section_paths(hints[f.name], f"{path}{f.name}.", out)
    return out


def validate(config, path: str | None = None):
    """The validation pass: every field's range or choices, then each
    section's cross-field ``check``, depth first; returns ``config``.
    Raises ConfigError naming the first field that is wrong (by its dotted
    name in a Scenario, also when ``config`` is one section of it)."""
    if path is None:
        path = _section_paths().get(type(config), "")
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        name = f"{path}{f.name}"
        if dataclasses.is_dataclass(value):
            validate(value, f"{name}.")
        elif _is_drake_config(type(value)):
            for key, meta in DRAKE_FIELDS.get(f.name, {}).items():
                _check_value(f"{name}.{key}", getattr(value, key), meta)
        else:
            _check_value(name, value, f.metadata)
    config.check()
    return config
