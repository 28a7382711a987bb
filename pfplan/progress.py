"""Progress on stderr for the long steps of the command line (tqdm).

Shown only when stderr is a terminal and ``--quiet`` is not given; nothing is printed
otherwise, so pipes and logs stay clean.
"""

from __future__ import annotations

import sys


def enabled(quiet: bool = False) -> bool:
    """Whether progress is shown: not ``quiet`` and stderr is a terminal."""
    if quiet:
        return False
    try:
        return sys.stderr is not None and sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


class StageBar:
    """A bar over named stages: call it with each stage's name as it starts, ``"done"`` at the end.

    Used as the ``on_stage`` callback of :func:`pfplan.pipeline.analyse`.
    """

    def __init__(self, title: str, stages: tuple[str, ...], quiet: bool = False):
        self._stages = stages
        self._bar = None
        if enabled(quiet):
            from tqdm import tqdm

            self._bar = tqdm(total=len(stages), desc=title, unit="step", file=sys.stderr, leave=False,
                             bar_format="{desc}: {n_fmt}/{total_fmt} {postfix} [{elapsed}]")
        self._started = 0

    def __call__(self, name: str) -> None:
        if self._bar is None:
            return
        if name == "done":
            self._bar.update(self._bar.total - self._bar.n)
            self.close()
            return
        if self._started:
            self._bar.update(1)
        self._started += 1
        self._bar.set_postfix_str(name)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def trial_bar(iterable, title: str, quiet: bool = False):
    """``iterable`` wrapped in a tqdm bar of trials when progress is shown."""
    if not enabled(quiet):
        return iterable
    from tqdm import tqdm

    return tqdm(iterable, desc=title, unit="trial", file=sys.stderr, leave=False)
