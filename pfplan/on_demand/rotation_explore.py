"""Six-dof exploration of SP labels from the start (DESIGN.md §11), over rotation slices.

The measured configurations are the cells of the dense method's grid
(:func:`pfplan.partition_build.measurement_grid`, at a coarse ``planning.resolution``); only the cells reached
from the start region widened by U are labelled, wave by wave (the face neighbours of the cells of
non-empty label), by :class:`~pfplan.on_demand.rotation_slices.RotationSlices`. A label is a set of
hypotheses (their contact keys), numbered as met: no bit mask, so there is no limit on how many
hypotheses a task meets. A cell whose box meets no contact is free when its centre is (one FCL query),
else empty (no measurement can fall there). The SPs are the connected regions of one label.

This is the partition's first half (labels and SPs); :mod:`pfplan.on_demand.six_dof` merges the labels
(:mod:`pfplan.on_demand.merged_labels`) and builds the force states, CGraph and operators over them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from pfplan.on_demand.exploration import next_wave, start_cells
from pfplan.on_demand.rotation_slices import RotationSlices
from pfplan.oracle import ContactOracle

#: the label of a free cell whose box meets no contact
FREE_LABEL = frozenset()


@dataclass
class LabelGrid:
    """What the exploration labelled."""

    ids: np.ndarray  #: grid of label ids: -1 not labelled, 0 empty, k > 0 ``labels[k]``
    labels: list = field(default_factory=list)  #: id -> frozenset of hypothesis indices (id 0: None)
    waves: int = 0

    def sps(self) -> tuple[np.ndarray, int]:
        """The SP of every cell (-1: none) and how many SPs: connected regions (face neighbours) of one
        non-empty label id."""
        out = -np.ones(self.ids.shape, dtype=np.int64)
        count = 0
        for k in np.unique(self.ids):
            if k <= 0:
                continue
            comp, n = ndimage.label(self.ids == k)
            out[comp > 0] = comp[comp > 0] - 1 + count
            count += n
        return out, count


def explore(model: RotationSlices, oracle: ContactOracle, origin: np.ndarray, cell: np.ndarray, shape: tuple,
            max_cells: int | None = None) -> LabelGrid:
    """Label the cells reachable from the start, wave by wave (module docstring); stop after
    ``max_cells`` cells if given (the grid then holds what was labelled)."""
    ids = -np.ones(shape, dtype=np.int64)
    out = LabelGrid(ids=ids, labels=[None])
    number: dict = {}
    wave = np.unique(start_cells(model.task, origin, cell, shape), axis=0)
    done = 0
    while len(wave):
        if max_cells is not None and done >= max_cells:
            break
        out.waves += 1
        Q = origin + wave * cell
        hit = model.labels(Q)
        contact = hit.any(axis=1)
        free = np.zeros(len(Q), bool)
        if (~contact).any():
            free[~contact] = ~oracle.colliding_many(Q[~contact])
        lab = np.zeros(len(Q), dtype=np.int64)
        for i in np.flatnonzero(contact | free):
            key = frozenset(np.flatnonzero(hit[i]).tolist())
            if key not in number:
                number[key] = len(out.labels)
                out.labels.append(key)
            lab[i] = number[key]
        ids[tuple(wave.T)] = lab
        done += len(wave)
        wave = next_wave(ids, wave[lab != 0])
    return out
