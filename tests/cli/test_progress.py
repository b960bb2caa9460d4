"""CLI: the progress bar callback."""

from __future__ import annotations

import sys

import typer

from kitewind.cli._common import progress_bar


class _Bar:
    def __init__(self, log, length):
        self.log, self.length = log, length

    def __enter__(self):
        self.log.append(("open", self.length))
        return self

    def __exit__(self, *exc):
        self.log.append(("close",))

    def update(self, n):
        self.log.append(("update", n))


def test_a_restarting_run_gets_a_new_bar(monkeypatch):
    log: list = []
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    monkeypatch.setattr(typer, "progressbar",
                        lambda length, label, file: _Bar(log, length))
    with progress_bar("estimating") as progress:
        progress(50, 100)
        progress(100, 100)
        progress(30, 80)  # a second estimate starts
        progress(80, 80)
    assert log == [("open", 100), ("update", 50), ("update", 50), ("close",),
                   ("open", 80), ("update", 30), ("update", 50), ("close",)]
