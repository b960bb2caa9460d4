"""The synthetic-log regression suite: seed 0 of every case against the stored table.

A figure fails when it is worse than the stored seed-0 figure by more than the stored
seed-to-seed spread (``harness.allowed``). Regenerate the table with
``python3 tests/regression/harness.py --update`` when a change is meant to move it.
"""

from __future__ import annotations

import json

import pytest
from harness import CASES, FIGURES, TABLE, allowed, run_case

STORED = json.loads(TABLE.read_text())["cases"]


def test_every_case_is_stored():
    assert set(STORED) == {c.name for c in CASES}


def test_allowed_is_seed_zero_plus_spread():
    stored = {"speed_error": [0.10, 0.25, 0.05], "convergence_s": [None, 30.0, 40.0]}
    assert allowed("speed_error", stored) == pytest.approx(0.10 + 0.20)
    assert allowed("convergence_s", stored) is None
    assert allowed("speed_error", {"speed_error": [0.1, 0.1, 0.1]}) == pytest.approx(0.12)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_accuracy_does_not_worsen(case):
    now = run_case(case, seed=0)
    stored = STORED[case.name]
    # as for the figures: fewer windows than any stored seed reached is a regression
    assert now["windows"] >= min(stored["windows"]), "fewer converged ten-minute windows"
    worse = []
    for figure in FIGURES:
        limit = allowed(figure, stored)
        if limit is None:
            continue
        if now[figure] is None and None in stored[figure]:
            continue  # some seeds never produced it either: within the seed spread
        if now[figure] is None or now[figure] > limit:
            worse.append(f"{figure}: {now[figure]} > {limit:.3g} (stored {stored[figure]})")
    assert not worse, f"{case.name}: " + "; ".join(worse)
