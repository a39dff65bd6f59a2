"""The paper's Runner (``models/runner.urdf``): 22 kg, an LM linkage per leg
(the lateral joint, modelled as a prismatic slide of the whole leg), elbow
fore legs and knee hind legs. Its scenario defaults are the schema's own."""

from __future__ import annotations

from pathlib import Path

from .description import RobotDescription

#: Runner's model file.
RUNNER_URDF = Path(__file__).resolve().parent.parent.parent / "models" / "runner.urdf"

#: Eq. 1: lateral foot displacement per unit slide travel x_L.
FORE_LINKAGE_RATIO = 5.5
HIND_LINKAGE_RATIO = 6.08

RUNNER = RobotDescription(
    name="runner",
    # Fore legs bend as elbows (+1), hind legs as knees (-1): the sign of Eq. 14.
    knee_sign={"lf": +1.0, "rf": +1.0, "rh": -1.0, "lh": -1.0},
    # Eq. 1: foot = 5.5 x_L (fore legs), 6.08 x_L (hind legs).
    linkage_ratio={"lf": FORE_LINKAGE_RATIO, "rf": FORE_LINKAGE_RATIO,
                   "rh": HIND_LINKAGE_RATIO, "lh": HIND_LINKAGE_RATIO},
    urdf=lambda: RUNNER_URDF,
    defaults=lambda base: {},
    summary="the paper's Runner (models/runner.urdf), LM linkages as the lateral joints",
)
