"""The exceptions wigwag raises on purpose."""

from __future__ import annotations

__all__ = ["BackendError", "ConfigError", "MalformedConfigError", "SourceError", "WigwagError"]


class WigwagError(Exception):
    """Root of every error wigwag raises on purpose."""


class ConfigError(WigwagError):
    """A configuration file is missing, malformed or invalid; the message names file and line."""


class MalformedConfigError(ConfigError):
    """A file cannot be read as a document at all: missing, not UTF-8, not valid YAML or
    JSON, or beyond the loader's limits (size, nesting, expanded aliases)."""


class SourceError(WigwagError):
    """An input (camera, video, folder, dataset) cannot be opened or read."""


class BackendError(WigwagError):
    """A robot or transport back end failed."""
