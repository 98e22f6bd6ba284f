"""The installed package's version (a leaf: the CLI and the package's top read it)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("humanise")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"
