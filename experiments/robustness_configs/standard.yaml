# Standard robustness battery: every agent of the standard benchmark on every registered id,
# over 5 sizes per perturbation kind (4 control steps), the default task (2048 steps, 201 time
# units), 10 test episodes per cell (seeds 10000 + k; MPC 2, it re-plans 512 times per episode).
# PPO: the five runs of the standard benchmark (experiments/results/standard/runs/ppo/<id>/seed_*),
# each playing 2 of the 10 episodes; ids without runs have no PPO row. ppo_robust: the robust PPO
# runs (experiments/results/robust_ppo/runs/ppo/<id>/seed_*, the satellite only), the same episodes.
#   python -m experiments.robustness --config standard --out experiments/results/robustness \
#       --jobs 1 --only-agents ppo_robust      # runs only that row's pending cells
#
# Cells per agent and id: 1 nominal + 6 kinds x 4 sizes + 3 control steps = 28. MPC runs 2 sizes
# per kind (15 cells): at 8 steps per period every one of its solves fails and an episode costs
# ~140 s (measured); elsewhere one full episode costs 24-40 s of one core.
# Measured wall seconds per full episode on 2 idle cores: scripted 0.1, zero 0.05, PPO 0.9,
# MPC 24 nominal / 31 at 32 steps per period / 40 at 16, so: MPC 2 x 15 x 2 x ~26 s ~ 26 min of
# one core, PPO 2 x 28 x 10 x 0.9 s ~ 8 min, scripted and zero ~ 1 min: ~18 min on 2 idle cores
# with --jobs 2. Measured on the 2-core machine shared with other jobs (load 7-10): 71 min for the
# planar body and the satellite (experiments/results/robustness/README.md).
#
#   python -m experiments.robustness --config standard --out experiments/results/robustness --jobs 2
name: standard
envs: all
env_kwargs: {}
episodes: 10
seed: 0
success_tolerance: 0.01
perturbations:
  observation_noise: {sizes: [0, 0.001, 0.003, 0.01, 0.03], groups: {xi: 1.0, pose: 1.0}}
  action_noise: {sizes: [0, 0.01, 0.03, 0.1, 0.3]}
  action_delay: {sizes: [0, 1, 2, 4, 8]}
  disturbance: {sizes: [0, 0.003, 0.01, 0.03, 0.1]}
  disturbance_walk: {sizes: [0, 0.001, 0.003, 0.01, 0.03]}
  disturbance_unmatched: {sizes: [0, 0.0003, 0.001, 0.003, 0.01]}
  steps_per_period: {sizes: [64, 32, 16, 8]}
  parameters: {sizes: [0, 0.05, 0.1, 0.2, 0.3]}
agents:
  - name: scripted
    kwargs: {epsilon: 0.1}
  - name: mpc
    episodes: 2
    exclude:
      observation_noise: [0.001, 0.03]
      action_noise: [0.01, 0.3]
      action_delay: [1, 4]
      disturbance: [0.003, 0.1]
      disturbance_walk: [0.01, 0.03]
      steps_per_period: [8]
      parameters: [0.05, 0.2]
  - name: ppo
    runs: experiments/results/standard/runs/ppo
  # Robust PPO: trained with randomized inertia (relative half-width 0.1) and observation noise
  # (std 0.003 on xi and pose), experiments/hyperparams/ppo_robust.yml; satellite only (3 seeds).
  - name: ppo
    label: ppo_robust
    runs: experiments/results/robust_ppo/runs/ppo
  - name: zero
