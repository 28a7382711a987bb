"""Check the box-pair decisions of the yes/no collision queries against FCL on a task's own queries.

    .venv/bin/python bench/box_check.py tasks/peg_hole_ry.yaml [more tasks]

Builds each task's contact space (as ``pfplan plan`` does) with every ``Scene.colliding_many``
call recorded, then asks FCL's ``collide`` at every recorded configuration and part, the way
main did before :mod:`pfplan.box_overlap` (every pair, in order, stopping at the first hit), and
compares. Prints per task the configurations asked, the FCL calls the decisions left and made,
and the number of configurations where the answers differ (it must be 0; the exit status is 1
otherwise).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pfplan.contact_sampling import build_contact_space  # noqa: E402
from pfplan.fcl_scene import Scene  # noqa: E402
from pfplan.spec import load_task  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tasks", nargs="+")
    args = ap.parse_args(argv)
    bad = 0
    for path in args.tasks:
        task = load_task(path)
        scene = Scene.from_task(task)
        calls = []
        plain = scene.colliding_many

        def recording(Q, part=None):
            out = plain(Q, part)
            calls.append((np.array(Q, dtype=float), part, out.copy()))
            return out

        scene.colliding_many = recording
        t0 = time.perf_counter()
        build_contact_space(task, oracle=scene)
        t1 = time.perf_counter()
        asked = sum(len(Q) for Q, _, _ in calls)
        differ = sum(int(np.count_nonzero(scene.colliding_by_fcl_alone(Q, part) != out)) for Q, part, out in calls)
        bad += differ
        print(f"{task.name}: {asked:,} configurations asked in {len(calls)} calls; {scene.decided:,} pair queries "
              f"decided without FCL, {scene.queries:,} FCL calls in all ({t1 - t0:.1f} s); "
              f"FCL alone at every configuration: {time.perf_counter() - t1:.1f} s; differing {differ}", flush=True)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
