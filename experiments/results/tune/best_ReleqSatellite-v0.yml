ReleqSatellite-v0:
  policy: MlpPolicy
  n_envs: 8
  normalize: dict(norm_obs=True, norm_reward=True)
  n_steps: 1024
  batch_size: 128
  gamma: 0.99
  learning_rate: 0.00020139687635979466
  ent_coef: 0.00019469788273546754
  clip_range: 0.3
  n_epochs: 5
  gae_lambda: 0.9
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs: dict(log_std_init=-0.8782, net_arch=dict(pi=[64, 64], vf=[64, 64]),
    activation_fn=nn.Tanh)
