"""harness: a JSBSim-backed validation harness for vision-based autonomous landing."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("harness")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.1.0+src"
