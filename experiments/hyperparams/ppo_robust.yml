# Robust PPO (domain randomisation) for the satellite (rl-baselines3-zoo format, keyed by env id).
#
# The standard satellite entry of ppo.yml (same hyperparameters, same 500k-timestep budget), with
# every training sub-environment perturbed (``env_wrapper``, applied innermost first):
#   * RandomizedParameters: the principal inertias drawn per episode in nominal * (1 +- 0.1);
#   * ObservationNoise: Gaussian measurement noise, std 0.003 on each velocity (xi) and each
#     transverse pose-error component (pose).
# Validation during training runs in the nominal environment. Selected with --conf-file:
#   releq train --algo ppo --env ReleqSatellite-v0 --conf-file experiments/hyperparams/ppo_robust.yml \
#       --seed S --eval-freq 25000 --out experiments/results/robust_ppo/runs/ppo/ReleqSatellite-v0/seed_S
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
  env_wrapper:
    - releq_gym.wrappers.RandomizedParameters:
        widths: {inertia: 0.1}
    - releq_gym.wrappers.ObservationNoise:
        xi: 0.003
        pose: 0.003
        perturb_info: false   # training reads the observation only, not info["xi"] / info["g"]
