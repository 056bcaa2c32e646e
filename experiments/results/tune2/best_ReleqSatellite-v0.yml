ReleqSatellite-v0:
  policy: MlpPolicy
  n_envs: 8
  normalize: dict(norm_obs=True, norm_reward=False)
  n_steps: 1024
  batch_size: 128
  gamma: 0.9995
  learning_rate: 5.4989011658416445e-05
  ent_coef: 1.7229266772357282e-06
  clip_range: 0.2
  n_epochs: 10
  gae_lambda: 0.99
  max_grad_norm: 0.5
  policy_kwargs: dict(log_std_init=-2.9879, net_arch=dict(pi=[128, 128], vf=[128,
    128]), activation_fn=nn.ReLU)
