"""The planner core never needs Drake (DESIGN.md §1)."""

from __future__ import annotations

import subprocess
import sys

CODE = """
import sys, importlib, pkgutil
sys.modules['pydrake'] = None
import pfplan
for m in pkgutil.iter_modules(pfplan.__path__):
    importlib.import_module('pfplan.' + m.name)
from pfplan.pipeline import analyse, solve
from pfplan.spec import load_task
an = analyse(load_task('tasks/block_corner_2d.yaml'))
solve(an, 'aO')
assert not any(k.startswith('pydrake') and sys.modules[k] is not None for k in sys.modules)
print('ok')
"""


def test_pfplan_imports_and_plans_with_pydrake_blocked():
    from conftest import ROOT

    r = subprocess.run([sys.executable, "-c", CODE], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "ok"


def test_the_drake_verbs_say_what_is_missing_without_pydrake():
    from conftest import ROOT

    code = ("import sys; sys.modules['pydrake'] = None\nfrom pfplan.cli import main\n"
            "sys.exit(main(sys.argv[1:]))")
    for verb in ("simulate", "compare", "view"):
        r = subprocess.run([sys.executable, "-c", code, verb, "tasks/block_corner_2d.yaml"], cwd=ROOT,
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 4, r.stderr
        assert r.stderr.startswith(f"pfplan {verb}: error: {verb} needs the Drake side (models/)")
        assert len(r.stderr.strip().splitlines()) == 1
