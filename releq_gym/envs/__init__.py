"""Gymnasium environments: the planar body and the satellite with the shared speed task.

Registered ids (on ``import releq_gym``; :func:`releq_gym.env_ids` lists them):
``ReleqPlanarBody-v0`` and ``ReleqSatellite-v0``, each with a native vector entry point
(``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``). The task is documented
in :mod:`releq_gym.envs.task`; its parts live in ``layout``, ``task_kernels``, ``config`` and
``info``; ``registration`` holds the entry points.
"""

from .base import PLAYBACK_SPEED, ReleqEnv, render_fps
from .config import ACCURATE_SUBSTEPS, DEFAULT_REWARD_WEIGHTS, TaskConfig, episode_steps
from .layout import INFO_KEYS, OBSERVATION_LAYOUT
from .planar_body import PlanarBodyEnv, PlanarBodyVectorEnv
from .satellite import SatelliteEnv, SatelliteVectorEnv
from .vector import ReleqVectorEnv

__all__ = [
    "ACCURATE_SUBSTEPS",
    "DEFAULT_REWARD_WEIGHTS",
    "INFO_KEYS",
    "OBSERVATION_LAYOUT",
    "PLAYBACK_SPEED",
    "PlanarBodyEnv",
    "PlanarBodyVectorEnv",
    "ReleqEnv",
    "ReleqVectorEnv",
    "SatelliteEnv",
    "SatelliteVectorEnv",
    "TaskConfig",
    "episode_steps",
    "render_fps",
]
