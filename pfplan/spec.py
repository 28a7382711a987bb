"""The task file (DESIGN.md §8): a typed, strict schema.

Every value is checked here, so the library and the CLI share one set of rules. Each
error is a :class:`~pfplan.errors.TaskError` whose message is one line naming the key,
the bad value and what is allowed, e.g.
``moving.size: expected 3 numbers for a box, got [0.04, 0.04]``.

Units are SI (metres, radians, newtons); configurations follow the order of ``dofs``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from pfplan.dofs import ALL_DOFS, ROTATIONAL
from pfplan.errors import TaskError
from pfplan.part_schema import Part, default_fillet_tolerance, part_from_dict
from pfplan.spiral import Spiral, parse_spiral
from pfplan.task_checks import fail, mapping, number, string, vector
from pfplan.task_yaml import parse_yaml

#: the control modes that execute operators (DESIGN.md §6); the plan file has a spec for each
MODES = ("damping", "stiffness", "hybrid")


@dataclass(frozen=True)
class Start:
    """Where the fine motion starts: a nominal configuration and its spread."""

    configuration: tuple[float, ...]  #: nominal start, one value per dof
    spread: tuple[float, ...]  #: half-widths of the start box, one per dof


@dataclass(frozen=True)
class Goal:
    """The goal (DESIGN.md §8): parts all touched, a box of true configurations, or both."""

    contacts: tuple[str, ...] = ()  #: environment parts that must all be touched
    #: per dof (task order): (low, high) bounds on the true configuration; (-inf, inf) where not given
    region: tuple[tuple[float, float], ...] | None = None


@dataclass(frozen=True)
class Uncertainty:
    """Worst-case sensing errors (DESIGN.md §3)."""

    position: tuple[float, ...]  #: half-widths of the measured-pose box, per dof (m or rad)
    force_magnitude: float  #: U_M: a measured force at most this large may be zero (N)
    force_angle: float  #: U_phi: worst angle between measured and true force (rad)


#: the values of ``planning.method``
PLANNING_METHODS = ("dense", "on-demand", "auto")


@dataclass(frozen=True)
class Planning:
    """Resolution of the dense partition (not in DESIGN.md §8; optional, with defaults)."""

    resolution: float = 0.25  #: grid cell of measured configurations, as a fraction of U
    directions: int = 720  #: candidate directions on the circle (2 dof); sphere sizes scale from it
    surface_step: float = 0.5  #: step of the C-obstacle sampling grid, as a fraction of the grid cell
    mesh_tolerance: float = 1e-5  #: how far a mesh's convex pieces may stand out of the mesh (m)
    #: how the PF-states are found: ``dense`` (the grid over the workspace), ``on-demand`` (DESIGN.md
    #: §11: explored from the start), ``auto`` (dense up to 3 dofs where the grid fits, else on-demand)
    method: str = "auto"


@dataclass(frozen=True)
class Control:
    """Gains of the three control modes (DESIGN.md §6) and run limits of the executor."""

    speed: float = 0.03  #: commanded speed s along delta (m/s, scaled)
    admittance: float = 0.006  #: damping: A in v = s*delta + A*f (m/s/N); s/A is the steady push (N)
    stiffness: float = 2000.0  #: stiffness: K of tau = K(x_d - x) - D xdot (N/m)
    lead: float = 0.002  #: stiffness: bound of the setpoint's lead over the measured pose (m)
    force: float = 2.0  #: hybrid: desired contact force along the state's normals (N)
    force_gain: float = 0.002  #: hybrid: velocity per newton of force error (m/s/N)
    #: hybrid: the largest reading along a velocity-controlled translation before that motion yields to it
    #: (N, scaled; :mod:`pfplan.force_ceiling`): twice the damping law's steady push s/A at the shipped gains
    force_limit: float = 10.0
    timeout: float = 12.0  #: executor: simulated seconds before a trial times out
    loop_limit: int = 6  #: executor: visits of a repetitive loop before giving up
    jam_time: float = 1.0  #: executor: seconds without progress in a non-goal state = jam
    spiral: Spiral = field(default_factory=Spiral)  #: the spiral-search baseline (pfplan.spiral)


@dataclass(frozen=True)
class Task:
    """One task file, validated."""

    name: str
    summary: str
    dofs: tuple[str, ...]
    moving: Part
    environment: tuple[Part, ...]
    workspace: tuple[tuple[float, float], ...]  #: ranges per dof, in ``dofs`` order
    start: Start
    goal: Goal
    uncertainty: Uncertainty
    friction: float = 0.0  #: Coulomb coefficient between the moving part and the environment
    scale_length: float | None = None  #: L; None: the moving part's bounding-sphere radius
    planning: Planning = field(default_factory=Planning)
    control: Control = field(default_factory=Control)
    source: str | None = None  #: the file it was read from

    @property
    def n(self) -> int:
        """Number of dofs."""
        return len(self.dofs)

    @property
    def rotational(self) -> tuple[bool, ...]:
        """For each dof, whether it is a rotation."""
        return tuple(d in ROTATIONAL for d in self.dofs)

    def part(self, name: str) -> Part:
        """The environment part called ``name``."""
        for p in self.environment:
            if p.name == name:
                return p
        raise KeyError(name)


# --------------------------------------------------------------------------- readers


def _goal(value: Any, dofs: list[str], env_names: list[str]) -> Goal:
    """``goal: {contacts: [part, ...], region: {dof: [lo, hi], ...}}``, one or both (DESIGN.md §8)."""
    g = mapping(value, "goal", ("contacts", "region"))
    if not g:
        raise TaskError("goal: missing contacts or region (say which parts must be touched, or a box of "
                        "configurations such as region: {z: [-0.012, -0.009]})")
    contacts: list = []
    if "contacts" in g:
        contacts = g["contacts"]
        if not isinstance(contacts, list) or not contacts or not all(isinstance(c, str) for c in contacts):
            raise fail("goal.contacts", contacts, "expected a non-empty list of environment part names")
        for c in contacts:
            if c not in env_names:
                raise fail("goal.contacts", c, f"unknown part; environment parts: {', '.join(env_names)}")
        if len(set(contacts)) != len(contacts):
            raise fail("goal.contacts", contacts, "each part once")
    region = None
    if "region" in g:
        r = mapping(g["region"], "goal.region", tuple(dofs))
        if not r:
            raise fail("goal.region", {}, f"expected ranges for some of the dofs {', '.join(dofs)}")
        bounds = []
        for x in dofs:
            if x in r:
                lo, hi = vector(r[x], f"goal.region.{x}", 2, "numbers [low, high]")
                if not lo < hi:
                    raise fail(f"goal.region.{x}", [lo, hi], "expected low < high")
                bounds.append((lo, hi))
            else:
                bounds.append((-math.inf, math.inf))
        region = tuple(bounds)
    return Goal(contacts=tuple(contacts), region=region)


#: how a task holds a dof fixed (DESIGN.md §2: dofs not listed are fixed at 0)
_FIXED_DOF = "held fixed at 0 by leaving it out of dofs"

_TOP_KEYS = ("name", "summary", "dofs", "moving", "environment", "workspace", "start", "goal",
             "uncertainty", "friction", "scale_length", "planning", "control")


def task_from_dict(data: Any, source: str | None = None) -> Task:
    """Validate a parsed task file and return the :class:`Task`.

    Raises
    ------
    TaskError
        The first problem found, as one line naming the key.
    """
    base = Path(source).parent if source else None
    d = mapping(data, "", _TOP_KEYS, required=("name", "dofs", "moving", "environment", "start", "goal",
                                                 "uncertainty"))
    name = string(d["name"], "name")
    summary = d.get("summary", "")
    if not isinstance(summary, str):
        raise fail("summary", summary, "expected a string")

    dofs = d["dofs"]
    if not isinstance(dofs, list) or not all(isinstance(x, str) for x in dofs):
        raise fail("dofs", dofs, f"expected a list of dof names from {' '.join(ALL_DOFS)}")
    for x in dofs:
        if x not in ALL_DOFS:
            raise fail("dofs", x, f"unknown dof; allowed: {' '.join(ALL_DOFS)}")
    for x in dofs:
        if dofs.count(x) > 1:
            raise fail("dofs", dofs, f"dof {x!r} is repeated; list each dof once")
    if not 2 <= len(dofs) <= 6:
        raise fail("dofs", dofs, "expected 2 to 6 dofs")
    n = len(dofs)

    moving = part_from_dict(d["moving"], "moving", base)
    env_raw = d["environment"]
    if not isinstance(env_raw, list) or not env_raw:
        raise fail("environment", env_raw, "expected a non-empty list of parts")
    environment = tuple(part_from_dict(p, f"environment[{i}]", base) for i, p in enumerate(env_raw))
    names = [moving.name] + [p.name for p in environment]
    for nm in names:
        if names.count(nm) > 1:
            raise fail("environment", nm, "part names must be unique (moving part included)")

    st = mapping(d["start"], "start", ("configuration", "spread"), required=("configuration",))
    start = Start(
        configuration=vector(st["configuration"], "start.configuration", n, f"numbers (one per dof {dofs})"),
        spread=vector(st.get("spread", [0.0] * n), "start.spread", n, "numbers >= 0", nonneg=True),
    )

    goal = _goal(d["goal"], dofs, [p.name for p in environment])

    u = mapping(d["uncertainty"], "uncertainty", ("position", "force_magnitude", "force_angle"),
                 required=("position", "force_magnitude", "force_angle"))
    uncertainty = Uncertainty(
        position=vector(u["position"], "uncertainty.position", n, "positive numbers"),
        force_magnitude=number(u["force_magnitude"], "uncertainty.force_magnitude", minimum=0.0),
        force_angle=number(u["force_angle"], "uncertainty.force_angle", minimum=0.0),
    )
    if any(v <= 0 for v in uncertainty.position):
        raise fail("uncertainty.position", list(uncertainty.position),
                    f"expected positive numbers (a dof known exactly is {_FIXED_DOF})")
    if uncertainty.force_angle >= math.pi / 4:
        raise fail("uncertainty.force_angle", uncertainty.force_angle, "expected an angle below pi/4 rad")

    ws_raw = d.get("workspace")
    workspace = []
    if ws_raw is None:
        ws_raw = {}
    ws = mapping(ws_raw, "workspace", tuple(dofs))
    for i, x in enumerate(dofs):
        if x in ws:
            lo, hi = vector(ws[x], f"workspace.{x}", 2, "numbers [low, high]")
            if not lo < hi:
                raise fail(f"workspace.{x}", [lo, hi], f"expected low < high (a dof that does not move is "
                            f"{_FIXED_DOF})")
        else:
            c = start.configuration[i]
            span = 20.0 * uncertainty.position[i] + start.spread[i]
            lo, hi = c - span, c + span
        workspace.append((lo, hi))
    for i, x in enumerate(dofs):
        lo, hi = workspace[i]
        c, s = start.configuration[i], start.spread[i]
        if not lo <= c - s or not c + s <= hi:
            raise fail("start", [_tidy(c - s), _tidy(c + s)], f"the start region along {x} must lie inside "
                        f"workspace.{x} [{lo:g}, {hi:g}]")
    if goal.region is not None:
        for i, x in enumerate(dofs):
            (g_lo, g_hi), (lo, hi) = goal.region[i], workspace[i]
            if g_hi < lo or g_lo > hi:
                raise fail(f"goal.region.{x}", [g_lo, g_hi], f"expected a range that meets workspace.{x} "
                            f"[{lo:g}, {hi:g}] (no configuration of the workspace can reach this goal)")

    friction = number(d.get("friction", 0.0), "friction", minimum=0.0)
    if friction > 2.0:
        raise fail("friction", friction, "expected a coefficient between 0 and 2")
    scale_length = d.get("scale_length")
    if scale_length is not None:
        scale_length = number(scale_length, "scale_length", positive=True)

    planning = Planning()
    if "planning" in d:
        p = mapping(d["planning"], "planning", ("resolution", "directions", "surface_step", "mesh_tolerance",
                                                 "method"))
        res = number(p.get("resolution", planning.resolution), "planning.resolution", positive=True)
        if res > 1.0:
            raise fail("planning.resolution", res, "expected a fraction of the position uncertainty in (0, 1]")
        dirs = p.get("directions", planning.directions)
        if isinstance(dirs, bool) or not isinstance(dirs, int) or not 36 <= dirs <= 7200:
            raise fail("planning.directions", dirs, "expected an integer from 36 to 7200")
        step = number(p.get("surface_step", planning.surface_step), "planning.surface_step", positive=True)
        if step > 1.0:
            raise fail("planning.surface_step", step, "expected a fraction of the grid cell in (0, 1]")
        mesh_tol = number(p.get("mesh_tolerance", planning.mesh_tolerance), "planning.mesh_tolerance", positive=True)
        method = p.get("method", planning.method)
        if method not in PLANNING_METHODS:
            raise fail("planning.method", method, "expected one of " + ", ".join(PLANNING_METHODS))
        planning = Planning(resolution=res, directions=dirs, surface_step=step, mesh_tolerance=mesh_tol,
                            method=method)

    control = Control()
    if "control" in d:
        fields = tuple(Control.__dataclass_fields__)
        c = mapping(d["control"], "control", fields)
        values = {}
        for k, v in c.items():
            if k == "spiral":
                values[k] = parse_spiral(v, len(dofs))
            elif k == "loop_limit":
                if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                    raise fail("control.loop_limit", v, "expected a positive integer")
                values[k] = v
            else:
                values[k] = number(v, f"control.{k}", positive=True)
        control = Control(**values)

    rotational = tuple(x in ROTATIONAL for x in dofs)
    fillets = default_fillet_tolerance(planning, uncertainty.position, rotational)

    def resolved(part: Part) -> Part:
        if part.shape != "mesh" or part.fillet_tolerance is not None:
            return part
        return replace(part, fillet_tolerance=fillets)

    moving, environment = resolved(moving), tuple(resolved(p) for p in environment)
    return Task(name=name, summary=summary, dofs=tuple(dofs), moving=moving, environment=environment,
                workspace=tuple(workspace), start=start, goal=goal, uncertainty=uncertainty,
                friction=friction, scale_length=scale_length, planning=planning, control=control,
                source=source)


def _tidy(x: float) -> float:
    """``x`` without the last digits of float sums (``0.008499999999999999`` -> ``0.0085``), for messages."""
    return float(f"{x:.12g}")


def load_task(path: str | Path) -> Task:
    """Read and validate a task file.

    Raises
    ------
    TaskError
        The file is missing, is not YAML, or breaks the schema.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise TaskError(f"{path}: cannot read the task file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise TaskError(f"{path}: not a text file (a task file is YAML in UTF-8)") from None
    try:
        data = parse_yaml(text)
    except TaskError as exc:
        raise TaskError(f"{path}: {exc}") from None
    if not isinstance(data, dict):
        raise TaskError(f"{path}: expected a YAML mapping of task keys, got {type(data).__name__}")
    try:
        return task_from_dict(data, source=str(path))
    except TaskError as exc:
        raise TaskError(f"{path}: {exc}") from None
