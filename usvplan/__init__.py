"""usvplan: river-chart mission planner for fleets of uncrewed surface vessels (LF-ACO)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("usvplan")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
