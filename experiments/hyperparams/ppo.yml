# PPO hyperparameters for the releq tasks (rl-baselines3-zoo format, keyed by env id).
#
# Chosen per id by the Optuna search of experiments/tune.py under the final reward (with the
# termination charge of releq_gym.envs.task, "Termination"; TPE sampler, median pruner; the zoo's
# PPO space narrowed for long, slow episodes plus gSDE and the activation function, see
# experiments.tune.sample_ppo_params):
#   python -m experiments.tune --env ID --trials 200 --timesteps 150000 --evaluations 5 \
#       --eval-episodes 5 --timeout T --out experiments/results/tune2
# run twice (T = 1080 s, then resumed with T = 3720 s). Budget: 81 min wall per id, both ids at
# once on a 2-core machine (one core each, 2.7 core-hours in all); 150k timesteps per trial,
# 5 validations of 5 episodes (seeds 5000 + k).
#   ReleqPlanarBody-v0: 116 trials (45 complete, 71 pruned); best #16, validation return -1960
#   ReleqSatellite-v0:   87 trials (29 complete, 58 pruned); best #27, validation return -22.3
# (zero force scores -113 and the scripted agent -9.2 / -10.6 on the same validation episodes.)
# Details, plots and every trial: experiments/results/tune2/README.md. (An earlier search under
# the exploitable reward, experiments/results/tune/, is kept for the record only.)
#
# n_timesteps is the standard benchmark's budget (experiments/configs/standard.yaml), 3.3x the
# search's.
ReleqPlanarBody-v0:
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  n_envs: 8
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 2048
  batch_size: 512
  gamma: 0.995
  gae_lambda: 0.9
  learning_rate: !!float 4.292e-5
  clip_range: 0.1
  ent_coef: !!float 3.237e-4
  n_epochs: 5
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs: "dict(log_std_init=-0.9456, net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.ReLU)"

ReleqSatellite-v0:
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  n_envs: 8
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 1024
  batch_size: 128
  gamma: 0.9995
  gae_lambda: 0.99
  learning_rate: !!float 5.499e-5
  clip_range: 0.2
  ent_coef: !!float 1.723e-6
  n_epochs: 10
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2.9879, net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.ReLU)"

# ReleqUnderwaterVehicle-v0: not searched; a copy of the satellite's tuned entry above (the other
# intermediate-axis-like instability; same task, reward and speed range), as a starting point.
ReleqUnderwaterVehicle-v0:
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  n_envs: 8
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 1024
  batch_size: 128
  gamma: 0.9995
  gae_lambda: 0.99
  learning_rate: !!float 5.499e-5
  clip_range: 0.2
  ent_coef: !!float 1.723e-6
  n_epochs: 10
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2.9879, net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.ReLU)"
