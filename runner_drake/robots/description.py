"""A robot model's description: what the controller needs beyond its URDF."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..frames import LEGS

#: The values of ``robot.model``.
ROBOT_MODELS = ("runner", "go1")


@dataclass(frozen=True)
class RobotDescription:
    """One robot model.

    Every geometric and inertial fact stays in the model file; this holds
    what a URDF has no element for:

    * ``knee_sign`` (leg -> +1 / -1): the sign of Eq. 14's knee swing and of
      the crouch; +1 for a leg whose knee points backward (Runner's fore
      "elbows", every Go1 leg), -1 for one whose knee points forward
      (Runner's hind knees). With the controller's joint convention (hip
      positive swings the foot forward, knee about +y) +1 flexes the knee
      with a negative angle.
    * ``linkage_ratio`` (leg -> unitless): lateral foot displacement per unit
      of the lateral oscillator's command, Eq. 1 (Runner's LM linkage: 5.5
      fore, 6.08 hind; 1 where the command is the foot offset itself).
    * ``defaults``: a function of the schema's default Scenario returning
      the scenario fields that depend on the robot, as dotted keys
      (``gait.knee_amplitude``) and values; applied
      when a scenario switches to this model (config/loading.py
      with_robot_defaults). Runner's are the schema's own.
    * ``urdf``: a function returning the model file's path (it may build it;
      errors are ConfigErrors naming robot.model).
    """
    name: str
    knee_sign: dict
    linkage_ratio: dict
    urdf: Callable
    defaults: Callable = None
    summary: str = ""

    def __post_init__(self):
        for table in (self.knee_sign, self.linkage_ratio):
            assert set(table) == set(LEGS), table
