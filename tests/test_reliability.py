"""Issue 12, items 3-6: progress, warnings for silent bad plans, YAML numbers and duplicate keys, exit codes."""

from __future__ import annotations

import io
import subprocess
import sys

import pytest
import yaml

from conftest import ROOT
from pfplan.cli import main

CORNER = str(ROOT / "tasks" / "block_corner_2d.yaml")
PEG = str(ROOT / "tasks" / "peg_hole_2d.yaml")


def _exit(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


# ----------------------------------------------------------------- 3. progress


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_is_shown_on_a_terminal_only_and_never_with_quiet(monkeypatch, capsys):
    assert main(["plan", CORNER, "--no-cache"]) == 0
    assert capsys.readouterr().err == ""  # stderr is not a terminal here
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    assert main(["plan", CORNER, "--no-cache"]) == 0
    shown = term.getvalue()
    for stage in ("contact space", "partition", "operators"):
        assert stage in shown
    term2 = _Terminal()
    monkeypatch.setattr(sys, "stderr", term2)
    assert main(["plan", CORNER, "--no-cache", "--quiet"]) == 0
    assert term2.getvalue() == ""


# ----------------------------------------------------------------- 4. warnings


def _peg(tmp_path, **edit):
    d = yaml.safe_load(open(PEG))
    d.update(edit)
    p = tmp_path / "peg.yaml"
    p.write_text(yaml.safe_dump(d))
    return str(p)


def test_a_goal_surface_within_u_of_the_workspace_is_warned_about(tmp_path, capsys):
    near = _peg(tmp_path, workspace={"x": [-0.035, 0.004], "y": [-0.0105, 0.012]})
    assert main(["plan", near]) == 0
    err = capsys.readouterr().err
    assert "warning: goal surface" in err and "(bottom)" in err and "y = -0.0105" in err, err
    for task in sorted((ROOT / "tasks").glob("*_2d.yaml")):
        assert main(["plan", str(task)]) == 0
        assert "warning" not in capsys.readouterr().err, task


def test_a_coarse_resolution_names_the_lost_surface_and_a_resolution_that_resolves_it(capsys):
    import re

    assert main(["plan", PEG, "--resolution", "0.3"]) == 3
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "'bottom'" in err and "loses" in err, err
    suggested = re.search(r"--resolution ([0-9.]+)", err).group(1)
    assert float(suggested) < 0.3
    assert main(["plan", PEG, "--resolution", suggested]) == 0


# ----------------------------------------------------------------- 5. YAML


def _corner_text(**replace) -> str:
    text = open(CORNER).read()
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new)
    return text


def test_numbers_in_every_notation(tmp_path, capsys):
    from pfplan.spec import load_task

    base = load_task(CORNER)
    u = base.uncertainty.position
    text = open(CORNER).read()
    p = tmp_path / "t.yaml"
    exp = [f"{x:.0e}".replace("e-0", "e-") for x in u]  # e.g. 3e-3: no dot, YAML 1.1 reads a string
    new = yaml.safe_load(text)
    new["uncertainty"]["position"] = "@@"
    new["friction"] = "@F@"
    out = yaml.safe_dump(new).replace("'@@'", "[" + ", ".join(exp) + "]").replace("'@F@'", ".5")
    p.write_text(out)
    t = load_task(p)
    assert t.uncertainty.position == pytest.approx(tuple(float(e) for e in exp)) and t.friction == 0.5
    assert main(["check", str(p)]) == 0


def test_a_repeated_key_is_refused_in_one_line_with_key_and_line(tmp_path, capsys):
    assert "planning" not in open(CORNER).read()
    text = open(CORNER).read().rstrip("\n") + "\nplanning:\n  resolution: 0.25\n  resolution: 0.5\n"
    p = tmp_path / "dup.yaml"
    p.write_text(text)
    assert main(["check", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    line = len(text.rstrip("\n").splitlines())
    assert len(err.splitlines()) == 1 and "'resolution' is repeated" in err and f"line {line}:" in err, err
    assert f"first at line {line - 1}" in err


# ----------------------------------------------------------------- 6. exit codes


@pytest.mark.parametrize("argv", [
    ["simulate", CORNER, "--trials", "0"],
    ["simulate", CORNER, "--seed", "-5"],
    ["plan", CORNER, "--seed", "-5"],
    ["plan", CORNER, "--resolution", "0"],
    ["plan", CORNER, "--resolution", "nan"],
    ["simulate", CORNER, "--push", "-1"],
    ["simulate", CORNER, "--record-trial", "x"],
    ["compare", CORNER, "--modes", "damping,magic"],
    ["compare", CORNER, "--modes", ","],
    ["compare", CORNER, "--trials", "0"],
    ["plan", str(ROOT / "tasks" / "missing.yaml")],
    ["simulate", CORNER, "--plan", str(ROOT / "tasks" / "missing.json")],
])
def test_bad_input_exits_2_in_one_line(argv, capsys):
    assert _exit(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "error" in err and "Traceback" not in err, err


def test_an_internal_error_exits_70_and_asks_for_a_report(monkeypatch, capsys):
    import pfplan.report

    def broken(*a, **k):
        raise ValueError("a bug")

    monkeypatch.setattr(pfplan.report, "describe_partition", broken)
    assert main(["plan", CORNER]) == 70
    err = capsys.readouterr().err
    assert "internal error" in err and "ValueError: a bug" in err and "report" in err


def test_a_closed_pipe_is_quiet(tmp_path):
    """``pfplan plan ... | head -1``: no traceback, no "internal error", exit 141 like a SIGPIPE'd tool."""
    script = "import sys; from pfplan.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.Popen([sys.executable, "-c", script, "plan", PEG, "--no-cache"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.readline()
    proc.stdout.close()  # the reader goes away after one line
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141
    assert "Traceback" not in err and "internal error" not in err and "Exception ignored" not in err, err
