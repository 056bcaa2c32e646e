"""The registered ids' entry points: environment creators that give the environment its time limit.

The environments own their time limit (``max_episode_steps`` if given, else
``round(duration / dt)``, see :mod:`releq_gym.envs.task`), so the ids are registered with
``max_episode_steps=None``: ``gym.make(id, duration=D)`` is then not cut by a ``TimeLimit`` of the
registry's default length. ``gym.make`` consumes its own ``max_episode_steps`` argument (to add a
``TimeLimit``) and does not pass it to the entry point; these creators read it from that call
(the ``max_episode_steps`` local of :func:`gymnasium.make`, the documented parameter) and hand it to
the environment, so that ``gym.make(id, max_episode_steps=K)`` runs ``K`` steps also beyond the
default length, charges a termination against ``K`` and reports ``spec.max_episode_steps == K``.
``-1`` (no ``TimeLimit``) leaves the environment's own limit. When the creator is called in any
other way the keyword ``max_episode_steps`` works as for the classes. ``tests/test_time_limit.py``
checks every case, so a change in Gymnasium's ``make`` shows as a failing test.

The vector entry points are the classes themselves: ``gym.make_vec`` passes ``max_episode_steps``
through to them.
"""

from __future__ import annotations

import sys
from typing import Any

import gymnasium

from .base import ReleqEnv
from .planar_body import PlanarBodyEnv
from .satellite import SatelliteEnv
from .underwater_vehicle import UnderwaterVehicleEnv

__all__ = ["make_planar_body", "make_satellite", "make_underwater_vehicle"]


def _make_argument(depth: int) -> int | None:
    """The ``max_episode_steps`` argument of the ``gymnasium.make`` call ``depth`` frames up."""
    try:
        frame = sys._getframe(depth + 1)
    except ValueError:  # pragma: no cover - no such frame
        return None
    if frame.f_code is not gymnasium.envs.registration.make.__code__:
        return None
    value = frame.f_locals.get("max_episode_steps")
    if value is None or (type(value) is int and value == -1):
        return None
    return value  # validated by the environment (a positive integer)


def _create(cls: type[ReleqEnv], kwargs: dict[str, Any]) -> ReleqEnv:
    if "max_episode_steps" not in kwargs:
        steps = _make_argument(2)  # _create <- make_<id> <- gymnasium.make
        if steps is not None:
            kwargs = {**kwargs, "max_episode_steps": steps}
    return cls(**kwargs)


def make_planar_body(**kwargs: Any) -> ReleqEnv:
    """``PlanarBodyEnv(**kwargs)`` with the time limit of the ``gym.make`` call (module docstring)."""
    return _create(PlanarBodyEnv, kwargs)


def make_satellite(**kwargs: Any) -> ReleqEnv:
    """``SatelliteEnv(**kwargs)`` with the time limit of the ``gym.make`` call (module docstring)."""
    return _create(SatelliteEnv, kwargs)


def make_underwater_vehicle(**kwargs: Any) -> ReleqEnv:
    """``UnderwaterVehicleEnv(**kwargs)`` with the time limit of the ``gym.make`` call."""
    return _create(UnderwaterVehicleEnv, kwargs)


make_planar_body.metadata = PlanarBodyEnv.metadata  # type: ignore[attr-defined]
make_satellite.metadata = SatelliteEnv.metadata  # type: ignore[attr-defined]
make_underwater_vehicle.metadata = UnderwaterVehicleEnv.metadata  # type: ignore[attr-defined]
