"""The robots the controller drives, one description per model
(``robot.model``): where its model file comes from, what the URDF cannot
say (the knee sign of Eq. 14 and the lateral linkage of Eq. 1) and the
scenario defaults that depend on the robot (gait, push, reflex sizes).

* ``runner`` (robots/runner.py): the paper's Runner, ``models/runner.urdf``;
* ``go1`` (robots/go1.py): a Unitree Go1, its URDF from the
  ``example-robot-data`` package rewritten to the controller's conventions.

Nothing here imports Drake.
"""

from .description import ROBOT_MODELS, RobotDescription


def description(name: str) -> RobotDescription:
    """The description of ``robot.model = name``."""
    if name == "runner":
        from .runner import RUNNER
        return RUNNER
    if name == "go1":
        from .go1 import GO1
        return GO1
    raise KeyError(name)


__all__ = ["ROBOT_MODELS", "RobotDescription", "description"]
