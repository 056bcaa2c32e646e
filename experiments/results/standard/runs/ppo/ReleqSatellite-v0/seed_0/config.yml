algo: ppo
env_id: ReleqSatellite-v0
seed: 0
hyperparams:
  n_timesteps: 500000.0
  policy: MlpPolicy
  n_envs: 8
  normalize: dict(norm_obs=True, norm_reward=True)
  n_steps: 1024
  batch_size: 128
  gamma: 0.99
  gae_lambda: 0.9
  learning_rate: 0.0002014
  clip_range: 0.3
  ent_coef: 0.0001947
  n_epochs: 5
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs: dict(log_std_init=-0.8782, net_arch=dict(pi=[64, 64], vf=[64, 64]),
    activation_fn=nn.Tanh)
env_kwargs: {}
timesteps: 500000
n_envs: 8
normalize: true
normalize_kwargs:
  norm_obs: true
  norm_reward: true
  gamma: 0.99
policy: MlpPolicy
algo_kwargs:
  n_steps: 1024
  batch_size: 128
  gamma: 0.99
  gae_lambda: 0.9
  learning_rate: 0.0002014
  clip_range: 0.3
  ent_coef: 0.0001947
  n_epochs: 5
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs:
    log_std_init: -0.8782
    net_arch:
      pi:
      - 64
      - 64
      vf:
      - 64
      - 64
    activation_fn: <class 'torch.nn.modules.activation.Tanh'>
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
git_commit: 98db1510bc083f738f3a5a0d8c0ef2050cfe4b73
git_dirty: true
command: releq benchmark --config experiments/configs/standard.yaml --out experiments/results/standard
  --jobs 2 --no-progress
date: '2026-12-13T14:02:56+00:00'
