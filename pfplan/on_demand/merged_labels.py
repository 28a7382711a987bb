"""Contact hypotheses a sensor can tell apart, from the feature-pair labels of rotation slices (DESIGN.md §3, §11).

The slices (:mod:`pfplan.on_demand.rotation_slices`) name every hypothesis by the feature pairs of its
contacts: one C-obstacle face ``(part, moving feature, environment feature)``, or two or three of them
meeting. In six dofs with ``U`` of millimetres and a degree, a box in a hole meets hundreds of such
formations (BENCHMARKS.md, "Six dofs: labels by rotation slices"), and which ones changes from cell to
cell, so the SPs are single cells. Most of those hypotheses are not told apart by any measurement: the
position sensor cannot say which corner of the peg is on the chamfer, and the force sensor reads a
wrench in the union of their cones. This module re-labels the explored grid with coarser hypotheses, at
one of four *levels* (each merges more than the last):

``pairs``
    As the slices name them (a contact is a feature pair; a formation the set of its contacts).
``vertices``
    Every contact written as its vertex contacts: a moving face or edge on an environment face is the
    set ``{(part, v, face)}`` of its vertices ``v`` on that face, a moving face on an environment edge or
    vertex the set ``{(part, face, w)}``; a formation is the union of its contacts' sets. A face flush on
    a face (a contact of its own at zero turn) is then one formation with the contacts of its corners
    (the suggestion of the six-dof section: contacts whose pieces coincide are one). Two edges that are
    parallel at zero turn (a degenerate edge-edge pair) are the contacts at their ends
    (:func:`vertex_contacts`).
``features``
    A contact named by the environment feature it touches, ``(part, environment feature)``: which corner,
    edge or face of the moving part touches is not part of the name; a formation is the set of
    environment features touched.
``parts``
    A contact named by the environment part it touches; a hypothesis is the set of parts touched
    (the level of a task's ``goal.contacts``).

A merged hypothesis is a frozenset of *merged contacts* (the names above); the label of a cell is the
set of the merged hypotheses of its feature-pair hypotheses. Merging can only join hypotheses, never
split one, so a label's merged set is the image of its feature-pair set (the property the tests check:
two feature-pair hypotheses are joined only when their merged names are equal).

Names beyond 26 surfaces (:func:`surface_name`): a letter, then, from the 27th surface on, the letter
followed by a number (``a``..``z``, ``a1``..``z1``, ``a2``, ...). A state name is its surfaces' names
run together, which stays readable and unambiguous because a number always ends a name: ``a1bc2`` is
``a1``, ``b``, ``c2``.
"""

from __future__ import annotations

import string
from dataclasses import dataclass

import numpy as np

from pfplan.features import MOVING, Feature, Polytope
from pfplan.on_demand.rotation_explore import LabelGrid

#: the merge levels, finest first
LEVELS = ("pairs", "vertices", "features", "parts")


def surface_name(i: int) -> str:
    """The name of surface ``i`` (0-based): ``a``..``z``, then ``a1``..``z1``, ``a2``, ...

    >>> [surface_name(i) for i in (0, 25, 26, 27, 52)]
    ['a', 'z', 'a1', 'b1', 'a2']
    """
    if i < 0:
        raise ValueError(f"surface index: {i}; must be >= 0")
    letter, lap = string.ascii_lowercase[i % 26], i // 26
    return letter if lap == 0 else f"{letter}{lap}"


def split_names(joined: str) -> list[str]:
    """The surface names of a run-together name (the inverse of ``"".join``, any case).

    >>> split_names("a1bc2")
    ['a1', 'b', 'c2']
    """
    out: list[str] = []
    for ch in joined:
        if ch.isdigit():
            if not out:
                raise ValueError(f"surface names: {joined!r}; a name starts with a letter")
            out[-1] += ch
        else:
            out.append(ch)
    return out


def _vertex_ids(poly: Polytope, f: Feature) -> tuple[int, ...]:
    if f.kind == "vertex":
        return (f.index,)
    return tuple(poly.edges[f.index]) if f.kind == "edge" else tuple(poly.faces[f.index])


#: two unit edge directions whose cross product is shorter than this are parallel (as
#: :meth:`pfplan.features.BasicContact.from_features` decides that an edge-edge pair does not cross)
PARALLEL = 1e-9


def _faces_at_edge(poly: Polytope, index: int) -> tuple[int, ...]:
    """The faces of ``poly`` that hold edge ``index`` (its two ends)."""
    a, b = poly.edges[index]
    return tuple(i for i, face in enumerate(poly.faces) if a in face and b in face)


def parallel_edges(key: tuple, moving: Polytope, env: list[Polytope]) -> bool:
    """Whether a contact key is an edge-edge pair whose edges are parallel at zero turn (the moving
    part's frame M aligned with the world): a degenerate contact, see :func:`vertex_contacts`."""
    part, f_mov, f_env = key
    if not f_mov.kind == f_env.kind == "edge":
        return False
    cross = np.cross(moving.edge_direction(f_mov.index), env[part].edge_direction(f_env.index))
    return bool(np.linalg.norm(cross) < PARALLEL)


def vertex_contacts(key: tuple, moving: Polytope, env: list[Polytope]) -> frozenset:
    """The vertex contacts (a frozenset of keys) of one feature-pair contact ``(part, moving, env)``
    (the ``vertices`` level of the module docstring).

    An edge-edge pair whose edges are parallel at zero turn (the peg's bottom edge along a chamfer's
    edge) is degenerate there: at zero turn the two edges touch along a segment, the pair's normal
    (perpendicular to both edges) is undefined, and on either side of zero it flips. It is written as
    the contacts at the ends of that segment: each end vertex of the moving edge on each environment
    face that holds the environment edge (vertex-face), and each end vertex of the environment edge on
    each moving face that holds the moving edge (face-vertex). Their normals span every reaction such
    a line contact can give (the environment edge's normal cone, and the moving edge's, negated); the
    union with the hypothesis's other contacts drops those already present.
    """
    part, f_mov, f_env = key
    if parallel_edges(key, moving, env):
        ends_mov, ends_env = moving.edges[f_mov.index], env[part].edges[f_env.index]
        on_env = {(part, Feature(MOVING, "vertex", v), Feature(part, "face", F))
                  for v in ends_mov for F in _faces_at_edge(env[part], f_env.index)}
        on_mov = {(part, Feature(MOVING, "face", G), Feature(part, "vertex", w))
                  for w in ends_env for G in _faces_at_edge(moving, f_mov.index)}
        return frozenset(on_env | on_mov)
    if f_env.kind == "face" and f_mov.kind != "vertex":
        return frozenset((part, Feature(MOVING, "vertex", v), f_env) for v in _vertex_ids(moving, f_mov))
    if f_mov.kind == "face" and f_env.kind != "vertex":
        return frozenset((part, f_mov, Feature(part, "vertex", w)) for w in _vertex_ids(env[part], f_env))
    return frozenset({key})


def merged_contacts(keys: tuple, level: str, moving: Polytope, env: list[Polytope]) -> frozenset:
    """The merged name (a frozenset of merged contacts) of one feature-pair hypothesis ``keys`` (its
    contact keys) at ``level``.

    Raises
    ------
    ValueError
        An unknown level.
    """
    if level == "pairs":
        return frozenset(keys)
    if level == "vertices":
        return frozenset().union(*(vertex_contacts(k, moving, env) for k in keys))
    if level == "features":
        return frozenset((k[0], k[2]) for k in keys)
    if level == "parts":
        return frozenset(k[0] for k in keys)
    raise ValueError(f"merge level: {level!r}; one of {', '.join(LEVELS)}")


@dataclass(frozen=True)
class MergedLabels:
    """An explored grid re-labelled with merged hypotheses."""

    level: str
    grid: LabelGrid  #: ids over the merged labels (``grid.labels[k]``: frozenset of merged hypothesis indices)
    hypotheses: tuple  #: merged hypothesis index -> its name (frozenset of merged contacts)
    of_pair: np.ndarray  #: (H,) feature-pair hypothesis index -> merged hypothesis index
    contacts: tuple  #: the merged contacts met, in order of first appearance

    def sizes(self) -> np.ndarray:
        """(SPs,) cells of each SP (connected regions of one merged label)."""
        sp, count = self.grid.sps()
        return np.bincount(sp[sp >= 0].ravel(), minlength=count) if count else np.zeros(0, int)


def merge(grid: LabelGrid, pair_keys: list, level: str, moving: Polytope, env: list[Polytope]) -> MergedLabels:
    """Re-label an explored grid (:func:`pfplan.on_demand.rotation_explore.explore`) at ``level``.

    Parameters
    ----------
    grid : the feature-pair labels (ids per cell; ``labels[k]`` a frozenset of hypothesis indices).
    pair_keys : per feature-pair hypothesis its contact keys (:attr:`RotationSlices.keys`).
    level : one of :data:`LEVELS`.
    moving, env : the moving part's polytope (frame M) and the environment parts' (world).
    """
    names: dict = {}
    of_pair = np.zeros(len(pair_keys), dtype=np.int64)
    for h, keys in enumerate(pair_keys):
        name = merged_contacts(keys, level, moving, env)
        of_pair[h] = names.setdefault(name, len(names))
    hypotheses = tuple(sorted(names, key=names.get))
    contacts: dict = {}
    for name in hypotheses:
        for c in sorted(name, key=repr):
            contacts.setdefault(c, len(contacts))
    number: dict = {}
    labels: list = [None]
    lut = np.zeros(len(grid.labels), dtype=np.int64)
    for k, lab in enumerate(grid.labels):
        if k == 0:
            continue
        new = frozenset(int(of_pair[h]) for h in lab)
        if new not in number:
            number[new] = len(labels)
            labels.append(new)
        lut[k] = number[new]
    ids = np.where(grid.ids > 0, lut[np.maximum(grid.ids, 0)], grid.ids)
    return MergedLabels(level=level, grid=LabelGrid(ids=ids, labels=labels, waves=grid.waves), hypotheses=hypotheses,
                        of_pair=of_pair, contacts=tuple(contacts))
