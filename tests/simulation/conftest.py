"""Checks shared by the simulator tests."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest


def _assert_flown_coefficients(raw: pd.DataFrame, table, *, every: int) -> None:  # noqa: ANN001
    """The raw table's lift and drag coefficients are ``table``'s at the recorded angle of
    attack, sideslip and control inputs (what docs/validation.md's mismatch study reads),
    and the reel-out sideslip is a few degrees."""
    for _, r in raw.iloc[::every].iterrows():
        c = table.coefficients(r.angle_of_attack, r.sideslip_angle, steering=r.steering_input,
                               depower=r.depower_input)
        assert c[0] == pytest.approx(r.lift_coefficient, abs=1e-12)
        assert c[1] == pytest.approx(r.drag_coefficient, abs=1e-12)
    ro = (raw["phase"] == "reel-out").to_numpy()
    assert 0.0 < np.sqrt(np.mean(raw["sideslip_angle"].to_numpy()[ro] ** 2)) < math.radians(15.0)


@pytest.fixture
def assert_flown_coefficients():
    """:func:`_assert_flown_coefficients`, for both topologies' tests."""
    return _assert_flown_coefficients
