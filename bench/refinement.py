"""Refinement of a task's partition (issue 8): the analysis at several resolutions, and what differs
between each resolution and the next, in the census of tests/test_rotation_partition.py (states by
the feature pairs of their SP and force labels; letters are not stable across resolutions).

    .venv/bin/python bench/refinement.py tests/data/rotation/block_corner_rz.yaml 0.5 0.25 0.125

Prints, per resolution, the PF-states, CGraph edges, SPs, hypotheses and CPU time; per pair, whether
the partitions are the same (isomorphic CGraphs with the same state attributes), the hypotheses found
at one resolution only, the SP labels whose counts differ, and the census rows that differ. Analyses go
through the analysis cache ($PFPLAN_CACHE). Deterministic: no random draw.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_rotation_partition import _feature, census, same_partition  # noqa: E402

from pfplan.cache import analyse_cached  # noqa: E402
from pfplan.spec import load_task  # noqa: E402


def hypothesis_names(an) -> list[str]:
    keys = [_feature(s) for s in an.cs.surfaces]
    return ["free" if h.is_free else "+".join(sorted(keys[i] for i in h.surfaces)) for h in an.cs.hypotheses]


def sp_labels(an) -> Counter:
    names = hypothesis_names(an)
    return Counter(tuple(sorted(names[h] for h in sp.hypotheses)) for sp in an.partition.sps)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("task")
    ap.add_argument("resolutions", type=float, nargs="+")
    args = ap.parse_args(argv)
    task = load_task(args.task)
    analyses = []
    for r in args.resolutions:
        t0 = time.process_time()
        an = analyse_cached(task, r)[0]
        print(f"resolution {r}: {len(an.partition.states)} PF-states, {an.cgraph.number_of_edges()} CGraph edges, "
              f"{len(an.partition.sps)} SPs, {len(an.cs.hypotheses)} hypotheses, {time.process_time() - t0:.0f} s CPU",
              flush=True)
        analyses.append(an)
    for (ra, a), (rb, b) in zip(zip(args.resolutions, analyses), zip(args.resolutions[1:], analyses[1:])):
        print(f"--- {ra} -> {rb}: same partition: {same_partition(a, b)}")
        ha, hb = set(hypothesis_names(a)), set(hypothesis_names(b))
        print(f"hypotheses only at {ra}: {sorted(ha - hb)}; only at {rb}: {sorted(hb - ha)}")
        sa, sb = sp_labels(a), sp_labels(b)
        for label in sorted(set(sa) | set(sb), key=str):
            if sa[label] != sb[label]:
                print(f"SPs {sa[label]} -> {sb[label]}: {' '.join(label)}")
        ca, cb = census(a), census(b)
        rows = [k for k in set(ca) | set(cb) if ca[k] != cb[k]]
        print(f"census rows that differ: {len(rows)}; PF-states in them {sum(ca[k] for k in rows)} -> "
              f"{sum(cb[k] for k in rows)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
