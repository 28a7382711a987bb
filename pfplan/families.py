"""Generated task families: 2-dof slots and slanted corners nobody tuned the planner for.

Each generator takes a ``numpy.random.Generator`` (or a seed) and returns a task document
(the dict a task file parses to), so a family is reproducible from one seed and each task
can be written out as YAML and run from the command line.

Slots (:func:`slot_task`): a peg of width ``w`` (6-16 mm) into a slot ``w + clearance``
wide (clearance 0.1-2 mm), 4-12 mm deep; each entry edge bevelled or not (45 degrees, 30
degrees from the vertical wall, or none; one side only is one of the draws); the far side
of the slot optionally raised by a step (a shoulder, 1-6 mm); the peg starts above and to
one side of the slot; the position uncertainty is drawn from 0.5 to 5 times the clearance
(and at least 0.15 mm, so the grid of measured configurations stays under
``MAX_FAMILY_CELLS``: a task finer than that is the dense method's limit, not the
family's); the C-obstacle sampling step is set to resolve the clearance with 3 samples
(``planning.surface_step``). Corners (:func:`corner_task`): a block into a corner whose floor and wall are
slanted by up to 15 degrees.

Every wall is a convex prism extruded along z, so the tasks are 2-dof (x, y) and frictionless
(the shipped control gains; DESIGN.md §8).
"""

from __future__ import annotations

import math

import numpy as np

#: the depth (z) of every generated prism (m)
DEPTH = 0.03
#: chamfer kinds a slot edge can have: angle of the bevel from the vertical wall (deg), or None
CHAMFERS = (None, 45.0, 30.0)


def rng_of(seed) -> np.random.Generator:
    """``seed`` itself when it is a ``numpy.random.Generator``, else a generator seeded with it."""
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


def log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    """A draw from ``rng`` uniform in ``log`` between ``lo`` and ``hi`` (clearances, uncertainty ratios)."""
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def rounded(x: float) -> float:
    """Round to a micrometre fraction so documents print as short numbers."""
    return round(float(x), 7)


def prism(points_xy, name: str) -> dict:
    """A convex part: the polygon ``points_xy`` (m, in the world xy plane) extruded along z,
    its vertices rounded by :func:`rounded`."""
    verts = [[rounded(x), rounded(y), rounded(z)] for x, y in points_xy for z in (-DEPTH / 2, DEPTH / 2)]
    return {"name": name, "shape": "convex", "vertices": verts}


def slot_document(*, width: float, clearance: float, depth: float, chamfer_left: float | None,
                  chamfer_right: float | None, chamfer_size: float, step: float, start_dx: float,
                  start_dy: float, u: float, force_angle: float = 0.15, name: str = "slot") -> dict:
    """A peg-into-slot task (2 dof, x y), every length in metres.

    The peg's frame is its bottom centre; the slot's centre line is x = 0 and its rim y = 0.
    ``start_dx`` is the start's x (negative: left of the slot), ``start_dy`` its height above
    the rim (to the peg's bottom). A chamfer is the bevel's angle from the vertical wall
    (deg) with horizontal size ``chamfer_size``; ``step`` raises the right-hand rim.
    """
    half = (width + clearance) / 2
    outer = max(abs(start_dx) + width + 6 * u + 0.01, 0.03)
    rim_l, rim_r = 0.0, step
    env = []
    # left wall: top-right corner bevelled
    pts = [(-outer, -depth), (-half, -depth)]
    if chamfer_left:
        h = chamfer_size / math.tan(math.radians(chamfer_left))
        pts += [(-half, rim_l - h), (-half - chamfer_size, rim_l)]
    else:
        pts += [(-half, rim_l)]
    pts += [(-outer, rim_l)]
    env.append(prism(pts, "left"))
    pts = [(half, -depth), (outer, -depth), (outer, rim_r)]
    if chamfer_right:
        h = chamfer_size / math.tan(math.radians(chamfer_right))
        pts += [(half + chamfer_size, rim_r), (half, rim_r - h)]
    else:
        pts += [(half, rim_r)]
    env.append(prism(pts, "right"))
    env.append({"name": "bottom", "shape": "box", "size": [2 * outer, 0.02, DEPTH],
                "position": [0.0, rounded(-depth - 0.01), 0.0]})
    peg_h = 0.03
    margin = 3 * u + 0.001
    lo_x = min(start_dx, 0.0) - half - margin
    hi_x = max(start_dx, 0.0) + half + margin
    top = start_dy + max(step, 0.0)
    doc = {
        "name": name,
        "summary": (f"{width * 1e3:.1f} mm peg into a slot with {clearance * 1e3:.2f} mm clearance, "
                    f"{depth * 1e3:.1f} mm deep, chamfers {chamfer_left}/{chamfer_right} deg, step "
                    f"{step * 1e3:.1f} mm, position known to +-{u * 1e3:.2f} mm"),
        "dofs": ["x", "y"],
        "moving": {"name": "peg", "shape": "box", "size": [rounded(width), peg_h, DEPTH],
                   "position": [0.0, peg_h / 2, 0.0]},
        "environment": env,
        "workspace": {"x": [rounded(lo_x), rounded(hi_x)], "y": [rounded(-depth - margin), rounded(top + margin)]},
        "start": {"configuration": [rounded(start_dx), rounded(top)], "spread": [rounded(0.5 * u), rounded(0.5 * u)]},
        "goal": {"contacts": ["bottom"]},
        "uncertainty": {"position": [rounded(u), rounded(u)], "force_magnitude": 0.5, "force_angle": force_angle},
        "friction": 0.0,
    }
    # the C-obstacle sampling must resolve the slot: at least 3 samples across the clearance
    surface_step = min(0.5, clearance / (3 * 0.25 * u))
    if surface_step < 0.5:
        doc["planning"] = {"surface_step": math.floor(surface_step * 1000) / 1000}
    return doc


#: the dense grid of a generated task stays below this many cells (U is raised if needed)
MAX_FAMILY_CELLS = 250_000


def grid_cells(doc: dict) -> int:
    """The dense method's grid size for a document: cells of a quarter U per dof (its default resolution)."""
    U = doc["uncertainty"]["position"]
    spans = [hi - lo for lo, hi in doc["workspace"].values()]
    return int(np.prod([math.ceil(s / (0.25 * u)) for s, u in zip(spans, U)]))


def slot_task(seed, index: int = 0) -> dict:
    """A random slot task (see the module docstring); ``index`` names it."""
    rng = rng_of(seed)
    width = rng.uniform(0.006, 0.016)
    clearance = log_uniform(rng, 1e-4, 2e-3)
    depth = rng.uniform(0.004, 0.012)
    kind = rng.integers(0, 5)  # 0 none, 1 both 45, 2 both 30, 3 left only, 4 right only
    size = rng.uniform(0.0005, 0.002)
    ang = float(rng.choice([45.0, 30.0]))
    cl, cr = {0: (None, None), 1: (45.0, 45.0), 2: (30.0, 30.0), 3: (ang, None), 4: (None, ang)}[int(kind)]
    step = float(rng.choice([0.0, rng.uniform(0.001, 0.006)]))
    u = clearance * log_uniform(rng, 0.5, 5.0)
    u = max(u, 1.5e-4)
    side = float(rng.choice([-1.0, 1.0])) if step == 0.0 else -1.0  # with a step, start on the low side
    start_dx = side * rng.uniform(0.002, 0.008)
    start_dy = rng.uniform(0.002, 0.005)
    phi = rng.uniform(0.1, 0.2)
    def make(u):
        return slot_document(width=width, clearance=clearance, depth=depth, chamfer_left=cl, chamfer_right=cr,
                             chamfer_size=size, step=step, start_dx=start_dx, start_dy=start_dy, u=u,
                             force_angle=phi, name=f"slot-{index:03d}")

    doc = make(u)
    while grid_cells(doc) > MAX_FAMILY_CELLS:
        u *= 1.25
        doc = make(u)
    return doc


def corner_task(seed, index: int = 0) -> dict:
    """A square block into a corner whose floor and wall are slanted (up to 15 degrees)."""
    rng = rng_of(seed)
    side = rng.uniform(0.02, 0.05)
    a_floor = math.radians(rng.uniform(-15, 15))  # floor slope (positive: rising to the right)
    a_wall = math.radians(rng.uniform(-15, 15))  # wall lean from the vertical (positive: leaning right)
    u = rng.uniform(0.0015, 0.004)
    L = 0.2
    # the floor's face y = x tan(a_floor) and the wall's x = y tan(a_wall) meet at the origin
    wall = [(-0.06, -0.05), (-0.05 * math.tan(a_wall), -0.05), (L * math.tan(a_wall), L), (-0.06, L)]
    floor = [(-0.05, -0.06), (L, -0.06), (L, L * math.tan(a_floor)), (-0.05, -0.05 * math.tan(a_floor))]
    x0 = rng.uniform(0.05, 0.09)
    # the block's corner sits where the floor and wall meet (the origin) at the goal
    doc = {
        "name": f"corner-{index:03d}",
        "summary": f"{side * 1e3:.0f} mm block into a corner, floor {math.degrees(a_floor):+.1f} deg, wall "
                   f"{math.degrees(a_wall):+.1f} deg, position known to +-{u * 1e3:.1f} mm",
        "dofs": ["x", "y"],
        "moving": {"name": "block", "shape": "box", "size": [rounded(side)] * 3,
                   "position": [rounded(side / 2), rounded(side / 2), 0]},
        "environment": [prism(floor, "floor"), prism(wall, "wall")],
        "workspace": {"x": [-0.012, 0.12], "y": [-0.012, 0.12]},
        "start": {"configuration": [rounded(x0), rounded(x0 * math.tan(a_floor) + rng.uniform(0.02, 0.04))],
                  "spread": [0.004, 0.004]},
        "goal": {"contacts": ["floor", "wall"]},
        "uncertainty": {"position": [rounded(u), rounded(u)], "force_magnitude": 0.5,
                        "force_angle": rounded(rng.uniform(0.1, 0.25))},
        "friction": 0.0,
    }
    return doc


def family(seed: int, slots: int, corners: int = 0) -> list[dict]:
    """``slots`` slot tasks and ``corners`` corner tasks, each from its own stream of ``seed``."""
    out = [slot_task(np.random.default_rng([seed, 0, i]), i) for i in range(slots)]
    out += [corner_task(np.random.default_rng([seed, 1, i]), i) for i in range(corners)]
    return out
