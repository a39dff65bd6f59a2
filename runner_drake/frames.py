"""The one mapping between the paper's coordinates and Drake's.

Paper (WCS, Section II-B): x lateral, positive from the robot's left to its
right seen from behind; y forward; z up. "Roll" is rotation about the forward
axis, "pitch" about the lateral axis.

Drake model (``models/runner.urdf``): x forward, y left, z up. So

    paper lateral  (+ right) = -(Drake y)
    paper forward            = +(Drake x)
    roll  = RollPitchYaw(R_WB).roll()   (about forward x; positive: right side down)
    pitch = RollPitchYaw(R_WB).pitch()  (about lateral y; positive: nose down)
    yaw   = RollPitchYaw(R_WB).yaw()

Signals in this package are named by meaning (``lateral_acc``, ``roll``) and
expressed in the paper's sense: ``lateral_*`` is positive to the robot's right.
"""

import numpy as np

#: Gravitational acceleration (m/s^2), the plant's and the LIPM's.
GRAVITY = 9.81

#: Unit vector of the paper's positive lateral direction (robot's right) in
#: the Drake body / heading frame.
LATERAL_AXIS = np.array([0.0, -1.0, 0.0])
#: Unit vector of the forward direction in the Drake body / heading frame.
FORWARD_AXIS = np.array([1.0, 0.0, 0.0])

#: Leg names in the paper's numbering 1 LF, 2 RF, 3 RH, 4 LH.
LEGS = ("lf", "rf", "rh", "lh")
#: +1 for legs on the robot's left, -1 on its right.
SIDE = {"lf": +1.0, "rf": -1.0, "rh": -1.0, "lh": +1.0}


def lateral_from_world_y(y):
    """Paper lateral coordinate (positive right) from Drake world y."""
    return -np.asarray(y)
