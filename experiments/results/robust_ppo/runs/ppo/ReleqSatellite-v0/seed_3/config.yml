algo: ppo
env_id: ReleqSatellite-v0
seed: 3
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
  env_wrapper:
  - releq_gym.wrappers.RandomizedParameters:
      widths:
        inertia: 0.1
  - releq_gym.wrappers.ObservationNoise:
      xi: 0.003
      pose: 0.003
      perturb_info: false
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
env_wrapper:
- name: releq_gym.wrappers.RandomizedParameters
  kwargs:
    widths:
      inertia: 0.1
- name: releq_gym.wrappers.ObservationNoise
  kwargs:
    xi: 0.003
    pose: 0.003
    perturb_info: false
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
git_commit: 2b2d12e535dbfd65420a9d6ca347668a33206b05
git_dirty: false
command: __main__.py train --algo ppo --env ReleqSatellite-v0 --conf-file experiments/hyperparams/ppo_robust.yml
  --seed 3 --eval-freq 25000 --eval-episodes 5 --checkpoint-freq 50000 --no-progress
  --out /work/main/experiments/results/robust_ppo/runs/ppo/ReleqSatellite-v0/seed_3
date: '2026-12-14T23:44:00+00:00'
