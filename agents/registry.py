"""Every agent by name, as rl-baselines3-zoo's ``ALGOS``: name -> how to build it and its options.

:data:`AGENTS` maps a name to an :class:`AgentEntry`: the constructor (an import path string
``"module:callable"``, imported only when the agent is built, so this module loads neither torch
nor Stable-Baselines3), the constructor options with their command-line flags
(:class:`AgentOption`), whether the agent needs a trained model, and which attributes of the
unwrapped environment it reads. The ``releq`` CLI takes its ``--agent`` choices and the agent flags
from here.

A new agent is one module with a class ``MyAgent(env, **options)`` (methods ``reset(obs, info)``
and ``act(obs, info)``) plus one entry::

    register(AgentEntry("mine", "agents.mine:MyAgent", help="...",
                        options=(AgentOption("gain", float, 1.0, "the gain", "--gain"),)))
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "AGENTS",
    "AGENT_NAMES",
    "SB3_ALGOS",
    "AgentEntry",
    "AgentOption",
    "agent_entry",
    "agent_options",
    "make_agent",
    "register",
]

#: The Stable-Baselines3 algorithms (``releq train --algo``; trained agents of ``--agent``).
SB3_ALGOS: tuple[str, ...] = ("ppo", "sac", "td3", "a2c", "ddpg")


def _optional_float(text: str) -> float | None:
    return None if text.lower() in ("none", "null", "") else float(text)


@dataclass(frozen=True)
class AgentOption:
    """One constructor option of an agent and its command-line flag.

    Attributes:
        name: The constructor keyword.
        type: Converts the flag's text (``float``, ``str``, ...); unused for boolean actions.
        default: Default value (also the constructor's).
        help: One line for ``--help``.
        flag: The command-line flag (several agents may share one, e.g. ``--model``).
        action: ``"store"`` (takes a value), ``"store_true"`` or ``"store_false"``.
    """

    name: str
    type: Callable[[str], Any]
    default: Any
    help: str
    flag: str
    action: str = "store"


@dataclass(frozen=True)
class AgentEntry:
    """How to build one agent.

    Attributes:
        name: The agent's name (``--agent NAME``).
        target: ``"module:callable"``; called as ``callable(env, **fixed, **options)``.
        help: One line describing the agent.
        options: Its constructor options.
        trained: It needs ``model=PATH`` (a trained model).
        takes_seed: It receives the evaluation seed as ``seed=``.
        fixed: Keywords always passed (e.g. ``algo="ppo"``).
        needs: Attributes of ``env.unwrapped`` it reads (checked before building).
    """

    name: str
    target: str
    help: str = ""
    options: tuple[AgentOption, ...] = ()
    trained: bool = False
    takes_seed: bool = False
    fixed: dict[str, Any] = field(default_factory=dict)
    needs: tuple[str, ...] = ()

    def load(self) -> Callable[..., Any]:
        """Import and return the constructor named by :attr:`target`."""
        module, _, attr = self.target.partition(":")
        factory: Callable[..., Any] = getattr(importlib.import_module(module), attr)
        return factory

    def build(self, env: Any, *, model: Any = None, seed: int = 0, **options: Any) -> Any:
        """Build the agent for ``env`` (see :func:`make_agent`)."""
        known = {o.name for o in self.options}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ValueError(
                f"agent {self.name!r} has no option {', '.join(map(repr, unknown))} "
                f"(options: {', '.join(sorted(known)) or 'none'})"
            )
        base = getattr(env, "unwrapped", env)
        missing = [name for name in self.needs if not hasattr(base, name)]
        if missing:
            spec = getattr(env, "spec", None)
            env_name = spec.id if spec is not None else type(base).__name__
            raise ValueError(
                f"agent {self.name!r} needs a releq environment (it reads "
                f"{', '.join(missing)}), not {env_name!r}"
            )
        kwargs: dict[str, Any] = {**self.fixed, **options}
        if self.trained:
            if model is None:
                raise ValueError(
                    f"agent {self.name!r} needs --model PATH (a run directory or model .zip)"
                )
            kwargs["model"] = model
        elif model is not None:
            raise ValueError(f"--model is only for trained agents, not {self.name!r}")
        if self.takes_seed:
            kwargs["seed"] = seed
        return self.load()(env, **kwargs)


_SB3_OPTIONS = (
    AgentOption(
        "deterministic",
        bool,
        True,
        "trained agents: sample from the policy instead of its mean action",
        "--stochastic",
        "store_false",
    ),
    AgentOption(
        "allow_env_mismatch",
        bool,
        False,
        "trained agents: evaluate a model on another env id than it was trained on",
        "--allow-env-mismatch",
        "store_true",
    ),
    AgentOption(
        "allow_unnormalized",
        bool,
        False,
        "trained agents: run on raw observations when the VecNormalize statistics are missing",
        "--allow-unnormalized",
        "store_true",
    ),
)

_RELEQ_NEEDS = ("system", "dt", "max_force")

#: Name -> entry of every agent, in the order of ``--agent``'s choices.
AGENTS: dict[str, AgentEntry] = {}


def register(entry: AgentEntry) -> None:
    """Add (or replace) an agent."""
    AGENTS[entry.name] = entry


register(
    AgentEntry(
        "scripted",
        "agents.speed_control:SpeedControlAgent",
        help="the paper's speed control (Proposition 11)",
        options=(
            AgentOption("epsilon", float, 0.1, "scripted agent: epsilon", "--epsilon"),
            AgentOption(
                "rho",
                _optional_float,
                None,
                "scripted agent: fixed rho (default: track the target)",
                "--rho",
            ),
            AgentOption(
                "respect_bound",
                bool,
                True,
                "scripted agent: ignore the force bound (the env clips)",
                "--ignore-force-bound",
                "store_false",
            ),
            AgentOption(
                "force_margin",
                float,
                0.9,
                "scripted agent: fraction of max_force a primitive's peak may use, in (0, 1]",
                "--force-margin",
            ),
            AgentOption(
                "mode",
                str,
                "fixed",
                "scripted agent: 'fixed' or 'fastest' (per-primitive eps, rho: largest step "
                "under the bound, eps <= --eps-max)",
                "--scripted-mode",
            ),
            AgentOption(
                "eps_max",
                float,
                0.3,
                "scripted agent, --scripted-mode fastest: largest eps",
                "--eps-max",
            ),
        ),
        needs=_RELEQ_NEEDS,
    )
)
register(
    AgentEntry(
        "mpc",
        "agents.mpc:MPCAgent",
        help="nonlinear model-predictive control (the mpc extra)",
        options=(AgentOption("config", str, None, "MPC agent: settings YAML", "--mpc-config"),),
        needs=_RELEQ_NEEDS,
    )
)
register(AgentEntry("zero", "agents.baselines:ZeroAgent", help="zero force"))
register(
    AgentEntry(
        "random",
        "agents.baselines:RandomAgent",
        help="uniformly random actions (seeded with the evaluation seed)",
        takes_seed=True,
    )
)
for _algo in SB3_ALGOS:
    register(
        AgentEntry(
            _algo,
            "agents.loading:sb3_agent",
            help=f"a trained Stable-Baselines3 {_algo.upper()} model (--model PATH)",
            options=_SB3_OPTIONS,
            trained=True,
            fixed={"algo": _algo},
        )
    )

#: Every agent name (``releq evaluate --agent``).
AGENT_NAMES: tuple[str, ...] = tuple(AGENTS)


def agent_entry(name: str) -> AgentEntry:
    """The entry of ``name``; ``ValueError`` naming the known agents if there is none."""
    try:
        return AGENTS[name]
    except KeyError:
        raise ValueError(f"unknown agent {name!r} (known: {', '.join(AGENTS)})") from None


def agent_options() -> dict[str, AgentOption]:
    """Every option flag of every agent, once (flag -> option), for building a CLI."""
    out: dict[str, AgentOption] = {}
    for entry in AGENTS.values():
        for option in entry.options:
            out.setdefault(option.flag, option)
    return out


def make_agent(
    name: str,
    env: Any,
    *,
    model: Any = None,
    seed: int = 0,
    **options: Any,
) -> Any:
    """Build an agent by name, bound to ``env``.

    Args:
        name: One of :data:`AGENT_NAMES`.
        env: The evaluation environment.
        model: Path of a trained model (a run directory or a ``.zip``) for the trained agents.
        seed: Seed of the agents that take one (``random``).
        **options: The agent's options (:attr:`AgentEntry.options`), e.g. ``epsilon``, ``rho``
            for ``scripted``; ``config`` for ``mpc``; ``deterministic``, ``allow_env_mismatch``,
            ``allow_unnormalized`` for the SB3 agents.

    Returns:
        The agent.

    Raises:
        ValueError: For an unknown name or option, a missing or superfluous model path, or an
            environment the agent cannot act in.
        FileNotFoundError: If the model file does not exist.
    """
    return agent_entry(name).build(env, model=model, seed=seed, **options)
