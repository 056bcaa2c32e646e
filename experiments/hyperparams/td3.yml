# TD3 for the releq tasks (rl-baselines3-zoo format). Not tuned: zoo defaults with the long
# discount the task needs and small Gaussian action noise (a constant force bias is integrated
# over the whole episode). Checkpoints include the replay buffer.
ReleqPlanarBody-v0: &releq
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  n_envs: 1
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.999
  train_freq: 8
  gradient_steps: 8
  noise_type: normal
  noise_std: 0.05
  policy_kwargs: "dict(net_arch=[256, 256])"

ReleqSatellite-v0:
  <<: *releq
