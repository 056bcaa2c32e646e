"""Agents for the releq_gym environments and the one evaluation loop they all share.

Every agent exposes the same two methods, called by :func:`agents.evaluation.evaluate`:

* ``reset(obs, info)`` at the start of each episode, and
* ``act(obs, info) -> action`` at every step,

where ``obs`` and ``info`` are exactly what the environment returned. Modules:

* :mod:`agents.baselines` -- :class:`~agents.baselines.ZeroAgent` and
  :class:`~agents.baselines.RandomAgent`.
* :mod:`agents.speed_control` -- the paper's scripted controller (``SpeedControlAgent``).
* :mod:`agents.mpc` -- a nonlinear MPC baseline (optional ``mpc`` extra).
* :mod:`agents.sb3_agents` -- Stable-Baselines3 training, checkpoints and the loading adapter.
* :mod:`agents.evaluation` -- the evaluation loop, the task metrics and the seed scheme.

Nothing heavy is imported here: ``import agents`` does not import torch or Stable-Baselines3.
"""

from __future__ import annotations

__all__ = ["baselines", "evaluation", "sb3_agents", "speed_control"]
