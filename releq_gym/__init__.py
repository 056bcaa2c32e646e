"""releq_gym: underactuated mechanical systems on Lie groups as Gymnasium environments.

Importing the package registers ``ReleqPlanarBody-v0``, ``ReleqSatellite-v0`` and
``ReleqUnderwaterVehicle-v0`` (entry points are
strings, so the environments and their compiled kernels load only when first made, or when
``releq_gym.envs`` is first accessed). :func:`env_ids` lists the registered ids.

The ids are registered without ``max_episode_steps``: each environment owns its time limit
(``round(duration / dt)``, 2048 steps by default, or its ``max_episode_steps`` keyword) and reports
it as ``env.spec.max_episode_steps`` (see :mod:`releq_gym.envs.task`).
"""

from __future__ import annotations

import importlib
from typing import Any

from gymnasium.envs.registration import register as _register
from gymnasium.envs.registration import registry as _registry

__version__ = "0.1.0"
__all__ = ["DEFAULT_EPISODE_STEPS", "MAX_EPISODE_STEPS", "REWARD_THRESHOLDS", "env_ids"]

#: Default episode: 64 pi time units at dt = 2 pi / 64 -> 2048 steps (``envs.episode_steps()``).
DEFAULT_EPISODE_STEPS = 2048
#: The same number under its earlier name.
MAX_EPISODE_STEPS = DEFAULT_EPISODE_STEPS
#: Reward thresholds: the scripted speed_control agent's mean return at the defaults (eps = 0.1,
#: rho_max = 2, midpoint sampling) over the 50 test episodes with reset seeds 10000-10049, rounded
#: down (planar -18.85, satellite -20.19, underwater vehicle -20.04; the zero agent scores
#: -146.2 on each). Measured with
#: ``releq evaluate --agent scripted --env ID --episodes 50 --seed 0`` (and ``--agent zero``).
REWARD_THRESHOLDS = {
    "ReleqPlanarBody-v0": -19.0,
    "ReleqSatellite-v0": -21.0,
    "ReleqUnderwaterVehicle-v0": -21.0,
}

_ENTRY_POINT_PREFIX = "releq_gym."

for _id, _creator, _module, _vector in (
    ("ReleqPlanarBody-v0", "make_planar_body", "planar_body", "PlanarBodyVectorEnv"),
    ("ReleqSatellite-v0", "make_satellite", "satellite", "SatelliteVectorEnv"),
    (
        "ReleqUnderwaterVehicle-v0",
        "make_underwater_vehicle",
        "underwater_vehicle",
        "UnderwaterVehicleVectorEnv",
    ),
):
    if _id not in _registry:
        _register(
            id=_id,
            entry_point=f"releq_gym.envs.registration:{_creator}",
            vector_entry_point=f"releq_gym.envs.{_module}:{_vector}",
            max_episode_steps=None,
            reward_threshold=REWARD_THRESHOLDS[_id],
        )


def env_ids() -> tuple[str, ...]:
    """The registered releq_gym ids (entry point in ``releq_gym.``), sorted, from Gymnasium's
    registry: the one list of ids (``ReleqPlanarBody-v0``, ``ReleqSatellite-v0``,
    ``ReleqUnderwaterVehicle-v0`` today)."""
    return tuple(
        sorted(
            env_id
            for env_id, spec in _registry.items()
            if isinstance(spec.entry_point, str)
            and spec.entry_point.startswith(_ENTRY_POINT_PREFIX)
        )
    )


def __getattr__(name: str) -> Any:
    # ``releq_gym.envs`` (and ``releq_gym.envs.episode_steps``) after a plain ``import releq_gym``,
    # without loading numba at import time
    if name == "envs":
        return importlib.import_module("releq_gym.envs")
    raise AttributeError(f"module 'releq_gym' has no attribute {name!r}")
