# Standard robustness battery: every agent of the standard benchmark on every registered id,
# over 5 sizes per perturbation kind (4 control steps), the default task (2048 steps, 201 time
# units), 10 test episodes per cell (seeds 10000 + k; MPC 2, it re-plans 512 times per episode).
# PPO: the five runs of the standard benchmark (experiments/results/standard/runs/ppo/<id>/seed_*),
# each playing 2 of the 10 episodes; ids without runs have no PPO row.
#
# Cells per agent and id: 1 nominal + 5 kinds x 4 sizes + 3 control steps = 24 (MPC 23: at 8 steps
# per period every one of its solves fails and an episode costs ~140 s, measured, so that cell is
# excluded). Sized for ~30 min with --jobs 2 on 2 shared cores (measured wall seconds per
# episode at full length: scripted 0.1, zero 0.05, PPO 0.9, MPC 24 nominal / 31 at 32 steps per
# period / 40 at 16): MPC 2 x (21 x 2 x 24 + 2 x 31 + 2 x 40) s ~ 36 min of one core, PPO
# 2 x 24 x 10 x 0.9 s ~ 7 min, scripted and zero ~ 1 min; the measured time is in run.json.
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
  steps_per_period: {sizes: [64, 32, 16, 8]}
agents:
  - name: scripted
    kwargs: {epsilon: 0.1}
  - name: mpc
    episodes: 2
    exclude: {steps_per_period: [8]}
  - name: ppo
    runs: experiments/results/standard/runs/ppo
  - name: zero
