"""Gymnasium environments: any mechanical system meeting the assumptions with the shared speed task.

Registered ids (on ``import releq_gym``; :func:`releq_gym.env_ids` lists them):
``ReleqPlanarBody-v0``, ``ReleqSatellite-v0`` and ``ReleqUnderwaterVehicle-v0``, each with a
native vector entry point (``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``).

Any other system: ``ReleqEnv(system, **task_kwargs)`` (single) and
``ReleqVectorEnv(system, num_envs, **task_kwargs)`` (batched) for a
:class:`~releq_gym.mechanics.MechanicalSystem` on SO(3), SE(2) or SE(3) meeting the standing
assumption and Assumptions 1-5 (so ``m = n - 1``); the task keywords are those of
:class:`TaskConfig` (``max_force``, ``steps_per_period``, ``duration``, ``initial_speed``, ...,
``pose_limit``: ``n - 1`` bounds, default by group). Observation ``(xi, target, cos(t/2),
sin(t/2), pose_error)`` of size ``2 n + 2``, action ``Box(-1, 1, (m,))``, reward, termination and
``info`` as for the registered ids (shapes from ``n``, ``m``); a system failing an assumption is
rejected with the ``ValueError`` naming it. The task is documented
in :mod:`releq_gym.envs.task`; its parts live in ``layout``, ``task_kernels``, ``config`` and
``info``; ``registration`` holds the entry points.
"""

from .base import PLAYBACK_SPEED, ReleqEnv, render_fps
from .config import ACCURATE_SUBSTEPS, DEFAULT_REWARD_WEIGHTS, TaskConfig, episode_steps
from .layout import INFO_KEYS, OBSERVATION_LAYOUT
from .planar_body import PlanarBodyEnv, PlanarBodyVectorEnv
from .satellite import SatelliteEnv, SatelliteVectorEnv
from .underwater_vehicle import UnderwaterVehicleEnv, UnderwaterVehicleVectorEnv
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
    "UnderwaterVehicleEnv",
    "UnderwaterVehicleVectorEnv",
    "episode_steps",
    "render_fps",
]
