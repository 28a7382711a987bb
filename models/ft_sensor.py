"""The F/T sensor of the weld hand→part, as a generalized force of the task dofs (DESIGN.md §2, §7).

In a run, the reading and the truth are Drake's own ports (:func:`add_force_outputs`, C++: the
plant's generalized contact forces, the push, and the part's inertial load). The Python
:class:`ForceTorqueSensor` computes the same from the weld's reaction wrench, negated (the
environment's wrench on the part in quasi-static contact), mapped through the part's spatial
velocity Jacobian and scaled, and the true contact wrench from the plant's contact results; tests
compare the two. :func:`part_forces` gives the true contacts per environment part.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ContactResults, MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.primitives import MatrixGain

from pfplan.dofs import ALL_DOFS, world_axes

ALL_TRANSLATIONS = ("x", "y", "z")
from pfplan.geometry import dof_scales
from pfplan.kinematics import full_configuration, pose_from_q, rot_rpy
from pfplan.spec import Task


def dof_axes_W(dofs: tuple[str, ...], q: np.ndarray, R_WM: np.ndarray | None = None) -> np.ndarray:
    """The world axis (n, 3) of each dof's joint at ``q``: translations along ``e_x, e_y, e_z``;
    with ``R_WM = Rz Ry Rx`` the rotations turn about ``e_z`` (rz), ``Rz e_y`` (ry) and
    ``Rz Ry e_x = R_WM e_x`` (rx), the columns of ``pfplan.kinematics.point_jacobian``'s rotations.
    ``R_WM``: the part's rotation at ``q`` (``rot_rpy`` of its angles) when the caller has it.

    >>> dof_axes_W(("x", "rz", "ry"), np.array([0.1, np.pi / 2, 0.0])).round(12).tolist()
    [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]]
    """
    return _axes_at(dofs, full_configuration(dofs, q), R_WM)


_EYE = np.eye(3)


def _axes_at(dofs: tuple[str, ...], c: np.ndarray, R_WM: np.ndarray | None) -> np.ndarray:
    """:func:`dof_axes_W` at the full configuration ``c`` (6,)."""
    rows = {"x": _EYE[0], "y": _EYE[1], "z": _EYE[2], "rz": _EYE[2]}
    if "ry" in dofs:
        rows["ry"] = np.array([-np.sin(c[5]), np.cos(c[5]), 0.0])
    if "rx" in dofs:
        rows["rx"] = (rot_rpy(*c[3:]) if R_WM is None else R_WM)[:, 0]
    return np.array([rows[d] for d in dofs])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of two 3-vectors, with its operations (each component ``a_i b_j − a_k b_l``),
    without its overhead (tens of µs a call).

    >>> _cross(np.array([1.0, 2.0, 3.0]), np.array([-2.0, 0.5, 4.0])).tolist() == np.cross([1.0, 2.0, 3.0], [-2.0, 0.5, 4.0]).tolist()
    True
    """
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


class ForceTorqueSensor(LeafSystem):
    """The F/T sensor of the weld hand→part, as a generalized force of the task dofs.

    Inputs: ``state`` (plant state ``[q, v]``, in the plant's joint order), ``reaction_forces`` (the plant's),
    ``contact_results`` (the plant's). Outputs, all shape (n,), in **scaled** coordinates
    (translations in N; rotations the torque about the task's rotation axis divided by
    ``L``, N):

    - ``generalized_force``: from the weld reaction, ``-F_M`` (the environment's wrench on
      the part, in quasi-static contact; it also carries the part's inertial load);
    - ``true_generalized_force``: the sum of the contact wrenches on the part from the
      plant's contact results (the truth, for logs and tests).

    Both map a wrench on M about M's origin, expressed in W, to the dofs through the rpy
    Jacobian of DESIGN §2 (the spatial velocity Jacobian ``J_V_WM(q)`` of the hand chain, whose
    joint rates are the rpy rates): a translation takes the force along its world axis, a
    rotation the torque about its joint's world axis (:func:`dof_axes_W`). Computed from the
    state input alone, with no plant context of its own.
    """

    def __init__(self, plant: MultibodyPlant, weld_index, part_body, task: Task, moving_geometries,
                 environment_geometry: dict, perm: np.ndarray):
        super().__init__()
        self._perm = np.asarray(perm)
        self._plant = plant
        self._dofs = tuple(task.dofs)
        self._rotational = np.array(task.rotational)
        self._weld = int(weld_index)
        self._body = part_body
        self._scale = dof_scales(task)
        self._n = task.n
        # the moving part's geometries: one, or one per convex piece of a non-convex mesh
        self._moving = frozenset(moving_geometries)
        self._env = dict(environment_geometry)
        # translations only: the part never turns, so the map to the dofs is a selection
        self._axes = None if any(task.rotational) else world_axes(task.dofs)
        if self._axes is not None:  # the translational reading in Python numbers (one point a plant step)
            self._pick = list(zip(np.asarray(self._axes).tolist(), self._scale.tolist()))
        self._full_index = [ALL_DOFS.index(d) for d in self._dofs]  # as full_configuration places them
        nx = plant.num_multibody_states()
        self.state_port = self.DeclareVectorInputPort("state", nx)
        self.reaction_port = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()] * plant.num_joints()))
        self.contact_port = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        # computed from the inputs alone (not time), so a reading is evaluated once per plant step
        inputs = {self.input_port_ticket(p.get_index()) for p in (self.state_port, self.reaction_port)}
        self.DeclareVectorOutputPort("generalized_force", self._n, self._calc_measured, prerequisites_of_calc=inputs)
        truth = {self.input_port_ticket(p.get_index()) for p in (self.state_port, self.contact_port)}
        self.DeclareVectorOutputPort("true_generalized_force", self._n, self._calc_true, prerequisites_of_calc=truth)

    def _q(self, context) -> np.ndarray:
        """The configuration (n,) in task dof order, from the plant state input."""
        return self.state_port.Eval(context)[:self._n][self._perm]

    def _full(self, q: np.ndarray) -> np.ndarray:
        """``[x y z rx ry rz]`` (6,) of ``q`` (:func:`pfplan.kinematics.full_configuration`)."""
        c = np.zeros(6)
        c[self._full_index] = q
        return c

    def _map(self, context, tau_W: np.ndarray, f_W: np.ndarray, c: np.ndarray | None = None,
             R_WM: np.ndarray | None = None) -> np.ndarray:
        """A wrench about M's origin in W as generalized forces (n,), scaled; ``c`` and ``R_WM``
        (the full configuration and its rotation) when the caller has them."""
        if self._axes is not None:
            return f_W[self._axes] / self._scale
        axes = _axes_at(self._dofs, self._full(self._q(context)) if c is None else c, R_WM)
        return np.where(self._rotational, axes @ tau_W, axes @ f_W) / self._scale

    def _X_WM(self, context) -> np.ndarray:
        return pose_from_q(self._dofs, self._q(context))

    def _calc_measured(self, context, output: BasicVector) -> None:
        F_M_M = self.reaction_port.Eval(context)[self._weld]
        if self._axes is not None:  # M is parallel to W: -F[axes] / scale, elementwise as numpy does it
            f = F_M_M.translational().tolist()
            output.SetFromVector([-f[a] / s for a, s in self._pick])
            return
        c = self._full(self._q(context))
        R_WM = rot_rpy(*c[3:])  # = pose_from_q(...)[:3, :3]
        tau_W = -(R_WM @ F_M_M.rotational())
        f_W = -(R_WM @ F_M_M.translational())
        output.SetFromVector(self._map(context, tau_W, f_W, c, R_WM))

    def contact_wrench(self, context, parts: bool = True) -> tuple[np.ndarray, np.ndarray, dict]:
        """Total contact wrench on the part about M's origin in W, and force magnitude per part name
        (empty unless ``parts``)."""
        results: ContactResults = self.contact_port.Eval(context)
        c = self._full(self._q(context))
        p_WMo = c[:3]  # = pose_from_q(...)[:3, 3]
        inspector = None
        tau = np.zeros(3)
        force = np.zeros(3)
        per_part: dict[str, float] = {}
        for i in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(i)
            surf = info.contact_surface()
            F = info.F_Ac_W()
            ids = (surf.id_M(), surf.id_N())
            if ids[0] not in self._moving and ids[1] not in self._moving:
                continue
            # F_Ac_W acts on the body of geometry M; flip it when the part is N.
            sign = 1.0 if ids[0] in self._moving else -1.0
            other = ids[1] if sign > 0 else ids[0]
            f = sign * F.translational()
            t = sign * F.rotational() + _cross(surf.centroid() - p_WMo, f)
            tau += t
            force += f
            name = self._env.get(other) if parts else None
            if name is not None:
                per_part[name] = per_part.get(name, 0.0) + float(np.linalg.norm(f))
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            pair = info.point_pair()
            ids = (pair.id_A, pair.id_B)
            if ids[0] not in self._moving and ids[1] not in self._moving:
                continue
            # contact_force is on body B; flip it when the part is A.
            sign = 1.0 if ids[1] in self._moving else -1.0
            other = ids[0] if sign > 0 else ids[1]
            f = sign * info.contact_force()
            tau += _cross(info.contact_point() - p_WMo, f)
            force += f
            name = self._env.get(other) if parts else None
            if name is not None:
                per_part[name] = per_part.get(name, 0.0) + float(np.linalg.norm(f))
        del inspector
        return tau, force, per_part

    def _calc_true(self, context, output: BasicVector) -> None:
        tau, force, _ = self.contact_wrench(context, parts=False)
        output.SetFromVector(self._map(context, tau, force))


def part_forces(results: ContactResults, moving: frozenset, environment: dict) -> dict[str, float]:
    """The contact force magnitude (N) on the moving part (geometries ``moving``) from each environment
    part (``environment``: GeometryId → name), summed over the contacts in ``results``."""
    per_part: dict[str, float] = {}
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        surf = info.contact_surface()
        ids = (surf.id_M(), surf.id_N())
        other = ids[1] if ids[0] in moving else ids[0] if ids[1] in moving else None
        name = environment.get(other)
        if name is not None:
            per_part[name] = per_part.get(name, 0.0) + float(np.linalg.norm(info.F_Ac_W().translational()))
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        pair = info.point_pair()
        other = pair.id_A if pair.id_B in moving else pair.id_B if pair.id_A in moving else None
        name = environment.get(other)
        if name is not None:
            per_part[name] = per_part.get(name, 0.0) + float(np.linalg.norm(info.contact_force()))
    return per_part


def push_pulse(task: Task, push):
    """A source of the push as generalized forces (n,) in task order, dof units: the force along each
    translation (applied at the part's origin, it has no torque about the joints' axes), zero after it.
    Fed to the plant's applied generalized force, it moves the hand chain as the force on the part would."""
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    f = np.array([float(push.newtons * np.asarray(push.direction_W, float)[ALL_TRANSLATIONS.index(d)])
                  if d in ALL_TRANSLATIONS else 0.0 for d in task.dofs])
    zero, end = np.zeros(task.n), push.start + push.duration
    if push.start > 0:
        times, values = [0.0, push.start, end, end + 1.0], [zero, f, zero, zero]
    else:
        times, values = [0.0, end, end + 1.0], [f, zero, zero]
    return TrajectorySource(PiecewisePolynomial.ZeroOrderHold(times, np.column_stack(values)))


def add_force_outputs(builder, plant: MultibodyPlant, instance, task: Task, P: np.ndarray, pulse=None):
    """The true generalized contact force and the F/T reading (without its errors), both (n,) scaled,
    from Drake's own ports, evaluated in C++ (no Python at each step).

    The truth is the plant's generalized contact forces on the hand's dofs (``Jᵀ`` of the contact
    wrenches on the part about its origin: a translation takes the force along its axis, a rotation the
    torque about its joint's axis). The reading is what the weld hand→part transmits, negated: the
    contact forces, plus the push (it acts on the part, beyond the sensor), minus the part's own
    inertial load ``M_part q̈`` (the part's mass on translations, its moment about its origin on
    rotations; exact with one rotational dof, to first order in the turn's rates with more, the
    part's inertia being a sphere's). :class:`ForceTorqueSensor` computes the same from the weld's
    reaction wrench (``weld_generalized_force``; tests compare the two). Returns the truth's port, the
    reading's, and the reading's terms in the order they are summed (contact, inertial load, push).
    """
    from pydrake.systems.primitives import Adder

    scale = dof_scales(task)
    to_scaled = P / scale[:, None]  # plant order → task order, scaled
    contact = builder.AddSystem(MatrixGain(to_scaled))
    contact.set_name("contact_force")
    builder.Connect(plant.get_generalized_contact_forces_output_port(instance), contact.get_input_port())
    from models.servo import scaled_inertia

    load = scaled_inertia(task, part_only=True) * scale ** 2  # dof units: kg, or kg m^2 on a rotation
    inertial = builder.AddSystem(MatrixGain(-load[:, None] * to_scaled))
    inertial.set_name("part_inertial_load")
    builder.Connect(plant.get_generalized_acceleration_output_port(instance), inertial.get_input_port())
    terms = [contact.get_output_port(), inertial.get_output_port()]
    if pulse is not None:  # the push acts on the part, beyond the sensor: the weld carries it
        scaled = builder.AddSystem(MatrixGain(np.diag(1.0 / scale)))
        builder.Connect(pulse.get_output_port(), scaled.get_input_port())
        terms.append(scaled.get_output_port())
    total = builder.AddSystem(Adder(len(terms), task.n))
    total.set_name("ft_reading")
    for i, port in enumerate(terms):
        builder.Connect(port, total.get_input_port(i))
    return contact.get_output_port(), total.get_output_port(), terms
