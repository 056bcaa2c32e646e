"""releq_gym: underactuated mechanical systems on Lie groups as Gymnasium environments.

Importing the package registers ``ReleqPlanarBody-v0`` and ``ReleqSatellite-v0`` (entry points are
strings, so the environments and their compiled kernels load only when first made).
"""

__version__ = "0.1.0"

from gymnasium.envs.registration import register as _register
from gymnasium.envs.registration import registry as _registry

#: Default episode: 64 pi time units at dt = 2 pi / 64 -> 2048 steps (see envs.episode_steps).
MAX_EPISODE_STEPS = 2048
#: Reward thresholds: the scripted speed_control agent's mean return at the defaults (eps = 0.1,
#: rho <= 2 per primitive, midpoint sampling) over 50 episodes, rounded down: planar mean -4.67,
#: satellite mean -16.68 (docs/CONTRACT.md, "Measured by control").
REWARD_THRESHOLDS = {"ReleqPlanarBody-v0": -5.0, "ReleqSatellite-v0": -17.0}

for _id, _module, _single, _vector in (
    ("ReleqPlanarBody-v0", "planar_body", "PlanarBodyEnv", "PlanarBodyVectorEnv"),
    ("ReleqSatellite-v0", "satellite", "SatelliteEnv", "SatelliteVectorEnv"),
):
    if _id not in _registry:
        _register(
            id=_id,
            entry_point=f"releq_gym.envs.{_module}:{_single}",
            vector_entry_point=f"releq_gym.envs.{_module}:{_vector}",
            max_episode_steps=MAX_EPISODE_STEPS,
            reward_threshold=REWARD_THRESHOLDS[_id],
        )
