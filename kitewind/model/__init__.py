"""Point-mass tethered-kite model of the estimator (see :mod:`kitewind.model.pointmass`)."""

from .pointmass import *  # noqa: F403
from .pointmass import __all__  # noqa: F401
