"""The exceptions wigwag raises on purpose."""

from __future__ import annotations

__all__ = ["BackendError", "ConfigError", "SourceError", "WigwagError"]


class WigwagError(Exception):
    """Root of every error wigwag raises on purpose."""


class ConfigError(WigwagError):
    """A configuration file is missing, malformed or invalid; the message names file and line."""


class SourceError(WigwagError):
    """An input (camera, video, folder, dataset) cannot be opened or read."""


class BackendError(WigwagError):
    """A robot or transport back end failed."""
