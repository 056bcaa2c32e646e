# SAC for the releq tasks (rl-baselines3-zoo format). Not tuned: zoo defaults for continuous
# control with the long discount the task needs (see ppo.yml). Off-policy: checkpoints include
# the replay buffer, so --resume continues with it. ~10x slower per step than PPO on CPU.
ReleqPlanarBody-v0: &releq
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  n_envs: 1
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.999
  tau: 0.005
  train_freq: 8
  gradient_steps: 8
  ent_coef: auto
  use_sde: true
  policy_kwargs: "dict(log_std_init=-3, net_arch=[256, 256])"

ReleqSatellite-v0:
  <<: *releq
