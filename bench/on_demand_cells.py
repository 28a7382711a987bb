"""Cell by cell, the basic contacts in each SP label: the dense method against the on-demand one.

For one task, both analyses; for every grid cell that has an SP in both, the set of basic contacts
(feature pairs: environment part, moving feature, environment feature) of the label's hypotheses,
plus ``free``; how many cells agree, the kinds of difference (contacts only in the dense label,
only in the on-demand one), and how far the differing cells lie from a dense SP boundary (chessboard
distance in cells). It separates the SP labels (which contacts a box meets) from the formations.
No random draw.

    PYTHONPATH=. .venv/bin/python bench/on_demand_cells.py tests/data/rotation/block_corner_rz.yaml
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections import Counter

import numpy as np
from scipy import ndimage


def contact_sets(an) -> list[frozenset]:
    """Per SP of an analysis: the feature pairs of its label's hypotheses (and ``free``)."""
    cs, part = an.cs, an.partition
    key = [(s.part, s.contact.moving, s.contact.env) for s in cs.surfaces]
    out = []
    for sp in part.sps:
        ks = set()
        for h in sp.hypotheses:
            ks |= {key[i] for i in cs.hypotheses[h].surfaces}
            if cs.hypotheses[h].is_free:
                ks.add("free")
        out.append(frozenset(ks))
    return out


def main(argv=None) -> int:
    from pfplan.pipeline import analyse
    from pfplan.spec import load_task

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("task")
    args = ap.parse_args(argv)
    task = load_task(args.task)
    dense = analyse(dataclasses.replace(task, planning=dataclasses.replace(task.planning, method="dense")))
    mine = analyse(dataclasses.replace(task, planning=dataclasses.replace(task.planning, method="on-demand")))
    kd, ko = contact_sets(dense), contact_sets(mine)
    gd, go = dense.partition.sp_grid, mine.partition.sp_grid
    both = (gd >= 0) & (go >= 0)
    same = np.zeros(gd.shape, bool)
    kinds = Counter()
    for i in map(tuple, np.argwhere(both)):
        a, b = kd[gd[i]], ko[go[i]]
        if a == b:
            same[i] = True
        else:
            kinds[(len(a - b), len(b - a))] += 1
    edge = np.zeros(gd.shape, bool)
    for ax in range(gd.ndim):
        d = np.diff(gd, axis=ax) != 0
        lo, hi = [slice(None)] * gd.ndim, [slice(None)] * gd.ndim
        lo[ax], hi[ax] = slice(0, -1), slice(1, None)
        edge[tuple(lo)] |= d
        edge[tuple(hi)] |= d
    dist = ndimage.distance_transform_cdt(~edge, metric="chessboard")
    print(f"cells with an SP: dense {int((gd >= 0).sum()):,}, on-demand {int((go >= 0).sum()):,}, both {int(both.sum()):,}; "
          f"the same contacts in {int(same.sum()):,} ({same.sum() / max(1, both.sum()):.1%})")
    print("differences (contacts only dense, only on-demand): cells:", kinds.most_common(8))
    print("differing cells by distance (cells) to a dense SP boundary:", Counter(dist[both & ~same].tolist()).most_common(6))
    return 0


if __name__ == "__main__":
    sys.exit(main())
