"""A part of the task file (DESIGN.md §8): its shape (box, cylinder, convex hull or mesh file) and pose.

:func:`part_from_dict` checks one ``moving`` or ``environment[i]`` entry; a mesh part's file is
resolved against the task file's folder, and its fillet tolerance, when not given, is set by the
task from the planning grid (:func:`default_fillet_tolerance`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pfplan.errors import TaskError
from pfplan.task_checks import fail, mapping, number, rank, string, vector

if TYPE_CHECKING:
    from pfplan.spec import Planning

SHAPES = ("box", "cylinder", "convex", "mesh")


@dataclass(frozen=True)
class Part:
    """A rigid part: its shape and the pose of the shape in the part's frame."""

    name: str  #: unique name, used by ``goal.contacts``
    shape: str  #: one of :data:`SHAPES`
    size: tuple[float, ...] = ()  #: box: full sizes (3); cylinder: radius, length
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: shape origin in the part frame (m)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: shape rotation in the part frame (rad)
    vertices: tuple[tuple[float, float, float], ...] = ()  #: convex: hull points in the shape frame (m)
    file: str | None = None  #: mesh: path of an OBJ or STL file, absolute after loading
    scale: float = 1.0  #: mesh: factor from the file's units to metres (0.001 for millimetres)
    #: mesh: faces narrower than this (m) round an edge and are merged into it, if the sharp edge stands at
    #: most this far from the mesh (:mod:`pfplan.fillets`); 0: none. The task resolves it (see
    #: :func:`default_fillet_tolerance`); ``None`` (a part built outside a task) means 0
    fillet_tolerance: float | None = None


PART_KEYS = ("name", "shape", "size", "position", "rpy", "vertices", "file", "scale", "fillet_tolerance")


def part_from_dict(value: Any, key: str, base: Path | None) -> Part:
    d = mapping(value, key, PART_KEYS, required=("name", "shape"))
    name = string(d["name"], f"{key}.name")
    shape = d["shape"]
    if shape not in SHAPES:
        raise fail(f"{key}.shape", shape, f"expected one of {', '.join(SHAPES)}")
    position = vector(d.get("position", [0, 0, 0]), f"{key}.position", 3)
    rpy = vector(d.get("rpy", [0, 0, 0]), f"{key}.rpy", 3)
    size: tuple[float, ...] = ()
    vertices: tuple[tuple[float, float, float], ...] = ()
    file = None
    scale = 1.0
    fillet_tolerance = None
    if shape == "box":
        if "size" not in d:
            raise TaskError(f"{key}.size: missing (a box needs its 3 full sizes)")
        size = vector(d["size"], f"{key}.size", 3, "numbers for a box", positive=True)
    elif shape == "cylinder":
        if "size" not in d:
            raise TaskError(f"{key}.size: missing (a cylinder needs radius and length)")
        size = vector(d["size"], f"{key}.size", 2, "numbers for a cylinder (radius, length)", positive=True)
    elif shape == "convex":
        raw = d.get("vertices")
        if not isinstance(raw, (list, tuple)) or len(raw) < 4:
            raise fail(f"{key}.vertices", raw, "expected a list of at least 4 [x, y, z] points")
        vertices = tuple(vector(v, f"{key}.vertices[{i}]", 3) for i, v in enumerate(raw))
        pts = [[c - o for c, o in zip(v, vertices[0])] for v in vertices[1:]]
        if rank(pts) < 3:
            raise fail(f"{key}.vertices", [list(v) for v in vertices[:4]] + (["..."] if len(vertices) > 4 else []),
                        "expected points that enclose a volume (these lie in a plane or on a line)")
    else:  # mesh
        raw = d.get("file")
        if not isinstance(raw, str):
            raise fail(f"{key}.file", raw, "expected the path of an OBJ or STL file, relative to the task file")
        path = (base / raw) if base is not None and not Path(raw).is_absolute() else Path(raw)
        if not path.is_file():
            raise fail(f"{key}.file", raw, "expected an existing OBJ or STL file")
        if path.suffix.lower() not in (".obj", ".stl"):
            raise fail(f"{key}.file", raw, "expected an OBJ or STL file (suffix .obj or .stl)")
        file = str(path.resolve())
        scale = number(d.get("scale", 1.0), f"{key}.scale", positive=True)
        if "fillet_tolerance" in d:
            fillet_tolerance = number(d["fillet_tolerance"], f"{key}.fillet_tolerance", minimum=0.0)
    for k, needed in (("size", ("box", "cylinder")), ("vertices", ("convex",)), ("file", ("mesh",)),
                      ("scale", ("mesh",)), ("fillet_tolerance", ("mesh",))):
        if k in d and shape not in needed:
            raise TaskError(f"{key}.{k}: not used by shape {shape!r} (only by {', '.join(needed)})")
    return Part(name=name, shape=shape, size=size, position=position, rpy=rpy, vertices=vertices, file=file,
                scale=scale, fillet_tolerance=fillet_tolerance)


def default_fillet_tolerance(planning: Planning, position: tuple[float, ...], rotational: tuple[bool, ...]) -> float:
    """The fillet tolerance of a mesh part that gives none (m): a tenth of the planning grid's smallest
    translational cell (``planning.resolution`` x the position uncertainty), and at least
    ``planning.mesh_tolerance``. Geometry that moves by less than a tenth of a cell moves the
    C-surfaces by less than the partition resolves; the trials draw the environment's true position
    within the (ten times larger) uncertainty anyway."""
    cells = [planning.resolution * u for u, rot in zip(position, rotational) if not rot]
    return max(planning.mesh_tolerance, min(cells) / 10) if cells else planning.mesh_tolerance
