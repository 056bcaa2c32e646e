# Settings of the receding-horizon nonlinear MPC baseline (agents/mpc.py, `releq ... --agent mpc`).
# Loaded by agents.mpc.load_config(); a mapping passed to MPCAgent(env, config) overrides keys here.

# Control grid: one piecewise-constant action per `steps_per_interval` environment control steps
# (dt = 2 pi / 64 by default), each environment step integrated by `rk4_substeps` RK4 steps.
steps_per_interval: 4
# Number of grid intervals in the horizon: 25 x 4 steps x dt = 9.8 time units at the default dt.
horizon: 25
rk4_substeps: 1
# Re-plan every this many environment steps (warm-started from the shifted previous plan).
replan_every: 4
# After a failed solve: "previous" keeps executing the previous plan (zero once it runs out),
# "zero" applies zero force until the next successful solve.
fallback: previous

cost:
  # null: the environment's reward weights (env.unwrapped.reward_weights); or a mapping with
  # w_speed, w_transverse, w_pose, w_force to use instead.
  weights: null
  # Multipliers on those weights (1 = the MPC minimises exactly the negative predicted reward).
  scale: {w_speed: 1.0, w_transverse: 1.0, w_pose: 1.0, w_force: 1.0}
  # Terminal cost = state part of the stage cost at the horizon's end held for this many time units.
  # (200 ~ the default episode, 64 pi: an error left at the horizon's end persists that long).
  terminal_time: 200.0
  # Extra terminal weight on (speed - target)^2, a soft terminal constraint "end at the target
  # speed". The speed is changed only through Lie brackets (quadratic in the force), so removing a
  # speed error e costs O(e) in transverse-velocity cost while it saves O(e^2): with the reward's
  # weights alone a finite-horizon MPC stops at an offset of order w_transverse / (w_speed T).
  # Satellite 0.2 -> 0.5: 0.015 under the first reward weights (10/10/1/0.01), above the 1e-2
  # tolerance (1.4e-3 with this term); 1e-4 under the current ones (100/1/1/0.1), 5e-5 with it.
  terminal_speed_weight: 2.0e+4

# Initial guess when the warm start is (nearly) zero and |speed - target| > speed_error_threshold:
# u = 0 is a stationary point of the NLP on the relative equilibrium (no linear controllability),
# so IPOPT is started from out-of-phase sinusoids amplitude * sin(frequency t + i pi/2) instead.
seed:
  amplitude: 0.3
  frequency: 1.0
  speed_error_threshold: 1.0e-3

# IPOPT options (a solve that ends with another status than Solve_Succeeded or
# Solved_To_Acceptable_Level counts as a failure and triggers the fallback).
solver:
  tol: 1.0e-6
  acceptable_tol: 1.0e-4
  acceptable_iter: 5
  max_iter: 100
  # Limits per re-plan in seconds (IPOPT's CPU and wall clocks); hitting one is a failed solve.
  max_cpu_time: 2.0
  max_wall_time: 4.0
  linear_solver: mumps
  # true: also warm-start the multipliers (shifted like the plan) with IPOPT's
  # warm_start_init_point and mu_init = 1e-4; halves the iterations at steady state (4 -> 2).
  warm_start_init_point: true
  print_level: 0
