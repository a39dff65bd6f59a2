"""Typed configuration: the one home of every gain, gait and plant parameter.

A Scenario is dataclasses of this package's parameters, each field with its
unit, its allowed range and where in the paper it comes from, and Drake's
own MultibodyPlantConfig (``plant_config``) and SimulatorConfig
(``simulator_config``), as RussTedrake/manipulation's scenarios embed them.
Geometry and mass do *not* live here: they live in ``models/runner.urdf``
and are read from the plant (:class:`runner_drake.systems.model.RunnerGeometry`).

Scenarios load from YAML (parsed by :mod:`pydrake.common.yaml`): a file
gives only the fields it changes. Loading checks keys and types;
:func:`validate`, one explicit pass after loading, checks every range and
the cross-field rules. Both raise :class:`ConfigError` naming the field,
e.g. ``cpg.duty_ratio = 1.2 is out of range: must be in (0, 1)``.

The package by job: :mod:`.fields` (a typed parameter, its range checks,
YAML data to the dataclasses and back), :mod:`.sections` (the CPG, gait,
robot, ground, sensing, simulation, push and sweep sections), :mod:`.reflex`
(the reflex's sections and strategies), :mod:`.scenario` (the Scenario with
Drake's own configs, and the validation pass), :mod:`.loading` (YAML files,
``--set`` overrides, the scenario as text). Every name is importable from
here.
"""

from ..errors import ConfigError
from .fields import (flat_raw, to_raw, parse_scalar)
from .sections import (PACKAGE_ROOT, DEFAULT_URDF, PAPER_K_T, CpgConfig, GaitConfig,
                       RobotConfig, GroundConfig, SENSING_MODES, SensingConfig,
                       SimulationConfig, PUSH_POINTS, PushConfig, SweepConfig,
                       ENGINES, MujocoConfig)
from .reflex import (STRATEGIES, PAPER_ADDITIONS, LM_DRIVES, PAPER_STRATEGIES, TRIGGERS,
                     PaperConfig, PAPER_LITERAL, FastTriggerConfig, WidenConfig,
                     BraceConfig, CrouchConfig, AmplitudeConfig, ReflexConfig)
from .scenario import (DRAKE_FIELDS, Scenario, common_step, validate)
from .loading import (set_overrides, load_scenario, scenario_from_dict, dump_scenario,
                      with_overrides, describe_scenario)

__all__ = ['ConfigError', 'flat_raw', 'to_raw', 'parse_scalar', 'PACKAGE_ROOT',
           'DEFAULT_URDF', 'PAPER_K_T', 'CpgConfig', 'GaitConfig', 'RobotConfig',
           'GroundConfig', 'SENSING_MODES', 'SensingConfig', 'SimulationConfig',
           'PUSH_POINTS', 'PushConfig', 'SweepConfig', 'ENGINES', 'MujocoConfig', 'STRATEGIES', 'PAPER_ADDITIONS',
           'LM_DRIVES', 'PAPER_STRATEGIES', 'TRIGGERS', 'PaperConfig', 'PAPER_LITERAL',
           'FastTriggerConfig', 'WidenConfig', 'BraceConfig', 'CrouchConfig',
           'AmplitudeConfig', 'ReflexConfig', 'DRAKE_FIELDS', 'Scenario',
           'common_step', 'validate', 'set_overrides', 'load_scenario',
           'scenario_from_dict', 'dump_scenario', 'with_overrides', 'describe_scenario']
