"""Record the executor's inputs in one simulated trial, for tests that replay them without Drake.

    .venv/bin/python tests/data/record_readings.py slot-015 damping 3 tests/data/readings/slot015_damping_3.json

The task is the named member of ``pfplan.families.family(1, 26, 6)``; the trial is trial ``K`` of
seed 1 (``pfplan.trials.draw_trial``), run as ``bench/families.py`` runs it. Every decision's
``(t, q_hat, f_hat)`` is written up to and including the one that ends the run, with the trial's
true environment offset (dof units) and the outcome as judged. Run it only to add a recording; say
in the commit which code recorded it.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    name, mode, trial, out = (argv or sys.argv[1:])[:4]
    trial = int(trial)
    import models.runner as runner
    from pfplan.executor import Executor
    from pfplan.families import family
    from pfplan.pipeline import analyse, solve
    from pfplan.run_operators import Operators
    from pfplan.spec import task_from_dict
    from pfplan.trials import draw_trial

    doc = next(d for d in family(1, 26, 6) if d["name"] == name)
    an = analyse(task_from_dict(doc))
    ops = Operators.from_solution(an, solve(an))
    readings = []

    class Recording(Executor):
        def decide(self, t, q_hat, f_hat):
            if self.outcome is None:
                readings.append([round(float(t), 6), *[float(f"{v:.9g}") for v in (*q_hat, *f_hat)]])
            return super().decide(t, q_hat, f_hat)

    runner.Executor = Recording
    draw = draw_trial(an.task, 1, trial)
    rec, _ = runner.run_one(an, ops, mode, draw)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    head = {"task": f"{name} of pfplan.families.family(1, 26, 6)", "mode": mode, "seed": 1, "trial": trial,
            "recorded_at": commit, "offset": draw.offset.tolist(), "success": rec["success"],
            "reason": rec["reason"], "columns": ["t", *[f"q{i}" for i in range(an.task.n)],
                                                 *[f"f{i}" for i in range(an.task.n)]]}
    rows = ",\n".join("  " + json.dumps(r) for r in readings)
    Path(out).write_text(json.dumps(head, indent=1)[:-2] + ',\n "readings": [\n' + rows + "\n ]\n}\n")
    print(f"{name} {mode} trial {trial}: {len(readings)} decisions, success {rec['success']} -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
