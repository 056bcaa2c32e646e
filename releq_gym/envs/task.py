"""The task: observation, reward, termination and info, defined once for every environment.

An environment is a mechanical system (:mod:`releq_gym.systems`) plus this task: start on the
relative equilibrium ``xi = initial_speed * xi_re``, reach and hold ``target_speed`` along ``xi_re``
while keeping the transverse velocity and the transverse pose error small with little force.

Everything per step runs in one compiled kernel over a batch, block by block of 32 environments
(structure of arrays, vectorized): clip the action, integrate
(:func:`releq_gym.mechanics.kernels.integrate_block`), observe, reward, flag. The single environment
calls it with a batch of one and the vector environment with a batch of ``N``, so both produce the
same numbers bit for bit.

Modules, one topic each (this module documents the task and re-exports their names):

* :mod:`releq_gym.envs.layout` -- the state row, parameter vector, observation and ``info`` layout;
* :mod:`releq_gym.envs.task_kernels` -- the compiled kernels ``task_step``, ``task_reset`` and
  ``task_autoreset`` (``n = 3``: SE(2), SO(3)); :mod:`releq_gym.envs.task_kernels_se3` -- their
  SE(3) twins (``n = 6``, ``m = 5``); :class:`TaskConfig` picks them by ``group.kernel_code``;
  ``task_outputs`` computes the ``info`` values a step left out (``outputs=False``);
* :mod:`releq_gym.envs.vector_kernels` -- the vector environment's whole step (task step,
  autoresets, flags) in one compiled call; :mod:`releq_gym.envs.uniforms` -- the autoresets'
  draws from the sub-environments' PCG64 generators in compiled code;
* :mod:`releq_gym.envs.randomize` -- per-episode physical parameters (``randomize``) as model
  rows the kernels read;
* :mod:`releq_gym.envs.config` -- :class:`TaskConfig`: defaults, validation, limits, reset draws;
* :mod:`releq_gym.envs.info` -- the ``info`` dicts (single, batched, per sub-environment, lazy);
* :mod:`releq_gym.envs.threads` -- how many threads a batched step uses;
* :mod:`releq_gym.mechanics.pose` -- the pose error's NumPy reference.

Time limit
----------
An episode is truncated at ``max_episode_steps`` steps if that keyword is given, else at
``round(duration / dt)``. The environments own this limit: the registered ids have no
``max_episode_steps`` (so ``gym.make`` adds no ``TimeLimit`` of its own), the made environment's
``spec.max_episode_steps`` reports the limit, and ``gym.make(id, max_episode_steps=K)`` reaches the
environment (:mod:`releq_gym.envs.registration`).

Termination
-----------
The episode terminates when the state leaves the velocity box (a component of ``xi`` beyond
``xi_limit``, or a non-finite state). Every reward is negative, so an episode that simply stopped
there would let an agent escape the rest of its cost by leaving the box on purpose (PPO found
exactly that on the satellite: spin up past the bound within ~3 time units). The terminating step
therefore also charges the rest of the episode at that step's cost rate, as if the state stayed
there: ``reward -= (max_steps - step) * dt * rate``. When a velocity component leaves the box its
clipped value is ``xi_limit = 5``, so the rate is at least 25 (transverse weight 1), against at
most ``100 * 0.2^2 = 4`` for doing nothing from any initial speed of the default range: spinning
out of the box costs far more than not trying. The charge is ``info["termination_penalty"]`` (0 on
every other step).

Non-finite states
-----------------
A state that turns non-finite terminates the step (``info["diverged"]``); its observation shows
each non-finite component at the edge of its box (the largest error the observation can show), so a
diverged state never looks like perfect tracking.

Pose error (why this side of the quotient; reference :mod:`releq_gym.mechanics.pose`)
-------------------------------------------------------------------------------------
With ``h = g_ref^{-1} g`` the reference set is ``{exp(s xi_re)}``; we write
``g = g_ref exp(s xi_re) g_e`` and observe the class of ``h`` modulo *left* multiplication by
``exp(s xi_re)``. Left translations commute with the left-invariant dynamics ``h_dot = h xi``, so
this class evolves as a function of itself and ``xi`` only: the observation is Markov. (The class
modulo right multiplication would change with the unobserved along-track coordinate ``s``.)

* SE(2), ``xi_re = e3`` (the body's second axis): the heading error ``atan2(h_10, h_00)`` in
  ``(-pi, pi]`` and the lateral offset ``h_02`` (the signed distance of the centre of mass from the
  line ``{g_ref exp(s e3)}`` along ``g_ref``'s first axis); both are invariant under
  ``h -> exp(s e3) h``.
* SO(3), ``xi_re = e3``: ``a = h^T e3`` is the reference spin axis in body coordinates; the tilt
  vector is ``theta (a_2, -a_1) / sin(theta)`` with ``theta = atan2(|(a_1, a_2)|, a_3)`` the tilt
  angle, i.e. the rotation vector taking ``a`` to the body's ``e3``. To first order both are the
  first two components of ``log(g_ref^{-1} g)``.
* SE(3), ``xi_re = e4`` (translation along the body's first axis): the rotation vector
  ``log(R_h)`` and the lateral offsets ``(h_13, h_23)`` (five components).
* Any other ``xi_re`` that a rotation ``c`` takes onto the axis (every direction on SO(3), a pure
  translation on SE(2)/SE(3)): the environment simulates ``system.in_body_frame(c)``, in which
  ``xi_re`` lies on the axis, so the formulas above apply (the class modulo ``exp(s xi_re)`` in the
  user's frame, exactly); :func:`releq_gym.mechanics.pose.axis_frame`.
"""

from __future__ import annotations

from .config import (
    ACCURATE_SUBSTEPS,
    DEFAULT_DURATION,
    DEFAULT_REWARD_WEIGHTS,
    DEFAULT_SPEED_RANGE,
    DEFAULT_STEPS_PER_PERIOD,
    DEFAULT_SUBSTEPS,
    DEFAULT_XI_LIMIT,
    TaskConfig,
    episode_steps,
    speed_range,
)
from .info import batched_info, row_info, row_infos
from .layout import *  # noqa: F403 - the layout constants (COL_*, P_*, widths, INFO_KEYS)
from .layout import INFO_KEYS, OBS_DIM, STATE_WIDTH
from .task_kernels import task_reset, task_step

__all__ = [
    "ACCURATE_SUBSTEPS",
    "DEFAULT_DURATION",
    "DEFAULT_REWARD_WEIGHTS",
    "DEFAULT_SPEED_RANGE",
    "DEFAULT_STEPS_PER_PERIOD",
    "DEFAULT_SUBSTEPS",
    "DEFAULT_XI_LIMIT",
    "INFO_KEYS",
    "OBS_DIM",
    "STATE_WIDTH",
    "TaskConfig",
    "batched_info",
    "episode_steps",
    "row_info",
    "row_infos",
    "speed_range",
    "task_reset",
    "task_step",
]
