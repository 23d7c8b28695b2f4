"""The ``Estimator`` protocol, the pass-through estimator and :func:`create_estimator`."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

from wigwag.errors import ConfigError
from wigwag.estimators.multi_pose import pose_estimator
from wigwag.estimators.parallel_hands import hands_estimator
from wigwag.registry import Registry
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


#: Factories by the name configurations use (``in`` and iteration work as on a dict).
ESTIMATORS: Registry[Callable[..., Estimator]] = Registry("estimator")
# MediaPipe Pose for one person; several (max_people) through MultiPose.
ESTIMATORS.register("pose", pose_estimator)
ESTIMATORS.register("hands", hands_estimator)
ESTIMATORS.register("passthrough", PassThrough)


def create_estimator(name: str, **options: Any) -> Estimator:
    """The estimator called ``name`` ("pose", "hands", "passthrough"), built with ``options``.

    Raises :class:`~wigwag.errors.ConfigError` for an unknown name (with a did-you-mean
    hint and the known names) or option.
    """
    factory = ESTIMATORS.get(name)
    try:
        return factory(**options)
    except TypeError as err:
        raise ConfigError(f"estimator {name!r}: {err}") from err
