"""What the scripted agent's speed-ups must not change: its actions against a plain reference loop
(bitwise, on a few seeds per id), the sampling grid against direct evaluation, the remembered
logarithms and exponentials of the control library against recomputing them; and the cost script
runs."""

from __future__ import annotations

import math
import sys
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import releq_gym
from agents.speed_control import DEFAULT_RHO_MAX, SpeedControlAgent
from releq_gym.control import AnalyticSignal, SampleGrid, TrigSeries, change_speed_steps
from releq_gym.control.system_data import system_data

IDS = list(releq_gym.env_ids())
GAUSS_NODES, GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(4)


def reference_actions(
    env_id: str, seed: int, epsilon: float = 0.1, sampling: str = "midpoint"
) -> tuple[np.ndarray, float]:
    """The actions of Proposition 11's agent written out plainly: per primitive ``rho`` steers to
    the target (``|rho| <= rho_max``), each half's control evaluated by ``AnalyticSignal.__call__``
    at the step midpoints (or averaged with 4-point Gauss-Legendre), divided by ``max_force``,
    clipped, float32; the generator measured at the end of each half. Returns the actions and
    the largest ``|u_i|`` of the halves started (float64, the agent's ``peak_force``)."""
    env = gym.make(env_id)
    base: Any = env.unwrapped
    system, dt, max_force = base.system, float(base.dt), float(base.max_force)
    steps = int(round(2.0 * math.pi / dt))
    k = np.arange(steps)
    if sampling == "midpoint":
        tau = (k + 0.5) * dt
    else:
        tau = ((k[:, None] + 0.5 * (1.0 + GAUSS_NODES[None, :])) * dt).reshape(-1)
    obs, info = env.reset(seed=seed)
    g0 = np.array(info["g_ref"], dtype=float)
    sigma = system.speed(np.asarray(info["xi"], dtype=float))
    target = float(info["target_speed"])
    actions: list[np.ndarray] = []
    peak = 0.0
    while True:
        gap = target - sigma
        rho = 0.0 if abs(gap) <= 1e-12 else float(np.clip(gap / epsilon**2, -2.0, 2.0))
        generator = change_speed_steps(system, epsilon, sigma, rho, g0, info["g"], info["xi"])
        segment = next(generator)
        while True:
            u = segment.control(tau)
            if sampling == "average":
                u = 0.5 * np.einsum("snm,n->sm", u.reshape(steps, 4, -1), GAUSS_WEIGHTS)
            peak = max(peak, float(np.abs(u).max()))
            for row in u:
                action = np.clip(row / max_force, -1.0, 1.0).astype(np.float32)
                actions.append(action)
                obs, _, terminated, truncated, info = env.step(action)
                if terminated or truncated:
                    return np.array(actions), peak
            measured = (np.asarray(info["g"], dtype=float), np.asarray(info["xi"], dtype=float))
            try:
                segment = generator.send(measured)
            except StopIteration as stop:
                result = stop.value
                break
        sigma = result.sigma_next
        if abs(sigma - target) <= 1e-12:
            sigma = target
        g0 = result.g0_next


def system_of(env_id: str) -> Any:
    base: Any = gym.make(env_id).unwrapped
    return base.system


def agent_actions(env_id: str, seed: int, **kwargs: Any) -> tuple[np.ndarray, float]:
    env = gym.make(env_id)
    agent = SpeedControlAgent(env, **kwargs)
    obs, info = env.reset(seed=seed)
    agent.reset(obs, info)
    actions = []
    while True:
        action = agent.act(obs, info)
        actions.append(np.array(action))
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return np.array(actions), agent.peak_force


def assert_bitwise(a: np.ndarray, b: np.ndarray) -> None:
    assert a.dtype == b.dtype and a.shape == b.shape
    assert a.tobytes() == b.tobytes()  # also tells -0.0 from 0.0


def test_reference_rho_max_is_the_agents_default():
    assert DEFAULT_RHO_MAX == 2.0


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("seed", [0, 3, 7])
def test_agent_actions_are_bitwise_the_reference_loop(env_id, seed):
    """Standard settings (the bound inactive): the bound-aware agent and the one ignoring the bound
    both apply exactly the reference loop's actions, every step of a whole default episode, and
    their float64 peak force is the reference's."""
    reference, peak = reference_actions(env_id, seed)
    for kwargs in ({}, {"respect_bound": False}):
        actions, agent_peak = agent_actions(env_id, seed, **kwargs)
        assert_bitwise(actions, reference)
        assert agent_peak == peak


@pytest.mark.parametrize("env_id", ["ReleqPlanarBody-v0", "ReleqSatellite-v0"])
def test_average_sampling_is_bitwise_the_reference_loop(env_id):
    actions, peak = agent_actions(env_id, 1, sampling="average")
    reference, reference_peak = reference_actions(env_id, 1, sampling="average")
    assert_bitwise(actions, reference)
    assert peak == reference_peak


# ------------------------------------------------------------------ the sampling grid
def random_signal(rng: np.random.Generator, system: Any) -> AnalyticSignal:
    """Trigonometric, exponential and left-multiplied terms on the system's own exponentials."""
    data = system_data(system)
    m = system.m
    trig = TrigSeries(np.arange(1.0, 6.0), rng.standard_normal((5, m)), rng.standard_normal((5, m)))
    constant = TrigSeries(np.array([0.0, 2.0]), np.zeros((2, m)), rng.standard_normal((2, m)))
    signal = (
        AnalyticSignal.trig(trig)
        + AnalyticSignal.exp_times(data.exp_Q_form, 0.3, -2.0 * math.pi, constant)
        + rng.standard_normal((m, m)) @ AnalyticSignal.exp_times(data.exp_M_form, -0.25, 0.0, trig)
    )
    return signal + signal.derivative()


@pytest.mark.parametrize("env_id", IDS)
def test_sample_grid_is_bitwise_direct_evaluation(env_id):
    system = system_of(env_id)
    rng = np.random.default_rng(5)
    t = (np.arange(64) + 0.5) * (2.0 * math.pi / 64)
    grid = SampleGrid(t)
    for _ in range(3):  # the later rounds read the grid's caches
        for signal in (random_signal(rng, system), random_signal(rng, system).simplified()):
            direct = signal(t)
            assert_bitwise(signal.sample(grid), direct)
            assert_bitwise(signal.sample(grid), direct)


def test_sample_grid_caches_are_bounded_and_keyed_exactly():
    grid = SampleGrid(np.linspace(0.0, 1.0, 5), max_entries=2)
    for nu in range(5):
        grid.trig(np.array([float(nu)]))
    assert len(grid._trig) <= 2
    system = system_of("ReleqSatellite-v0")
    exponential = system_data(system).exp_Q_form
    first = grid.exponential(exponential, 0.3, 0.0)
    assert grid.exponential(exponential, 0.3, 0.0) is first  # a hit
    assert grid.exponential(exponential, math.nextafter(0.3, 1.0), 0.0) is not first
    assert grid.exponential(exponential, 0.3, -0.0) is not first  # -0.0 is its own key
    assert not first.flags.writeable


@pytest.mark.parametrize(
    "t, max_entries, match",
    [
        (np.zeros((2, 2)), 4, "t must be a 1-D array"),
        (np.array([0.0, np.nan]), 4, "t must be a 1-D array of finite"),
        (np.zeros(3), 0, "max_entries"),
        (np.zeros(3), True, "max_entries"),
    ],
)
def test_sample_grid_bad_input(t, max_entries, match):
    with pytest.raises(ValueError, match=match):
        SampleGrid(t, max_entries=max_entries)


# ------------------------------------------------------------------ the control library's memos
def test_change_speed_memos_return_what_recomputing_returns():
    """A primitive run twice (the second time its start log and exponentials are remembered) and
    once after the memos are emptied give bitwise the same result, and a different start is not
    answered from the memo."""
    cs = sys.modules["releq_gym.control.change_speed"]
    system = system_of("ReleqUnderwaterVehicle-v0")
    G = system.group
    rng = np.random.default_rng(2)
    g0 = G.exp(0.01 * rng.standard_normal(system.n))
    g = G.exp(0.01 * rng.standard_normal(system.n))
    xi = 0.3 * system.xi_re + 1e-3 * rng.standard_normal(system.n)

    def primitive():
        generator = change_speed_steps(system, 0.1, 0.3, 1.0, g0, g, xi)
        next(generator)
        generator.send((g, xi))
        with pytest.raises(StopIteration) as stop:
            generator.send((g, xi))
        return stop.value.value

    results = [primitive(), primitive()]
    memo = cs._memo(system)
    memo.offset = memo.speed = None
    results.append(primitive())
    for field in ("nu_error", "xi_error", "eta", "mu", "g0_next", "nu_error_next"):
        for other in results[1:]:
            assert_bitwise(getattr(other, field), getattr(results[0], field))
    assert_bitwise(results[0].nu_error, G.log(G.inverse(g0) @ g) / 0.1**2)
    other_g = G.exp(0.02 * rng.standard_normal(system.n))
    assert_bitwise(cs._offset_log(system, g0, other_g), G.log(G.inverse(g0) @ other_g))
    assert_bitwise(
        cs._speed_exponentials(system, 0.31)[1], G.exp(-2.0 * math.pi * 0.31 * system.xi_re)
    )


# ------------------------------------------------------------------ the cost script
def test_agent_cost_script_runs(capsys):
    from experiments import agent_cost

    status = agent_cost.main(["--quick", "--envs", "ReleqPlanarBody-v0"])
    out = capsys.readouterr().out
    assert status in (0, 1)
    assert "ReleqPlanarBody-v0" in out and "target: agent episode <= 2.0x" in out
