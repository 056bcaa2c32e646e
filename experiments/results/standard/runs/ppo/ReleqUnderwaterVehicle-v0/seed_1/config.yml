algo: ppo
env_id: ReleqUnderwaterVehicle-v0
seed: 1
hyperparams:
  n_timesteps: 500000.0
  policy: MlpPolicy
  n_envs: 8
  normalize: dict(norm_obs=True, norm_reward=False)
  n_steps: 1024
  batch_size: 128
  gamma: 0.9995
  gae_lambda: 0.99
  learning_rate: 5.499e-05
  clip_range: 0.2
  ent_coef: 1.723e-06
  n_epochs: 10
  max_grad_norm: 0.5
  policy_kwargs: dict(log_std_init=-2.9879, net_arch=dict(pi=[128, 128], vf=[128,
    128]), activation_fn=nn.ReLU)
env_kwargs: {}
timesteps: 500000
n_envs: 8
normalize: true
normalize_kwargs:
  norm_obs: true
  norm_reward: false
  gamma: 0.9995
policy: MlpPolicy
algo_kwargs:
  n_steps: 1024
  batch_size: 128
  gamma: 0.9995
  gae_lambda: 0.99
  learning_rate: 5.499e-05
  clip_range: 0.2
  ent_coef: 1.723e-06
  n_epochs: 10
  max_grad_norm: 0.5
  policy_kwargs:
    log_std_init: -2.9879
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
  platform: Linux-6.18.44-fc-v1782-x86_64-with-glibc2.36
  cpu: Intel(R) Xeon(R) Processor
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
git_commit: 179add5f572a05a3dd03b0e58d57b6e4d6502e56
git_dirty: true
command: releq benchmark --config /tmp/bench/standard_vehicle.yaml --out /tmp/bench/vehicle
  --jobs 2 --no-progress
date: '2026-12-14T22:11:28+00:00'
