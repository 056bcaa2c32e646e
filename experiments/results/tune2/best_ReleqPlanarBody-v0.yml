ReleqPlanarBody-v0:
  policy: MlpPolicy
  n_envs: 8
  normalize: dict(norm_obs=True, norm_reward=False)
  n_steps: 2048
  batch_size: 512
  gamma: 0.995
  learning_rate: 4.2917506077523207e-05
  ent_coef: 0.00032367604519811485
  clip_range: 0.1
  n_epochs: 5
  gae_lambda: 0.9
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs: dict(log_std_init=-0.9456, net_arch=dict(pi=[128, 128], vf=[128,
    128]), activation_fn=nn.ReLU)
