"""kitewind: state and wind estimation for airborne wind energy kites.

Parts (each a subpackage, importing only parts below it)::

    cli -> studies -> reports, estimation, simulation -> model, data_formats -> nomenclature
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("kitewind")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
