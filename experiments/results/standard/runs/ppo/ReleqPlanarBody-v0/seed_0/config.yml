algo: ppo
env_id: ReleqPlanarBody-v0
seed: 0
hyperparams:
  n_timesteps: 500000.0
  policy: MlpPolicy
  n_envs: 8
  normalize: dict(norm_obs=True, norm_reward=False)
  n_steps: 2048
  batch_size: 512
  gamma: 0.995
  gae_lambda: 0.9
  learning_rate: 4.292e-05
  clip_range: 0.1
  ent_coef: 0.0003237
  n_epochs: 5
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs: dict(log_std_init=-0.9456, net_arch=dict(pi=[128, 128], vf=[128,
    128]), activation_fn=nn.ReLU)
env_kwargs: {}
timesteps: 500000
n_envs: 8
normalize: true
normalize_kwargs:
  norm_obs: true
  norm_reward: false
  gamma: 0.995
policy: MlpPolicy
algo_kwargs:
  n_steps: 2048
  batch_size: 512
  gamma: 0.995
  gae_lambda: 0.9
  learning_rate: 4.292e-05
  clip_range: 0.1
  ent_coef: 0.0003237
  n_epochs: 5
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs:
    log_std_init: -0.9456
    net_arch:
      pi:
      - 128
      - 128
      vf:
      - 128
      - 128
    activation_fn: <class 'torch.nn.modules.activation.ReLU'>
eval:
  freq: 25000
  episodes: 5
  seeds: 5000 + k
checkpoint_freq: 50000
torch_threads: 1
machine:
  hostname: vm
  platform: Linux-6.18.44-fc-v1607-x86_64-with-glibc2.36
  cpu: AMD EPYC
  cpu_count: 2
  affinity: 2
versions:
  python: 3.11.7
  releq_gym: 0.1.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
  scipy: 1.17.1
  numba: 0.68.1
  optuna: 5.1.0
git_commit: 8fd74516c0c333b6b54dcf4f44feed6942d21923
git_dirty: false
command: releq benchmark --config experiments/configs/standard.yaml --out experiments/results/standard
  --jobs 2
date: '2026-12-13T16:26:34+00:00'
