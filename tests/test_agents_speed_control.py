"""The scripted speed_control agent in the environments: accuracy against the continuous-time
reference, reaching the target, no saturation, the SB3 adapter, and bad use."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import releq_gym
from agents.speed_control import SpeedControlAgent, SpeedControlPolicy
from releq_gym.control import speed_control

IDS = list(releq_gym.env_ids())


def base(env: gym.Env) -> Any:
    """``env.unwrapped`` with the releq attributes (``system``, ``max_force``, ``duration``)."""
    return env.unwrapped


def run(env, agent, seed=0, options=None, steps=None):
    obs, info = env.reset(seed=seed, options=options)
    agent.reset(obs, info)
    actions, total = [], 0.0
    k = 0
    while True:
        action = agent.act(obs, info)
        actions.append(np.array(action))
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        k += 1
        if terminated or truncated or (steps is not None and k >= steps):
            break
    return np.array(actions), info, total


#: steps per 2 pi at which the sampled agent is within 2x of the continuous reference, where the
#: default (64) is not: the underwater vehicle's controls reach the 20th harmonic, and at 64 steps
#: its error per primitive is about 30x the reference (7.5e-4 against 2.6e-5; 1.9e-4 at 128,
#: 5.4e-5 at 256, 3.4e-5 at 384, 2.9e-5 at 512: second order in dt).
STEPS_WITHIN_2X = {"ReleqUnderwaterVehicle-v0": 512}


@pytest.mark.parametrize("env_id", IDS)
def test_sampled_agent_within_2x_of_continuous_reference(env_id):
    """eps = 0.1, rho = 1, from the RE at speed 0.3, default steps_per_period (64; see
    STEPS_WITHIN_2X for the exceptions): the velocity error after each primitive is within 2x of
    the continuous-time reference; no saturation."""
    from releq_gym.envs import episode_steps

    steps = STEPS_WITHIN_2X.get(env_id)
    if steps is None:
        env = gym.make(env_id)
        steps = 64
    else:
        env = gym.make(
            env_id, steps_per_period=steps, max_episode_steps=episode_steps(64 * math.pi, steps)
        )
    agent = SpeedControlAgent(env, epsilon=0.1, rho=1.0)
    n_primitives = 4
    run(
        env,
        agent,
        options={"initial_speed": 0.3, "target_speed": 0.3},
        steps=n_primitives * 2 * steps + 1,
    )  # the last act() measures
    system = base(env).system
    sampled = np.array(
        [np.linalg.norm(p.xi_end - p.sigma_next * system.xi_re) for p in agent.primitives]
    )
    reference = speed_control(
        system,
        0.1,
        1.0,
        n_primitives,
        0.3,
        np.eye(system.group.matrix_dim),
        0.3 * system.xi_re,
        samples_per_period=0,
    ).velocity_error()[1:]
    assert len(sampled) == n_primitives
    np.testing.assert_allclose(
        [p.sigma_next for p in agent.primitives], 0.3 + 0.01 * np.arange(1, 5)
    )
    assert np.all(sampled <= 2.0 * reference), (sampled, reference)
    assert agent.saturated_steps == 0
    assert agent.peak_force < base(env).max_force


@pytest.mark.parametrize("env_id", IDS)
def test_average_sampling_is_also_accurate(env_id):
    """Sampling by the step average (4-point Gauss-Legendre) is as good as the midpoint, within 3x
    (measured: 8.7e-5 against 6.0e-5 on the planar body; the step's start would be 100x worse, see
    agents.speed_control)."""
    env = gym.make(env_id)
    errors = {}
    for sampling in ("midpoint", "average"):
        agent = SpeedControlAgent(env, epsilon=0.1, rho=1.0, sampling=sampling)
        run(env, agent, options={"initial_speed": 0.3, "target_speed": 0.3}, steps=257)
        system = base(env).system
        p = agent.primitives[-1]
        errors[sampling] = np.linalg.norm(p.xi_end - p.sigma_next * system.xi_re)
    assert errors["average"] < 3 * errors["midpoint"]


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("initial,target", [(0.2, 0.4), (0.4, 0.2), (0.3, 0.25), (0.33, 0.33)])
def test_reaches_the_target(env_id, initial, target):
    env = gym.make(env_id)
    agent = SpeedControlAgent(env, epsilon=0.1)
    actions, info, _ = run(env, agent, options={"initial_speed": initial, "target_speed": target})
    assert info["t"] == pytest.approx(base(env).duration)
    assert abs(info["speed"] - target) < 1e-3
    assert info["transverse_velocity"] < 1e-3
    assert np.linalg.norm(info["pose_error"]) < 5e-3
    assert np.all(np.abs(actions) <= 1.0)
    assert agent.saturated_steps == 0
    assert agent.peak_force <= 0.8 * base(env).max_force
    # the rho schedule: |rho| <= 2, then holds (rho = 0) once the reference speed is the target
    rhos = [p.rho for p in agent.primitives]
    assert max(abs(r) for r in rhos) <= 2.0
    needed = math.ceil(round(abs(target - initial) / (0.01 * 2.0), 9))
    assert all(r == 0.0 for r in rhos[needed:])
    assert agent.sigma == target


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_adapter_gives_the_same_actions(env_id):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.evaluation import evaluate_policy

    env = gym.make(env_id)
    direct, _, direct_return = run(env, SpeedControlAgent(env, epsilon=0.1), seed=7)

    single = gym.make(env_id)
    policy = SpeedControlPolicy(single, epsilon=0.1)
    obs, _ = single.reset(seed=7)
    adapted = []
    for _ in range(len(direct)):
        action, _ = policy.predict(obs)
        adapted.append(action)
        obs, *_ = single.step(action)
    np.testing.assert_array_equal(np.array(adapted), direct)

    venv = make_vec_env(env_id, n_envs=1, seed=7)
    vec_policy = SpeedControlPolicy(venv, epsilon=0.1)
    vec_obs: Any = venv.reset()
    vec_actions = []
    episode_start = np.ones(1, dtype=bool)
    for _ in range(len(direct)):
        action, _ = vec_policy.predict(vec_obs, episode_start=episode_start)
        vec_actions.append(action[0])
        vec_obs, _, dones, _ = venv.step(action)
        episode_start = dones
    np.testing.assert_array_equal(np.array(vec_actions), direct)

    mean, _ = evaluate_policy(vec_policy, venv, n_eval_episodes=2, deterministic=True)
    assert isinstance(mean, float) and mean > -60.0


def test_bad_use():
    env = gym.make("ReleqPlanarBody-v0")
    agent = SpeedControlAgent(env)
    obs, info = env.reset(seed=0)
    with pytest.raises(RuntimeError, match="reset"):
        agent.act(obs, info)
    for bad in (0.0, 1.0, -0.1, float("nan")):
        with pytest.raises(ValueError, match="epsilon"):
            SpeedControlAgent(env, epsilon=bad)
    with pytest.raises(ValueError, match="rho"):
        SpeedControlAgent(env, rho=float("inf"))
    with pytest.raises(ValueError, match="sampling"):
        SpeedControlAgent(env, sampling="start")

    class Fake:
        unwrapped = None

    fake = Fake()
    fake.unwrapped = type("U", (), {"system": base(env).system, "dt": 0.1, "max_force": 1.0})()
    with pytest.raises(ValueError, match="integer"):
        SpeedControlAgent(fake)
    # skipping steps is detected at the next segment boundary
    agent.reset(obs, info)
    for _ in range(64):
        agent.act(obs, info)
    with pytest.raises(RuntimeError, match="once per environment step"):
        agent.act(obs, info)


def test_finer_steps_approach_the_continuous_reference():
    """Satellite, sigma = 0.3, rho = 1, midpoint sampling: about 3.4e-4 at 64 steps per
    2 pi and 2.3e-4 (the continuous-time value) at 128."""
    from releq_gym.envs import episode_steps

    errors = {}
    for steps in (64, 128):
        env = gym.make(
            "ReleqSatellite-v0",
            steps_per_period=steps,
            max_episode_steps=episode_steps(64 * math.pi, steps),
        )
        agent = SpeedControlAgent(env, epsilon=0.1, rho=1.0)
        run(env, agent, options={"initial_speed": 0.3, "target_speed": 0.3}, steps=2 * steps + 1)
        p = agent.primitives[0]
        errors[steps] = np.linalg.norm(p.xi_end - p.sigma_next * base(env).system.xi_re)
    assert errors[64] == pytest.approx(3.4e-4, rel=0.1)
    assert errors[128] == pytest.approx(2.3e-4, rel=0.1)
