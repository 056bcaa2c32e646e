# PPO hyperparameters for the releq tasks (rl-baselines3-zoo format, keyed by env id).
#
# Chosen per id by the Optuna search of experiments/tune.py under the final reward (TPE sampler,
# median pruner; the zoo's PPO space narrowed for long, slow episodes plus gSDE and the activation
# function, see experiments.tune.sample_ppo_params):
#   python -m experiments.tune --env ID --trials 200 --timesteps 150000 --evaluations 5 \
#       --eval-episodes 5 --timeout 4800 --out experiments/results/tune
# Budget: 80 min wall per id, both ids at once on a 2-core machine (one core each, 2.7 core-hours
# in all); 150k timesteps per trial, 5 validations of 5 episodes (seeds 5000 + k).
#   ReleqPlanarBody-v0: 83 trials (35 complete, 48 pruned); best #81, validation return -1572
#   ReleqSatellite-v0: 101 trials (38 complete, 63 pruned); best #91, validation return -30.3
# (zero force scores -113 and the scripted agent -9.2 / -10.6 on the same validation episodes.)
# Details, plots and every trial: experiments/results/tune/README.md.
#
# CAVEAT: the search ran before the termination charge (releq_gym.envs.task, "Termination"); the
# satellite winner's plateau at -30.3 was an exploit of the earlier reward (spin past the velocity
# bound within 3-5 time units, ending the episode and its cost). Its entry is kept as a starting
# point; the search is to be rerun under the corrected reward.
#
# Both winners use gSDE resampled every 8 steps (state-dependent exploration: the observation
# holds the phase clock) and VecNormalize on observations. n_timesteps is the standard
# benchmark's budget (experiments/configs/standard.yaml), 3.3x the search's.
ReleqPlanarBody-v0:
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  n_envs: 8
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 256
  batch_size: 64
  gamma: 0.995
  gae_lambda: 0.99
  learning_rate: !!float 7.794e-5
  clip_range: 0.2
  ent_coef: !!float 9.833e-6
  n_epochs: 5
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs: "dict(log_std_init=-0.5523, net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.ReLU)"

ReleqSatellite-v0:
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  n_envs: 8
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 1024
  batch_size: 128
  gamma: 0.99
  gae_lambda: 0.9
  learning_rate: !!float 2.014e-4
  clip_range: 0.3
  ent_coef: !!float 1.947e-4
  n_epochs: 5
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs: "dict(log_std_init=-0.8782, net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"
