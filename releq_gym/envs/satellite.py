"""The satellite with two thrusters of Example 13 as an environment (``ReleqSatellite-v0``)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from ..systems import satellite
from .base import ReleqEnv
from .config import (
    DEFAULT_DURATION,
    DEFAULT_SPEED_RANGE,
    DEFAULT_STEPS_PER_PERIOD,
    DEFAULT_SUBSTEPS,
    DEFAULT_XI_LIMIT,
)
from .rendering import SatelliteRenderer
from .vector import ReleqVectorEnv

DEFAULT_MAX_FORCE = 2.0


class SatelliteEnv(ReleqEnv):
    r"""
    ## Description

    A rigid satellite (Nordkvist & Bullo, Example 13) on SO(3) with principal inertias
    `(J1, J2, J3)` and two thrusters producing torques about the first two principal axes
    (`b_i = e_i / J_i`). Spin about the unactuated third axis, `xi_re = e3`, is a relative
    equilibrium; the task is to change the spin rate along it from `initial_speed` to
    `target_speed` using only the two transverse torques (which is possible because
    `<b1 : b2> = (J2 - J1)/(J1 J2 J3) e3 != 0`, Assumption 2, i.e. `J1 != J2`), keeping the
    transverse angular velocity and the tilt of the spin axis small with little torque.

    The dynamics are `R_dot = R hat(omega)` and Euler's equations
    `I omega_dot = (I omega) x omega + f u`, integrated by a structure-preserving fourth-order
    Runge-Kutta-Munthe-Kaas method (`releq_gym.mechanics`; `R` stays a rotation to rounding) with
    the torque held over each control step (zero-order hold) and `substeps` internal steps.

    ## Action Space

    `Box(-1, 1, (2,), float32)`. The applied torque is `u = max_force * clip(action, -1, 1)`
    about body axes 1 and 2: out-of-range actions are clipped; a non-finite action raises
    `ValueError`.

    | Num | Action | Min | Max |
    |-----|--------|-----|-----|
    | 0 | `u1 / max_force`, torque about the first principal axis | -1 | 1 |
    | 1 | `u2 / max_force`, torque about the second principal axis | -1 | 1 |

    ## Observation Space

    `Box(low, high, (8,), float32)`, every component clipped into the box (`L = xi_limit`):

    | Num | Observation | Min | Max |
    |-----|-------------|-----|-----|
    | 0-2 | body angular velocity `omega` | -L | L |
    | 3 | `target_speed` of the episode | -L | L |
    | 4 | `cos(t / 2)`, phase clock (period `4 pi`, one `change_speed` primitive) | -1 | 1 |
    | 5 | `sin(t / 2)` | -1 | 1 |
    | 6-7 | tilt vector of the reference spin axis in body coordinates | -pi | pi |

    The tilt vector: with `a = R^T R_ref e3` (the reference spin axis seen from the body) and the
    tilt angle `theta = atan2(|(a1, a2)|, a3)` in `[0, pi]`, it is `theta (a2, -a1) / sin(theta)`,
    the rotation vector (third component 0) taking `a` to the body axis `e3`; its norm is the tilt
    angle, and to first order it equals the first two components of `log(R_ref^T R)`. It is the
    class of `R_ref^T R` modulo rotations `exp(s e3)` on the reference's side,
    `R = R_ref exp(s e3) R_e`: these commute with the left-invariant dynamics, so together with
    `omega` it is Markov; the spin phase `s` is not observed (see `releq_gym.envs.task`).

    ## Rewards

    Per step, with `speed = omega_3` (the coefficient of `xi_re` in the basis `{b1, b2, xi_re}`):

    `r = -dt * (w_speed (speed - target)^2 + w_transverse |omega - speed e3|^2
    + w_pose |tilt|^2 + w_force |action|^2)`

    with default weights `w_speed = 100, w_transverse = 1, w_pose = 1, w_force = 0.1`
    (keyword `reward_weights`). The speed term dominates on purpose: the speed along the
    unactuated `xi_re` can only be changed through transverse motion (the Lie bracket
    `<b1 : b2>`), so a heavy transverse weight would punish every policy that does the task
    (at weights 10/10/1/0.01 doing nothing out-scored the paper's controller on the satellite).
    The terms use the clipped (observed) quantities, so the reward is
    bounded per step; scaling by `dt` keeps returns independent of `steps_per_period`. The four
    terms are in `info` (`cost_speed`, `cost_transverse`, `cost_pose`, `cost_force`).

    **Termination charge.** The step that terminates (the velocity left its box) also charges the
    rest of the episode at its own cost rate, `r -= (max_steps - step) dt * rate`, as if the state
    stayed there (`info["termination_penalty"]`): otherwise, with every reward negative, leaving
    the box on purpose would end the cost early (PPO found that: spin up past the bound in ~3 time
    units). At the bound the rate is at least 25, against at most 4 for doing nothing from any
    default initial speed.

    ## Starting State

    `R = R_ref = I` (or `options["g"]`), `omega = initial_speed * e3` (or `options["xi"]`), on the
    relative equilibrium. `initial_speed` and `target_speed` are numbers or `(low, high)` ranges
    sampled uniformly from `np_random` (default `(0.2, 0.4)` each). With `perturbation = p > 0`,
    six numbers `z ~ U(-1, 1)` are drawn and `omega += p z[:3]`, `R = R_ref exp(p z[3:])` (where
    not set by options). `reset(options=...)` accepts `"initial_speed"`, `"target_speed"`, `"g"`,
    `"xi"`.

    ## Episode End

    * Truncation: after `max_episode_steps` steps if that keyword is given (also as
      `gym.make(id, max_episode_steps=K)`), else after `round(duration / dt)` steps (default
      `64 pi` time units = 2048 steps). The environment truncates by itself (also unwrapped) and
      `env.spec.max_episode_steps` is this number, so `gym.make(id, duration=D)` runs the whole
      `D` and `TimeAwareObservation` sees the true length; `releq_gym.envs.episode_steps(duration,
      steps_per_period)` computes it.
    * Termination: only on divergence, a non-finite state or `|omega_i| > xi_limit` for some `i`
      (`info["diverged"] = True`), with the termination charge of the Rewards section. A
      non-finite component is observed at the edge of its box, never as zero.
    * `step()` after `terminated` or `truncated` without `reset()`, and `step()` before the first
      `reset()`, raise `RuntimeError`: an ended episode never continues (its termination charge is
      paid once).

    `info` always holds `g` (the rotation, 3x3), `xi`, `g_ref`, `t`, `speed`, `target_speed`,
    `force` (the applied torque `u`), `transverse_velocity` (`|omega - speed e3|`), `pose_error`
    (the tilt vector), the four cost terms, `diverged` and `termination_penalty`. `controller_state()` returns the same
    for the latest state.

    ## Arguments

    ```python
    import gymnasium as gym
    env = gym.make("ReleqSatellite-v0", render_mode="rgb_array", inertia=(1.0, 2.0, 3.0))
    ```

    * `inertia=(J1, J2, J3)`: positive, finite, `J1 != J2` (Assumption 2); a `ValueError` names
      the offending parameter. The default has `J3 = J1 + J2`, where `A_re = ad_{xi_re}`.
    * `steps_per_period=64`: `dt = 2 pi / steps_per_period`. `substeps=2` internal RKMK4 steps
      per control step (`4` is the "accurate" setting: energy and momentum drift below 1e-6 over
      1e4 steps from `|xi| <= 1`; the default keeps them below 1e-4 at twice the speed).
    * `duration=64 pi`, `max_force=2.0`, `initial_speed=(0.2, 0.4)`, `target_speed=(0.2, 0.4)`,
      `perturbation=0.0`, `reward_weights=None` (a mapping or 4 numbers), `xi_limit=5.0`,
      `render_mode=None` (`"human"` or `"rgb_array"`).
    * `max_episode_steps=None`: the time limit in steps (`None`: `round(duration / dt)`).

    Limits (a `ValueError` names the argument and gives the reason): `steps_per_period` at most
    `10**6`, `substeps` at most 1000, `perturbation` in `[0, xi_limit]`; one RKMK4 substep
    `dt / substeps` times `sqrt(3) xi_limit + dt max_force |B|` at most 1 (the integrator resolves
    the motion; rejects an absurd `max_force` such as `1e308`); the condition numbers of the
    inertia and of the basis `[b_1 b_2 xi_re]` at most `1e12`; an episode at most `10**7` steps
    and `10**8` integrator substeps (see `releq_gym.envs.config`).

    The unwrapped environment exposes read-only `system`, `dt`, `max_force`, `duration`,
    `max_episode_steps`, `substeps`, `steps_per_period`, `reward_weights`, `xi_limit`,
    `observation_layout`, `physical_parameters`. `set_parameters(**physical)` simulates other
    physical parameters from the next `reset` on (validated now; `system` stays the nominal one,
    `info["parameters"]` holds the simulated values).

    Perturbations (off by default): `randomize={keyword: w}` draws the physical keywords of each
    episode as `nominal (1 + w u)`, `u ~ U(-1, 1)` per component, from `np_random` at `reset`
    (relative half-widths `0 <= w < 1`; `info["parameters"]` holds the drawn values, `system`
    stays the nominal one; `releq_gym.envs.randomize`). `set_external_force(f)` holds an
    external body force `f` (`n` numbers, the dual basis of `system`'s algebra; any direction,
    matched or not) from the next step on, added to `F u` in the kernel.

    ## Rendering

    `render_mode="rgb_array"` returns a 400 x 400 RGB frame per call, `"human"` draws in a
    matplotlib window (nothing on a headless machine). `metadata["render_fps"]` is
    `1 / dt = steps_per_period / (2 pi)` (10.19 at the default): one frame per control step, so a
    video recorded with `gymnasium.wrappers.RecordVideo` plays in real time, one second of video
    per simulated time unit (`releq_gym.envs.base.PLAYBACK_SPEED`).

    ## Version History

    * v0: Initial version.
    """

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        inertia: Sequence[float] = (1.0, 2.0, 3.0),
        steps_per_period: int = DEFAULT_STEPS_PER_PERIOD,
        substeps: int = DEFAULT_SUBSTEPS,
        duration: float = DEFAULT_DURATION,
        max_force: float = DEFAULT_MAX_FORCE,
        initial_speed: Any = DEFAULT_SPEED_RANGE,
        target_speed: Any = DEFAULT_SPEED_RANGE,
        perturbation: float = 0.0,
        reward_weights: Any = None,
        xi_limit: float = DEFAULT_XI_LIMIT,
        randomize: Mapping[str, float] | None = None,
        max_episode_steps: int | None = None,
    ) -> None:
        super().__init__(
            satellite(inertia),
            render_mode=render_mode,
            max_episode_steps=max_episode_steps,
            parameters="inertia",
            physical={"inertia": inertia},
            builder=satellite,
            randomize=randomize,
            steps_per_period=steps_per_period,
            substeps=substeps,
            duration=duration,
            max_force=max_force,
            initial_speed=initial_speed,
            target_speed=target_speed,
            perturbation=perturbation,
            reward_weights=reward_weights,
            xi_limit=xi_limit,
            pose_limit=(math.pi, math.pi),
        )

    def _make_renderer(self) -> SatelliteRenderer:
        assert self.render_mode is not None  # a renderer is made only when rendering
        return SatelliteRenderer(self.render_mode, self.metadata["render_fps"])


class SatelliteVectorEnv(ReleqVectorEnv):
    """``num_envs`` satellites in one compiled batch, the vector entry point of ``ReleqSatellite-v0``
    (``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``).

    The same task, keywords, limits and time limit as :class:`SatelliteEnv` (every sub-environment
    reproduces it bit for bit for the same seeds and actions) plus ``num_envs`` (at most
    ``10**7``), ``info`` (``"lazy"``, ``"full"`` or ``"none"``: when the batched ``info`` is built)
    and ``num_threads`` (``randomize`` draws per sub-environment, from its own generator);
    Gymnasium 1.x vector semantics (next-step autoreset, ``reset_mask``, batched ``info``) as
    documented in :mod:`releq_gym.envs.vector`. It does not
    render.
    """

    def __init__(
        self,
        num_envs: int = 1,
        *,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        info: str = "lazy",
        num_threads: int | None = None,
        inertia: Sequence[float] = (1.0, 2.0, 3.0),
        steps_per_period: int = DEFAULT_STEPS_PER_PERIOD,
        substeps: int = DEFAULT_SUBSTEPS,
        duration: float = DEFAULT_DURATION,
        max_force: float = DEFAULT_MAX_FORCE,
        initial_speed: Any = DEFAULT_SPEED_RANGE,
        target_speed: Any = DEFAULT_SPEED_RANGE,
        perturbation: float = 0.0,
        reward_weights: Any = None,
        xi_limit: float = DEFAULT_XI_LIMIT,
        randomize: Mapping[str, float] | None = None,
    ) -> None:
        super().__init__(
            satellite(inertia),
            num_envs,
            max_episode_steps=max_episode_steps,
            render_mode=render_mode,
            info=info,
            num_threads=num_threads,
            parameters="inertia",
            physical={"inertia": inertia},
            builder=satellite,
            randomize=randomize,
            steps_per_period=steps_per_period,
            substeps=substeps,
            duration=duration,
            max_force=max_force,
            initial_speed=initial_speed,
            target_speed=target_speed,
            perturbation=perturbation,
            reward_weights=reward_weights,
            xi_limit=xi_limit,
            pose_limit=(math.pi, math.pi),
        )
