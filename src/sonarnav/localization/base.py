"""The contract of a pose estimator, its registry, and the known-pose estimator.

An estimator is told, in order: ``reset(rng, start)`` at take-off (the start is known, as
in the thesis's tasks), ``predict(sample)`` with every odometry sample (the physics
tick's motion), and ``correct(readings, grid)`` with the sonar readings of a sonar tick,
placed on its current estimate, once the vehicle's own map has voted them, and
``hold_altitude(z)`` with each usable downward-sonar altitude (m). ``state`` is the
estimate (pose, speed and yaw rate as the odometry measured them) and ``covariance`` its
3 × 3 covariance in (x, y, yaw) (m², rad²).

An estimator sees only odometry, readings and the vehicle's own map — never the world or
the true pose. The one exception is the thesis's assumption itself, ``truth``: a perfect
positioning system whose fix comes with each odometry sample (``OdometrySample.fix``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol, TypeVar

import numpy as np

from sonarnav.config import Config, ConfigError
from sonarnav.types import OdometrySample, Reading, VehicleState


class PoseEstimator(Protocol):
    """What the on-board stack asks of a pose estimator (module docstring)."""

    name: str

    def reset(self, rng: np.random.Generator, start: VehicleState) -> None: ...

    def predict(self, sample: OdometrySample) -> None: ...

    def correct(self, readings: Sequence[Reading], grid) -> None: ...

    def hold_altitude(self, altitude_m: float) -> None: ...

    @property
    def state(self) -> VehicleState: ...

    @property
    def covariance(self) -> np.ndarray: ...


E = TypeVar("E")
_ESTIMATORS: dict[str, Callable[[Config], PoseEstimator]] = {}


def estimator(name: str) -> Callable[[E], E]:
    """Class decorator: register a pose estimator under ``name`` (a
    ``localization.method``); a name taken already is refused."""
    def decorate(cls: E) -> E:
        if name in _ESTIMATORS:
            raise ValueError(f"pose estimator {name!r} is registered already")
        _ESTIMATORS[name] = cls      # type: ignore[assignment]
        return cls

    return decorate


def make_estimator(config: Config) -> PoseEstimator:
    """The estimator of ``config.localization.method``."""
    method = config.localization.method
    if method not in _ESTIMATORS:
        raise ConfigError(f"localization.method {method!r} has no estimator (registered: "
                          f"{', '.join(sorted(_ESTIMATORS))})")
    return _ESTIMATORS[method](config)


@estimator("truth")
class KnownPose:
    """The thesis's known pose (``localization.method = truth``): the estimate is the fix
    of a perfect positioning system, bit for bit, and its covariance zero."""

    name = "truth"

    def __init__(self, config: Config) -> None:
        self._state = VehicleState(0.0, 0.0, 0.0)

    def reset(self, rng: np.random.Generator, start: VehicleState) -> None:
        self._state = start

    def predict(self, sample: OdometrySample) -> None:
        if sample.fix is None:
            raise RuntimeError("localization.method truth needs the positioning fix with "
                               "every odometry sample (OdometrySample.fix)")
        self._state = sample.fix

    def correct(self, readings: Sequence[Reading], grid) -> None:
        """Nothing to correct: the pose is known."""

    def hold_altitude(self, altitude_m: float) -> None:
        """The fix has the altitude already."""

    @property
    def state(self) -> VehicleState:
        return self._state

    @property
    def covariance(self) -> np.ndarray:
        return np.zeros((3, 3))
