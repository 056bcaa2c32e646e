"""A rigid body in an ideal fluid on SE(3) with five thrusters as an environment
(``ReleqUnderwaterVehicle-v0``)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ..systems import UNDERWATER_INERTIA, UNDERWATER_MASSES, underwater_vehicle
from .base import ReleqEnv
from .config import (
    DEFAULT_DURATION,
    DEFAULT_SPEED_RANGE,
    DEFAULT_STEPS_PER_PERIOD,
    DEFAULT_SUBSTEPS,
    DEFAULT_XI_LIMIT,
)
from .rendering import VehicleRenderer
from .vector import ReleqVectorEnv

#: The scripted agent (eps = 0.1, rho_max = 2) peaks at PEAK_SCRIPTED_FORCE over the default
#: speed range; the bound leaves it at most 80% of max_force (see the class docstring).
PEAK_SCRIPTED_FORCE = 1.5
DEFAULT_MAX_FORCE = 2.0


class UnderwaterVehicleEnv(ReleqEnv):
    r"""
    ## Description

    A rigid body submerged in an ideal fluid (Kirchhoff's equations) on SE(3), configuration
    `g = [[R, p], [0, 1]]`, body velocity `xi = (omega, v)` (angular first), inertia
    `I = diag(J1, J2, J3, m1, m2, m3)` whose entries include the fluid's added inertia and added
    mass (`releq_gym.systems.underwater_vehicle`). Five body-fixed inputs: torques about the three
    body axes and forces along the second and third (sway, heave); there is **no surge thruster**.
    The steady glide along the first body axis, `xi_re = e4 = (0, 0, 0, 1, 0, 0)`, is a relative
    equilibrium; the task is to change the surge speed `v1` from `initial_speed` to
    `target_speed` using only the transverse inputs, keeping the transverse velocity, the attitude
    error and the lateral offset from the reference line small with little force.

    Physics. With momenta `Pi = J omega`, `P = m v` the equations are
    `Pi_dot = Pi x omega + P x v + tau`, `P_dot = P x omega + F`. The term `P x v` is the
    **Munk moment**: for a prolate body (`m1 < m2, m3`, the default `masses = (1, 2, 2.4)`) it
    turns a body gliding along its long axis broadside, so the steady glide is **unstable**, as
    the satellite's spin about its intermediate axis is: linearised at `sigma xi_re` there are two
    pairs of real eigenvalues `+-sigma sqrt(m1 (m3 - m1) / (J2 m3))` (pitch-heave) and
    `+-sigma sqrt(m1 (m2 - m1) / (J3 m2))` (yaw-sway). The surge speed can only be changed
    through the transverse motion: the surge component of the symmetric product `<b3 : b4>`
    (yaw torque with sway force) is `-1 / (J3 m1) != 0` (Assumption 2). Assumptions 1-5 hold for
    every positive parameter set. Integration as for the other ids (RKMK4, zero-order hold,
    `substeps` internal steps; `R` stays a rotation to rounding).

    ## Action Space

    `Box(-1, 1, (5,), float32)`. The applied input is `u = max_force * clip(action, -1, 1)`;
    a non-finite action raises `ValueError`.

    | Num | Action | Min | Max |
    |-----|--------|-----|-----|
    | 0-2 | `u1..u3 / max_force`, torques about body axes 1, 2, 3 | -1 | 1 |
    | 3 | `u4 / max_force`, force along body axis 2 (sway) | -1 | 1 |
    | 4 | `u5 / max_force`, force along body axis 3 (heave) | -1 | 1 |

    ## Observation Space

    `Box(low, high, (14,), float32)`, every component clipped into the box (`L = xi_limit`,
    `D` the offset bound, `sqrt(3) (xi_limit duration + perturbation) + 1`, never reached before
    the velocity bound ends the episode):

    | Num | Observation | Min | Max |
    |-----|-------------|-----|-----|
    | 0-2 | body angular velocity `omega` | -L | L |
    | 3-5 | body linear velocity `v` (surge, sway, heave) | -L | L |
    | 6 | `target_speed` of the episode | -L | L |
    | 7 | `cos(t / 2)`, phase clock (period `4 pi`, one `change_speed` primitive) | -1 | 1 |
    | 8 | `sin(t / 2)` | -1 | 1 |
    | 9-11 | attitude error: rotation vector `log(R_ref^T R)` | -pi | pi |
    | 12-13 | lateral offset: components 2, 3 of `R_ref^T (p - p_ref)` | -D | D |

    The pose error (components 9-13) is the class of `h = g_ref^{-1} g` modulo
    `exp(s xi_re)` on the reference's side (`g = g_ref exp(s e4) g_e`, a shift along the
    reference line): the distance travelled along the line is not observed; the rest is
    Markov together with `xi` (`releq_gym.mechanics.pose`).

    ## Rewards

    As for the other ids (`releq_gym.envs.task`), with `speed = v1` (the coefficient of
    `xi_re` in the basis `{b1, ..., b5, xi_re}`):
    `r = -dt * (w_speed (speed - target)^2 + w_transverse |xi - speed e4|^2
    + w_pose |pose_error|^2 + w_force |action|^2)`, default weights 100, 1, 1, 0.1, the terms
    computed from the observed (clipped) quantities; the terminating step adds the termination
    charge. `reward_threshold` (-21.0) is the scripted agent's mean return over the 50 test
    episodes (reset seeds 10000-10049) rounded down.

    ## Starting State

    `g = g_ref = I` (or `options["g"]`, a 4x4 element of SE(3)), `xi = initial_speed * e4` (or
    `options["xi"]`, 6 numbers), on the relative equilibrium; `initial_speed`, `target_speed`
    numbers or `(low, high)` ranges (default `(0.2, 0.4)`), sampled from `np_random`. With
    `perturbation = p > 0`, twelve numbers `z ~ U(-1, 1)`: `xi += p z[:6]`,
    `g = g_ref exp(p z[6:])`. `reset(options=...)` accepts `"initial_speed"`,
    `"target_speed"`, `"g"`, `"xi"`.

    ## Episode End

    As for the other ids: truncation after `max_episode_steps` (else `round(duration / dt)`,
    2048 steps by default), reported as `env.spec.max_episode_steps`; termination on
    divergence (a non-finite state or `|xi_i| > xi_limit`) with the termination charge;
    `step()` after the end without `reset()` raises `RuntimeError`.

    `info` holds the same keys as for the other ids, with the shapes of this system: `g` and
    `g_ref` `(4, 4)`, `xi` `(6,)`, `force` `(5,)` (the applied `u`), `pose_error` `(5,)`; `t`,
    `speed`, `target_speed`, `transverse_velocity` (`|xi - speed e4|`), the four cost terms,
    `diverged` and `termination_penalty` are numbers.

    ## Arguments

    ```python
    import gymnasium as gym
    env = gym.make("ReleqUnderwaterVehicle-v0", inertia=(0.5, 1.5, 1.8), masses=(1.0, 2.0, 2.4))
    ```

    * `inertia=(J1, J2, J3)`, `masses=(m1, m2, m3)`: positive and finite (a `ValueError` names
      the parameter).
    * `max_force=2.0`: the bound on every input. The scripted agent (`eps = 0.1`,
      `rho_max = 2`) peaks at `|u_i| = 1.50` over the default speed range (grid
      `{0.2, 0.225, ..., 0.4}^2`, worst change `0.4 -> 0.2`), 75% of it.
    * `steps_per_period=64`, `substeps=2`, `duration=64 pi`, `initial_speed=(0.2, 0.4)`,
      `target_speed=(0.2, 0.4)`, `perturbation=0.0`, `reward_weights=None`, `xi_limit=5.0`,
      `render_mode=None` (`"human"` or `"rgb_array"`), `max_episode_steps=None`: as for the
      other ids, with the same limits (`releq_gym.envs.config`).

    The unwrapped environment exposes the same read-only attributes as the other ids
    (`system`, `dt`, `max_force`, ..., `observation_layout`, `physical_parameters`) and
    `set_parameters(inertia=..., masses=...)`.

    Perturbations (off by default): `randomize={keyword: w}` draws the physical keywords of each
    episode as `nominal (1 + w u)`, `u ~ U(-1, 1)` per component, from `np_random` at `reset`
    (relative half-widths `0 <= w < 1`; `info["parameters"]` holds the drawn values, `system`
    stays the nominal one; `releq_gym.envs.randomize`). `set_external_force(f)` holds an
    external body force `f` (`n` numbers, the dual basis of `system`'s algebra; any direction,
    matched or not) from the next step on, added to `F u` in the kernel.

    ## Rendering

    `"rgb_array"`: a 400 x 400 3-D view of the body axes at the body's position, the path of its
    centre and the reference line `{g_ref exp(s e4)}` (dashed); `"human"` in a matplotlib window.

    ## Version History

    * v0: Initial version.
    """

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        inertia: Sequence[float] = UNDERWATER_INERTIA,
        masses: Sequence[float] = UNDERWATER_MASSES,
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
            underwater_vehicle(inertia, masses),
            render_mode=render_mode,
            max_episode_steps=max_episode_steps,
            parameters="inertia, masses",
            physical={"inertia": inertia, "masses": masses},
            builder=underwater_vehicle,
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
        )

    def _make_renderer(self) -> VehicleRenderer:
        assert self.render_mode is not None  # a renderer is made only when rendering
        return VehicleRenderer(self.render_mode, self.metadata["render_fps"])


class UnderwaterVehicleVectorEnv(ReleqVectorEnv):
    """``num_envs`` underwater vehicles in one compiled batch, the vector entry point of
    ``ReleqUnderwaterVehicle-v0`` (``gym.make_vec(id, num_envs=N,
    vectorization_mode="vector_entry_point")``).

    The same task, keywords, limits and time limit as :class:`UnderwaterVehicleEnv` (every
    sub-environment reproduces it bit for bit for the same seeds and actions) plus ``num_envs``,
    ``info`` (``"lazy"``, ``"full"`` or ``"none"``: when the batched ``info`` is built) and
    ``num_threads`` (``randomize`` draws per sub-environment, from its own generator); Gymnasium
    1.x vector semantics as documented in :mod:`releq_gym.envs.vector`. It does not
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
        inertia: Sequence[float] = UNDERWATER_INERTIA,
        masses: Sequence[float] = UNDERWATER_MASSES,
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
            underwater_vehicle(inertia, masses),
            num_envs,
            max_episode_steps=max_episode_steps,
            render_mode=render_mode,
            info=info,
            num_threads=num_threads,
            parameters="inertia, masses",
            physical={"inertia": inertia, "masses": masses},
            builder=underwater_vehicle,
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
        )
