batch_size: 128
clip_range: 0.2
ent_coef: 1.723e-06
env_kwargs: {}
env_wrapper:
- releq_gym.wrappers.RandomizedParameters:
    widths:
      inertia: 0.1
- releq_gym.wrappers.ObservationNoise:
    perturb_info: false
    pose: 0.003
    xi: 0.003
gae_lambda: 0.99
gamma: 0.9995
learning_rate: 5.499e-05
max_grad_norm: 0.5
n_envs: 8
n_epochs: 10
n_steps: 1024
n_timesteps: 500000.0
normalize:
  norm_obs: true
  norm_reward: false
policy: MlpPolicy
policy_kwargs: dict(log_std_init=-2.9879, net_arch=dict(pi=[128, 128], vf=[128, 128]),
  activation_fn=nn.ReLU)
