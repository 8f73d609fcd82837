"""The package version (its own module, so that modules can read it without importing the package's API)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("tanglenet")
except PackageNotFoundError:  # pragma: no cover
    __version__ = "0+unknown"
