"""Forward kinematics of a tree of rigid bodies on 1-dof joints under a
floating base: what the controller computes of its own robot each tick
(feet, centre of mass and their velocities), compiled.

The tree is a table (systems/kinematics.py reads it from the plant): bodies
in topological order, body 0 the floating base, and for every other body b
its parent p, its joint's type (revolute, prismatic or weld), the joint's
fixed frames and axis, and the body's mass and centre of mass. With X_PF the
joint frame F on the parent, X_FM(q) the joint's motion (a rotation by q
about the axis, or a translation q along it) and X_MB the body in the
joint's child frame M,

    X_WB = X_WP X_PF X_FM(q) X_MB,

and with the joint's rate qd, about or along a = R_WF axis,

    w_B = w_P + a qd (revolute),
    v_Bo = v_Po + w_P x (p_Bo - p_Po) + (a qd) x (p_Bo - p_Fo) (revolute)
                                       + a qd (prismatic).

The base's pose is its quaternion (w, x, y, z; normalised) and position, its
velocity [w_WB; v_WBo] in world: Drake's quaternion floating joint.
"""

from __future__ import annotations

import math

import numpy as np

from .compiled import compiled

#: Joint types in the tree table.
BASE, REVOLUTE, PRISMATIC, WELD = 0, 1, 2, 3


def quaternion_matrix(q):
    """R(q) for a unit quaternion (w, x, y, z)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    R[1, 0], R[1, 1], R[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    R[2, 0], R[2, 1], R[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    return R


quaternion_matrix = compiled(quaternion_matrix)


def quaternion_rotation(q):
    """R (3x3) of the quaternion q = (w, x, y, z), normalised first
    (quaternion_matrix of q / |q|)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return quaternion_matrix(np.array([q[0] / n, q[1] / n, q[2] / n, q[3] / n]))


quaternion_rotation = compiled(quaternion_rotation)


def axis_rotation(axis, angle):
    """R (3x3) of a rotation by ``angle`` (rad) about the unit ``axis``
    (Rodrigues)."""
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    x, y, z = axis[0], axis[1], axis[2]
    R = np.empty((3, 3))
    R[0, 0] = c + x * x * t
    R[0, 1] = x * y * t - z * s
    R[0, 2] = x * z * t + y * s
    R[1, 0] = y * x * t + z * s
    R[1, 1] = c + y * y * t
    R[1, 2] = y * z * t - x * s
    R[2, 0] = z * x * t - y * s
    R[2, 1] = z * y * t + x * s
    R[2, 2] = c + z * z * t
    return R


axis_rotation = compiled(axis_rotation)


def _rotate(R, v, out):
    """out = R v (3x3 by 3), without allocating."""
    for i in range(3):
        out[i] = R[i, 0] * v[0] + R[i, 1] * v[1] + R[i, 2] * v[2]


_rotate = compiled(_rotate)


def _compose(A, B, out):
    """out = A B (3x3 by 3x3), without allocating."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


_compose = compiled(_compose)


def _cross_add(a, b, out):
    """out += a x b."""
    out[0] += a[1] * b[2] - a[2] * b[1]
    out[1] += a[2] * b[0] - a[0] * b[2]
    out[2] += a[0] * b[1] - a[1] * b[0]


_cross_add = compiled(_cross_add)


def tree_poses(parent, kind, q_index, R_PF, p_PF, axis, R_MB, p_MB, R_base, p_base, q):
    """(R_WB (nb, 3, 3), p_WB (nb, 3)) of every body for the base pose
    (R_base, p_base) and the joint positions in ``q`` (the plant's position
    vector; q_index: each joint's row)."""
    nb = parent.shape[0]
    R = np.empty((nb, 3, 3))
    p = np.empty((nb, 3))
    R_WF = np.empty((3, 3))
    R_WM = np.empty((3, 3))
    r = np.empty(3)
    p_WM = np.empty(3)
    R[0] = R_base
    p[0] = p_base
    for b in range(1, nb):
        P = parent[b]
        _compose(R[P], R_PF[b], R_WF)
        _rotate(R[P], p_PF[b], r)
        for i in range(3):
            p_WM[i] = p[P, i] + r[i]
        if kind[b] == REVOLUTE:
            _compose(R_WF, axis_rotation(axis[b], q[q_index[b]]), R_WM)
        else:
            R_WM[:, :] = R_WF
            if kind[b] == PRISMATIC:
                _rotate(R_WF, axis[b], r)
                for i in range(3):
                    p_WM[i] += r[i] * q[q_index[b]]
        _compose(R_WM, R_MB[b], R[b])
        _rotate(R_WM, p_MB[b], r)
        for i in range(3):
            p[b, i] = p_WM[i] + r[i]
    return R, p


tree_poses = compiled(tree_poses)


def tree_velocities(parent, kind, v_index, R_PF, p_PF, axis, R, p, w_base, v_base, v):
    """(w_WB (nb, 3), v_WBo (nb, 3)) of every body, from the poses of
    :func:`tree_poses`, the base's velocity and the plant's velocity vector
    ``v`` (v_index: each joint's row)."""
    nb = parent.shape[0]
    w = np.empty((nb, 3))
    vo = np.empty((nb, 3))
    R_WF = np.empty((3, 3))
    a = np.empty(3)
    r = np.empty(3)
    w[0] = w_base
    vo[0] = v_base
    for b in range(1, nb):
        P = parent[b]
        for i in range(3):
            w[b, i] = w[P, i]
            vo[b, i] = vo[P, i]
            r[i] = p[b, i] - p[P, i]
        _cross_add(w[P], r, vo[b])
        if kind[b] == REVOLUTE or kind[b] == PRISMATIC:
            _compose(R[P], R_PF[b], R_WF)
            _rotate(R_WF, axis[b], a)
            rate = v[v_index[b]]
            for i in range(3):
                a[i] *= rate
            if kind[b] == REVOLUTE:
                _rotate(R[P], p_PF[b], r)
                for i in range(3):
                    w[b, i] += a[i]
                    r[i] = p[b, i] - p[P, i] - r[i]        # p_Bo - p_Fo
                _cross_add(a, r, vo[b])
            else:
                for i in range(3):
                    vo[b, i] += a[i]
    return w, vo


tree_velocities = compiled(tree_velocities)


def centre_of_mass(mass, com_B, R, p):
    """The bodies' centre of mass in world (3) for their poses."""
    total = 0.0
    c = np.zeros(3)
    r = np.empty(3)
    for b in range(mass.shape[0]):
        _rotate(R[b], com_B[b], r)
        for i in range(3):
            c[i] += mass[b] * (p[b, i] + r[i])
        total += mass[b]
    return c / total


centre_of_mass = compiled(centre_of_mass)


def centre_of_mass_velocity(mass, com_B, R, w, vo):
    """The bodies' centre-of-mass velocity in world (3)."""
    total = 0.0
    c = np.zeros(3)
    r = np.empty(3)
    u = np.empty(3)
    for b in range(mass.shape[0]):
        _rotate(R[b], com_B[b], r)
        for i in range(3):
            u[i] = vo[b, i]
        _cross_add(w[b], r, u)
        for i in range(3):
            c[i] += mass[b] * u[i]
        total += mass[b]
    return c / total


centre_of_mass_velocity = compiled(centre_of_mass_velocity)
