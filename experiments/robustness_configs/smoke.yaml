# Robustness smoke battery: seconds, for CI (tests/test_robustness.py). Short episodes
# (duration 30 time units, 306 steps: not long enough for every target, so success here means
# little), 2 episodes per cell, 2 sizes per kind, the two agents without training.
#
#   python -m experiments.robustness --config smoke --out /tmp/robustness_smoke
name: smoke
envs: all
env_kwargs: {duration: 30}
episodes: 2
seed: 0
success_tolerance: 0.01
perturbations:
  observation_noise: {sizes: [0, 0.01], groups: {xi: 1.0, pose: 1.0}}
  action_noise: {sizes: [0, 0.1]}
  action_delay: {sizes: [0, 2]}
  disturbance: {sizes: [0, 0.05]}
  disturbance_walk: {sizes: [0, 0.05]}
  disturbance_unmatched: {sizes: [0, 0.01]}
  steps_per_period: {sizes: [64, 16]}
  parameters: {sizes: [0, 0.1]}
agents:
  - name: scripted
    kwargs: {epsilon: 0.1}
  - name: zero
