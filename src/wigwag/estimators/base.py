"""The ``Estimator`` protocol, the pass-through estimator and :func:`create_estimator`."""

from __future__ import annotations

import difflib
import logging
from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

from wigwag.errors import ConfigError
from wigwag.estimators.mediapipe_solutions import MediaPipeHands, MediaPipePose
from wigwag.types import Frame, Skeleton

__all__ = ["ESTIMATORS", "Estimator", "PassThrough", "create_estimator"]

logger = logging.getLogger(__name__)


@runtime_checkable
class Estimator(Protocol):
    """Turns a frame into the skeletons seen in it (an empty list when none)."""

    def estimate(self, frame: Frame) -> list[Skeleton]: ...

    def close(self) -> None: ...


class PassThrough:
    """For sources whose frames already carry skeletons (OpenPose JSON, recordings)."""

    def estimate(self, frame: Frame) -> list[Skeleton]:
        return list(frame.skeletons or ())

    def close(self) -> None:
        """Nothing to release."""


#: Factories by the name configurations use.
ESTIMATORS: dict[str, Callable[..., Estimator]] = {
    "pose": MediaPipePose,
    "hands": MediaPipeHands,
    "passthrough": PassThrough,
}


def create_estimator(name: str, **options: Any) -> Estimator:
    """The estimator called ``name`` ("pose", "hands", "passthrough"), built with ``options``.

    Raises :class:`~wigwag.errors.ConfigError` for an unknown name or option.
    """
    try:
        factory = ESTIMATORS[name]
    except KeyError:
        close = difflib.get_close_matches(name, ESTIMATORS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(f"unknown estimator {name!r} (known: {', '.join(ESTIMATORS)}){hint}") from None
    try:
        return factory(**options)
    except TypeError as err:
        raise ConfigError(f"estimator {name!r}: {err}") from err
