humanoid:
  trials: 3000
  progress_every: 100
  checkpoint_every: 20
  backend: numba
  env:
    dt: 0.01
    physics_dt: 0.002
    t_total: 10.0
    l_stand: 0.35
    l_down: 0.2
    u_max: 0.08726646259971647
    u_max_per: control_step
    reward_reading: penalty
    reward_gain: 20.0
    reward_scale: per_step
    failure_weight: 1.0
    torque_limit: [3.0, 3.0, 3.0]
    actuation: servo
    collision_detector: fcl
    success_tol: 0.02
    rise_height: 0.3
  agent:
    gamma: 0.9
    gamma_per: control_step
    beta: 0.1
    alpha: 0.02
    lambda: 0.6
    lambda_per: control_step
    noise: {model: gaussian, sigma: 0.1, correlation: 0.0}
    goal_value: zero
    reset_activation_trace: true
  network:
    shape: [2.0, 0.57, 2.0, 0.57, 2.0, 0.57, 2.0, 0.57]
    delta_max: 0.5
    a_min: 0.4
    T_add: 1.0
    kappa: 0.9
    eps_max: 5.0
    T_erase: 3.0
    elimination_rule: most_active
    eta_initial: open
    initial_capacity: 512
    growth_block: 512
    max_units: 20000
    allocation_test: a
  success: {criterion: greedy_rollout}
  recording: {path_every: 500, frame_stride: 2}
