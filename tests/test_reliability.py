"""Issue 12, items 3-6: progress, warnings for silent bad plans, YAML numbers and duplicate keys, exit codes."""

from __future__ import annotations

import io
import subprocess
import sys

import numpy as np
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


def test_a_workspace_warning_gives_a_turn_in_degrees_and_a_translation_in_mm():
    from pfplan.diagnostics import _amount

    assert _amount("rz", np.radians(1.5)) == "1.50°"
    assert _amount("ry", 0.0175) == "1.00°"
    assert _amount("x", 0.00061) == "0.61 mm"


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
    proc.stdout.close()  # the reader goes away before the first line: every write then fails, as after head -1
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141
    assert "Traceback" not in err and "internal error" not in err and "Exception ignored" not in err, err


# ----------------------------------------------------------------- 10. help, recording, live view


def test_every_flag_has_help_and_shows_its_default():
    from pfplan.cli import _parser

    p = _parser()
    sub = next(a for a in p._actions if a.__class__.__name__ == "_SubParsersAction")
    for verb, vp in sub.choices.items():
        for action in vp._actions:
            if action.dest == "help":
                continue
            assert action.help, (verb, action.dest)
        text = " ".join(vp.format_help().split())
        for action in vp._actions:
            if action.option_strings and action.dest != "help" and action.default not in (None, False):
                assert "default" in vp._get_formatter()._get_help_string(action), (verb, action.dest)
        assert "TASK.yaml" in text
    sim = " ".join(sub.choices["simulate"].format_help().split())
    for shown in ("--trials N number of trials (>= 1) (default: 1)", "(default: damping)", "(default: 0)"):
        assert shown in sim, shown


def test_record_a_chosen_trial_without_a_meshcat_server_line(tmp_path, capfd):
    pytest.importorskip("pydrake")
    html = tmp_path / "r.html"
    assert main(["simulate", PEG, "--trials", "2", "--record", str(html), "--record-trial", "1", "--quiet"]) == 0
    out, err = capfd.readouterr()
    assert "replay of trial 1" in out and "listening" not in (out + err).lower()
    assert html.read_text()[:200].lower().count("<html") == 1


def test_record_the_first_failure(tmp_path, capsys, monkeypatch):
    pytest.importorskip("pydrake")
    import models.campaign

    real = models.campaign.run_one
    recorded = []

    def fail_trial_one(an, ops, mode, draw, meshcat=None, record=None, realtime=False):
        rec, log = real(an, ops, mode, draw, meshcat=meshcat, record=record, realtime=realtime)
        if draw.index == 1:
            rec = dict(rec, success=False, reason="jam")
        if record is not None:
            recorded.append(draw.index)
        return rec, log

    monkeypatch.setattr(models.campaign, "run_one", fail_trial_one)
    html = tmp_path / "r.html"
    assert main(["simulate", PEG, "--trials", "3", "--record", str(html), "--record-trial", "first-failure",
                 "--quiet"]) == 0
    assert recorded == [1] and "replay of trial 1" in capsys.readouterr().out and html.exists()


def test_meshcat_keeps_serving_until_ctrl_c_on_a_terminal(monkeypatch, capsys):
    pytest.importorskip("pydrake")
    import time

    import pfplan.cli_simulate

    monkeypatch.setattr(pfplan.cli_simulate, "_interactive", lambda: True)
    monkeypatch.setattr(pfplan.cli_simulate, "_wait_for_viewer", lambda meshcat, seconds=30.0: None)
    sleeps = []

    def sleep(s):
        sleeps.append(s)
        if len(sleeps) >= 3:
            raise KeyboardInterrupt

    import models.campaign

    monkeypatch.setattr(models.campaign, "run_campaign", _fake_campaign)
    monkeypatch.setattr(time, "sleep", sleep)
    assert main(["simulate", PEG, "--meshcat"]) == 0
    out = capsys.readouterr().out
    assert "Meshcat: http://" in out and "until Ctrl-C" in out and len(sleeps) == 3


def _fake_campaign(an, ops, mode, trials, seed, **kw):
    from pfplan.trials import summarise

    rec = {"trial": 0, "success": True, "reason": None, "time": 1.0, "peak_force": 1.0, "replans": 0,
           "sim_time": 1.0, "wall_time": 1.0}
    return summarise(an.task, mode, seed, [rec])
