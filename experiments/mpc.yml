# Example override file for the receding-horizon MPC baseline (`releq ... --agent mpc --mpc-config FILE`,
# or agents.mpc.load_config(FILE) / MPCAgent(env, FILE)).
#
# The defaults live in one place, agents.mpc.DEFAULT_CONFIG (documented key by key there); a file
# like this one overrides only the keys it sets (nested keys merge). An unknown key or a bad value
# is a ConfigError naming this file and the key. This example sets nothing; uncomment to override:
#
# horizon: 40              # grid intervals in the horizon (default 25)
# steps_per_interval: 4    # environment steps per piecewise-constant action
# replan_every: 4          # re-plan every this many environment steps
# fallback: previous       # after a failed solve: previous | zero
# cost:
#   weights: null          # null: the environment's reward weights; or {w_speed: .., w_transverse: .., w_pose: .., w_force: ..}
#   scale: {w_speed: 1.0, w_transverse: 1.0, w_pose: 1.0, w_force: 1.0}
#   terminal_time: 200.0
#   terminal_speed_weight: 2.0e+4
# seed: {amplitude: 0.01, frequency: 1.0, speed_error_threshold: 1.0e-3}
# solver:
#   max_cpu_time: 2.0      # seconds per re-plan; hitting it is a failed solve (fallback)
#   max_iter: 100
