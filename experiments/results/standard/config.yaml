# Standard benchmark: 5 training seeds of PPO on both ids plus every agent without training,
# all on the same 20 test episodes (seeds 10000 + k) of the default task (2048 steps, 201 time units).
#
# PPO hyperparameters: experiments/hyperparams/ppo.yml (per id, from the Optuna search of
# experiments/results/tune2/README.md, 150k timesteps per trial); here 500k timesteps per seed,
# validated every 25k steps on the search's 5 validation episodes (seeds 5000 + k).
#
# Sized for < 60 min on a 2-core machine with `--jobs 2`. Measured on the development machine
# (experiments/results/standard/benchmark.md, sessions.json), with the tune2 hyperparameters:
#   PPO: 10 runs x 500k timesteps, 3.7 (planar) / 5.7 (satellite) min per run   ~ 47 min of one core
#   MPC: 2 x 3 episodes (512 re-plans each)
#   scripted / zero / random: 20 episodes each                                   ~ 1 min
# whole grid: 28.9 min of wall time.
#
#   releq benchmark --config experiments/configs/standard.yaml --out experiments/results/standard --jobs 2
name: standard
description: "the published benchmark: 5 PPO seeds x 500k steps, 20 test episodes, ~29 min on 2 cores"
# ReleqUnderwaterVehicle-v0 (added with the third system) is in the grid too; its cells are not in
# the measured times above (PPO there uses the satellite's tuned entry of ppo.yml, not searched yet),
# so the whole grid now takes about 1.5x the time above.
envs: [ReleqPlanarBody-v0, ReleqSatellite-v0, ReleqUnderwaterVehicle-v0]
env_kwargs: {}
evaluation: {episodes: 20, seed: 0}
agents:
  - name: zero
  - name: random
  - name: scripted
    kwargs: {epsilon: 0.1}
  - name: ppo
    seeds: [0, 1, 2, 3, 4]
    timesteps: 500000
    eval_freq: 25000
    eval_episodes: 5
    checkpoint_freq: 50000
  - name: mpc
    episodes: 3
