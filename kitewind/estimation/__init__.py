"""State, parameter and wind estimation: square-root UKF and unscented RTS smoother."""

from .evaluation import evaluate
from .results import EstimateResult, read_results


def estimate(*args, **kwargs):  # noqa: D103 - thin lazy wrapper, documented in estimator
    from .estimator import estimate as _estimate

    return _estimate(*args, **kwargs)


estimate.__doc__ = "Estimate kite state and wind from a FlightLog (see estimator.estimate)."

__all__ = ["EstimateResult", "estimate", "evaluate", "read_results"]
