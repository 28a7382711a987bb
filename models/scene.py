"""A Drake scene built from a task: the moving part on an actuated hand, and its F/T sensor.

Frames (Drake monogram notation): W world, H hand, M the moving part's frame (the task's
part frame; ``q`` is the pose ``X_WM``, DESIGN.md §2), E_i environment part i.

The hand is a serial chain world → prismatic x → y → z → revolute rz → ry → rx → hand,
holding only the task's dofs. The revolute order rz, ry, rx makes the chain's rotation
``Rz(rz) @ Ry(ry) @ Rx(rx)``, the fixed-axis roll-pitch-yaw of
:func:`pfplan.kinematics.pose_from_q`, so the joint positions *are* the task configuration
``q``. The moving part is welded to the hand (``X_HM = I``); the weld's reaction wrench is
the F/T sensor. Environment parts are welded to the world at :func:`shape_pose`, shifted
by the trial's true offset ``offset_W``, or displaced by its true pose ``X_WE`` when the
offset turns it too (which the robot does not know).

Each actuator runs the plant's implicit PD (``PdControllerGains``), fed through the
diagram input ``desired_state`` = ``[q_d, v_d]``; see :mod:`controllers` for how the three
control modes are written as desired states, and :func:`models.servo.servo_gains` for the gains.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    Convex,
    Cylinder,
    GeometryId,
    InMemoryMesh,
    ProximityProperties,
)
from pydrake.common import MemoryFile
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import (
    PdControllerGains,
    PrismaticJoint,
    RevoluteJoint,
    SpatialInertia,
    UnitInertia,
)
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain

from pfplan.bases import hull_triangles
from pfplan.geometry import part_pieces, part_vertices, scale_length, shape_pose
from models.ft_sensor import ForceTorqueSensor, add_force_outputs, part_forces, push_pulse
from models.servo import HAND_MASS, PART_MASS, ServoGains, servo_gains
from pfplan.spec import Part, Task

#: simulation step (s); the controllers run at their own period (controllers.base.PERIOD)
TIME_STEP = 4e-3
#: "hydroelastic_with_fallback" (face contact; shared/DEPENDENCIES.md) or "point"
CONTACT_MODEL = "hydroelastic_with_fallback"
#: mass of each intermediate link of the chain (kg)
LINK_MASS = 1e-3
#: hydroelastic modulus of the compliant moving part (Pa). A vertex pressed on a face sinks
#: up to about 0.5 mm under 5 N at this value (the executor allows for it, see
#: pfplan.identification); 5e7 and 1e8 made a damped approach bounce off the floor (issue 7)
HYDROELASTIC_MODULUS = 5e6
#: Hunt-Crossley dissipation of the contact (s/m)
DISSIPATION = 20.0

_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0),
         "rx": (1.0, 0.0, 0.0), "ry": (0.0, 1.0, 0.0), "rz": (0.0, 0.0, 1.0)}
#: joint order of the chain, world outwards (translations, then rz, ry, rx: see the module doc)
CHAIN_ORDER = ("x", "y", "z", "rz", "ry", "rx")


@dataclass
class SceneHandles:
    """What :func:`build_scene` made: the diagram and the handles a trial needs."""

    task: Task
    diagram: Diagram  #: inputs: ``desired_state``; outputs: see :class:`ForceTorqueSensor`
    plant: MultibodyPlant
    scene_graph: object
    gains: ServoGains
    joint_names: tuple[str, ...]  #: the actuated joints, in task dof order
    moving_geometry: GeometryId  #: the moving part's (first) collision geometry
    environment_geometry: dict  #: GeometryId -> environment part name
    sensor: "ForceTorqueSensor | None"  #: the Python weld sensor, with ``weld_sensor`` only
    visualizer: object | None = None  #: MeshcatVisualizer when a meshcat was given
    offset_W: np.ndarray = field(default_factory=lambda: np.zeros(3))
    X_WE: np.ndarray = field(default_factory=lambda: np.eye(4))  #: (4, 4) the environment's true pose
    perm: np.ndarray | None = None  #: plant position index of each task dof
    #: the diagram's outputs whose sum, in this order, is ``generalized_force`` (contact, inertial load, push)
    reading_terms: tuple = ()
    moving_geometries: tuple = ()  #: all the moving part's collision geometries (one per convex piece)

    def plant_context(self, root_context):
        """The plant's context inside a context of :attr:`diagram` (or of a diagram holding it)."""
        return self.plant.GetMyMutableContextFromRoot(root_context)

    def set_configuration(self, root_context, q: np.ndarray, v: np.ndarray | None = None) -> None:
        """Place the hand at joint positions ``q`` (task dof units), velocities ``v`` (default 0)."""
        ctx = self.plant_context(root_context)
        n = self.task.n
        q_plant, v_plant = np.zeros(n), np.zeros(n)
        q_plant[self.perm] = np.asarray(q, float)
        if v is not None:
            v_plant[self.perm] = np.asarray(v, float)
        self.plant.SetPositions(ctx, q_plant)
        self.plant.SetVelocities(ctx, v_plant)


# ----------------------------------------------------------------------------- shapes


def _obj_mesh(points: np.ndarray, name: str) -> InMemoryMesh:
    """The convex hull of ``points`` as OBJ text held in memory (no file is written)."""
    lines = [f"v {p[0]:.9g} {p[1]:.9g} {p[2]:.9g}" for p in points]
    lines += ["f " + " ".join(str(i + 1) for i in face) for face in hull_triangles(points)]
    return InMemoryMesh(mesh_file=MemoryFile("\n".join(lines) + "\n", ".obj", name))


def drake_shapes(part: Part, tolerance: float = 1e-5) -> list:
    """The Drake shapes of a part, in its shape frame (the pose is :func:`shape_pose`).

    A convex part becomes a :class:`Convex`; a mesh becomes one :class:`Convex` per convex
    piece of its decomposition (:func:`pfplan.geometry.part_pieces`), the same pieces the
    planner's FCL scene uses, so a block with a hole keeps its hole. Points go through OBJ
    text in memory (the same text a file would hold, so the same hull).
    """
    if part.shape == "box":
        return [Box(*part.size)]
    if part.shape == "cylinder":
        r, length = part.size
        return [Cylinder(r, length)]
    if part.shape == "mesh":
        return [Convex(_obj_mesh(p, f"{part.name}.{k}")) for k, p in enumerate(part_pieces(part, tolerance))]
    return [Convex(_obj_mesh(np.asarray(part.vertices, float), part.name))]


def _resolution_hint(part: Part) -> float:
    extent = np.ptp(part_vertices(part), axis=0)
    return float(max(np.max(extent) / 8.0, 1e-3))


# ----------------------------------------------------------------------------- builder


def _add_chain(plant: MultibodyPlant, task: Task, instance):
    """Bodies and actuated joints of the hand chain; returns (hand body, joints in dof order)."""
    tiny = SpatialInertia(LINK_MASS, np.zeros(3), UnitInertia.SolidSphere(0.01))
    L = scale_length(task)
    hand_inertia = SpatialInertia(HAND_MASS, np.zeros(3), UnitInertia.SolidSphere(max(L, 1e-3)))
    ordered = [d for d in CHAIN_ORDER if d in task.dofs]
    parent = plant.world_body()
    joints = {}
    for k, dof in enumerate(ordered):
        last = k == len(ordered) - 1
        body = plant.AddRigidBody("hand" if last else f"link_{dof}", instance, hand_inertia if last else tiny)
        kind = PrismaticJoint if dof in ("x", "y", "z") else RevoluteJoint
        joint = plant.AddJoint(kind(f"joint_{dof}", parent.body_frame(), body.body_frame(), np.array(_AXES[dof])))
        joints[dof] = joint
        parent = body
    return parent, [joints[d] for d in task.dofs]


@dataclass(frozen=True)
class Push:
    """A force pulse on the moving part: ``newtons`` along ``direction_W`` from ``start`` for ``duration`` s."""

    newtons: float  #: magnitude (N)
    start: float  #: simulated s
    duration: float  #: s
    direction_W: np.ndarray  #: (3,) unit vector, world frame


def build_scene(task: Task, offset_W: np.ndarray = np.zeros(3), meshcat=None, mode: str = "damping",
                gains: ServoGains | None = None, hydroelastic_modulus: float = HYDROELASTIC_MODULUS,
                discrete_contact_approximation: str = "lagged", push: Push | None = None,
                X_WE: np.ndarray | None = None, weld_sensor: bool = False) -> SceneHandles:
    """Build the Drake diagram of a task.

    Parameters
    ----------
    task : the validated task.
    offset_W : shape (3,), the true environment offset (m, world frame) of this trial.
    X_WE : shape (4, 4), the environment's true pose (a rotation too,
        :func:`pfplan.trials.environment_pose`); it replaces ``offset_W`` when given.
    meshcat : a ``pydrake.geometry.Meshcat``; adds a ``MeshcatVisualizer`` when given.
    mode : control mode, which chooses the actuators' PD gains (:func:`servo_gains`).
    gains : explicit PD gains instead.
    hydroelastic_modulus : of the compliant moving part (Pa).
    discrete_contact_approximation : ``"lagged"`` or ``"sap"``.
    push : a force pulse on the moving part (a disturbance the robot does not command), applied as
        generalized forces on the hand's joints (:func:`models.ft_sensor.push_pulse`).
    weld_sensor : add the Python weld sensor (:class:`~models.ft_sensor.ForceTorqueSensor`; tests).

    Returns
    -------
    SceneHandles
        ``diagram`` has the input ``desired_state`` (2n: ``[q_d, v_d]``) and the outputs
        ``configuration`` (n), ``velocity`` (n), ``state`` (2n), ``generalized_force`` (n,
        scaled: the F/T reading without its errors, :func:`models.ft_sensor.add_force_outputs`),
        ``true_generalized_force`` (n, scaled: the contact forces alone), ``contact_results``, and with
        ``weld_sensor`` ``weld_generalized_force`` (n, scaled: the weld reaction mapped in Python by
        :class:`~models.ft_sensor.ForceTorqueSensor`, for tests).
    """
    if X_WE is None:
        X_WE = np.eye(4)
        X_WE[:3, 3] = np.asarray(offset_W, float).reshape(3)
    X_WE = np.asarray(X_WE, float).reshape(4, 4)
    offset_W = X_WE[:3, 3].copy()
    builder = DiagramBuilder()
    config = MultibodyPlantConfig(time_step=TIME_STEP, discrete_contact_approximation=discrete_contact_approximation,
                                  contact_model=CONTACT_MODEL)
    plant, scene_graph = AddMultibodyPlant(config, builder)
    plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))
    instance = plant.AddModelInstance("hand")
    hand, joints = _add_chain(plant, task, instance)

    L = scale_length(task)
    part_inertia = SpatialInertia(PART_MASS, np.zeros(3), UnitInertia.SolidSphere(max(L, 1e-3)))
    part_body = plant.AddRigidBody(task.moving.name, instance, part_inertia)
    weld = plant.WeldFrames(hand.body_frame(), part_body.body_frame(), RigidTransform())

    friction = CoulombFriction(task.friction, task.friction)
    X_MS = RigidTransform(shape_pose(task.moving))
    props = ProximityProperties()
    AddCompliantHydroelasticProperties(_resolution_hint(task.moving), hydroelastic_modulus, props)
    AddContactMaterial(DISSIPATION, 1e5, friction, props)
    # a non-convex moving mesh: each convex piece a compliant hydroelastic geometry on the same body
    shapes = drake_shapes(task.moving, task.planning.mesh_tolerance)
    moving_geometries = []
    for k, shape in enumerate(shapes):
        name = task.moving.name if len(shapes) == 1 else f"{task.moving.name}.{k}"
        moving_geometries.append(plant.RegisterCollisionGeometry(part_body, X_MS, shape, name, props))
        plant.RegisterVisualGeometry(part_body, X_MS, shape, name, np.array([0.85, 0.45, 0.1, 1.0]))
    moving_geometry = moving_geometries[0]

    env_geometry = {}
    for part in task.environment:
        X_WS = RigidTransform(X_WE @ shape_pose(part))  # S: the part's shape frame
        props = ProximityProperties()
        AddRigidHydroelasticProperties(_resolution_hint(part), props)
        AddContactMaterial(DISSIPATION, 1e5, friction, props)
        shapes = drake_shapes(part, task.planning.mesh_tolerance)
        for k, shape in enumerate(shapes):
            name = part.name if len(shapes) == 1 else f"{part.name}.{k}"
            gid = plant.RegisterCollisionGeometry(plant.world_body(), X_WS, shape, name, props)
            plant.RegisterVisualGeometry(plant.world_body(), X_WS, shape, name, np.array([0.55, 0.6, 0.65, 0.6]))
            env_geometry[gid] = part.name

    gains = gains or servo_gains(task, mode)
    for i, (dof, joint) in enumerate(zip(task.dofs, joints)):
        act = plant.AddJointActuator(f"act_{dof}", joint)
        act.set_controller_gains(PdControllerGains(p=float(gains.kp[i]), d=float(gains.kd[i])))
    plant.Finalize()
    # The plant orders positions along the chain (rz before rx); the task orders them as
    # `dofs`. perm[i] is the plant index of task dof i (velocities share the order).
    perm = np.array([j.position_start() for j in joints])
    if [j.velocity_start() for j in joints] != perm.tolist():
        raise RuntimeError("joint position and velocity orders differ")
    P = np.zeros((task.n, task.n))
    P[np.arange(task.n), perm] = 1.0  # q_task = P @ q_plant
    to_task = builder.AddSystem(MatrixGain(np.kron(np.eye(2), P)))
    to_task.set_name("state_in_task_order")
    builder.Connect(plant.get_state_output_port(), to_task.get_input_port())

    sensor = None
    if weld_sensor:
        sensor = builder.AddSystem(ForceTorqueSensor(plant, weld.index(), part_body, task, moving_geometries,
                                                     env_geometry, perm))
        sensor.set_name("ft_sensor")
        builder.Connect(plant.get_state_output_port(), sensor.state_port)
        builder.Connect(plant.get_reaction_forces_output_port(), sensor.reaction_port)
        builder.Connect(plant.get_contact_results_output_port(), sensor.contact_port)
    pulse = None
    if push is not None and push.newtons > 0:
        pulse = builder.AddSystem(push_pulse(task, push))  # (n,) in task order, dof units
        pulse.set_name("push")
        to_plant = builder.AddSystem(MatrixGain(P.T))
        builder.Connect(pulse.get_output_port(), to_plant.get_input_port())
        builder.Connect(to_plant.get_output_port(), plant.get_applied_generalized_force_input_port())
    true_force, reading, reading_terms = add_force_outputs(builder, plant, instance, task, P, pulse)
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(task.n)))
    builder.Connect(zero.get_output_port(), plant.get_actuation_input_port(instance))

    builder.ExportInput(plant.get_desired_state_input_port(instance), "desired_state")
    builder.ExportOutput(to_task.get_output_port(), "state")
    from pydrake.systems.primitives import Demultiplexer

    demux = builder.AddSystem(Demultiplexer([task.n, task.n]))
    builder.Connect(to_task.get_output_port(), demux.get_input_port())
    builder.ExportOutput(demux.get_output_port(0), "configuration")
    builder.ExportOutput(demux.get_output_port(1), "velocity")
    builder.ExportOutput(reading, "generalized_force")
    for k, port in enumerate(reading_terms):  # the same reading's terms, for a trial to sum in one adder
        builder.ExportOutput(port, f"generalized_force_term_{k}")
    builder.ExportOutput(true_force, "true_generalized_force")
    if sensor is not None:
        builder.ExportOutput(sensor.GetOutputPort("generalized_force"), "weld_generalized_force")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")

    visualizer = None
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role

        params = MeshcatVisualizerParams()
        params.role = Role.kIllustration
        visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)

    diagram = builder.Build()
    diagram.set_name(f"scene:{task.name}")
    return SceneHandles(task=task, diagram=diagram, plant=plant, scene_graph=scene_graph, gains=gains,
                        joint_names=tuple(j.name() for j in joints), moving_geometry=moving_geometry,
                        moving_geometries=tuple(moving_geometries),
                        environment_geometry=env_geometry, sensor=sensor, visualizer=visualizer,
                        offset_W=offset_W, X_WE=X_WE, perm=perm,
                        reading_terms=tuple(f"generalized_force_term_{k}" for k in range(len(reading_terms))))


def touching_parts(scene: SceneHandles, root_context, min_force: float = 1e-3) -> list[str]:
    """Names of the environment parts the moving part touches in the simulator (true contacts).

    A part counts when its contact force on the moving part exceeds ``min_force`` (N).
    """
    results = scene.plant.get_contact_results_output_port().Eval(scene.plant.GetMyContextFromRoot(root_context))
    per_part = part_forces(results, frozenset(scene.moving_geometries), scene.environment_geometry)
    return sorted(name for name, f in per_part.items() if f > min_force)
