# PPO hyperparameters for the releq tasks (rl-baselines3-zoo format, keyed by env id).
#
# The episodes are long and slow: 2048 control steps of dt = 2 pi / 64 (201 time units), and a
# speed change takes tens to hundreds of time units. Hence a long discount horizon
# (gamma 0.999: 1 / (1 - gamma) = 1000 steps ~ 98 time units), long rollouts (8 envs x 1024
# steps = 4 episodes per update), VecNormalize on observations and rewards (the reward is scaled
# by dt and tiny near the target), and a small initial action noise (log_std -2): a constant
# force bias is integrated over the whole episode, so wide Gaussian exploration is very costly.
# Chosen with experiments/tune.py (budget and results: experiments/results/tune/README.md).
ReleqPlanarBody-v0: &releq
  n_timesteps: !!float 4e5
  policy: MlpPolicy
  n_envs: 8
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

ReleqSatellite-v0:
  <<: *releq
