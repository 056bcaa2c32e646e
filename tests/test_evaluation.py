"""The shared evaluation loop: seeds, metrics (hand-computed values), agents, SB3 adapter."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import releq_gym  # noqa: F401
from agents.baselines import RandomAgent, ZeroAgent
from agents.evaluation import (
    EVALUATION_SEED_BASE,
    TRAIN_SEED_LIMIT,
    VALIDATION_SEED_BASE,
    check_training_seed,
    evaluate,
    evaluation_seeds,
    run_episode,
    summarize,
    validation_seeds,
)
from agents.registry import make_agent

SHORT: dict[str, Any] = {"duration": 8 * math.pi}  # 256 steps


class ScriptedSpeedEnv(gym.Env):
    """A stand-in with the contract's info keys whose speed follows a given sequence."""

    def __init__(self, speeds: list[float], target: float = 1.0, dt: float = 0.5) -> None:
        self.speeds = speeds
        self.target = target
        self.dt = dt
        self.max_force = 2.0
        self.observation_space = gym.spaces.Box(-10, 10, (1,), np.float32)
        self.action_space = gym.spaces.Box(-1, 1, (2,), np.float32)

    def _info(self) -> dict[str, Any]:
        return {
            "t": self.k * self.dt,
            "speed": self.speeds[self.k],
            "target_speed": self.target,
            "force": self.force,
            "transverse_velocity": 0.1 * self.k,
            "pose_error": np.array([3.0 * self.k, 4.0 * self.k]),
            "diverged": False,
        }

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        self.k = 0
        self.force = np.zeros(2)
        return np.zeros(1, np.float32), self._info()

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        self.k += 1
        self.force = self.max_force * np.clip(np.asarray(action, dtype=float), -1, 1)
        done = self.k == len(self.speeds) - 1
        return np.zeros(1, np.float32), -1.0, False, done, self._info()


class ConstantAgent:
    def __init__(self, action: list[float]) -> None:
        self.action = np.array(action, dtype=np.float32)

    def reset(self, obs: Any, info: Any) -> None:
        pass

    def act(self, obs: Any, info: Any) -> np.ndarray:
        return self.action


def test_seed_ranges_are_disjoint() -> None:
    test = set(evaluation_seeds(0, 1000)) | set(evaluation_seeds(3, 1000))
    validation = set(validation_seeds(5000))
    training = set(range(TRAIN_SEED_LIMIT))
    assert not (test & validation) and not (test & training) and not (validation & training)
    assert evaluation_seeds(2, 3) == [12_000, 12_001, 12_002]
    assert validation_seeds(2) == [VALIDATION_SEED_BASE, VALIDATION_SEED_BASE + 1]
    assert min(test) == EVALUATION_SEED_BASE
    check_training_seed(0, 8)
    with pytest.raises(ValueError, match="training range"):
        check_training_seed(TRAIN_SEED_LIMIT - 4, 8)
    with pytest.raises(ValueError):
        evaluation_seeds(-1, 3)
    with pytest.raises(ValueError):
        evaluation_seeds(0, 1001)


def test_time_to_target_is_the_entry_that_lasts() -> None:
    # within 0.01 of 1.0 at steps 2 (leaves again), then from step 4 on: t = 4 * 0.5 = 2.0
    env = ScriptedSpeedEnv([0.5, 0.9, 1.0, 0.9, 0.995, 1.0, 1.005])
    m = run_episode(env, ZeroAgent(env), seed=0)
    assert m["time_to_target"] == pytest.approx(2.0)
    assert m["final_speed_error"] == pytest.approx(0.005)
    assert m["return"] == -6.0 and m["length"] == 6.0 and m["duration"] == pytest.approx(3.0)
    # time averages over the steps: k = 1..6 -> mean k = 3.5; |pose| = 5k
    assert m["mean_transverse_velocity"] == pytest.approx(0.35)
    assert m["final_transverse_velocity"] == pytest.approx(0.6)
    assert m["mean_pose_error"] == pytest.approx(17.5)
    assert m["final_pose_error"] == pytest.approx(30.0)
    # never settles (last step outside) -> inf; on target from reset -> 0
    assert math.isinf(
        run_episode(ScriptedSpeedEnv([1.0, 1.0, 0.5]), ZeroAgent(env), 0)["time_to_target"]
    )
    assert (
        run_episode(ScriptedSpeedEnv([1.0, 1.0, 1.0]), ZeroAgent(env), 0)["time_to_target"] == 0.0
    )


def test_force_metrics_against_hand_values() -> None:
    env = ScriptedSpeedEnv([0.0] * 5)  # 4 steps of dt 0.5
    m = run_episode(env, ConstantAgent([1.0, -0.5]), seed=0)
    # u = (2, -1): |u|^2 = 5 over 2 time units
    assert m["control_effort"] == pytest.approx(10.0)
    assert m["peak_force"] == pytest.approx(2.0)
    assert m["saturation_fraction"] == 1.0
    m = run_episode(env, ConstantAgent([0.5, 0.0]), seed=0)
    assert m["saturation_fraction"] == 0.0 and m["peak_force"] == pytest.approx(1.0)
    assert m["wall_per_time_unit"] > 0


@pytest.mark.parametrize("env_id", ["ReleqPlanarBody-v0", "ReleqSatellite-v0"])
def test_zero_agent_in_the_real_environments(env_id: str) -> None:
    env = gym.make(env_id, **SHORT)
    same = run_episode(env, ZeroAgent(env), 1, options={"initial_speed": 0.3, "target_speed": 0.3})
    assert same["time_to_target"] == 0.0 and same["final_speed_error"] < 1e-9
    assert same["control_effort"] == 0.0 and same["peak_force"] == 0.0
    assert same["length"] == 256 and same["diverged"] == 0.0
    off = run_episode(env, ZeroAgent(env), 1, options={"initial_speed": 0.3, "target_speed": 0.35})
    assert math.isinf(off["time_to_target"])
    assert off["final_speed_error"] == pytest.approx(0.05, abs=1e-9)
    # raw return = - sum dt w_speed (speed - target)^2 over the steps
    weights: Any = getattr(env.unwrapped, "reward_weights")  # noqa: B009
    w = weights["speed"] if "speed" in weights else None
    if w is not None:
        assert off["return"] == pytest.approx(-w * 0.05**2 * 8 * math.pi, rel=1e-6)


def test_return_is_the_raw_sum_of_rewards() -> None:
    env = gym.make("ReleqSatellite-v0", **SHORT)
    agent = RandomAgent(env, seed=3)
    m = run_episode(env, agent, seed=10_000)
    agent = RandomAgent(env, seed=3)
    obs, info = env.reset(seed=10_000)
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, info = env.step(agent.act(obs, info))
        total += float(r)
        done = term or trunc
    assert m["return"] == pytest.approx(total, rel=0, abs=0)


def test_evaluate_is_deterministic_and_summarised() -> None:
    env = gym.make("ReleqPlanarBody-v0", **SHORT)
    seeds = evaluation_seeds(0, 3)
    a = evaluate(env, RandomAgent(env, 0), seeds, agent_name="random")
    b = evaluate(env, RandomAgent(env, 0), seeds, agent_name="random")
    assert [e["return"] for e in a.episodes] == [e["return"] for e in b.episodes]
    assert a.column("seed").tolist() == seeds
    s = summarize(a.episodes)
    assert s["return_mean"] == pytest.approx(np.mean(a.column("return")))
    assert "final_speed_error_median" in s


def test_agent_counters_are_collected() -> None:
    class Counting(ConstantAgent):
        @property
        def episode_stats(self) -> dict[str, Any]:
            return {"n_failures": 2, "last_status": "ok", "solve_seconds_mean": 0.5}

    env = ScriptedSpeedEnv([0.0] * 3)
    m = run_episode(env, Counting([0.0, 0.0]), seed=0)
    assert m["agent_n_failures"] == 2.0 and m["agent_solve_seconds_mean"] == 0.5
    assert "agent_last_status" not in m


def test_make_agent_errors(tmp_path: Any) -> None:
    env = gym.make("ReleqSatellite-v0", **SHORT)
    assert isinstance(make_agent("zero", env), ZeroAgent)
    with pytest.raises(ValueError, match="unknown agent"):
        make_agent("dqn", env)
    with pytest.raises(ValueError, match="--model"):
        make_agent("ppo", env)
    with pytest.raises(FileNotFoundError):
        make_agent("ppo", env, model=str(tmp_path / "missing.zip"))
    with pytest.raises(FileNotFoundError, match="no model.zip"):
        make_agent("ppo", env, model=str(tmp_path))


def test_scripted_agent_through_the_loop() -> None:
    pytest.importorskip("agents.speed_control")
    env = gym.make("ReleqSatellite-v0", **SHORT)
    agent = make_agent("scripted", env, epsilon=0.1)
    m = run_episode(env, agent, seed=10_000, options={"initial_speed": 0.3, "target_speed": 0.3})
    assert m["length"] == 256 and m["saturation_fraction"] == 0.0


def test_sb3_adapter_normalises_with_frozen_statistics(tmp_path: Any) -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.callbacks import frozen_copy as _frozen_copy
    from agents.env_factory import make_train_env
    from agents.loading import SB3Agent

    venv = VecNormalize(make_train_env("ReleqSatellite-v0", 2, 0, SHORT))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(128)
    frozen = _frozen_copy(venv)
    mean_before = frozen.obs_rms.mean.copy()
    agent = SB3Agent(model, frozen)
    env = gym.make("ReleqSatellite-v0", **SHORT)
    obs, info = env.reset(seed=10_000)
    normalized: Any = venv.normalize_obs(obs[None])
    expected, _ = model.predict(normalized[0], deterministic=True)
    np.testing.assert_array_equal(agent.act(obs, info), expected)
    run_episode(env, agent, seed=10_001)
    np.testing.assert_array_equal(frozen.obs_rms.mean, mean_before)  # never updated
    assert frozen.training is False and frozen.norm_reward is False


@pytest.mark.parametrize("env_id", ["ReleqPlanarBody-v0", "ReleqSatellite-v0"])
def test_learning_curve_levels_are_on_the_validation_episodes(env_id: str) -> None:
    from agents.evaluation import validation_seeds
    from experiments.learning_curves import validation_levels

    short: dict[str, Any] = {"duration": 8 * math.pi}
    level = validation_levels(env_id, 3, short, algo="zero")
    # zero force stays on the relative equilibrium: return = -w_speed T (initial - target)^2
    env = gym.make(env_id, **short)
    expected = []
    for seed in validation_seeds(3):
        _, info = env.reset(seed=seed)
        gap = info["speed"] - info["target_speed"]
        weights: Any = getattr(env.unwrapped, "reward_weights")  # noqa: B009
        expected.append(-weights["speed"] * 8 * math.pi * gap**2)
    assert level["label"] == "zero"
    assert level["return"] == pytest.approx(np.mean(expected), rel=1e-9)
    scripted = validation_levels(env_id, 3, short)
    # two primitives do not reach every target, but they get closer than zero force
    assert scripted["return"] > level["return"]
    assert scripted["speed_error"] < level["speed_error"]
