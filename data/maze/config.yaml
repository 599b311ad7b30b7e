maze:
  trials: 1000
  progress_every: 100
  checkpoint_every: 100
  backend: numba
  layout:
    name: u-trap
    arena: [0.0, 0.0, 7.0, 7.0]
    start: [3.5, 1.0]
    goal: [3.5, 6.0]
    goal_radius: 0.5
    walls:
    - [2.0, 4.0, 5.0, 4.0]
    - [2.0, 4.0, 2.0, 3.25]
    - [5.0, 4.0, 5.0, 3.25]
  env: {u_max: 0.5, dt: 1.0, max_steps: 600, wall_contact: stop, reward_sign: negative}
  agent:
    gamma: 0.9
    beta: 0.1
    alpha: 0.02
    lambda: 0.6
    noise: {model: gaussian, sigma: 1.0, correlation: 0.0}
    goal_value: zero
    reset_activation_trace: true
    gamma_per: control_step
    lambda_per: control_step
  network:
    shape: [4.0, 4.0]
    delta_max: 0.5
    a_min: 0.4
    T_add: 100
    kappa: 0.9
    eps_max: 5.0
    T_erase: 100
    elimination_rule: most_active
    eta_initial: open
    initial_capacity: 512
    growth_block: 512
    max_units: 20000
    allocation_test: a
  success: {criterion: greedy_rollout}
  recording: {path_every: 50}
