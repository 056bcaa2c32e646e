"""Agents for the releq_gym environments and the one evaluation loop they all share.

Every agent exposes the same two methods, called by :func:`agents.evaluation.evaluate`:

* ``reset(obs, info)`` at the start of each episode, and
* ``act(obs, info) -> action`` at every step,

where ``obs`` and ``info`` are exactly what the environment returned. Modules:

* :mod:`agents.registry` -- every agent by name with its options (``make_agent``).
* :mod:`agents.baselines` -- :class:`~agents.baselines.ZeroAgent` and
  :class:`~agents.baselines.RandomAgent`.
* :mod:`agents.speed_control` -- the paper's scripted controller (``SpeedControlAgent``).
* :mod:`agents.mpc` -- a nonlinear MPC baseline (optional ``mpc`` extra).
* :mod:`agents.evaluation` -- the evaluation loop, the task metrics and the seed scheme.
* Stable-Baselines3: :mod:`agents.hyperparams` (zoo-format files; the safe value parser
  :mod:`agents.expressions`), :mod:`agents.env_factory`, :mod:`agents.training`,
  :mod:`agents.callbacks`, :mod:`agents.runs` (run directory, lock, resume checks),
  :mod:`agents.loading` (trained models as agents), :mod:`agents.zoo` (rl-baselines3-zoo layout).
* Support: :mod:`agents.io` (atomic writes), :mod:`agents.provenance`, :mod:`agents.progress`,
  :mod:`agents.errors`.

Nothing heavy is imported here: ``import agents`` does not import torch or Stable-Baselines3.
"""

from __future__ import annotations

__all__ = [
    "baselines",
    "callbacks",
    "env_factory",
    "errors",
    "evaluation",
    "expressions",
    "hyperparams",
    "io",
    "loading",
    "mpc",
    "progress",
    "provenance",
    "registry",
    "runs",
    "speed_control",
    "training",
    "zoo",
]
