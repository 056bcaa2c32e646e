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
#: rho_max = 2, midpoint sampling) over the 50 test episodes with reset seeds 10000-10049, rounded
#: down (planar -18.85, satellite -20.19; the zero agent scores -146.2 on both). Measured with
#: ``releq evaluate --agent scripted --env ID --episodes 50 --seed 0`` (and ``--agent zero``).
REWARD_THRESHOLDS = {"ReleqPlanarBody-v0": -19.0, "ReleqSatellite-v0": -21.0}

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
