# Scaling benchmark: a reduced standard grid for measuring the backends' speed-up
# (python -m experiments.benchmark.scaling -> experiments/results/scaling.md).
# The standard agents on the default task (2048-step episodes), 5 test episodes, and PPO with
# 2 seeds x 16k timesteps: 10 cells of unequal length, about 50 s of CPU time on one core.
name: scaling
description: "reduced standard for measuring the backends' speed-up (2 PPO seeds x 16k steps)"
envs: [ReleqPlanarBody-v0, ReleqSatellite-v0]
env_kwargs: {}
evaluation: {episodes: 5, seed: 0}
agents:
  - name: zero
  - name: random
  - name: scripted
    kwargs: {epsilon: 0.1}
  - name: ppo
    seeds: [0, 1]
    timesteps: 16384
    eval_freq: 8192
    eval_episodes: 1
    checkpoint_freq: 8192
