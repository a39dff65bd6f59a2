"""The robot's kinematic tree read from its MultibodyPlant, for the compiled
kinematics of core/kinematics.py: the controller's feet, centre of mass and
their velocities without a call into the plant per tick.

Every number comes from the plant (the URDF): each joint's frames, axis and
type, each body's mass and centre of mass. tests/test_kinematics.py checks
the results against the plant's own at random states.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import JointIndex

from ..core.compiled import compiled
from ..core.kinematics import (BASE, PRISMATIC, REVOLUTE, WELD, centre_of_mass,
                               centre_of_mass_velocity, quaternion_rotation, tree_poses,
                               tree_velocities)
from ..frames import LEGS

_KIND = {"revolute": REVOLUTE, "prismatic": PRISMATIC, "weld": WELD}


def whole_body(ints, R_PF, p_PF, axis, R_MB, p_MB, mass, com_B, feet, iq, iv, nq, x):
    """(centre of mass (3), its velocity (3), the feet's origins (len(feet), 3))
    in world for the plant state x, in one compiled call."""
    parent, kind, q_index, v_index = ints[:, 0], ints[:, 1], ints[:, 2], ints[:, 3]
    R_base = quaternion_rotation(x[iq:iq + 4])
    R, p = tree_poses(parent, kind, q_index, R_PF, p_PF, axis, R_MB, p_MB, R_base,
                      x[iq + 4:iq + 7], x[:nq])
    w, vo = tree_velocities(parent, kind, v_index, R_PF, p_PF, axis, R, p,
                            x[nq + iv:nq + iv + 3], x[nq + iv + 3:nq + iv + 6], x[nq:])
    out = np.empty((feet.shape[0], 3))
    for i in range(feet.shape[0]):
        out[i] = p[feet[i]]
    return (centre_of_mass(mass, com_B, R, p), centre_of_mass_velocity(mass, com_B, R, w, vo),
            out)


whole_body = compiled(whole_body)


def feet_in_base(ints, R_PF, p_PF, axis, R_MB, p_MB, feet, q):
    """The feet's origins (len(feet), 3) in the base's frame for the
    position vector q (its base part ignored)."""
    R, p = tree_poses(ints[:, 0], ints[:, 1], ints[:, 2], R_PF, p_PF, axis, R_MB, p_MB,
                      np.eye(3), np.zeros(3), q)
    out = np.empty((feet.shape[0], 3))
    for i in range(feet.shape[0]):
        out[i] = p[feet[i]]
    return out


feet_in_base = compiled(feet_in_base)


class RobotKinematics:
    """The tree of ``model`` in ``plant`` (its floating base the torso) as
    the arrays of core/kinematics.py, and the signals the controller reads:

    * :meth:`whole_body` (x): centre of mass (3, m, world), its velocity (3,
      m/s) and the four feet's origins (4 x 3, m, world), legs 1-4;
    * :meth:`feet_in_torso` (joint positions): the feet's origins in the
      torso frame (4 x 3, m);
    * :meth:`poses` (x): every body's (R_WB, p_WB), by the plant's body index.
    """

    def __init__(self, plant, model, base: str = "torso"):
        root = plant.GetBodyByName(base, model)
        joints = {}
        for i in plant.GetJointIndices(model):
            joint = plant.get_joint(JointIndex(int(i)))
            joints[int(joint.child_body().index())] = joint
        bodies = [int(root.index())]
        for b in bodies:        # breadth first: every parent before its children
            bodies += sorted(c for c, j in joints.items() if int(j.parent_body().index()) == b)
        self.body_index = np.array(bodies)
        order = {b: k for k, b in enumerate(bodies)}
        nb = len(bodies)
        self.ints = np.zeros((nb, 4), dtype=np.int64)
        self.R_PF, self.R_MB = np.tile(np.eye(3), (nb, 1, 1)), np.tile(np.eye(3), (nb, 1, 1))
        self.p_PF, self.p_MB, self.axis = np.zeros((nb, 3)), np.zeros((nb, 3)), np.zeros((nb, 3))
        self.mass, self.com_B = np.zeros(nb), np.zeros((nb, 3))
        self.ints[0] = (-1, BASE, -1, -1)
        for k, b in enumerate(bodies):
            body = plant.get_body(type(root.index())(b))
            self.mass[k] = body.default_mass()
            self.com_B[k] = body.default_com()
            if k == 0:
                continue
            joint = joints[b]
            kind = joint.type_name()
            if kind not in _KIND:
                raise ValueError(f"joint {joint.name()!r}: type {kind!r} is not "
                                 "revolute, prismatic or weld")
            X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
            X_BM = joint.frame_on_child().GetFixedPoseInBodyFrame()
            if kind == "weld":
                X_PF = X_PF.multiply(joint.X_FM())
            X_MB = X_BM.inverse()
            self.R_PF[k], self.p_PF[k] = X_PF.rotation().matrix(), X_PF.translation()
            self.R_MB[k], self.p_MB[k] = X_MB.rotation().matrix(), X_MB.translation()
            if kind == "revolute":
                self.axis[k] = joint.revolute_axis()
            elif kind == "prismatic":
                self.axis[k] = joint.translation_axis()
            self.ints[k] = (order[int(joint.parent_body().index())], _KIND[kind],
                            joint.position_start() if kind != "weld" else -1,
                            joint.velocity_start() if kind != "weld" else -1)
        self.feet = np.array([order[int(plant.GetBodyByName(f"{leg}_foot", model).index())]
                              for leg in LEGS])
        self.iq = root.floating_positions_start()
        self.iv = root.floating_velocities_start_in_v()
        self.nq = plant.num_positions()
        self._q = np.zeros(self.nq)

    def whole_body(self, x):
        """(com (3), com velocity (3), feet (4, 3)) in world for the state x."""
        return whole_body(self.ints, self.R_PF, self.p_PF, self.axis, self.R_MB, self.p_MB,
                          self.mass, self.com_B, self.feet, self.iq, self.iv, self.nq,
                          np.ascontiguousarray(x, dtype=float))

    def feet_in_torso(self, q_rows, joint_positions):
        """The feet's origins in the torso frame (4, 3) with the joints at
        ``joint_positions`` (their rows ``q_rows`` in the position vector)."""
        self._q[q_rows] = joint_positions
        return feet_in_base(self.ints, self.R_PF, self.p_PF, self.axis, self.R_MB,
                            self.p_MB, self.feet, self._q)

    def poses(self, x):
        """{plant body index: (R_WB, p_WB)} for the state x."""
        x = np.ascontiguousarray(x, dtype=float)
        iq = self.iq
        R, p = tree_poses(self.ints[:, 0], self.ints[:, 1], self.ints[:, 2], self.R_PF,
                          self.p_PF, self.axis, self.R_MB, self.p_MB,
                          quaternion_rotation(x[iq:iq + 4]), x[iq + 4:iq + 7], x[:self.nq])
        return {int(b): (R[k], p[k]) for k, b in enumerate(self.body_index)}
