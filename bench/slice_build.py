"""CPU time of building rotation slices (six dofs), and a digest of what they hold.

    PYTHONPATH=. .venv/bin/python bench/slice_build.py TASK.yaml [--slices N] [--repeat R]

Plans nothing: the task's analysis comes from the cache (:func:`pfplan.cache.analyse_cached`, under a key
without the code's version, so commits being compared read the same entry; planned and cached on first use;
only its lattice, polytopes and slice keys are used), and the lattice slices its exploration built are built again, in the same order, by a
fresh :class:`pfplan.on_demand.rotation_slices.RotationSlices` of the same task and lattice
(``--slices N``: the first N of them). Prints the CPU time (``time.process_time``, best of ``--repeat``), per
slice, and a SHA-256 over every slice's arrays and the hypotheses' and contacts' keys in the order they
were met: two commits that print the same digest built bit-identical slices.
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import sys
import time
from pathlib import Path

import numpy as np

try:
    import pfplan  # noqa: F401  (the checkout on PYTHONPATH, when one is given)
except ImportError:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def fresh(slices):
    """A copy of ``slices`` with nothing built: the same task, polytopes and lattice."""
    out = copy.copy(slices)
    out.slices, out.keys, out.index, out.contacts, out.slices_built = {}, [], {}, {}, 0
    out.__dict__.pop("_pieces", None)
    return out


def digest(slices) -> str:
    h = hashlib.sha256()
    for k, s in slices.slices.items():
        h.update(repr(k).encode())
        for a in (s.rotation, s.hyp, s.axes, s.lo, s.hi, s.box_lo, s.box_hi, *s.pieces):
            h.update(np.ascontiguousarray(a).tobytes())
    h.update(repr(slices.keys).encode())
    h.update(repr(sorted(slices.contacts, key=repr)).encode())
    return h.hexdigest()[:16]


def main(argv=None) -> int:
    import pfplan.cache as cache
    from pfplan.spec import load_task

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("task")
    ap.add_argument("--slices", type=int, default=None)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args(argv)
    task = load_task(args.task)
    cache.code_version = lambda: "bench/slice_build.py"  # one entry for every commit (module docstring)
    an, _ = cache.analyse_cached(task)
    built = an.cs.slices
    keys = list(built.slices)[:args.slices]
    best, out = np.inf, None
    for _ in range(args.repeat):
        s = fresh(built)
        c0 = time.process_time()
        for k in keys:
            s.slice(k)
        best = min(best, time.process_time() - c0)
        out = s
    print(f"{Path(args.task).stem}: {len(keys)} slices in {best:.2f} s CPU ({1e3 * best / len(keys):.1f} ms a slice, "
          f"best of {args.repeat}); {len(out.keys)} hypotheses, {len(out.contacts)} contacts; digest {digest(out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
