"""The agent registry: names, options, construction, and a new agent in one entry."""

from __future__ import annotations

import math
import subprocess
import sys
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import releq_gym  # noqa: F401 - registers the ids
from agents.baselines import RandomAgent, ZeroAgent
from agents.registry import (
    AGENT_NAMES,
    AGENTS,
    SB3_ALGOS,
    AgentEntry,
    AgentOption,
    agent_entry,
    agent_options,
    make_agent,
    register,
)

SHORT: dict[str, Any] = {"duration": 8 * math.pi}


def test_names_and_kinds() -> None:
    assert AGENT_NAMES == tuple(AGENTS)
    assert {"zero", "random", "scripted", "mpc", *SB3_ALGOS} <= set(AGENT_NAMES)
    assert [n for n in AGENT_NAMES if AGENTS[n].trained] == list(SB3_ALGOS)
    for name in AGENT_NAMES:
        module, _, attr = AGENTS[name].target.partition(":")
        assert module.startswith("agents.") and attr


def test_options_describe_the_constructors() -> None:
    scripted = {o.name: o for o in agent_entry("scripted").options}
    assert scripted["epsilon"].default == 0.1 and scripted["epsilon"].flag == "--epsilon"
    assert scripted["rho"].default is None and scripted["rho"].type("0.5") == 0.5
    assert scripted["rho"].type("none") is None
    assert [o.name for o in agent_entry("mpc").options] == ["config"]
    ppo = {o.name: o for o in agent_entry("ppo").options}
    assert ppo["deterministic"].action == "store_false" and ppo["deterministic"].default is True
    assert {"allow_env_mismatch", "allow_unnormalized"} <= set(ppo)
    flags = agent_options()
    assert {"--epsilon", "--rho", "--mpc-config", "--allow-env-mismatch"} <= set(flags)
    assert len(flags) == len(set(flags))


def test_option_defaults_are_the_constructors_defaults() -> None:
    import inspect

    for entry in AGENTS.values():
        if entry.name == "mpc":
            pytest.importorskip("casadi")
        parameters = inspect.signature(entry.load()).parameters
        for option in entry.options:
            assert option.name in parameters, (entry.name, option.name)
            assert parameters[option.name].default == option.default, (entry.name, option.name)
        for name in entry.fixed:
            assert name in parameters, (entry.name, name)


def test_importing_the_registry_loads_nothing_heavy() -> None:
    code = (
        "import sys, agents.registry; "
        "print(sorted(m for m in ('torch', 'stable_baselines3', 'gymnasium', 'casadi') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_make_agent_builds_each_untrained_agent() -> None:
    env = gym.make("ReleqSatellite-v0", **SHORT)
    assert isinstance(make_agent("zero", env), ZeroAgent)
    random = make_agent("random", env, seed=3)
    assert isinstance(random, RandomAgent)
    obs = np.zeros(1)
    np.testing.assert_array_equal(random.act(obs, {}), RandomAgent(env, seed=3).act(obs, {}))
    scripted = make_agent("scripted", env, epsilon=0.2, rho=None)
    assert scripted.epsilon == 0.2


def test_make_agent_errors_name_the_input() -> None:
    env = gym.make("ReleqSatellite-v0", **SHORT)
    with pytest.raises(ValueError, match="unknown agent 'dqn'"):
        make_agent("dqn", env)
    with pytest.raises(ValueError, match="no option 'gain'"):
        make_agent("scripted", env, gain=2.0)
    with pytest.raises(ValueError, match="no option 'epsilon'"):
        make_agent("zero", env, epsilon=0.1)
    with pytest.raises(ValueError, match="--model"):
        make_agent("ppo", env)
    with pytest.raises(ValueError, match="--model is only for trained agents"):
        make_agent("zero", env, model="runs/x")


@pytest.mark.parametrize("name", ["scripted", "mpc"])
def test_model_based_agents_refuse_a_foreign_env(name: str) -> None:
    env = gym.make("Pendulum-v1")
    with pytest.raises(ValueError, match=f"agent '{name}' needs a releq environment.*Pendulum-v1"):
        make_agent(name, env)


class _GainAgent:
    """A test agent: constant action ``gain``."""

    def __init__(self, env: Any, gain: float = 1.0) -> None:
        self.action = np.full(env.action_space.shape, gain, dtype=np.float32)

    def reset(self, obs: Any, info: Any) -> None:
        pass

    def act(self, obs: Any, info: Any) -> np.ndarray:
        return self.action


def test_a_new_agent_is_one_entry() -> None:
    entry = AgentEntry(
        "gain",
        f"{__name__}:_GainAgent",
        help="constant action",
        options=(AgentOption("gain", float, 1.0, "the action", "--gain"),),
    )
    register(entry)
    try:
        env = gym.make("ReleqSatellite-v0", **SHORT)
        agent = make_agent("gain", env, gain=0.5)
        assert np.all(agent.act(None, {}) == 0.5)
        assert agent_options()["--gain"].name == "gain"
    finally:
        AGENTS.pop("gain")


def test_the_registry_is_the_one_home_of_agent_names() -> None:
    import agents.evaluation as evaluation

    for name in ("make_agent", "AGENT_NAMES", "SB3_ALGOS"):
        assert not hasattr(evaluation, name)


def _agent_imports() -> dict[str, set[str]]:
    """Module -> the modules it imports (also inside functions), for every module of agents/."""
    import ast
    from pathlib import Path

    folder = Path(__file__).resolve().parents[1] / "agents"
    names = {p.stem for p in folder.glob("*.py")}
    graph: dict[str, set[str]] = {}
    for file in folder.glob("*.py"):
        edges: set[str] = set()
        for node in ast.walk(ast.parse(file.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                edges |= {alias.name for alias in node.names}
            elif isinstance(node, ast.ImportFrom):
                if node.level == 1:
                    if node.module:
                        edges.add(f"agents.{node.module}")
                    else:
                        edges |= {f"agents.{a.name}" for a in node.names if a.name in names}
                elif node.module:
                    edges.add(node.module)
        graph[f"agents.{file.stem}"] = edges
    return graph


def test_agents_import_no_experiments_and_have_no_cycles() -> None:
    graph = _agent_imports()
    for module, edges in graph.items():
        upper = sorted(e for e in edges if e == "experiments" or e.startswith("experiments."))
        assert not upper, f"{module} imports {upper}"
    local = {m: {e for e in edges if e in graph and e != m} for m, edges in graph.items()}
    state: dict[str, int] = {}

    def visit(module: str, path: list[str]) -> None:
        state[module] = 1
        for target in local[module]:
            assert state.get(target) != 1, f"import cycle: {' -> '.join([*path, target])}"
            if target not in state:
                visit(target, [*path, target])
        state[module] = 2

    for module in local:
        if module not in state:
            visit(module, [module])
