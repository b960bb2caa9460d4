"""Report figures: functions returning Figures, no global style change."""

from __future__ import annotations

import matplotlib
from matplotlib.figure import Figure

from kitewind.reports.comparison import compare
from kitewind.reports.figures import REPORT_FIGURES, render_png


def test_every_figure_returns_a_figure_and_leaves_rcparams(profile, estimate) -> None:  # noqa: ANN001
    before = dict(matplotlib.rcParams)
    c = compare(estimate, profile)
    for key, caption, func in REPORT_FIGURES:
        fig = func(c)
        assert isinstance(fig, Figure), key
        assert caption
        png = render_png(fig)
        assert png.startswith(b"\x89PNG")
    after = dict(matplotlib.rcParams)
    assert {k: v for k, v in after.items() if before.get(k) != v and k != "backend"} == {}


def test_figures_without_windows(profile, estimate) -> None:  # noqa: ANN001
    late = estimate.assign(
        time=estimate["time"] + (profile.interval_end[-1] - profile.interval_start[0]) * 2
    )
    c = compare(late, profile)
    assert len(c.windows) == 0
    for key, _, func in REPORT_FIGURES:
        fig = func(c)
        assert isinstance(fig, Figure), key
        assert render_png(fig).startswith(b"\x89PNG")


def test_single_window_axis_is_not_years_wide(profile, estimate) -> None:  # noqa: ANN001
    from dataclasses import replace

    one = replace(
        profile,
        data=profile.data.iloc[:1],
        interval_end=profile.interval_end[:1],
        met=profile.met.iloc[:1],
    )
    c = compare(estimate, one)
    ax = REPORT_FIGURES[0][2](c).axes[0]
    lo, hi = ax.get_xlim()
    assert hi - lo < 1.0  # days
