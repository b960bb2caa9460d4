"""Site-assessment reports: ten-minute comparison with a lidar, figures, HTML and PDF.

Entry points: :func:`build_report` (files in, report files out), :func:`compare` (the
ten-minute comparison as tables), :func:`load_estimate` (an estimator results table and its
JSON summary).
"""

from .build import ReportResult, build_report, load_estimate
from .comparison import (
    CRITERIA,
    Comparison,
    ComparisonSettings,
    compare,
    direction_kpis,
    power_density,
    speed_kpis,
    vector_mean_direction,
    wrap_degrees,
)

__all__ = [
    "CRITERIA",
    "Comparison",
    "ComparisonSettings",
    "ReportResult",
    "build_report",
    "compare",
    "direction_kpis",
    "load_estimate",
    "power_density",
    "speed_kpis",
    "vector_mean_direction",
    "wrap_degrees",
]
