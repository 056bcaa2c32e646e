"""The planar rigid body of Example 12 (Fig. 1) as an environment (``ReleqPlanarBody-v0``)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..systems import planar_body
from .base import ReleqEnv
from .config import (
    DEFAULT_DURATION,
    DEFAULT_SPEED_RANGE,
    DEFAULT_STEPS_PER_PERIOD,
    DEFAULT_SUBSTEPS,
    DEFAULT_XI_LIMIT,
)
from .rendering import PlanarRenderer
from .vector import ReleqVectorEnv

DEFAULT_MAX_FORCE = 0.5
DEFAULT_OFFSET_LIMIT = None


def _offset_limit(value: Any, xi_limit: Any, duration: Any, perturbation: Any) -> float:
    """The lateral-offset bound of the observation box.

    ``None`` (default): a bound the offset cannot reach before the velocity bound terminates the
    episode: ``|d/dt offset| <= |(v1, v2)| <= sqrt(2) xi_limit`` and the initial offset is at most
    ``sqrt(2) perturbation``, so ``sqrt(2) (xi_limit duration + perturbation) + 1`` is never
    exceeded (the observation is then never clipped in this component).
    """
    if value is None:
        try:
            bound = math.sqrt(2.0) * (float(xi_limit) * float(duration) + float(perturbation)) + 1.0
        except (TypeError, ValueError):
            bound = math.nan  # the task config names the bad argument
        return bound if math.isfinite(bound) and bound > 0.0 else 1.0
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = math.nan
    if not (math.isfinite(x) and x > 0.0):
        raise ValueError(f"offset_limit must be a positive finite number or None, got {value!r}")
    return x


class PlanarBodyEnv(ReleqEnv):
    r"""
    ## Description

    A rigid body in the plane (Nordkvist & Bullo, Example 12 and Fig. 1) on the group SE(2). Two
    body forces act at distance `arm` (`h`) from the centre of mass: one pushes along the body's
    first axis, the other combines a torque and a push along the second axis, so that
    `b1 = e2 / m` and `b2 = -h/J e1 + e3/m` in the paper's algebra coordinates
    `xi = (omega, v1, v2)` (angular velocity, then body-fixed linear velocity). The body cannot push
    itself directly along its second axis `xi_re = e3`: the task is to change its speed along that
    relative equilibrium (translation at constant velocity) by oscillating the two inputs, as the
    paper's `speed_control` does, from `initial_speed` to `target_speed`, while keeping the
    transverse velocity, the heading error and the lateral offset from the reference line small.

    The dynamics are `g_dot = g hat(xi)` and `xi_dot = -1/2 <xi : xi> + B u` with
    `I = diag(J, m, m)`, i.e. `J omega_dot = -h u2`, `m v1_dot = m omega v2 + u1`,
    `m v2_dot = -m omega v1 + u2`. They are integrated by a structure-preserving fourth-order
    Runge-Kutta-Munthe-Kaas method (`releq_gym.mechanics`) with the force held over each control
    step (zero-order hold) and `substeps` internal steps.

    ## Action Space

    `Box(-1, 1, (2,), float32)`. The applied body force is `u = max_force * clip(action, -1, 1)`:
    out-of-range actions are clipped; a non-finite action raises `ValueError`.

    | Num | Action | Min | Max |
    |-----|--------|-----|-----|
    | 0 | `u1 / max_force`, force along the body's first axis | -1 | 1 |
    | 1 | `u2 / max_force`, force of `b2` (torque `-h u2`, push along the 2nd axis) | -1 | 1 |

    ## Observation Space

    `Box(low, high, (8,), float32)`, every component clipped into the box (`L = xi_limit`):

    | Num | Observation | Min | Max |
    |-----|-------------|-----|-----|
    | 0 | `omega`, angular velocity | -L | L |
    | 1 | `v1`, body velocity along the first axis | -L | L |
    | 2 | `v2`, body velocity along the second axis | -L | L |
    | 3 | `target_speed` of the episode | -L | L |
    | 4 | `cos(t / 2)`, phase clock (period `4 pi`, one `change_speed` primitive) | -1 | 1 |
    | 5 | `sin(t / 2)` | -1 | 1 |
    | 6 | heading error in `(-pi, pi]` | -pi | pi |
    | 7 | lateral offset from the reference line (`D = offset_limit`, 1423 by default: never reached, see Arguments) | -D | D |

    The pose error is the class of `g_ref^{-1} g` modulo `exp(s xi_re)` on the reference's side,
    `g = g_ref exp(s e3) g_e`: the heading error is the angle of `g_ref^{-1} g` and the lateral
    offset the signed distance of the centre of mass from the line `{g_ref exp(s e3)}`, measured
    along `g_ref`'s first axis. This side of the quotient commutes with the left-invariant dynamics,
    so together with `xi` it is Markov; the along-track position `s` is not observed (see
    `releq_gym.envs.task`).

    ## Rewards

    Per step, with `speed` the coefficient of `xi_re` when `xi` is written in the basis
    `{b1, b2, xi_re}` (here `v2 + J omega / (h m)`, not `v2`):

    `r = -dt * (w_speed (speed - target)^2 + w_transverse |xi - speed xi_re|^2
    + w_pose |pose_error|^2 + w_force |action|^2)`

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

    `g = g_ref = I` (identity, or `options["g"]`), `xi = initial_speed * e3` (or `options["xi"]`),
    on the relative equilibrium. `initial_speed` and `target_speed` are numbers or `(low, high)`
    ranges sampled uniformly from `np_random` (default `(0.2, 0.4)` each). With
    `perturbation = p > 0`, six numbers `z ~ U(-1, 1)` are drawn and `xi += p z[:3]`,
    `g = g_ref exp(p z[3:])` (where not set by options). `reset(options=...)` accepts
    `"initial_speed"`, `"target_speed"`, `"g"`, `"xi"`.

    ## Episode End

    * Truncation: after `max_episode_steps` steps if that keyword is given (also as
      `gym.make(id, max_episode_steps=K)`), else after `round(duration / dt)` steps (default
      `64 pi` time units = 2048 steps). The environment truncates by itself (also unwrapped) and
      `env.spec.max_episode_steps` is this number, so `gym.make(id, duration=D)` runs the whole
      `D` and `TimeAwareObservation` sees the true length; `releq_gym.envs.episode_steps(duration,
      steps_per_period)` computes it.
    * Termination: only on divergence, a non-finite state or `|xi_i| > xi_limit` for some `i`
      (`info["diverged"] = True`), with the termination charge of the Rewards section. A
      non-finite component is observed at the edge of its box, never as zero.
    * `step()` after `terminated` or `truncated` without `reset()`, and `step()` before the first
      `reset()`, raise `RuntimeError`: an ended episode never continues (its termination charge is
      paid once).

    `info` always holds `g` (3x3), `xi`, `g_ref`, `t`, `speed`, `target_speed`, `force` (the
    applied `u`), `transverse_velocity` (`|xi - speed xi_re|`), `pose_error` (unclipped), the four
    cost terms, `diverged` and `termination_penalty`. `controller_state()` returns the same for
    the latest state.

    ## Arguments

    ```python
    import gymnasium as gym
    env = gym.make("ReleqPlanarBody-v0", render_mode="rgb_array", mass=1.0, inertia=1.0, arm=1.0)
    ```

    * `mass`, `inertia`, `arm`: `m`, `J`, `h`, positive and finite (`h > 0` for Assumption 2).
    * `steps_per_period=64`: `dt = 2 pi / steps_per_period`. `substeps=2` internal RKMK4 steps
      per control step (`4` is the "accurate" setting: energy and momentum drift below 1e-6
      over 1e4 steps from `|xi| <= 1`; the default keeps them below 1e-4 at twice the speed).
    * `duration=64 pi`, `max_force=0.5`, `initial_speed=(0.2, 0.4)`, `target_speed=(0.2, 0.4)`,
      `perturbation=0.0`, `reward_weights=None` (a mapping or 4 numbers), `xi_limit=5.0`,
      `offset_limit=None`, `render_mode=None` (`"human"` or `"rgb_array"`). `offset_limit=None`
      sets the lateral-offset bound to `sqrt(2) (xi_limit duration + perturbation) + 1` (1423 at
      the defaults), which the offset cannot reach before `|xi_i| > xi_limit` terminates the
      episode (`|d/dt offset| <= sqrt(2) xi_limit`), so that component is never clipped; a
      number sets a smaller box, in which the offset is clipped.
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
        mass: float = 1.0,
        inertia: float = 1.0,
        arm: float = 1.0,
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
        offset_limit: float | None = DEFAULT_OFFSET_LIMIT,
        max_episode_steps: int | None = None,
    ) -> None:
        self._arm = arm
        super().__init__(
            planar_body(mass, inertia, arm),
            render_mode=render_mode,
            max_episode_steps=max_episode_steps,
            parameters="mass, inertia, arm",
            physical={"mass": mass, "inertia": inertia, "arm": arm},
            builder=planar_body,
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
            pose_limit=(math.pi, _offset_limit(offset_limit, xi_limit, duration, perturbation)),
        )

    def _make_renderer(self) -> PlanarRenderer:
        assert self.render_mode is not None  # a renderer is made only when rendering
        return PlanarRenderer(self.render_mode, self.metadata["render_fps"], arm=float(self._arm))


class PlanarBodyVectorEnv(ReleqVectorEnv):
    """``num_envs`` planar bodies in one compiled batch, the vector entry point of ``ReleqPlanarBody-v0``
    (``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``).

    The same task, keywords, limits and time limit as :class:`PlanarBodyEnv` (every sub-environment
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
        mass: float = 1.0,
        inertia: float = 1.0,
        arm: float = 1.0,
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
        offset_limit: float | None = DEFAULT_OFFSET_LIMIT,
    ) -> None:
        super().__init__(
            planar_body(mass, inertia, arm),
            num_envs,
            max_episode_steps=max_episode_steps,
            render_mode=render_mode,
            info=info,
            num_threads=num_threads,
            parameters="mass, inertia, arm",
            physical={"mass": mass, "inertia": inertia, "arm": arm},
            builder=planar_body,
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
            pose_limit=(math.pi, _offset_limit(offset_limit, xi_limit, duration, perturbation)),
        )
