"""Generated rotating task families: a square peg into a hole, with the peg's turn as a third dof.

Two kinds, each modelled on a shipped task and drawn from a seed so that nobody tunes the planner
for them (bench/rotating_families.py plans and runs them):

* :func:`peg_hole_rz_task` (dofs x, y, rz; ``tasks/peg_hole_3dof.yaml``): the peg in the xy plane,
  inserted down along -y, turning about z; every part a convex prism extruded along z;
* :func:`peg_hole_ry_task` (dofs x, z, ry; ``tasks/peg_hole_ry.yaml``): the same picture in the
  vertical xz plane, inserted down along -z, turning about y; prisms extruded along y.

The draws (both kinds alike, every length in metres, ``u`` the position uncertainty):

* peg: a square section ``w`` x ``w``, ``w`` uniform in 6-16 mm, 20 mm long (``PEG_LENGTH``); the
  part frame is its bottom centre;
* hole: ``w + c`` wide, ``c`` log-uniform in 0.1-0.5 mm, depth uniform in 2-6 mm, between a
  near rim (left, top at 0) and a far-side block (right), on a bottom; the far side is raised by a
  shoulder (uniform 1-6 mm) or not (even odds);
* entry edges: none chamfered, both at 45 deg, both at 30 deg (from the vertical wall), the near
  one only or the far one only (even odds; one angle, 45 or 30, for a single chamfer), of
  horizontal size uniform in 0.3-1.5 mm, capped so that the bevel's height stays within
  ``CHAMFER_DEPTH_SHARE`` of the hole's depth;
* uncertainty: position ``u`` = 3-5 x ``c`` (log-uniform) in both translations, raised by factors
  1.25 while the dense grid would exceed ``MAX_ROTATING_CELLS`` (so a member says what the dense
  method can plan in reasonable time, not the family's limit; ``summary`` says when it was
  raised); rotation uniform in 0.5-1.5 deg; force angle uniform in 0.1-0.2 rad; force magnitude
  0.5 N; friction uniform in 0.1-0.3;
* start: to the near side of the hole by 1.5-4 ``u`` and above the rim by 1.5-3 ``u`` (both plus
  what the start's tilt takes), tilted by up to half the rotation uncertainty, spread
  ``u/2`` in the translations and 0.3 of the rotation uncertainty in the turn;
* workspace: the translations from 3 ``u`` beyond the start on the near side to 2 ``u`` past
  the hole's centre on the far side, from 2 ``u`` below the bottom to 3 ``u`` above the start
  (as the shipped tasks); the turn +-3 times the rotation uncertainty.

The planning keys copy the shipped tasks (``scale_length`` the peg's length, ``planning.directions``
360); ``planning.surface_step`` is set only where the default would sample the clearance fewer
than twice (:func:`surface_step_for`).
"""

from __future__ import annotations

import math

import numpy as np

from pfplan.families import grid_cells, log_uniform, rng_of, rounded

#: the peg's length (m), as the shipped pegs
PEG_LENGTH = 0.020
#: the extrusion depth of every environment prism (m): deeper than the widest peg
DEPTH = 0.03
#: the kinds of member and their dofs
KINDS = {"rz": ("x", "y", "rz"), "ry": ("x", "z", "ry")}
#: a chamfer's height (along the insertion) is at most this share of the hole's depth
CHAMFER_DEPTH_SHARE = 0.6
#: the dense grid of a generated member stays below this many cells (U is raised if needed)
MAX_ROTATING_CELLS = 120_000
#: the ranges the members are drawn from (see the module docstring)
WIDTH = (0.006, 0.016)
CLEARANCE = (1e-4, 5e-4)
HOLE_DEPTH = (0.002, 0.006)
CHAMFER_SIZE = (3e-4, 1.5e-3)
SHOULDER = (0.001, 0.006)
U_OVER_CLEARANCE = (3.0, 5.0)
U_ROTATION_DEG = (0.5, 1.5)
FRICTION = (0.1, 0.3)
FORCE_ANGLE = (0.1, 0.2)
#: the grid cell as a fraction of U (``planning.resolution``'s default)
CELL_IN_U = 0.25


def _to_3d(kind: str, across: float, along: float, depth: float) -> list[float]:
    """A point of the task's plane (``across`` the hole, ``along`` the insertion's axis, up) with
    the extrusion coordinate ``depth``, in world coordinates: rz kind (x, y, depth), ry kind
    (x, depth, z)."""
    return [rounded(across), rounded(along), rounded(depth)] if kind == "rz" else [rounded(across), rounded(depth), rounded(along)]


def plane_prism(kind: str, points, name: str) -> dict:
    """A convex part: the polygon ``points`` ((across, up) pairs, m) of the task's plane extruded
    by :data:`DEPTH` along the plane's normal (z for the rz kind, y for the ry kind)."""
    verts = [_to_3d(kind, a, b, d) for a, b in points for d in (-DEPTH / 2, DEPTH / 2)]
    return {"name": name, "shape": "convex", "vertices": verts}


def _box(kind: str, name: str, across: float, up: float, centre_across: float, centre_up: float) -> dict:
    size = [across, up, DEPTH] if kind == "rz" else [across, DEPTH, up]
    return {"name": name, "shape": "box", "size": [rounded(s) for s in size],
            "position": _to_3d(kind, centre_across, centre_up, 0.0)}


def surface_step_for(clearance: float, u: float) -> float | None:
    """``planning.surface_step`` that samples the clearance at least twice (the sampling step is
    ``surface_step * CELL_IN_U * u``), or None where the default 0.5 already does."""
    step = clearance / (2 * CELL_IN_U * u)
    return None if step >= 0.5 else math.floor(step * 1000) / 1000


def peg_hole_document(kind: str, *, width: float, clearance: float, depth: float,
                      chamfer_near: float | None, chamfer_far: float | None, chamfer_size: float,
                      shoulder: float, start_across: float, start_up: float, start_turn: float,
                      u: float, u_turn: float, friction: float, force_angle: float, name: str,
                      note: str = "") -> dict:
    """A square peg into a hole, with a turn (module docstring; every length in metres, angles in rad).

    The hole's centre line is ``across = 0`` and its near rim ``up = 0``; ``start_across`` is the
    start's offset (negative: on the near side), ``start_up`` its height above the rim (of the peg's
    bottom centre), ``start_turn`` its tilt. A chamfer is the bevel's angle from the vertical wall
    (deg) with horizontal size ``chamfer_size``; ``shoulder`` raises the far side.
    """
    if kind not in KINDS:
        raise ValueError(f"kind: {kind!r}; expected one of {', '.join(KINDS)}")
    half = (width + clearance) / 2
    spread = [0.5 * u, 0.5 * u, 0.3 * u_turn]
    lo = start_across - 3 * u
    hi = 2 * u
    top = start_up + 3 * u
    outer = abs(lo) + width + 0.01
    env = []
    near = [(-outer, -depth), (-half, -depth)]
    if chamfer_near:
        near += [(-half, -chamfer_size / math.tan(math.radians(chamfer_near))), (-half - chamfer_size, 0.0)]
    else:
        near += [(-half, 0.0)]
    env.append(plane_prism(kind, near + [(-outer, 0.0)], "rim"))
    far = [(half, -depth), (outer, -depth), (outer, shoulder)]
    if chamfer_far:
        far += [(half + chamfer_size, shoulder), (half, shoulder - chamfer_size / math.tan(math.radians(chamfer_far)))]
    else:
        far += [(half, shoulder)]
    env.append(plane_prism(kind, far, "shoulder" if shoulder > 0 else "far_rim"))
    env.append(_box(kind, "bottom", 2 * outer, 0.01, 0.0, -depth - 0.005))
    dofs = KINDS[kind]
    peg_size = [width, PEG_LENGTH, width] if kind == "rz" else [width, width, PEG_LENGTH]
    doc = {
        "name": name,
        "summary": (f"{width * 1e3:.1f} mm square peg into a hole {clearance * 1e3:.2f} mm wider and "
                    f"{depth * 1e3:.1f} mm deep ({', '.join(dofs)}), chamfers {chamfer_near}/{chamfer_far} deg "
                    f"({chamfer_size * 1e3:.2f} mm), shoulder {shoulder * 1e3:.1f} mm, position known to "
                    f"+-{u * 1e3:.2f} mm{note} and +-{math.degrees(u_turn):.2f} deg, friction {friction:.2f}"),
        "dofs": list(dofs),
        "moving": {"name": "peg", "shape": "box", "size": [rounded(s) for s in peg_size],
                   "position": _to_3d(kind, 0.0, PEG_LENGTH / 2, 0.0)},
        "environment": env,
        "workspace": {dofs[0]: [rounded(lo), rounded(hi)], dofs[1]: [rounded(-depth - 2 * u), rounded(top)],
                      dofs[2]: [rounded(-3 * u_turn), rounded(3 * u_turn)]},
        "start": {"configuration": [rounded(start_across), rounded(start_up), rounded(start_turn)], "spread": [rounded(s) for s in spread]},
        "goal": {"contacts": ["bottom"]},
        "uncertainty": {"position": [rounded(u), rounded(u), rounded(u_turn)], "force_magnitude": 0.5,
                        "force_angle": rounded(force_angle)},
        "friction": rounded(friction),
        "scale_length": PEG_LENGTH,
        "planning": {"directions": 360},
    }
    step = surface_step_for(clearance, u)
    if step is not None:
        doc["planning"]["surface_step"] = step
    return doc


def peg_hole_task(kind: str, seed, index: int = 0) -> dict:
    """A random member of kind ``rz`` or ``ry`` (the module docstring) from ``seed`` (an int or a
    ``numpy.random.Generator``); ``index`` names it ``peg-rz-003`` and so on."""
    rng = rng_of(seed)
    width = rng.uniform(*WIDTH)
    clearance = log_uniform(rng, *CLEARANCE)
    depth = rng.uniform(*HOLE_DEPTH)
    chamfers = int(rng.integers(0, 5))  # 0 none, 1 both 45, 2 both 30, 3 near only, 4 far only
    angle = float(rng.choice([45.0, 30.0]))
    near, far = {0: (None, None), 1: (45.0, 45.0), 2: (30.0, 30.0), 3: (angle, None), 4: (None, angle)}[chamfers]
    size = rng.uniform(*CHAMFER_SIZE)
    steepest = min([a for a in (near, far) if a] or [90.0])
    size = min(size, CHAMFER_DEPTH_SHARE * depth * math.tan(math.radians(steepest)))
    shoulder = rng.uniform(*SHOULDER) if rng.uniform() < 0.5 else 0.0
    u = clearance * log_uniform(rng, *U_OVER_CLEARANCE)
    u_turn = math.radians(rng.uniform(*U_ROTATION_DEG))
    friction = rng.uniform(*FRICTION)
    force_angle = rng.uniform(*FORCE_ANGLE)
    turn = rng.uniform(-0.5, 0.5) * u_turn
    tilt = abs(turn) + 0.3 * u_turn  # the start's largest tilt
    across_u, up_u = rng.uniform(1.5, 4.0), rng.uniform(1.5, 3.0)
    drawn = u

    def make(u: float) -> dict:
        note = f" (raised from {drawn * 1e3:.2f} mm for the grid)" if u > drawn else ""
        return peg_hole_document(
            kind, width=width, clearance=clearance, depth=depth, chamfer_near=near, chamfer_far=far,
            chamfer_size=size, shoulder=shoulder, start_across=-(across_u * u + PEG_LENGTH * tilt),
            start_up=up_u * u + 0.5 * width * tilt, start_turn=turn, u=u, u_turn=u_turn, friction=friction,
            force_angle=force_angle, name=f"peg-{kind}-{index:03d}", note=note)

    doc = make(u)
    for _ in range(12):  # the grid shrinks towards a floor (the turn's cells, the margins in U)
        if grid_cells(doc) <= MAX_ROTATING_CELLS:
            return doc
        u *= 1.25
        doc = make(u)
    raise ValueError(f"MAX_ROTATING_CELLS: {MAX_ROTATING_CELLS:,} is below the grid of {doc['name']} "
                     f"({grid_cells(doc):,} cells with U raised 12 times); expected at least 60,000")


def peg_hole_rz_task(seed, index: int = 0) -> dict:
    """A random x-y-rz member (:func:`peg_hole_task` of kind ``rz``)."""
    return peg_hole_task("rz", seed, index)


def peg_hole_ry_task(seed, index: int = 0) -> dict:
    """A random x-z-ry member (:func:`peg_hole_task` of kind ``ry``)."""
    return peg_hole_task("ry", seed, index)


def rotating_family(seed: int, n_rz: int, n_ry: int = 0) -> list[dict]:
    """``n_rz`` x-y-rz members and ``n_ry`` x-z-ry members, member ``i`` of kind ``k`` (0 rz, 1 ry)
    drawn from ``numpy.random.default_rng([seed, k, i])``."""
    out = [peg_hole_rz_task(np.random.default_rng([seed, 0, i]), i) for i in range(n_rz)]
    out += [peg_hole_ry_task(np.random.default_rng([seed, 1, i]), i) for i in range(n_ry)]
    return out
