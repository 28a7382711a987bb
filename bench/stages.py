"""Stage times of analysing and planning one task (seconds), for before/after comparisons.

    .venv/bin/python bench/stages.py tasks/block_corner_3d.yaml [--repeat 2]

Run it on two checkouts alternately (``git worktree add /tmp/before COMMIT`` and
``PYTHONPATH=/tmp/before``) to compare commits on the same machine and load.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("task")
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args(argv)
    from pfplan.pipeline import analyse, solve
    from pfplan.spec import load_task

    task = load_task(args.task)
    for _ in range(args.repeat):
        an = analyse(task)
        t0 = time.perf_counter()
        solve(an)
        times = dict(an.timings, solve=time.perf_counter() - t0)
        print(f"{task.name}: {len(an.partition.states)} states; "
              + ", ".join(f"{k} {v:.2f}" for k, v in times.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
