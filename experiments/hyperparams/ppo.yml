# PPO hyperparameters for the releq tasks (rl-baselines3-zoo format, keyed by env id).
#
# The episodes are long and slow: 2048 control steps of dt = 2 pi / 64 (201 time units), and a
# speed change takes tens to hundreds of time units. Hence a long discount horizon
# (gamma 0.995: 1 / (1 - gamma) = 200 steps ~ 20 time units, with GAE lambda 0.99), long
# rollouts (8 envs x 1024 steps = 4 episodes per update), VecNormalize on observations and
# rewards (the reward is scaled by dt and tiny near the target), and a small initial action noise
# (log_std -2.74, std 0.065): a constant force bias is integrated over the whole episode, so wide
# Gaussian exploration is very costly.
#
# Chosen by experiments/tune.py (Optuna TPE + median pruner, zoo's PPO space narrowed as
# documented there): budget 10 trials x 50,000 timesteps on ReleqSatellite-v0, 4 validations of
# 3 episodes per trial, 17.5 min wall on a shared 2-core machine; 5 trials completed, 5 pruned.
# Best trial (#1): mean validation return -34.1 after 50k steps (experiments/results/tune/).
# The planar body uses the same values (not searched separately: budget).
# NOTE: the search ran under the earlier reward weights (speed 10, transverse 10, pose 1,
# force 0.01); the weights are now 100 / 1 / 1 / 0.1 (commit 0b1715e) and it was not rerun.
ReleqPlanarBody-v0: &releq
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  n_envs: 8
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 1024
  batch_size: 256
  n_epochs: 20
  gamma: 0.995
  gae_lambda: 0.99
  learning_rate: !!float 1.013e-4
  clip_range: 0.3
  ent_coef: !!float 1.534e-4
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2.7449, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

ReleqSatellite-v0:
  <<: *releq
