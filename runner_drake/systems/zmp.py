"""ZmpEstimator: the ZMP of Eq. 15 (lateral and forward) and the measured
centre of pressure."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue, Value
from pydrake.multibody.math import SpatialAcceleration
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem, ValueProducer

from ..frames import FORWARD_AXIS, GRAVITY, LATERAL_AXIS


def zmp_lateral(masses, positions, accelerations, g=GRAVITY):
    """Eq. 15 (misprint fixed), in any horizontal coordinate x with z up:

        x_ZMP = (sum m_i (zdd_i + g) x_i - sum m_i xdd_i z_i) / sum m_i (zdd_i + g)

    The paper prints (xdd_i + g) z_i in the second sum; gravity has no x
    component, so the term is m_i xdd_i z_i. positions and accelerations are
    (n, 2) arrays of (x, z) and (xdd, zdd) of each body's centre of mass.
    """
    m = np.asarray(masses)
    p = np.asarray(positions)
    a = np.asarray(accelerations)
    w = m * (a[:, 1] + g)
    return float((w @ p[:, 0] - (m * a[:, 0]) @ p[:, 1]) / w.sum())


def centre_of_pressure(contact_results) -> tuple:
    """Lateral CoP (paper x, positive right, m) and total normal force (N)
    from the plant's contact results (hydroelastic patches at their
    centroids, and any point contacts)."""
    moment = 0.0
    fz_total = 0.0
    for i in range(contact_results.num_hydroelastic_contacts()):
        info = contact_results.hydroelastic_contact_info(i)
        fz = abs(info.F_Ac_W().translational()[2])
        moment += fz * (LATERAL_AXIS @ info.contact_surface().centroid())
        fz_total += fz
    for i in range(contact_results.num_point_pair_contacts()):
        info = contact_results.point_pair_contact_info(i)
        fz = abs(info.contact_force()[2])
        moment += fz * (LATERAL_AXIS @ info.contact_point())
        fz_total += fz
    if fz_total < 1e-9:
        return float("nan"), 0.0
    return moment / fz_total, fz_total


class ZmpEstimator(LeafSystem):
    """The robot's lateral ZMP by Eq. 15 over its bodies, and the measured CoP.

    Lateral is the paper's x: world, positive to the robot's right (frames.py).

    Inputs:
        state (nq + nv): plant state.
        body_spatial_accelerations (abstract): plant output (one step old).
        contact_results (abstract): plant output.

    Outputs:
        zmp_lateral (1, m): Eq. 15 from each body's CoM position and
            acceleration.
        zmp_forward (1, m): the same along the forward axis (world; the
            paper's y), for the pendulum plane of reflex.paper.foothold.
        cop_lateral (1, m): centre of pressure of the foot contact forces
            (NaN in flight).
    """

    def __init__(self, plant, model):
        super().__init__()
        self.plant = plant
        self._ctx = plant.CreateDefaultContext()
        self.bodies = [plant.get_body(i) for i in plant.GetBodyIndices(model)
                       if plant.get_body(i).default_mass() > 0]
        self.masses = np.array([b.default_mass() for b in self.bodies])
        self.p_BoBcm_B = [b.default_com() for b in self.bodies]
        n = plant.num_positions() + plant.num_velocities()
        self.state_port = self.DeclareVectorInputPort("state", n)
        self.acc_port = self.DeclareAbstractInputPort(
            "body_spatial_accelerations", Value([SpatialAcceleration()]))
        self.contact_port = self.DeclareAbstractInputPort(
            "contact_results", Value(ContactResults()))
        # Both ZMP outputs come from one evaluation of the bodies' kinematics.
        self._zmp = self.DeclareCacheEntry(
            "zmp [lateral, forward] (m)",
            ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros(2)),
                          calc=self._calc_zmp),
            prerequisites_of_calc={
                self.input_port_ticket(self.state_port.get_index()),
                self.input_port_ticket(self.acc_port.get_index())})
        for k, name in enumerate(("zmp_lateral", "zmp_forward")):
            self.DeclareVectorOutputPort(
                name, 1, lambda context, output, k=k: output.SetAtIndex(
                    0, self._zmp.Eval(context)[k]),
                prerequisites_of_calc={self._zmp.ticket()})
        self.DeclareVectorOutputPort(
            "cop_lateral", 1, self._calc_cop,
            prerequisites_of_calc={
                self.input_port_ticket(self.contact_port.get_index())})

    def body_com_kinematics(self, plant_context, accs):
        """(n, 3) CoM positions and (n, 3) CoM accelerations in world, from
        a plant context holding the state and the plant's
        body_spatial_accelerations list ``accs``."""
        p = np.empty((len(self.bodies), 3))
        a = np.empty((len(self.bodies), 3))
        for k, body in enumerate(self.bodies):
            X = body.EvalPoseInWorld(plant_context)
            w = body.EvalSpatialVelocityInWorld(plant_context).rotational()
            r = X.rotation().multiply(self.p_BoBcm_B[k])
            p[k] = X.translation() + r
            a[k] = accs[int(body.index())].Shift(r, w).translational()
        return p, a

    def horizontal_zmp(self, plant_context, accs) -> np.ndarray:
        """Eq. 15 (m) along the lateral and the forward axis, [lateral,
        forward], for the state in ``plant_context``."""
        p, a = self.body_com_kinematics(plant_context, accs)
        return np.array([zmp_lateral(self.masses, np.column_stack([p @ axis, p[:, 2]]),
                                     np.column_stack([a @ axis, a[:, 2]]))
                         for axis in (LATERAL_AXIS, FORWARD_AXIS)])

    def _calc_zmp(self, context, value):
        self.plant.SetPositionsAndVelocities(self._ctx, self.state_port.Eval(context))
        value.set_value(self.horizontal_zmp(self._ctx, self.acc_port.Eval(context)))

    def _calc_cop(self, context, output):
        output.SetAtIndex(0, centre_of_pressure(self.contact_port.Eval(context))[0])


class CentreOfPressure(LeafSystem):
    """The measured lateral CoP, outside the controller: with onboard sensing
    the controller never sees contact results, and the logs take
    ``cop_lateral`` from here.

    Input: contact_results (abstract): the plant's.
    Output: cop_lateral (1, m, world, positive right; NaN in flight).
    """

    def __init__(self):
        super().__init__()
        self.contact_port = self.DeclareAbstractInputPort(
            "contact_results", Value(ContactResults()))
        self.DeclareVectorOutputPort(
            "cop_lateral", 1, lambda context, output: output.SetAtIndex(
                0, centre_of_pressure(self.contact_port.Eval(context))[0]))
