"""The PPO search space of the Optuna study (rl-baselines3-zoo's, narrowed for the releq tasks)."""

from __future__ import annotations

from typing import Any

__all__ = ["sample_ppo_params"]


def sample_ppo_params(trial: Any, n_envs: int = 8) -> dict[str, Any]:
    """The zoo's PPO search space, as a zoo-format hyperparameter entry.

    Narrowed for long, slow episodes: gamma from 0.99 up (horizons of 100 to 2000 steps), rollouts
    of at least 256 steps per env, and a small initial action noise (``log_std_init`` in
    [-3, -0.5]) because a constant force bias is integrated over the whole episode. As in the
    zoo, generalized state-dependent exploration (``use_sde``, with ``sde_sample_freq``) and the
    activation function are searched too: gSDE's noise is a function of the observation, which
    holds the phase clock, so it can explore the phase-locked oscillations that change the speed
    along the unactuated direction; white per-step noise averages out of the Lie bracket.

    Args:
        trial: An ``optuna.Trial``.
        n_envs: Training environments.

    Returns:
        A hyperparameter entry for :func:`agents.training.train`.
    """
    n_steps = trial.suggest_categorical("n_steps", [256, 512, 1024, 2048])
    batch_size = trial.suggest_categorical("batch_size", [64, 128, 256, 512])
    gamma = trial.suggest_categorical("gamma", [0.99, 0.995, 0.999, 0.9995])
    learning_rate = trial.suggest_float("learning_rate", 1e-5, 2e-3, log=True)
    ent_coef = trial.suggest_float("ent_coef", 1e-8, 1e-2, log=True)
    clip_range = trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3])
    n_epochs = trial.suggest_categorical("n_epochs", [5, 10, 20])
    gae_lambda = trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98, 0.99])
    log_std_init = trial.suggest_float("log_std_init", -3.0, -0.5)
    net_arch = trial.suggest_categorical("net_arch", ["small", "medium"])
    norm_reward = trial.suggest_categorical("norm_reward", [True, False])
    activation = trial.suggest_categorical("activation_fn", ["tanh", "relu"])
    use_sde = trial.suggest_categorical("use_sde", [False, True])
    sde: dict[str, Any] = {}
    if use_sde:
        sde = {
            "use_sde": True,
            "sde_sample_freq": trial.suggest_categorical("sde_sample_freq", [-1, 8, 32, 128]),
        }
    layers = {"small": "[64, 64]", "medium": "[128, 128]"}[net_arch]
    activation_fn = {"tanh": "nn.Tanh", "relu": "nn.ReLU"}[activation]
    if batch_size > n_steps * n_envs:
        batch_size = n_steps * n_envs
    return {
        "policy": "MlpPolicy",
        "n_envs": n_envs,
        "normalize": f"dict(norm_obs=True, norm_reward={norm_reward})",
        "n_steps": n_steps,
        "batch_size": batch_size,
        "gamma": gamma,
        "learning_rate": learning_rate,
        "ent_coef": ent_coef,
        "clip_range": clip_range,
        "n_epochs": n_epochs,
        "gae_lambda": gae_lambda,
        "max_grad_norm": 0.5,
        **sde,
        "policy_kwargs": (
            f"dict(log_std_init={log_std_init:.4f}, net_arch=dict(pi={layers}, vf={layers}), "
            f"activation_fn={activation_fn})"
        ),
    }
