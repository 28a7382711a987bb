"""Two runs of a family bench paired trial by trial: won, lost and McNemar's exact p.

    .venv/bin/python bench/pair_family_runs.py BASE.json NEW.json [--modes damping stiffness]

BASE and NEW are ``--json`` outputs of ``bench/rotating_families.py``, ``bench/families.py`` or
``bench/six_dof_families.py`` with the same seed and trials (trial k of both has the same draw). Printed: per member and mode the successes of
each and the trials only one of them succeeded in (``won`` by NEW, ``lost``, with NEW's failure reason),
then per mode and over the modes the totals with McNemar's exact two-sided p (:func:`pfplan.stats.mcnemar_exact`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pfplan.stats import mcnemar_exact  # noqa: E402


def outcomes(member: dict, mode: str) -> tuple[list[bool], dict[int, str]]:
    """Per trial, success; and the failed trials' reasons."""
    m = member["modes"][mode]
    if "failed_trials" in m:  # bench/families.py, bench/rotating_families.py: [trial, reason, states]
        failed = {int(k): reason for k, reason, *_ in m["failed_trials"]}
    else:  # bench/six_dof_families.py: {"trial", "reason", ...}
        failed = {int(f["trial"]): f["reason"] for f in m["failed"]}
    return [k not in failed for k in range(m["trials"])], failed


def members(doc: dict) -> dict:
    """The planned members of a run by name (``tasks`` of the 2-dof and rotating benches, ``members`` of the six-dof one)."""
    return {t["name"]: t for t in doc.get("tasks", doc.get("members", [])) if t.get("modes")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("base", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--modes", nargs="+", default=["damping", "stiffness"])
    args = ap.parse_args(argv)
    base, new = (members(json.loads(path.read_text())) for path in (args.base, args.new))
    names = [n for n in new if n in base]
    every_a, every_b = [], []
    for mode in args.modes:
        mode_a, mode_b = [], []
        for n in names:
            if mode not in base[n]["modes"] or mode not in new[n]["modes"]:
                continue
            a, _ = outcomes(base[n], mode)
            b, why = outcomes(new[n], mode)
            mode_a += a
            mode_b += b
            won = [k for k in range(len(a)) if b[k] and not a[k]]
            lost = [f"{k} ({why[k]})" for k in range(len(a)) if a[k] and not b[k]]
            print(f"{n:12s} {mode:9s} {sum(a):2d} -> {sum(b):2d}  won {won}  lost {lost}")
        won = sum(y and not x for x, y in zip(mode_a, mode_b))
        lost = sum(x and not y for x, y in zip(mode_a, mode_b))
        print(f"{mode}: {sum(mode_a)}/{len(mode_a)} -> {sum(mode_b)}/{len(mode_b)}, won {won}, lost {lost}, "
              f"McNemar exact p = {mcnemar_exact(mode_a, mode_b):.3g}")
        every_a += mode_a
        every_b += mode_b
    won = sum(y and not x for x, y in zip(every_a, every_b))
    lost = sum(x and not y for x, y in zip(every_a, every_b))
    print(f"all modes: {sum(every_a)}/{len(every_a)} -> {sum(every_b)}/{len(every_b)}, won {won}, lost {lost}, "
          f"McNemar exact p = {mcnemar_exact(every_a, every_b):.3g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
