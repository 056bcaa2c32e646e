"""Gymnasium environments: the planar body and the satellite with the shared speed task.

Registered ids (on ``import releq_gym``): ``ReleqPlanarBody-v0`` and ``ReleqSatellite-v0``, each
with a native vector entry point (``gym.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")``).
"""

from .base import ReleqEnv
from .planar_body import PlanarBodyEnv, PlanarBodyVectorEnv
from .satellite import SatelliteEnv, SatelliteVectorEnv
from .task import ACCURATE_SUBSTEPS, DEFAULT_REWARD_WEIGHTS, TaskConfig, episode_steps
from .vector import ReleqVectorEnv

__all__ = [
    "ACCURATE_SUBSTEPS",
    "DEFAULT_REWARD_WEIGHTS",
    "PlanarBodyEnv",
    "PlanarBodyVectorEnv",
    "ReleqEnv",
    "ReleqVectorEnv",
    "SatelliteEnv",
    "SatelliteVectorEnv",
    "TaskConfig",
    "episode_steps",
]
