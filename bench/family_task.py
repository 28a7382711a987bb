"""Write one member of a generated task family to a YAML task file, to run it from the command line.

    .venv/bin/python bench/family_task.py slot-015 --slots 26 --corners 6 --seed 1 -o /tmp/slot-015.yaml
    .venv/bin/pfplan simulate /tmp/slot-015.yaml --mode damping --trials 60 --seed 1
    .venv/bin/python bench/family_task.py peg-rz-004 --rz 8 --ry 4 --seed 1 -o /tmp/peg-rz-004.yaml

The task is ``pfplan.families.family(seed, slots, corners)``'s member of that name (as
``bench/families.py`` builds and runs it), or, for a name ``peg-rz-...`` or ``peg-ry-...``,
``pfplan.rotating_families.rotating_family(seed, rz, ry)``'s (as ``bench/rotating_families.py``
does); the file is checked to parse back to the same task.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def document_yaml(doc: dict) -> str:
    """A generated task document as the text of a task file, checked to parse back to the same task
    (``ValueError`` if not)."""
    import yaml

    from pfplan.spec import task_from_dict
    from pfplan.task_yaml import parse_yaml

    text = yaml.safe_dump(doc, sort_keys=False)
    if task_from_dict(parse_yaml(text)) != task_from_dict(doc):
        raise ValueError(f"{doc['name']}: the YAML does not parse back to the same task")
    return text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("name", help="the task's name in the family, e.g. slot-015 or corner-004")
    ap.add_argument("--slots", type=int, default=26, help="generated slot tasks (default 26)")
    ap.add_argument("--corners", type=int, default=6, help="generated slanted-corner tasks (default 6)")
    ap.add_argument("--rz", type=int, default=8, help="generated x-y-rz members (default 8)")
    ap.add_argument("--ry", type=int, default=4, help="generated x-z-ry members (default 4)")
    ap.add_argument("--seed", type=int, default=1, help="family seed (default 1)")
    ap.add_argument("-o", "--output", required=True, help="the YAML file to write")
    args = ap.parse_args(argv)

    from pfplan.families import family
    from pfplan.rotating_families import rotating_family

    if args.name.startswith("peg-"):
        docs = {d["name"]: d for d in rotating_family(args.seed, args.rz, args.ry)}
        source = f"rotating_family({args.seed}, {args.rz}, {args.ry})"
    else:
        docs = {d["name"]: d for d in family(args.seed, args.slots, args.corners)}
        source = f"family({args.seed}, {args.slots}, {args.corners})"
    if args.name not in docs:
        print(f"name: {args.name!r} is not in {source}; expected one of {', '.join(docs)}", file=sys.stderr)
        return 2
    doc = docs[args.name]
    try:
        text = document_yaml(doc)
    except ValueError as exc:
        print(exc, file=sys.stderr)
        return 1
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    Path(args.output).write_text(text)
    print(f"{args.name}: {doc['summary']} -> {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
