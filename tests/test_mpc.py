"""The MPC baseline (agents/mpc.py): model = the env's system, reaches targets, fallbacks."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

ca = pytest.importorskip("casadi")

import releq_gym  # noqa: E402,F401 - registers the ids
from agents.evaluation import run_episode  # noqa: E402
from agents.mpc import MPCAgent, load_config  # noqa: E402
from agents.registry import make_agent  # noqa: E402

ENV_IDS = list(releq_gym.env_ids())
SHORT = 4.0 * math.pi  # one primitive of the scripted agent; 128 steps


def _env(env_id: str, duration: float = SHORT) -> gym.Env:
    return gym.make(env_id, duration=duration)


def test_config_defaults_in_code_and_validated():
    from pathlib import Path

    import yaml

    from agents.mpc import DEFAULT_CONFIG, _merge

    assert load_config() == DEFAULT_CONFIG  # the one default, in code (no file is read)
    config = load_config({"horizon": 7, "solver": {"max_iter": 3}})
    assert config["horizon"] == 7 and config["solver"]["max_iter"] == 3
    assert config["solver"]["tol"] == load_config()["solver"]["tol"]  # nested keys merge
    # the example override file of experiments/ changes nothing and validates
    path = Path(__file__).resolve().parents[1] / "experiments" / "mpc.yml"
    assert _merge(DEFAULT_CONFIG, yaml.safe_load(path.read_text()) or {}) == DEFAULT_CONFIG
    assert load_config(path) == DEFAULT_CONFIG
    with pytest.raises(ValueError, match="unknown MPC config keys"):
        load_config({"horizn": 7})
    with pytest.raises(ValueError, match="positive integer"):
        load_config({"horizon": 0})


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_model_is_the_environment_system(env_id):
    """The symbolic step equals the environment's transition (RK4 vs RKMK4, O(dt^5))."""
    env = _env(env_id)
    agent = MPCAgent(env, {"horizon": 2})
    system = env.unwrapped.system
    rng = np.random.default_rng(1)
    _, info = env.reset(seed=0, options={"initial_speed": 0.3, "target_speed": 0.3})
    for _ in range(5):
        action = rng.uniform(-1, 1, system.m).astype(np.float32)
        x0, target = agent.measured_state(info)
        x1, cost = agent._model.env_step(x0, action, target)
        _, reward, _, _, info = env.step(action)
        x_env, _ = agent.measured_state(info)
        assert np.max(np.abs(np.asarray(x1).ravel() - x_env)) < 1e-6
        # the stage cost is the negative reward (pose term through its smooth surrogate)
        assert float(cost) == pytest.approx(-reward, rel=1e-3, abs=1e-7)
    # the continuous-time field is eq. (3) and eq. (1) of the MechanicalSystem
    for _ in range(5):
        xi = rng.normal(size=system.n)
        h0 = system.group.exp(rng.normal(size=system.n))
        a = rng.uniform(-1, 1, system.m)
        rhs = np.asarray(agent._model.f(np.concatenate([xi, h0.reshape(-1, order="F")]), a)).ravel()
        expected = system.velocity_rhs(xi, env.unwrapped.max_force * a)
        assert np.allclose(rhs[: system.n], expected, atol=1e-12)
        h_dot = h0 @ system.group.hat(xi)
        k = system.group.matrix_dim
        assert np.allclose(rhs[system.n :].reshape(k, k, order="F"), h_dot, atol=1e-12)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reaches_target_within_bound(env_id):
    """Speed change 0.2 -> 0.3 within one primitive (4 pi), through the shared evaluation loop."""
    env = _env(env_id)
    agent = make_agent("mpc", env)
    actions = []
    act = agent.act

    def recording_act(obs, info):
        action = act(obs, info)
        actions.append(action)
        return action

    agent.act = recording_act
    metrics = run_episode(env, agent, seed=0, options={"initial_speed": 0.2, "target_speed": 0.3})
    actions = np.array(actions)
    assert actions.dtype == np.float32 and np.all(np.abs(actions) <= 1.0)
    assert metrics["peak_force"] <= env.unwrapped.max_force * (1 + 1e-9)
    assert metrics["final_speed_error"] < 1e-2
    assert metrics["time_to_target"] < SHORT / 2
    assert metrics["final_transverse_velocity"] < 1e-2
    assert metrics["agent_n_solves"] == math.ceil(metrics["length"] / agent.replan_every)
    assert metrics["agent_n_failures"] == 0
    assert metrics["agent_solve_seconds_mean"] > 0


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_default_budget_no_fallback(env_id):
    """At the default per-solve budget no re-plan falls back (SE(3) once failed every solve and
    applied zero force): the cold first solve converges in a few tens of IPOPT iterations and the
    warm-started re-plans in a few."""
    env = _env(env_id, duration=16 * 2 * math.pi / 64)  # 16 steps: 4 re-plans
    agent = MPCAgent(env)
    obs, info = env.reset(seed=10000)
    agent.reset(obs, info)
    iterations = []
    for _ in range(16):
        before = agent.stats["iterations_total"]
        action = agent.act(obs, info)
        iterations.append(agent.stats["iterations_total"] - before)
        obs, _, _, _, info = env.step(action)
    stats = agent.episode_stats
    assert stats["n_solves"] == 4 and stats["n_seeded"] == 1
    assert stats["n_failures"] == 0 and stats["n_fallbacks"] == 0
    assert stats["n_zero_fallbacks"] == 0 and stats["n_fallback_steps"] == 0
    assert stats["last_status"] == "Solve_Succeeded"
    solves = [i for i in iterations if i > 0]
    assert solves[0] < 60, solves  # the seeded cold solve (186 on SE(3) with a fixed seed)
    assert max(solves[1:]) <= 10, solves  # warm-started re-plans
    assert agent.plan is not None and np.any(agent.plan != 0)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reduced_state_is_exact(env_id):
    """The NLP's state keeps the rows of h the pose cost reads; its interval equals the full
    model's environment steps on those rows, and the cost is the same."""
    env = _env(env_id)
    agent = MPCAgent(env, {"horizon": 2})
    model = agent._model
    k = env.unwrapped.system.group.matrix_dim
    assert model.nx == model.n + len(model.rows) * k < model.nx_full
    _, info = env.reset(seed=3, options={"initial_speed": 0.25, "target_speed": 0.3})
    x_full, target = agent.measured_state(info)
    rng = np.random.default_rng(2)
    for _ in range(3):
        a = rng.uniform(-1, 1, model.m)
        x_red, cost_red = model.interval(model.reduce(x_full), a, target)
        cost = 0.0
        for _ in range(model.spi):
            x_full, c = model.env_step(x_full, a, target)
            x_full = np.asarray(x_full).ravel()
            cost += float(c)
        assert np.allclose(np.asarray(x_red).ravel(), model.reduce(x_full), atol=1e-12)
        assert float(cost_red) == pytest.approx(cost, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_cold_solve_from_the_small_seed(env_id):
    """From the small seeded excitation the first (cold) solve converges in a few tens of
    iterations to a plan that moves the speed, up and down (on SE(3) a seed of amplitude 0.3 led
    IPOPT to local minima 30-300 times costlier after 100-500 iterations)."""
    env = _env(env_id)
    agent = MPCAgent(env)
    for initial, target in ((0.2, 0.3), (0.4, 0.3)):
        options = {"initial_speed": initial, "target_speed": target}
        obs, info = env.reset(seed=0, options=options)
        agent.reset(obs, info)
        agent.act(obs, info)
        stats = agent.episode_stats
        assert stats["n_seeded"] == 1 and stats["n_failures"] == 0, stats["last_status"]
        assert stats["iterations_total"] < 60
        predicted = agent.predicted_trajectory()
        assert predicted is not None
        assert abs(predicted["speed"][-1] - target) < 0.1 * abs(initial - target)
        assert agent.plan is not None and np.abs(agent.plan).max() > 0.1


def test_cpu_time_limit_falls_back_to_zero_without_crashing():
    env = _env("ReleqSatellite-v0", duration=32 * 2 * math.pi / 64)  # 32 steps
    agent = MPCAgent(env, {"solver": {"max_cpu_time": 1e-9}})
    metrics = run_episode(env, agent, seed=0, options={"initial_speed": 0.2, "target_speed": 0.3})
    stats = agent.episode_stats
    assert metrics["length"] == 32
    assert stats["n_solves"] == 8 and stats["n_failures"] == 8 and stats["n_fallbacks"] == 8
    assert stats["n_zero_fallbacks"] == 8  # no plan ever existed
    assert stats["n_fallback_steps"] == 32
    assert "CpuTime" in stats["last_status"]
    assert metrics["control_effort"] == 0.0
    assert agent.stats["n_failures"] == 8  # cumulative counters too


def test_injected_solver_failure_uses_previous_plan():
    env = _env("ReleqPlanarBody-v0")
    agent = MPCAgent(env)
    obs, info = env.reset(seed=0, options={"initial_speed": 0.2, "target_speed": 0.3})
    agent.reset(obs, info)
    first = agent.act(obs, info)  # one successful solve
    plan = agent.plan.copy()
    assert agent.stats["n_failures"] == 0 and np.any(plan != 0)

    def broken(args):
        raise RuntimeError("injected")

    agent._solve = broken
    taken = [first]
    for _ in range(3 * agent.replan_every - 1):
        obs, _, _, _, info = env.step(taken[-1])
        taken.append(agent.act(obs, info))
    taken = np.array(taken)
    expected = np.repeat(plan, agent.spi, axis=0)[: len(taken)].astype(np.float32)
    assert np.array_equal(taken, expected)
    stats = agent.episode_stats
    assert stats["n_failures"] == 2 and stats["n_fallbacks"] == 2 and stats["n_zero_fallbacks"] == 0
    assert stats["last_status"].startswith("exception: RuntimeError")
    # past the end of the stale plan: zero force
    assert np.all(agent._planned_action(agent._plan_start + agent.spi * agent.horizon) == 0)


def test_tradeoff_outputs_from_rows(tmp_path):
    """experiments.tradeoff writes table, CSV and plot (incl. not-reached points and notes)."""
    pytest.importorskip("matplotlib")
    from experiments import tradeoff

    rows = []
    for env_id in ENV_IDS:
        for agent, setting, t_hit in (("scripted", "eps=0.1", 116.0), ("mpc", "H=25x4", math.inf)):
            rows.append(
                {
                    "env_id": env_id,
                    "agent": agent,
                    "setting": setting,
                    "reached": math.isfinite(t_hit),
                    "time_to_target": t_hit,
                    "effort_to_target": 2.5 if math.isfinite(t_hit) else math.nan,
                    "control_effort": 3.0,
                    "duration": 200.0,
                    "note": "",
                }
            )
        rows.append({"env_id": env_id, "agent": "ppo", "setting": "-", "note": "skipped: none"})
    tradeoff.write_csv(rows, tmp_path / "t.csv")
    tradeoff.write_markdown(rows, tmp_path / "t.md", "# header")
    tradeoff.plot(rows, tmp_path / "t.png", "title")
    text = (tmp_path / "t.md").read_text()
    assert "| scripted | eps=0.1 | 116 |" in text and "| inf |" in text and "skipped: none" in text
    assert (tmp_path / "t.png").stat().st_size > 1000
    assert len((tmp_path / "t.csv").read_text().splitlines()) == 1 + len(rows)
