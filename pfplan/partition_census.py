"""An analysis's PF-states and CGraph by names that do not depend on lettering, for comparing two methods.

The dense and the on-demand method letter the C-surfaces by the mean of their samples (DESIGN.md §3), and
where two surfaces' means tie in the first dof (the turning block's flush face and corner contact on the
wall both lie at x = 0) the letters are decided by rounding; so two analyses are compared here by feature
pairs instead:

* a C-surface is named by its feature pair, ``part:moving-env`` (``floor:edge8-face4``);
* a hypothesis by the sorted names of its surfaces, or (``closure=True``) of every surface whose contact
  holds on all of its set (:func:`closures`): the contact formation its set is. Two hypotheses with the same
  set then share a name: the dense method keeps one hypothesis per pair and triple of surfaces that meet,
  several of them on one set (the block flush in the corner: every pair and triple at q = 0), the on-demand
  method one per set (:meth:`pfplan.on_demand.slices.SliceModel._merge`);
* an SP by its label (the sorted hypothesis names), a PF-state by its SP and its force label.

:func:`quotient` merges the states of one SP with one force label (one state per set), and
:func:`same_graph` tests two such graphs for isomorphism with the same SP label, force label and goal
on every node.
"""

from __future__ import annotations

import networkx as nx
import numpy as np

from pfplan.features import MOVING

#: a contact holds at a point of a hypothesis's set when its constraint is within this of 0 (m): above the
#: dense formations' FCL tolerance (1e-3 of the step: their corner points reach turns of 1e-5 rad there)
CLOSURE_TOL = 1e-6


def feature_name(surface) -> str:
    """A C-surface's feature pair, ``part:moving-env`` (as ``tests/test_rotation_partition.py`` names it)."""
    c = surface.contact
    return f"{surface.part_name}:{c.moving.kind}{c.moving.index}-{c.env.kind}{c.env.index}"


def flush_rows(oracle, surface) -> list:
    """A surface's contact and, when its side opposite the face is an edge or a face, that contact at each of
    the side's vertices (a flush contact holds where all of them do: as ``SliceModel._vertex_rows`` reads it;
    kept apart so that this module runs against another branch's package, ``bench/on_demand_vs_dense.py``)."""
    from dataclasses import replace

    bc = surface.contact
    if bc.kind == "face-env":
        poly, feat, field = oracle.polytope(MOVING), bc.moving, "p_M"
    elif bc.kind == "face-moving":
        poly, feat, field = oracle.polytope(surface.part), bc.env, "p_E"
    else:
        return [bc]
    if feat.kind == "vertex":
        return [bc]
    ids = poly.edges[feat.index] if feat.kind == "edge" else poly.faces[feat.index]
    return [bc] + [replace(bc, **{field: poly.vertices[i]}) for i in ids]


def closures(cs, tol: float = CLOSURE_TOL) -> list[tuple[int, ...]]:
    """Per hypothesis of a contact space: the surfaces whose contact holds (``|g| <= tol``, m; a flush
    contact at each vertex of its edge or face) at every one of its points, its own included."""
    rows = [flush_rows(cs.oracle, s) for s in cs.surfaces]
    out = []
    for h in cs.hypotheses:
        if h.is_free or not len(h.points):
            out.append(tuple(h.surfaces))
            continue
        out.append(tuple(i for i in range(len(cs.surfaces)) if i in h.surfaces
                         or max(float(np.max(np.abs(c.g_many(h.points)))) for c in rows[i]) <= tol))
    return out


def summary(an, closure: bool = False) -> dict:
    """An analysis (:class:`pfplan.pipeline.Analysis`) by feature-pair names, as JSON-able data: the letters
    (letter -> feature pair), the hypothesis names, the SP labels, per state name its SP, SP label, force
    label (``null`` for the null state) and goal, and the CGraph edges."""
    cs, part = an.cs, an.partition
    keys = [feature_name(s) for s in cs.surfaces]
    members = closures(cs) if closure else [h.surfaces for h in cs.hypotheses]
    hyp = ["free" if h.is_free else "+".join(sorted(keys[i] for i in m)) for h, m in zip(cs.hypotheses, members)]
    sp_label = {sp.index: sorted({hyp[h] for h in sp.hypotheses}) for sp in part.sps}
    states = {}
    for s in part.states:
        force = "null" if s.null_force else "|".join(sorted({hyp[h] for h in s.hypotheses}))
        states[s.name] = {"sp": int(s.sp), "label": "&".join(sp_label[s.sp]), "force": force, "goal": bool(s.goal)}
    return {"method": an.method, "closure": closure, "letters": {s.letter: keys[i] for i, s in enumerate(cs.surfaces)},
            "hypotheses": sorted(set(hyp)), "sps": [sp_label[sp.index] for sp in part.sps], "states": states,
            "edges": [sorted(e) for e in an.cgraph.edges()]}


def quotient(sm: dict) -> nx.Graph:
    """The CGraph of a :func:`summary` with the states of one SP and one force label as one node (attributes
    ``label``, ``force``, ``goal``: goal when all its states are), and the edges between different nodes."""
    node = {name: (st["sp"], st["force"]) for name, st in sm["states"].items()}
    g = nx.Graph()
    for name, st in sm["states"].items():
        key = node[name]
        if key in g:
            g.nodes[key]["goal"] = g.nodes[key]["goal"] and st["goal"]
        else:
            g.add_node(key, label=st["label"], force=st["force"], goal=st["goal"])
    g.add_edges_from((node[x], node[y]) for x, y in sm["edges"] if node[x] != node[y])
    return g


def same_graph(ga: nx.Graph, gb: nx.Graph) -> bool:
    """Whether two :func:`quotient` graphs are isomorphic with the same SP label, force label and goal on
    every node."""
    def match(x, y):
        return (x["label"], x["force"], x["goal"]) == (y["label"], y["force"], y["goal"])

    return nx.is_isomorphic(ga, gb, node_match=match)
