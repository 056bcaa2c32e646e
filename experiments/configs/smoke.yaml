# Smoke benchmark: seconds, used by the tests (tests/test_cli.py). Short episodes (duration 8 pi =
# 2 primitives, 256 steps), tiny PPO runs; the numbers mean nothing, the pipeline is what is tested.
name: smoke
description: "seconds: every agent on short episodes, tiny PPO runs (tests the pipeline)"
envs: [ReleqPlanarBody-v0, ReleqSatellite-v0]
env_kwargs: {duration: 25.132741228718345}
evaluation: {episodes: 2, seed: 0}
agents:
  - name: zero
  - name: random
  - name: scripted
    kwargs: {epsilon: 0.1}
  - name: ppo
    seeds: [0, 1]
    timesteps: 512
    overrides: {n_envs: 2, n_steps: 128, batch_size: 64, n_epochs: 2}
    eval_freq: 256
    eval_episodes: 1
    checkpoint_freq: 256
