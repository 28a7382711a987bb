"""The sampled C-space coloured by SP, in Drake's Meshcat (drawn for ``pfplan view``, DESIGN.md §10).

What is drawn, under ``/cspace`` in the scene tree:

* ``/cspace/cells/<SP>``: the grid cell centres of the measured-configuration space that
  belong to each SP, a point cloud per SP in the SP's colour (so each SP can be switched
  on and off in Meshcat's scene-tree panel);
* ``/cspace/outside``: cells outside the uncertain contact subspace (their label is empty:
  deep inside an obstacle), pale grey (2 dof only);
* ``/cspace/surfaces/<letter>``: the sampled true configurations of each C-surface, dark;
* ``/cspace/sp/<SP>``: per SP a small cube in its colour (``marker``) and its name written
  as a flat triangle mesh (``label``) at the SP's most interior cell. Drake 1.51's Meshcat
  has no text object (drake#20884), so the name is rasterised with Pillow (a dependency of
  matplotlib) and each run of dark pixels becomes a quad; the name is also the path.
* ``/cspace/workspace``: the outline of the workspace (2 dof);
* ``/cspace/axes/<dof>``: each dof's axis from the workspace's lower corner, captioned with
  the dof, its unit and range (2 and 3 dof).

The picture frame: dof 1, 2, 3 on world x, y, z (rotational dofs multiplied by the scale
length ``L``, DESIGN.md §2), centred on the workspace and scaled so that its largest side
is ``SIZE`` metres. For 2 dof the picture lies in z = 0. A rotational dof whose workspace,
as the arc length ``L·θ``, would be less than ``MIN_SIDE`` of the largest side is stretched
to that (a turn of a few degrees would otherwise be a sheet a few cells thick, its cells
drawn as specks); its axis caption gives the stretch. Translations are never stretched.

The free SP is named ``OO`` here (its name in the partition is empty). Two SPs with the same
name get the suffixes ``_2``, ``_3``, ... in partition order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pfplan.errors import TaskError
from models.meshcat_text import text_mesh
from pfplan.geometry import dof_scales
from pfplan.naming import unique_names

ROOT = "/cspace"
CELLS = f"{ROOT}/cells"
OUTSIDE = f"{ROOT}/outside"
SURFACES = f"{ROOT}/surfaces"
SPS = f"{ROOT}/sp"
WORKSPACE = f"{ROOT}/workspace"
AXES = f"{ROOT}/axes"
#: largest side of the picture (m)
SIZE = 1.0
#: height of an SP label's letters (m, in the picture)
LABEL_HEIGHT = 0.035
#: the shortest side of a rotational dof's axis, as a fraction of the largest side
MIN_SIDE = 0.5

_PALETTE = [(0.90, 0.25, 0.20), (0.20, 0.55, 0.90), (0.25, 0.75, 0.30), (0.95, 0.65, 0.10),
            (0.60, 0.35, 0.80), (0.10, 0.75, 0.75), (0.90, 0.40, 0.70), (0.55, 0.40, 0.20),
            (0.45, 0.60, 0.10), (0.85, 0.15, 0.50)]
_FREE_RGB = (0.82, 0.88, 0.95)
_OUTSIDE_RGB = (0.93, 0.93, 0.93)
_SURFACE_RGB = (0.05, 0.05, 0.05)


@dataclass(frozen=True)
class Picture:
    """The map from configurations (dof units) to the picture's world frame (m)."""

    factors: np.ndarray  #: (n,) dof units -> drawn coordinates: 1 (m/m), or L times ``stretch`` (m/rad)
    centre: np.ndarray  #: (n,) workspace centre, drawn coordinates (m)
    scale: float  #: picture metres per drawn metre
    stretch: np.ndarray | None = None  #: (n,) how much each axis is stretched beyond L (1: not)

    def xyz(self, q: np.ndarray) -> np.ndarray:
        """Picture points (3, k) of configurations ``q`` (k, n); missing axes are 0."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        p = (q * self.factors - self.centre) * self.scale
        out = np.zeros((3, len(q)))
        out[: p.shape[1]] = p.T
        return out


def picture_of(task, size: float = SIZE) -> Picture:
    """The picture frame of a task: workspace centred on the origin, largest side ``size`` (m).

    Raises
    ------
    TaskError
        The task has more than 3 dof (the dense C-space picture needs at most 3 axes).
    """
    if task.n > 3:
        raise TaskError(f"view: draws tasks of 2 or 3 dof; {task.name} has {task.n} ({' '.join(task.dofs)})")
    factors = dof_scales(task)
    span = np.ptp(np.asarray(task.workspace, dtype=float), axis=1) * factors
    stretch = np.ones(task.n)
    rotational = np.asarray(task.rotational, dtype=bool)
    stretch[rotational] = np.maximum(1.0, MIN_SIDE * span.max() / span[rotational])
    factors = factors * stretch
    ws = np.asarray(task.workspace, dtype=float) * factors[:, None]
    extent = float(np.max(ws[:, 1] - ws[:, 0]))
    return Picture(factors=factors, centre=ws.mean(axis=1), scale=size / extent, stretch=stretch)


def sp_names(partition) -> list[str]:
    """One unique display name per SP, in partition order (the free SP is ``OO``)."""
    return unique_names(sp.name or "OO" for sp in partition.sps)


def sp_colour(partition, k: int) -> tuple[float, float, float]:
    """The RGB colour (0..1) of SP ``k``: pale for free space alone, else from a palette."""
    sp = partition.sps[k]
    if sp.label == 1:  # the bit of `free` alone
        return _FREE_RGB
    contact = [s.index for s in partition.sps if s.label != 1]
    return _PALETTE[contact.index(k) % len(_PALETTE)]


def summary_table(an) -> str:
    """One line per SP: its name, its number of grid cells, its PF-states."""
    part = an.partition
    names = sp_names(part)
    width = max(4, *(len(n) for n in names))
    rows = [f"{'SP':<{width}}  {'cells':>7}  states", f"{'-' * width}  {'-' * 7}  ------"]
    for sp, name in zip(part.sps, names):
        states = " ".join(s.name for s in part.states if s.sp == sp.index)
        rows.append(f"{name:<{width}}  {sp.cells:>7}  {states}")
    rows.append(f"{len(part.sps)} SPs, {len(part.states)} PF-states, grid {' x '.join(map(str, part.sp_grid.shape))}")
    return "\n".join(rows)


def _cloud(xyz: np.ndarray, rgb):
    """A Drake PointCloud of points (3, k) in one colour (RGB 0..1)."""
    from pydrake.perception import BaseField, Fields, PointCloud

    cloud = PointCloud(xyz.shape[1], Fields(BaseField.kXYZs | BaseField.kRGBs))
    cloud.mutable_xyzs()[:] = xyz
    cloud.mutable_rgbs()[:] = np.round(255 * np.asarray(rgb, dtype=float))[:, None].astype(np.uint8)
    return cloud


def _label_cell(partition, k: int) -> np.ndarray:
    """Grid index (n,) of a most interior cell of SP ``k`` (largest distance to its border),
    the one nearest the SP's centroid (the middle of a strip, not its end)."""
    from scipy import ndimage

    mask = partition.sp_grid == k
    depth = ndimage.distance_transform_edt(np.pad(mask, 1))[(slice(1, -1),) * mask.ndim]
    deepest = np.argwhere(depth >= depth.max() - 0.5)
    centroid = np.argwhere(mask).mean(axis=0)
    return deepest[int(np.argmin(np.linalg.norm(deepest - centroid, axis=1)))]


def show_cspace(an, meshcat, size: float = SIZE) -> None:
    """Draw the sampled C-space of an analysis, coloured by SP, in a Meshcat.

    Parameters
    ----------
    an : ``pfplan.pipeline.Analysis`` of a 2- or 3-dof task.
    meshcat : ``pydrake.geometry.Meshcat``; everything is drawn under ``/cspace``
        (replacing what was there).
    size : largest side of the picture (m).

    Raises
    ------
    TaskError
        The task has more than 3 dof.
    """
    from pydrake.geometry import Box, Rgba
    from pydrake.math import RigidTransform

    task, part = an.task, an.partition
    pic = picture_of(task, size)
    n = task.n
    meshcat.Delete(ROOT)
    centres = part.centres()
    flat = part.sp_grid.reshape(-1)
    step = float(np.min(part.cell * pic.factors)) * pic.scale  # a cell's side in the picture (m)
    names = sp_names(part)
    for k, name in enumerate(names):
        sel = flat == k
        if n == 3 and part.sps[k].label == 1:
            # free space would hide everything else in 3-D: every other cell along each axis
            idx = np.indices(part.sp_grid.shape).reshape(3, -1)
            sel &= np.all(idx % 2 == 0, axis=0)
        meshcat.SetObject(f"{CELLS}/{name}", _cloud(pic.xyz(centres[sel]), sp_colour(part, k)), point_size=step)
    if n == 2 and np.any(flat < 0):
        meshcat.SetObject(OUTSIDE, _cloud(pic.xyz(centres[flat < 0]), _OUTSIDE_RGB), point_size=step)
    lift = np.array([[0.0], [0.0], [0.002 if n == 2 else 0.0]])  # surfaces drawn over the cells
    for s in an.cs.surfaces:
        meshcat.SetObject(f"{SURFACES}/{s.letter}", _cloud(pic.xyz(s.points) + lift, _SURFACE_RGB),
                          point_size=0.6 * step)
    if n == 2:
        ws = np.asarray(task.workspace, dtype=float)
        corners = np.array([[ws[0, 0], ws[1, 0]], [ws[0, 1], ws[1, 0]], [ws[0, 1], ws[1, 1]],
                            [ws[0, 0], ws[1, 1]], [ws[0, 0], ws[1, 0]]])
        meshcat.SetLine(WORKSPACE, pic.xyz(corners), 2.0, Rgba(0.3, 0.3, 0.3, 1.0))
    _axes(task, pic, meshcat)
    box = Box(0.6 * LABEL_HEIGHT, 0.6 * LABEL_HEIGHT, 0.6 * LABEL_HEIGHT)
    for k, name in enumerate(names):
        r, g, b = sp_colour(part, k)
        p = pic.xyz(part.origin + _label_cell(part, k) * part.cell)[:, 0]
        if n == 2:
            p[2] = 0.01
        meshcat.SetObject(f"{SPS}/{name}/marker", box, Rgba(r, g, b, 1.0))
        meshcat.SetTransform(f"{SPS}/{name}/marker", RigidTransform(p))
        verts, faces = text_mesh(name, LABEL_HEIGHT)
        meshcat.SetTriangleMesh(f"{SPS}/{name}/label", verts, faces, Rgba(0.0, 0.0, 0.0, 1.0))
        meshcat.SetTransform(f"{SPS}/{name}/label",
                             RigidTransform(_upright(n), p + [0.5 * LABEL_HEIGHT, -0.4 * LABEL_HEIGHT, 0.001]))
    if n == 2:
        meshcat.SetCameraPose([0.0, -0.35 * size, 1.3 * size], [0.0, 0.0, 0.0])
    else:  # an oblique view of the cube of configurations
        meshcat.SetCameraPose([0.95 * size, -1.3 * size, 1.1 * size], [0.0, 0.0, 0.0])
    meshcat.SetProperty("/Grid", "visible", False)
    meshcat.SetProperty("/Axes", "visible", False)


def axis_labels(task, pic: Picture | None = None) -> list[str]:
    """The caption of each dof's axis: its name, unit and workspace range, and its stretch
    (:data:`MIN_SIDE`) when ``pic`` stretches it."""
    out = []
    stretch = pic.stretch if pic is not None and pic.stretch is not None else np.ones(len(task.dofs))
    for d, rot, (lo, hi), k in zip(task.dofs, task.rotational, task.workspace, stretch):
        if rot:
            note = f", drawn {k:.3g}x longer than L*{d}" if k > 1.0 + 1e-9 else ""
            out.append(f"{d} ({lo:.3f} to {hi:.3f} rad{note})")
        else:
            out.append(f"{d} ({lo * 1e3:.1f} to {hi * 1e3:.1f} mm)")
    return out


def _axes(task, pic: Picture, meshcat) -> None:
    """``/cspace/axes/<dof>``: a line along each dof from the workspace's lower corner, and
    its caption (:func:`axis_labels`) past the end."""
    from pydrake.geometry import Rgba
    from pydrake.math import RigidTransform

    ws = np.asarray(task.workspace, dtype=float)
    lo = ws[:, 0]
    for i, (d, caption) in enumerate(zip(task.dofs, axis_labels(task, pic))):
        end = lo.copy()
        end[i] = ws[i, 1]
        a, b = pic.xyz(lo)[:, 0], pic.xyz(end)[:, 0]
        meshcat.SetLine(f"{AXES}/{d}/line", np.c_[a, b], 3.0, Rgba(0.1, 0.1, 0.1, 1.0))
        verts, faces = text_mesh(caption, 1.2 * LABEL_HEIGHT)
        meshcat.SetTriangleMesh(f"{AXES}/{d}/label", verts, faces, Rgba(0.1, 0.1, 0.1, 1.0))
        off = (b - a) / max(float(np.linalg.norm(b - a)), 1e-9) * 0.05
        meshcat.SetTransform(f"{AXES}/{d}/label", RigidTransform(_upright(task.n), b + off + [0.0, 0.0, 0.002]))


def _upright(n: int):
    """The orientation of a caption: flat on the picture (2 dof), upright facing the oblique
    3-dof camera (which looks from -y)."""
    from pydrake.math import RotationMatrix

    return RotationMatrix() if n == 2 else RotationMatrix.MakeXRotation(np.pi / 2)
