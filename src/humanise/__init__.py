"""humanise: language-conditioned human motion generation in 3D scenes.

Importing the package is cheap: subpackages load their heavy dependencies (torch, anny)
only when they are used.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("humanise")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
