ReleqSatellite-v0:
  policy: MlpPolicy
  n_envs: 8
  normalize: dict(norm_obs=True, norm_reward=True)
  n_steps: 1024
  batch_size: 256
  gamma: 0.995
  learning_rate: 0.00010130330975713435
  ent_coef: 0.00015338651335458604
  clip_range: 0.3
  n_epochs: 20
  gae_lambda: 0.99
  max_grad_norm: 0.5
  policy_kwargs: dict(log_std_init=-2.7449, net_arch=dict(pi=[64, 64], vf=[64, 64]))
