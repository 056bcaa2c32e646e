"""What runs during training: periodic validation with the project's evaluation loop, the best
model, and atomic checkpoints (an SB3 callback).

Validation episodes use the validation seeds (``5000 + k``, :func:`agents.evaluation.validation_seeds`)
on one raw-reward environment (:func:`agents.env_factory.make_eval_env`); the model acts through
:class:`agents.loading.SB3Agent` with a frozen copy of the training statistics.
"""

from __future__ import annotations

import io
import math
import pickle
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from .env_factory import make_eval_env
from .evaluation import evaluate, validation_seeds
from .io import atomic_write_bytes
from .loading import SB3Agent
from .runs import TrainingRun

__all__ = [
    "TrainingCallback",
    "Validator",
    "frozen_copy",
    "save_model",
    "save_pickle",
    "write_checkpoint",
]


def save_model(model: Any, path: Any) -> None:
    """``model.save`` to ``path`` atomically."""
    buffer = io.BytesIO()
    model.save(buffer)
    atomic_write_bytes(path, buffer.getvalue())


def save_pickle(obj: Any, path: Any) -> None:
    """Pickle ``obj`` to ``path`` atomically."""
    atomic_write_bytes(path, pickle.dumps(obj))


def frozen_copy(normalizer: Any) -> Any:
    """An in-memory copy of a ``VecNormalize`` in evaluation mode (never pickled again)."""
    if normalizer is None:
        return None
    clone = pickle.loads(pickle.dumps(normalizer))  # noqa: S301 - our own object
    clone.training = False
    clone.norm_reward = False
    return clone


class Validator:
    """Validation of a model during training: records ``evaluations.npz``, keeps the best model.

    Args:
        run: The run directory.
        env_id: Environment id.
        env_kwargs: Environment keywords.
        algo: Algorithm name (recorded in the results).
        on_validation: Called as ``on_validation(timesteps, mean_return)`` after each validation.
    """

    def __init__(
        self,
        run: TrainingRun,
        env_id: str,
        env_kwargs: Mapping[str, Any],
        algo: str,
        on_validation: Callable[[int, float], None] | None = None,
    ) -> None:
        self.run = run
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs)
        self.algo = algo
        self.on_validation = on_validation
        self.eval_env: Any = None
        results = run.evaluations["results"]
        self.best_return = max((float(np.mean(r)) for r in results), default=-math.inf)

    def validate(self, model: Any, episodes: int, logger: Any) -> float:
        """Evaluate on the validation seeds, record, save the best model. Returns mean return."""
        if self.eval_env is None:
            self.eval_env = make_eval_env(self.env_id, self.env_kwargs)
        normalizer = model.get_vec_normalize_env()
        agent = SB3Agent(model, frozen_copy(normalizer), deterministic=True)
        result = evaluate(self.eval_env, agent, validation_seeds(episodes), agent_name=self.algo)
        returns = result.column("return")
        errors = result.column("final_speed_error")
        evaluations = self.run.evaluations
        evaluations["timesteps"].append(int(model.num_timesteps))
        evaluations["results"].append(returns)
        evaluations["ep_lengths"].append(result.column("length"))
        evaluations["final_speed_errors"].append(errors)
        self.run.save_evaluations()
        mean_return = float(np.mean(returns))
        logger.record("eval/mean_reward", mean_return)
        if np.any(np.isfinite(errors)):
            logger.record("eval/mean_final_speed_error", float(np.nanmean(errors)))
        if mean_return > self.best_return:
            self.best_return = mean_return
            save_model(model, self.run.out_dir / "best_model.zip")
            if normalizer is not None:
                save_pickle(normalizer, self.run.out_dir / "best_vecnormalize.pkl")
        if self.on_validation is not None:
            self.on_validation(int(model.num_timesteps), mean_return)
        return mean_return

    def close(self) -> None:
        """Close the validation environment."""
        if self.eval_env is not None:
            self.eval_env.close()
            self.eval_env = None


def write_checkpoint(run: TrainingRun, model: Any) -> None:
    """Write the model, its statistics and replay buffer into ``checkpoints/`` atomically, then
    ``checkpoint.json`` (keeping the previous checkpoint as the fallback)."""
    steps = int(model.num_timesteps)
    run.ckpt_dir.mkdir(parents=True, exist_ok=True)
    files: dict[str, str] = {"model": f"model_{steps}.zip"}
    save_model(model, run.ckpt_dir / files["model"])
    normalizer = model.get_vec_normalize_env()
    if normalizer is not None:
        files["vecnormalize"] = f"vecnormalize_{steps}.pkl"
        save_pickle(normalizer, run.ckpt_dir / files["vecnormalize"])
    if getattr(model, "replay_buffer", None) is not None:
        files["replay_buffer"] = f"replay_buffer_{steps}.pkl"
        buffer = io.BytesIO()
        model.save_replay_buffer(buffer)
        atomic_write_bytes(run.ckpt_dir / files["replay_buffer"], buffer.getvalue())
    run.write_checkpoint(steps, files)


class TrainingCallback(BaseCallback):
    """Periodic validation and atomic checkpoints.

    Both happen at the start of a rollout (after the previous update), when ``num_timesteps``
    has passed the next multiple of the frequency, so a checkpoint always holds a model trained
    on every step it counts.
    """

    def __init__(
        self,
        run: TrainingRun,
        validator: Validator,
        eval_freq: int,
        eval_episodes: int,
        checkpoint_freq: int,
    ) -> None:
        super().__init__(verbose=0)
        self.run = run
        self.validator = validator
        self.eval_freq = eval_freq
        self.eval_episodes = eval_episodes
        self.checkpoint_freq = checkpoint_freq
        self.next_eval = 0
        self.next_checkpoint = 0

    def _on_training_start(self) -> None:
        done = self.run.evaluations["timesteps"]
        self.next_eval = max((max(done) + self.eval_freq) if done else 0, 0)
        self.next_checkpoint = self.num_timesteps + self.checkpoint_freq

    def _on_rollout_start(self) -> None:
        if self.eval_freq > 0 and self.num_timesteps >= self.next_eval:
            self.validator.validate(self.model, self.eval_episodes, self.logger)
            while self.next_eval <= self.num_timesteps:
                self.next_eval += self.eval_freq
        if self.checkpoint_freq > 0 and self.num_timesteps >= self.next_checkpoint:
            write_checkpoint(self.run, self.model)
            while self.next_checkpoint <= self.num_timesteps:
                self.next_checkpoint += self.checkpoint_freq

    def _on_step(self) -> bool:
        return True
