"""Building the dense partition (DESIGN.md §3): the grid of measured configurations, each cell's SP
label, the SPs and their null and force states (:mod:`pfplan.pfstates` holds what is built and its
run-time queries; the states' names are its module doc's).
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy import ndimage

from pfplan.cell_lattice import CellLattice
from pfplan.cones import angle_to_cone, angle_to_cone_all
from pfplan.contact_space import ContactSpace
from pfplan.directions import Directions, candidate_directions
from pfplan.exact_cones import exact_friction_cones
from pfplan.force_regions import force_regions, shared_cones, witness_directions
from pfplan.goals import goal_rule
from pfplan.grid_labels import grid_labels
from pfplan.naming import unique_names
from pfplan.pfstates import SP, Partition, PFState, cell_centres
from pfplan.spec import Task


def _letters(cs: ContactSpace, hyps) -> str:
    return "".join(sorted({cs.surfaces[i].letter for h in hyps for i in cs.hypotheses[h].surfaces}))


def _force_name(cs: ContactSpace, hyps) -> str:
    singles = [cs.hypotheses[h] for h in hyps if len(cs.hypotheses[h].surfaces) == 1]
    if singles:
        return "".join(sorted(h.name for h in singles)).upper()
    # no single surface: the letters of its formations, the smallest ones (a vertex state
    # that may also be on one of its edges is named by that edge)
    least = min(len(cs.hypotheses[h].surfaces) for h in hyps)
    return _letters(cs, [h for h in hyps if len(cs.hypotheses[h].surfaces) == least]).upper()


def measurement_grid(task: Task, resolution: float) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """The grid of measured configurations over the workspace: centre of cell 0 and cell size
    (n,) in dof units, and the grid's shape; the cell is ``resolution * U``."""
    ws = np.asarray(task.workspace, dtype=float)
    cell = resolution * np.asarray(task.uncertainty.position, dtype=float)
    shape = np.maximum(1, np.ceil((ws[:, 1] - ws[:, 0]) / cell).astype(int))
    origin = ws[:, 0] + (0.5 + 0.0173) * cell
    return origin, cell, tuple(shape)


def build_partition(task: Task, cs: ContactSpace, resolution: float | None = None,
                    dirs: Directions | None = None) -> Partition:
    """Partition the uncertain contact subspace of a task into PF-states.

    Parameters
    ----------
    task, cs : the task and its contact space.
    resolution : float, optional
        Grid cell as a fraction of U (default ``task.planning.resolution``).
    dirs : Directions, optional
        Candidate directions (default from ``task.planning.directions``); in 3 dof the
        partition's set is these followed by the witness directions of the force regions
        (:func:`pfplan.force_regions.witness_directions`) and their negations.
    """
    res = resolution if resolution is not None else task.planning.resolution
    dirs = dirs or candidate_directions(task.n, task.planning.directions)
    origin, cell, shape = measurement_grid(task, res)
    # contact bits first (``cs.labels`` of every cell centre, bit for bit, by :func:`grid_labels`); free
    # is decided per connected contact-free region (one FCL query each)
    label = grid_labels(cs, origin, cell, shape)
    nocontact = label == 0
    comp, ncomp = ndimage.label(nocontact)
    for c in range(1, ncomp + 1):
        first = np.argwhere(comp == c)[0]
        if not cs.oracle.colliding_many((origin + first * cell)[None])[0]:
            label[comp == c] = 1
    return partition_from_labels(task, cs, label, origin, cell, dirs)


def partition_from_labels(task: Task, cs: ContactSpace, label: np.ndarray, origin: np.ndarray, cell: np.ndarray,
                          dirs: Directions, goal_rule_of: Callable = goal_rule) -> Partition:
    """The PF-states of a grid of SP labels: its SPs (connected regions of one non-empty label)
    and their null and force states (the second half of :func:`build_partition`).

    Parameters
    ----------
    task, cs : the task and its contact space.
    label : the SP label bit mask of every grid cell, free bit included (0: no SP there,
        outside the uncertain contact subspace or not explored).
    origin, cell : (n,) centre of cell 0 and the cell size (dof units).
    dirs : the candidate directions before the force regions' witness directions.
    goal_rule_of : builds the goal rule, as :func:`pfplan.goals.goal_rule` (the default) does; six dofs
        give theirs (:func:`pfplan.on_demand.six_dof_goals.six_dof_goal_rule`).
    """
    shape = label.shape
    sp_grid = -np.ones(shape, dtype=int)
    sps: list[SP] = []
    for value in np.unique(label):
        if value == 0:
            continue
        comp, ncomp = ndimage.label(label == value)
        for c in range(1, ncomp + 1):
            mask = comp == c
            sp_grid[mask] = len(sps)
            hyps = tuple(cs.hypotheses_of(int(value)))
            sps.append(SP(index=len(sps), name=_letters(cs, hyps), label=int(value), hypotheses=hyps,
                          cells=int(mask.sum())))
    # order SPs by their first cell in grid order, for stable names
    values, first = np.unique(sp_grid.ravel(), return_index=True)
    keep = values >= 0
    order = values[keep][np.argsort(first[keep])]  # old SP indices, by their first cell
    remap = np.empty(len(sps), dtype=int)
    remap[order] = np.arange(len(sps))
    sps = [SP(index=k, name=sps[old].name, label=sps[old].label, hypotheses=sps[old].hypotheses,
              cells=sps[old].cells) for k, old in enumerate(order)]
    sp_grid = np.where(sp_grid >= 0, remap[np.maximum(sp_grid, 0)], -1)

    mu_angle = np.arctan(task.friction)
    u_phi = task.uncertainty.force_angle
    # under a turn (below six dofs) the regions are made of the exact friction cones' rays, not widened
    rays = exact_friction_cones(task)
    region_mu = 0.0 if rays else mu_angle
    # the cone of each contact hypothesis of each SP (the same for every SP with translations only)
    generators = {}
    for sp in sps:
        mask = sp_grid == sp.index
        q_sp = cell_centres(origin, cell, mask)
        lattice = CellLattice(origin, cell, mask) if any(task.rotational) else None
        generators[sp.index] = {h: (cs.friction_rays_over(h, q_sp, cell, task.friction, lattice) if rays else
                                    cs.normals_over(h, q_sp, cell, lattice)) for h in sp.hypotheses if h != 0}
    exact = shared_cones(list(generators.values()))
    dirs = dirs.extended(witness_directions(list(generators.values()), u_phi, region_mu))
    H = len(cs.hypotheses)
    n_dofs = task.n
    angles = np.full((H, len(dirs)), np.pi)
    memo = {}
    for h in range(1, H):
        g = cs.hypotheses[h].normals
        if exact:
            angles[h] = np.maximum(0.0, angle_to_cone(dirs.vectors, g) - mu_angle)
            memo[(g.shape, g.tobytes())] = angles[h] <= u_phi
        else:  # rotations: the cone at the surfaces' first samples (the SPs' own cones label)
            many = n_dofs > 3 and len(g) > n_dofs  # past 3 dof: NNLS per direction (see force_regions)
            angles[h] = np.maximum(0.0, (angle_to_cone(dirs.vectors, g) if many else
                                         angle_to_cone_all(dirs.vectors, g)) - mu_angle)
    is_goal = goal_rule_of(task, cs, sp_grid, origin, cell)

    states: list[PFState] = []
    force_labels: dict[int, np.ndarray] = {}
    null_of: dict[int, int] = {}
    contiguous = set()
    for sp in sps:
        null_of[sp.index] = len(states)
        states.append(PFState(index=len(states), name=(sp.name or "O") + "O", sp=sp.index, null_force=True,
                              hypotheses=sp.hypotheses, directions=np.zeros(0, int), goal=False))
        regions = force_regions(generators[sp.index], u_phi, region_mu, dirs, memo=memo, exact=exact)
        force_labels[sp.index] = regions.labels
        first = len(states)
        for value, comp_idx in regions.regions:
            hyps = tuple(cs.hypotheses_of(int(value)))
            goal = is_goal(sp.index, hyps)
            states.append(PFState(index=len(states), name=(sp.name or "O") + _force_name(cs, hyps), sp=sp.index,
                                  null_force=False, hypotheses=hyps, directions=comp_idx, goal=goal))
        contiguous |= {(first + i, first + j) for i, j in regions.contiguous}
    states = _unique_names(states)
    return Partition(task=task, cs=cs, dirs=dirs, origin=origin, cell=cell, sp_grid=sp_grid, label_grid=label,
                     sps=sps, states=states, force_labels=force_labels, null_of=null_of, angles=angles,
                     force_contiguous=frozenset(contiguous), generators=generators)


def _unique_names(states: list[PFState]) -> list[PFState]:
    return [PFState(index=s.index, name=name, sp=s.sp, null_force=s.null_force, hypotheses=s.hypotheses,
                    directions=s.directions, goal=s.goal)
            for s, name in zip(states, unique_names([s.name for s in states]))]
