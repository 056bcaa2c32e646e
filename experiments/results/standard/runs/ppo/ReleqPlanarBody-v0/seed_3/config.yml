algo: ppo
env_id: ReleqPlanarBody-v0
seed: 3
hyperparams:
  n_timesteps: 300000.0
  policy: MlpPolicy
  n_envs: 8
  normalize: dict(norm_obs=True, norm_reward=True)
  n_steps: 1024
  batch_size: 256
  n_epochs: 20
  gamma: 0.995
  gae_lambda: 0.99
  learning_rate: 0.0001013
  clip_range: 0.3
  ent_coef: 0.0001534
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: dict(log_std_init=-2.7449, net_arch=dict(pi=[64, 64], vf=[64, 64]))
env_kwargs: {}
timesteps: 300000
n_envs: 8
normalize: true
normalize_kwargs:
  norm_obs: true
  norm_reward: true
  gamma: 0.995
policy: MlpPolicy
algo_kwargs:
  n_steps: 1024
  batch_size: 256
  n_epochs: 20
  gamma: 0.995
  gae_lambda: 0.99
  learning_rate: 0.0001013
  clip_range: 0.3
  ent_coef: 0.0001534
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    log_std_init: -2.7449
    net_arch:
      pi:
      - 64
      - 64
      vf:
      - 64
      - 64
eval:
  freq: 20000
  episodes: 3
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
git_commit: 2461cff8be2d7ecc457e07b884d0aab15906bbab
git_dirty: true
command: releq benchmark --config experiments/configs/standard.yaml --out experiments/results/standard
  --jobs 2 --no-progress
date: '2026-12-13T11:46:45+00:00'
