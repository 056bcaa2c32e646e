# Standard robustness battery: every agent of the standard benchmark on every registered id,
# over 5 sizes per perturbation kind (4 control steps), the default task (2048 steps, 201 time
# units), 10 test episodes per cell (seeds 10000 + k; MPC 2, it re-plans 512 times per episode).
# PPO: the five runs of the standard benchmark (experiments/results/standard/runs/ppo/<id>/seed_*),
# each playing 2 of the 10 episodes; ids without runs have no PPO row. ppo_robust: the robust PPO
# runs (experiments/results/robust_ppo/runs/ppo/<id>/seed_*, the satellite only), the same episodes.
#   python -m experiments.robustness --config standard --out experiments/results/robustness \
#       --jobs 1 --only-agents ppo_robust      # runs only that row's pending cells
#
# Cells per agent and id: 1 nominal + 7 kinds x 4 sizes + 3 control steps = 32, every agent on the
# whole grid. Wall seconds per cell are recorded in each cell file ("seconds") and the totals in
# experiments/results/robustness/run.json.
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
  - name: ppo
    runs: experiments/results/standard/runs/ppo
  # Robust PPO: trained with randomized inertia (relative half-width 0.1) and observation noise
  # (std 0.003 on xi and pose), experiments/hyperparams/ppo_robust.yml; satellite only (3 seeds).
  - name: ppo
    label: ppo_robust
    runs: experiments/results/robust_ppo/runs/ppo
  - name: zero
