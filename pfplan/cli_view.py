"""The ``view`` verb (DESIGN.md §10): the sampled C-space coloured by SP, in Meshcat.

It prints a table of the SPs, draws them with :func:`models.view.show_cspace`, and saves
the page (``--html``) or serves it live until Ctrl-C. Drake is imported inside the verb,
so this module imports without pydrake.
"""

from __future__ import annotations

import time
from typing import Callable

from pfplan.cli import analysis_for
from pfplan.errors import DependencyError
from pfplan.outputs import atomic_write, guard_output
from pfplan.pipeline import check_supported
from pfplan.spec import load_task


def _serve_forever() -> None:
    while True:
        time.sleep(1.0)


def view(args, wait: Callable[[], None] | None = None) -> int:
    """``pfplan view TASK [--html out.html]``: draw the C-space; save it or serve it live.

    Parameters
    ----------
    args : namespace with ``task`` (path of the task file) and ``html`` (path or ``None``).
    wait : called after drawing when no ``--html`` is given, to keep the server alive;
        the default sleeps until Ctrl-C.

    Returns
    -------
    The exit code, 0.

    Raises
    ------
    DependencyError
        Drake is not installed.
    TaskError
        The task file is invalid or has more than 3 dof.
    PlanFileError
        ``--html`` names an existing non-HTML file or a missing folder.
    """
    try:
        from pydrake.geometry import Meshcat, MeshcatParams

        from models.recording import quiet_meshcat
        from models.view import picture_of, show_cspace, summary_table
    except ImportError as exc:
        raise DependencyError(f"view needs the Drake side (models/): {exc}") from None

    out = (guard_output(args.html, "html", "--html", (args.task,), getattr(args, "force", False))
           if args.html else None)
    task = load_task(args.task)
    picture_of(task)  # refuses > 3 dof before the analysis
    check_supported(task)
    an = analysis_for(args, task)
    print(summary_table(an))
    meshcat = quiet_meshcat() if out is not None else Meshcat(MeshcatParams(host="localhost", port=0))
    show_cspace(an, meshcat)
    if out is not None:
        atomic_write(out, meshcat.StaticHtml())
        print(f"page written to {out}")
        return 0
    print(f"Meshcat: {meshcat.web_url()}  (Ctrl-C to stop)")
    try:
        (wait or _serve_forever)()
    except KeyboardInterrupt:
        print("stopped")
    return 0
