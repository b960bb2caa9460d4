"""State, parameter and wind estimation: square-root UKF and unscented RTS smoother."""

from typing import TYPE_CHECKING

from .evaluation import evaluate
from .results import EstimateResult, read_results

if TYPE_CHECKING:
    from .estimator import estimate

__all__ = ["EstimateResult", "estimate", "evaluate", "read_results"]


def __getattr__(name: str):  # noqa: ANN202 - PEP 562: the estimator (numba) on first use
    # a module attribute, not a wrapper function: a wrapper's frame would hold the log it
    # was given for the whole run, where estimate() lets go of it (docs/performance.md)
    if name == "estimate":
        from .estimator import estimate

        return estimate
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
