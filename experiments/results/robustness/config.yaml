name: standard
envs: all
env_kwargs: {}
episodes: 10
seed: 0
success_tolerance: 0.01
perturbations:
  observation_noise:
    sizes:
    - 0
    - 0.001
    - 0.003
    - 0.01
    - 0.03
    groups:
      xi: 1.0
      pose: 1.0
  action_noise:
    sizes:
    - 0
    - 0.01
    - 0.03
    - 0.1
    - 0.3
  action_delay:
    sizes:
    - 0
    - 1
    - 2
    - 4
    - 8
  disturbance:
    sizes:
    - 0
    - 0.003
    - 0.01
    - 0.03
    - 0.1
  disturbance_walk:
    sizes:
    - 0
    - 0.001
    - 0.003
    - 0.01
    - 0.03
  disturbance_unmatched:
    sizes:
    - 0
    - 0.0003
    - 0.001
    - 0.003
    - 0.01
  steps_per_period:
    sizes:
    - 64
    - 32
    - 16
    - 8
  parameters:
    sizes:
    - 0
    - 0.05
    - 0.1
    - 0.2
    - 0.3
agents:
- name: scripted
  kwargs:
    epsilon: 0.1
- name: mpc
  episodes: 2
- name: ppo
  runs: experiments/results/standard/runs/ppo
- name: ppo
  label: ppo_robust
  runs: experiments/results/robust_ppo/runs/ppo
- name: zero
