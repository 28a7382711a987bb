"""A generated six-dof task family: square pegs into chamfered square holes nobody tuned the planner for.

:func:`square_peg_task` draws one member from a seed, a document (the dict a task file parses to) built
as ``tasks/peg_hole_6dof.yaml`` is: a square peg, its frame at the centre of its bottom face, above a
square blind hole in a block of four convex wall pieces mitred along the hole's diagonals (east, north,
west, south: each a wall with its strip of chamfer) on a floor plate. The draws (lengths in metres):

* peg side ``s`` uniform in 8-16 mm, length uniform in 15-30 mm;
* diametral clearance ``c`` log-uniform in 0.1-0.5 mm (the hole is ``s + c`` wide);
* hole depth uniform in 6-12 mm; rim chamfer at 45 degrees, uniform in 0.5-1.5 mm, or none
  (one member in four, :data:`NO_CHAMFER`);
* position uncertainty ``U = 3 c``, at most 1 mm (:data:`MAX_POSITION_U`); rotation uncertainty
  uniform in 0.5-1 degree about each axis; friction uniform in 0.2-0.4;
* the peg's start ``h`` uniform in 1-3 mm above the mouth, centred on the hole, with the shipped
  file's spread (0.3 U in translation, 0.286 of the rotation uncertainty in each turn).

What the shipped file chose by hand is scaled: the workspace is +-3 U in x and y, from 0.5 U below the
floor to 2 U above the start in z, +-2.857 rotation uncertainties in each turn (the shipped +-0.05 rad at
U = 0.0175 rad); the outer block is 13.85 mm wider than the hole on each side (20 mm at the shipped
12.3 mm hole); ``scale_length`` is the peg's bounding-sphere radius to 0.1 mm; force uncertainty as
shipped (0.5 N, 0.17 rad). The goal is the shipped one: ``contacts: [floor]`` and a region on z at least
2/3 of the depth in (the floor is reachable only inside the hole, so touching it implies the depth; the
region says so to the planner).

:func:`family` gives members ``0 .. n-1`` of a seed, member ``i`` from its own stream
``np.random.default_rng([seed, 2, i])``, so adding members leaves the earlier ones as they were.
"""

from __future__ import annotations

import math

import numpy as np

from pfplan.families import log_uniform, rng_of, rounded

#: the largest position uncertainty a member draws (m), whatever its clearance
MAX_POSITION_U = 0.001
#: the chance that a member's hole has no chamfer
NO_CHAMFER = 0.25
#: how much wider than the hole the block is on each side (m); the shipped 40 mm block at a 12.3 mm hole
BLOCK_MARGIN = 0.01385
#: the workspace's half-range in each turn, in rotation uncertainties (shipped: 0.05 rad at 0.0175 rad)
TURN_RANGE_IN_U = 0.05 / 0.0175
#: the start's spread in each turn, in rotation uncertainties (shipped: 0.005 rad at 0.0175 rad)
SPREAD_TURN_IN_U = 0.005 / 0.0175
#: the wall pieces: name and the unit axis (x or y, sign) that points from the hole into the piece
WALLS = (("east", 0, 1.0), ("north", 1, 1.0), ("west", 0, -1.0), ("south", 1, -1.0))


def wall_piece(name: str, axis: int, sign: float, half_width: float, chamfer: float, depth: float,
               outer: float) -> dict:
    """One mitred wall piece of the block, a ``convex`` part (vertices in the world frame, m).

    The hole is ``|x|, |y| <= half_width`` from the mouth ``z = 0`` down to ``z = -depth``; the piece is the
    part of the block ``outer`` wide on each side that lies beyond the hole along ``sign * axis`` and
    between the two diagonals through the hole's corners; its rim is chamfered by ``chamfer`` at 45 deg
    (none when 0).
    """
    def point(u: float, v: float, z: float) -> list[float]:
        # u along the piece's axis (outward), v across it
        p = [0.0, 0.0, rounded(z)]
        p[axis] = rounded(sign * u)
        p[1 - axis] = rounded(v)
        return p

    rim = half_width + chamfer
    verts = [point(rim, -rim, 0.0), point(rim, rim, 0.0), point(outer, -outer, 0.0), point(outer, outer, 0.0)]
    if chamfer > 0:
        verts += [point(half_width, -half_width, -chamfer), point(half_width, half_width, -chamfer)]
    verts += [point(half_width, -half_width, -depth), point(half_width, half_width, -depth),
              point(outer, -outer, -depth), point(outer, outer, -depth)]
    return {"name": name, "shape": "convex", "vertices": verts}


def square_peg_document(*, side: float, length: float, clearance: float, depth: float, chamfer: float,
                        u_position: float, u_rotation: float, friction: float, start_height: float,
                        name: str = "square-peg") -> dict:
    """A square peg into a chamfered square hole, all six dofs (the module docstring; lengths in m,
    ``u_rotation`` in rad, ``chamfer`` 0 for none)."""
    half = (side + clearance) / 2
    outer = half + BLOCK_MARGIN
    u, ur = u_position, u_rotation
    turn = TURN_RANGE_IN_U * ur
    floor_thickness = 0.005
    env = [wall_piece(n, axis, sign, half, chamfer, depth, outer) for n, axis, sign in WALLS]
    env.append({"name": "floor", "shape": "box", "size": [rounded(2 * outer), rounded(2 * outer), floor_thickness],
                "position": [0.0, 0.0, rounded(-depth - floor_thickness / 2)]})
    z_lo = -depth - 0.5 * u
    radius = math.sqrt(2 * (side / 2) ** 2 + (length / 2) ** 2)
    chamfer_text = f"a {chamfer * 1e3:.2f} mm chamfered" if chamfer > 0 else "an unchamfered"
    return {
        "name": name,
        "summary": (f"{side * 1e3:.2f} x {length * 1e3:.1f} mm square peg into {chamfer_text} "
                    f"{(side + clearance) * 1e3:.2f} mm square hole {depth * 1e3:.1f} mm deep, pose known to "
                    f"+-{u * 1e3:.2f} mm and +-{math.degrees(ur):.2f} deg, friction {friction:.2f}, six dofs"),
        "dofs": ["x", "y", "z", "rx", "ry", "rz"],
        "moving": {"name": "peg", "shape": "box", "size": [rounded(side), rounded(side), rounded(length)],
                   "position": [0.0, 0.0, rounded(length / 2)]},
        "environment": env,
        "workspace": {"x": [rounded(-3 * u), rounded(3 * u)], "y": [rounded(-3 * u), rounded(3 * u)],
                      "z": [rounded(z_lo), rounded(start_height + 2 * u)],
                      "rx": [rounded(-turn), rounded(turn)], "ry": [rounded(-turn), rounded(turn)], "rz": [rounded(-turn), rounded(turn)]},
        "start": {"configuration": [0.0, 0.0, rounded(start_height), 0.0, 0.0, 0.0],
                  "spread": [rounded(0.3 * u)] * 3 + [rounded(SPREAD_TURN_IN_U * ur)] * 3},
        "goal": {"contacts": ["floor"], "region": {"z": [rounded(z_lo), rounded(-2 * depth / 3)]}},
        "uncertainty": {"position": [rounded(u)] * 3 + [rounded(ur)] * 3, "force_magnitude": 0.5, "force_angle": 0.17},
        "friction": rounded(friction),
        "scale_length": round(radius, 4),
    }


def square_peg_task(seed, index: int = 0) -> dict:
    """Member ``index`` of the family, drawn from ``seed`` (an int, a sequence of ints, or a
    ``numpy.random.Generator``); :func:`family` passes the member's own stream."""
    rng = rng_of(seed)
    side = rng.uniform(0.008, 0.016)
    length = rng.uniform(0.015, 0.030)
    clearance = log_uniform(rng, 1e-4, 5e-4)
    depth = rng.uniform(0.006, 0.012)
    chamfer = rng.uniform(0.0005, 0.0015)
    if rng.random() < NO_CHAMFER:
        chamfer = 0.0
    u_rotation = math.radians(rng.uniform(0.5, 1.0))
    friction = rng.uniform(0.2, 0.4)
    start_height = rng.uniform(0.001, 0.003)
    return square_peg_document(side=side, length=length, clearance=clearance, depth=depth, chamfer=chamfer,
                               u_position=min(3 * clearance, MAX_POSITION_U), u_rotation=u_rotation,
                               friction=friction, start_height=start_height, name=f"square-peg-{index:03d}")


def family(seed: int, members: int) -> list[dict]:
    """Members ``0 .. members-1`` of ``seed``, member ``i`` from ``np.random.default_rng([seed, 2, i])``."""
    return [square_peg_task(np.random.default_rng([seed, 2, i]), i) for i in range(members)]
