algo: ppo
env: ReleqSatellite-v0
env_kwargs: {}
gym_packages:
- releq_gym
n_timesteps: 500000
seed: 3
