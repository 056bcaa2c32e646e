ReleqPlanarBody-v0:
  policy: MlpPolicy
  n_envs: 8
  normalize: dict(norm_obs=True, norm_reward=False)
  n_steps: 256
  batch_size: 512
  gamma: 0.995
  learning_rate: 2.365381069548482e-05
  ent_coef: 4.93579809129487e-05
  clip_range: 0.2
  n_epochs: 5
  gae_lambda: 0.99
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs: dict(log_std_init=-0.5612, net_arch=dict(pi=[64, 64], vf=[64, 64]),
    activation_fn=nn.ReLU)
