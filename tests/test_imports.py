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
