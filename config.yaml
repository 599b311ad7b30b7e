# Configuration of the replication. Every key is described, typed and bounded in
# src/gsbfn/config.schema.yaml; a key left out takes the default given there, and these values
# ARE those defaults (tests/test_config.py keeps them equal). The paper's parameters are quoted
# with their section; the readings of its ambiguities are listed in paper_report/'s ledger.

seeds: 20            # runs per (task, method), as in the paper
first_seed: 1
tasks: [maze, humanoid]
methods: [a, ae]     # a = A-GSBFN (allocation only), ae = AE-GSBFN (allocation/elimination)
results_dir: results
data_dir: data       # the committed results data: every figure and report is rebuilt from it (docs/data.md)
examples: {method: ae, seed: 1, humanoid_trials: 300}   # data/recordings: one run per task (the humanoid's first 300 trials)
figures_dir: figures
report_dir: paper_report

maze:                # Sec. 4.1
  trials: 1000       # not given in the paper: the mean curves have flattened by then
  progress_every: 100
  checkpoint_every: 100    # trials; a killed run resumes from the last checkpoint
  backend: numba           # compiled trial loop (numpy: the plain reference implementation)
  layout:            # Fig. 3 is lost: S below a shallow U-shaped pocket, G above it
    name: u-trap
    arena: [0.0, 0.0, 7.0, 7.0]
    start: [3.5, 1.0]
    goal: [3.5, 6.0]
    goal_radius: 0.5
    walls:
      - [2.0, 4.0, 5.0, 4.0]
      - [2.0, 4.0, 2.0, 3.25]
      - [5.0, 4.0, 5.0, 3.25]
  env:
    u_max: 0.5       # u_j^max
    dt: 1.0          # Delta t = 1 step
    max_steps: 600   # "exceeded 600 steps"
    wall_contact: stop
    reward_sign: negative   # Eq. (14) read as r = -distance ("a large value is desirable")
  agent:
    gamma: 0.9
    beta: 0.1
    alpha: 0.02
    lambda: 0.6
    noise: {model: gaussian, sigma: 1.0, correlation: 0.0}
    goal_value: zero
    reset_activation_trace: true
    # actor_trace: true    # beyond the paper: Eq. (4) through an actor eligibility trace z_ij (absent: off, Eq. 4 as printed)
    # actor_lambda: 0.6    # its decay lambda_a, in the unit of lambda_per (absent: lambda)
  network:
    shape: [4.0, 4.0]        # M = diag(4.0, 4.0)
    delta_max: 0.5
    a_min: 0.4
    T_add: 100               # steps
    kappa: 0.9
    eps_max: 5.0
    T_erase: 100             # steps
    elimination_rule: most_active
    eta_initial: open
    initial_capacity: 512
    growth_block: 512
    max_units: 20000
  success:
    criterion: greedy_rollout
  recording:
    path_every: 50

humanoid:            # Sec. 4.2, simulated in DART (the paper used ODE)
  trials: 3000       # passes the paper's trial 2922
  progress_every: 100
  checkpoint_every: 20
  backend: numba           # compiled learner (numpy: the plain reference implementation)
  env:
    dt: 0.01                 # Delta t = 0.01 s
    physics_dt: 0.002        # DART step; 5 per control step
    t_total: 10.0
    l_stand: 0.35
    l_down: 0.20
    u_max: 0.08726646259971647   # pi/36
    u_max_per: control_step      # rad per 0.01 s step: joint speeds up to 8.7 rad/s
    reward_reading: penalty      # Eq. (17): both terms as penalties (r <= 0)
    reward_gain: 20.0
    reward_scale: per_step       # the running term per 0.01 s step, as printed (rate: per second, x dt)
    failure_weight: 1.0          # factor on the failure term, as printed
    torque_limit: [3.0, 3.0, 3.0]  # N m, hip pitch / knee / ankle pitch servos
    actuation: servo
    collision_detector: fcl
    success_tol: 0.02
    rise_height: 0.30
  agent:
    gamma: 0.9
    gamma_per: control_step  # gamma per 0.01 s step, as printed (second: 0.9 per second = 0.99895 per step)
    beta: 0.1
    alpha: 0.02
    lambda: 0.6
    lambda_per: control_step
    noise: {model: gaussian, sigma: 0.1, correlation: 0.0}   # see the schema: the maze's 1.0 grows thousands of units
    goal_value: zero
    reset_activation_trace: true
    # actor_trace: true    # beyond the paper: Eq. (4) through an actor eligibility trace z_ij (absent: off, Eq. 4 as printed)
    # actor_lambda: 0.6    # its decay lambda_a, in the unit of lambda_per (absent: lambda)
  network:
    shape: [2.0, 0.57, 2.0, 0.57, 2.0, 0.57, 2.0, 0.57]   # the paper's 6 entries + (2.0, 0.57) for the pitch pair
    delta_max: 0.5
    a_min: 0.4
    T_add: 1.0               # s
    kappa: 0.9
    eps_max: 5.0
    T_erase: 3.0             # s
    elimination_rule: most_active
    eta_initial: open
    initial_capacity: 512
    growth_block: 512
    max_units: 20000
  success:
    criterion: greedy_rollout
  recording:
    path_every: 500
    frame_stride: 2

baseline:            # the fixed-grid GSBFN (method "grid"): trained on the maze by `snakemake -j2`
  humanoid_box:      # [low, high] per entry of s (Eq. 15), only for counting the 8-D grid
    - [-2.007128639793479, 1.2217304763960306]     # th_W: hip pitch limits, -115..70 deg (model.py)
    - [-8.726646259971647, 8.726646259971647]      # dth_W: commanded joint speed u_max/dt
    - [0.0, 2.0943951023931953]                    # th_K: knee limits, 0..120 deg
    - [-8.726646259971647, 8.726646259971647]      # dth_K
    - [-1.0471975511965976, 1.0471975511965976]    # th_A: ankle pitch limits, -60..60 deg
    - [-8.726646259971647, 8.726646259971647]      # dth_A
    - [-1.5707963267948966, 1.5707963267948966]    # th_P: trunk pitch, +-pi/2
    - [-8.726646259971647, 8.726646259971647]      # dth_P: as the joints' (a lower bound)

sensitivity:         # `snakemake -j2 sensitivity`: each alternative reading over the same seeds
  variants:
    - {name: reward-as-printed, task: maze, about: "Eq. (14) with the printed sign, r = +distance", set: {env: {reward_sign: as_printed}}}
    - {name: eliminate-all, task: maze, about: "Definition 3.2 literally: every unit meeting Eq. (13) is removed", set: {network: {elimination_rule: all}}}
    - {name: noise-half, task: maze, about: "exploration noise sigma 0.5 instead of 1.0", set: {agent: {noise: {sigma: 0.5}}}}
    - {name: noise-double, task: maze, about: "exploration noise sigma 2.0 instead of 1.0", set: {agent: {noise: {sigma: 2.0}}}}
    - {name: wall-slide, task: maze, about: "moves slide along walls instead of stopping", set: {env: {wall_contact: slide}}}
    - name: deep-pocket
      task: maze
      about: "a second layout: a pocket 2 deep and 3.5 wide, from which leaving costs more (discounted) than staying"
      set:
        layout:
          name: deep-pocket
          start: [3.5, 1.5]
          walls: [[1.75, 4.5, 5.25, 4.5], [1.75, 4.5, 1.75, 2.5], [5.25, 4.5, 5.25, 2.5]]
    - {name: pitch-m-small, task: humanoid, about: "the pitch pair of M as (1.0, 0.3) instead of the joints' (2.0, 0.57)", set: {network: {shape: [2.0, 0.57, 2.0, 0.57, 2.0, 0.57, 1.0, 0.3]}}}

humanoid_map:        # `snakemake -j2 humanoid_map`: readings of Sec. 4.2 screened on A-GSBFN (paper_report/humanoid_map.md)
  seeds: 3           # a screen: 3 seeds x 600 trials per cell (the paper's protocol for the cells in `protocol`)
  trials: 600
  methods: [a]
  cells:
      - {name: faithful, about: "config.yaml's humanoid section as it is", set: {}}
      - {name: gamma-per-second, about: "gamma 0.9 per second of task time (0.99895 per step), as in the continuous-time actor-critic the paper builds on", set: {agent: {gamma_per: second}}}
      - {name: gl-per-second, about: "gamma and lambda per second (0.99895 and 0.99490 per step)", set: {agent: {gamma_per: second, lambda_per: second}}}
      - {name: gl-s-failure-x100, about: "gamma and lambda per second and the failure term x 100", set: {agent: {gamma_per: second, lambda_per: second}, env: {failure_weight: 100.0}}}
      - {name: rate-gamma-s, about: "the running term a rate, gamma per second", set: {env: {reward_scale: rate}, agent: {gamma_per: second}}}
      - {name: rate-gl-s-dmax, about: "the running term a rate, gamma and lambda per second, delta_max x dt = 0.005 (the threshold on the same scale as the rewards)", set: {env: {reward_scale: rate}, agent: {gamma_per: second, lambda_per: second}, network: {delta_max: 0.005}}}
      - {name: noise-0-03, about: "exploration noise sigma 0.03", set: {agent: {noise: {sigma: 0.03}}}}
      - {name: noise-0-3, about: "exploration noise sigma 0.3", set: {agent: {noise: {sigma: 0.3}}}}
      - {name: noise-1, about: "exploration noise sigma 1.0, the maze's (100 trials: the networks grow by tens of units per trial)", set: {trials: 100, agent: {noise: {sigma: 1.0}}}}
      - {name: noise-lowpass, about: "low-pass filtered noise (Doya 2000): rho 0.95 per step (tau 0.2 s), stationary sigma 0.1 as the main runs' white noise", set: {agent: {noise: {model: lowpass, sigma: 0.1, correlation: 0.95}}}}
      - {name: u-max-per-second, about: "u_max = pi/36 rad per second (100 trials: the knees cannot open in 10 s)", set: {trials: 100, env: {u_max_per: second}}}
      - {name: a-min-on-b, about: "Eq. (10)'s a_min tested against the normalized b_i (200 trials: one unit per network)", set: {trials: 200, network: {allocation_test: b}}}
      - {name: pitch-m-small, about: "the pitch pair of M as (1.0, 0.3) instead of the joints' (2.0, 0.57)", set: {network: {shape: [2.0, 0.57, 2.0, 0.57, 2.0, 0.57, 1.0, 0.3]}}}
      - {name: torque-6, about: "servo torque limits 6 N m instead of 3", set: {env: {torque_limit: [6.0, 6.0, 6.0]}}}
      - {name: rate-gl-s-dmax-lowpass, about: "the running term a rate, gamma and lambda per second, delta_max 0.005, low-pass noise (rho 0.95, sigma 0.1)", set: {env: {reward_scale: rate}, agent: {gamma_per: second, lambda_per: second, noise: {model: lowpass, sigma: 0.1, correlation: 0.95}}, network: {delta_max: 0.005}}}
  protocol: [pitch-m-small]   # cells also run at the paper's protocol (20 seeds x both methods x humanoid.trials): the sensitivity variant pitch-m-small

claim_map:           # `snakemake -j2 claim_map`: AE-GSBFN over grids of two parameters each
  task: maze
  rows: {key: network.eps_max, values: [2.5, 5.0, 10.0, 20.0]}
  cols: {key: network.kappa, values: [0.5, 0.7, 0.9]}
  more:
    - name: t-erase
      about: "T_erase (the age a unit must pass before it may be eliminated, Eq. 13) against eps_max, at the paper's kappa = 0.9"
      rows: {key: network.T_erase, values: [25, 100, 400]}
      cols: {key: network.eps_max, values: [2.5, 5.0, 20.0]}
    - name: walls
      about: "eps_max with moves that stop at walls (ours) or slide along them, at the paper's kappa and T_erase; A-GSBFN trained with sliding walls too"
      rows: {key: network.eps_max, values: [2.5, 5.0, 20.0]}
      cols: {key: env.wall_contact, values: [stop, slide]}

positive_control:    # `snakemake -j2 positive_control` (pip install -e '.[control]'): PPO, SAC, ARS on the same humanoid env, and CMA-ES open loop
  env_steps: {ppo: 1000000, sac: 500000, ars: 2000000, cma: 1200000}  # control steps per run (a 3000-trial GSBFN run takes about 0.6 M)
  checkpoint_every: 50000  # env steps; a killed run resumes there
  gamma: reading           # PPO's and SAC's discount: the reading's own per control step (0.9 under main), or a number
  ppo:                     # SB3 2.9's defaults, except the two normalizations (see the schema)
    learning_rate: 0.0003
    n_envs: 8              # copies of the env per rollout, one policy pass for all (speed; see the schema)
    n_steps: 256           # per copy: 8 x 256 = SB3's 2048 samples per update
    batch_size: 64
    n_epochs: 10
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0
    vf_coef: 0.5
    max_grad_norm: 0.5
    log_std_init: 0.0
    net_arch: [64, 64]
    normalize_observation: true
    normalize_reward: true
  sac:                     # the RL Zoo's MuJoCo SAC (SB3 defaults, learning_starts 1e4), smaller networks for the CPU
    source: "RL Zoo hyperparams/sac.yml (MuJoCo: SB3 defaults, learning_starts 1e4), networks [64, 64] for the CPU"
    learning_rate: 0.0003
    buffer_size: 1000000
    learning_starts: 10000
    batch_size: 256
    tau: 0.005
    train_freq: 1
    gradient_steps: 1
    ent_coef: auto
    target_update_interval: 1
    log_std_init: -3.0
    net_arch: [64, 64]
  ars:                     # the RL Zoo's ARS for Hopper-v3, a linear policy on normalized observations
    source: "RL Zoo hyperparams/ars.yml (Hopper-v3), alive_bonus_offset 0 (no alive bonus here)"
    n_delta: 8
    n_top: 4
    learning_rate: 0.01
    delta_std: 0.025
    n_eval_episodes: 1
    zero_policy: true
    alive_bonus_offset: 0.0
    normalize_observation: true
  cma:                     # the reward-only check: CMA-ES over 5 joint-angle keyframes per joint (open loop), from sitting
    source: "cma's defaults (its popsize rule gives 12 for 15 parameters), sigma0 0.5 rad"
    keyframes: 5
    horizon_s: 2.5         # the last keyframe; the plan holds still after it (the scripted stand-up is up by 1.9 s)
    popsize: 12
    sigma0: 0.5            # rad on every joint-angle offset
  readings:
    - {name: main, about: "the faithful reading: config.yaml's humanoid section as it is", set: {}}
    - {name: main-gamma-0-99, about: "main with gamma 0.99 per step", set: {}, gamma: 0.99}
    - {name: rate-gl-s-dmax, about: "the map's rate reading", set: {env: {reward_scale: rate}, agent: {gamma_per: second, lambda_per: second}, network: {delta_max: 0.005}}}
  runs:                    # a screen: one seed per (learner, reading); then at least 5 for the decisive rows (SAC under main: 5)
    - {learner: ppo, reading: main, seeds: 3}
    - {learner: ppo, reading: rate-gl-s-dmax, seeds: 1}
    - {learner: ars, reading: rate-gl-s-dmax, seeds: 5}
    - {learner: ars, reading: main, seeds: 1}
    - {learner: ppo, reading: main-gamma-0-99, seeds: 1}
    - {learner: cma, reading: main, seeds: 1}
    - {learner: cma, reading: rate-gl-s-dmax, seeds: 2}
    - {learner: sac, reading: rate-gl-s-dmax, seeds: 1}
    - {learner: sac, reading: main, seeds: 5}
    - {learner: sac, reading: main-gamma-0-99, seeds: 1}

ladder:              # `snakemake -j2 ladder` (paper_report/ladder.md) and `gsbfn train --env ID`: GSBFN on Gymnasium tasks
  learner:           # one rule for a task the paper never saw (see the schema): s(t) = the observation,
    env_steps: 100000        # M_i = shape_scale / spread_i, rewards x reward_rms / RMS, from random-policy rollouts
    checkpoint_every: 20     # episodes
    progress_every: 50
    backend: numba
    shape_scale: 1.0         # C
    reward_rms: 1.0
    calibration: {episodes: 20, seed: 0}
    grid_width: 3.0
    evaluation: {episodes: 10, seed: 1000000}   # noise-free episodes after training, as the RL Zoo evaluates
    agent:                   # the paper's maze parameters (Sec. 4.1), times in env steps
      gamma: 0.9
      gamma_per: control_step
      beta: 0.1
      alpha: 0.02
      lambda: 0.6
      lambda_per: control_step
      noise: {model: gaussian, sigma: 1.0, correlation: 0.0}
      goal_value: zero
      reset_activation_trace: true
      # actor_trace: true    # beyond the paper: Eq. (4) through an actor eligibility trace z_ij (absent: off, Eq. 4 as printed)
      # actor_lambda: 0.6    # its decay lambda_a, in the unit of lambda_per (absent: lambda)
    network:
      delta_max: 0.5
      a_min: 0.4
      allocation_test: a
      T_add: 100
      kappa: 0.9
      eps_max: 5.0
      T_erase: 100
      elimination_rule: most_active
      eta_initial: open
      initial_capacity: 512
      growth_block: 512
      max_units: 20000
    recording: {path_every: 100}
  seeds: 20
  methods: [a, ae]
  grid_max_dim: 4
  tuning:            # chosen per rung and method on these seeds (never evaluation seeds), from this grid
    seeds: [1001, 1002]
    grid:
      - {key: shape_scale, values: [0.5, 1.0, 2.0]}
      - {key: agent.noise.sigma, values: [0.3, 1.0]}
      - {key: agent.gamma, values: [0.9, 0.99]}
      - {key: network.delta_max, values: [0.5]}   # the paper's, on the learner's rewards (random-policy RMS 1): fixed for cost
      - {key: network.T_erase, values: [100, 1000]}
  ppo_seeds: 3
  ppo_checkpoint_every: 50000
  learns: {margin: 0.1, random_episodes: 100}
  project_rungs: [maze, humanoid]
  rungs:             # anchors: RL Baselines3 Zoo benchmark.md (one run each, deterministic policy); ppo: its hyperparams/ppo.yml
    - env: MountainCarContinuous-v0
      dim: 2
      budget: 100000
      threshold: 90
      threshold_from: "Gymnasium's reward_threshold"
      anchors:
        - {algorithm: PPO, score: 88.3, steps: 20000, source: RL Zoo benchmark.md}
        - {algorithm: SAC, score: 94.7, steps: 50000, source: RL Zoo benchmark.md}
        - {algorithm: TD3, score: 93.5, steps: 300000, source: RL Zoo benchmark.md}
        - {algorithm: A2C, score: 91.2, steps: 100000, source: RL Zoo benchmark.md}
      ppo: {normalize: true, n_envs: 1, batch_size: 256, n_steps: 8, gamma: 0.9999, learning_rate: 7.77e-05, ent_coef: 0.00429, clip_range: 0.1, n_epochs: 10, gae_lambda: 0.9, max_grad_norm: 5.0, vf_coef: 0.19, use_sde: true, log_std_init: -3.29, ortho_init: false, source: "RL Zoo hyperparams/ppo.yml, MountainCarContinuous-v0"}
    - env: Pendulum-v1
      dim: 3
      budget: 100000
      threshold: -400
      threshold_from: "a swing-up that holds the pendulum upright most of an episode"
      anchors:
        - {algorithm: PPO, score: -172, std: 104, steps: 100000, source: RL Zoo benchmark.md}
        - {algorithm: SAC, score: -157, std: 89, steps: 20000, source: RL Zoo benchmark.md}
        - {algorithm: TD3, score: -152, std: 90, steps: 20000, source: RL Zoo benchmark.md}
        - {algorithm: A2C, score: -163, std: 103, steps: 1000000, source: RL Zoo benchmark.md}
        - {algorithm: TRPO, score: -175, steps: 100000, source: RL Zoo benchmark.md}
      ppo: {n_envs: 4, n_steps: 1024, gae_lambda: 0.95, gamma: 0.9, n_epochs: 10, ent_coef: 0.0, learning_rate: 0.001, clip_range: 0.2, use_sde: true, sde_sample_freq: 4, source: "RL Zoo hyperparams/ppo.yml, Pendulum-v1"}
    - env: InvertedPendulum-v5
      dim: 4
      budget: 200000
      extra: mujoco
      threshold: 950
      threshold_from: "Gymnasium's reward_threshold"
      anchors:
        - {algorithm: "maximum return", score: 1000, source: "1 per step for 1000 steps"}
      ppo: {normalize: true, n_envs: 1, batch_size: 64, n_steps: 32, gamma: 0.999, learning_rate: 0.000222425, ent_coef: 1.37976e-07, clip_range: 0.4, n_epochs: 5, gae_lambda: 0.9, max_grad_norm: 0.3, vf_coef: 0.19816, source: "RL Zoo hyperparams/ppo.yml, InvertedPendulum-v3"}
    - env: Swimmer-v5
      dim: 8
      budget: 1000000
      tuning_budget: 200000  # cost: a fifth of the budget
      seeds: 10               # cost: 10 evaluation seeds (20 x 2 methods would take most of a day here)
      extra: mujoco
      threshold: 360
      threshold_from: "Gymnasium's reward_threshold"
      anchors:
        - {algorithm: PPO, score: 281.6, steps: 1000000, source: "RL Zoo benchmark.md, Swimmer-v3"}
        - {algorithm: SAC, score: 345.6, steps: 1000000, source: "RL Zoo benchmark.md, Swimmer-v3"}
        - {algorithm: TD3, score: 359.1, steps: 1000000, source: "RL Zoo benchmark.md, Swimmer-v3"}
        - {algorithm: TRPO, score: 365.7, steps: 1000000, source: "RL Zoo benchmark.md, Swimmer-v3"}
        - {algorithm: ARS, score: 355.3, steps: 2000000, source: "RL Zoo benchmark.md, Swimmer-v3"}
        - {algorithm: A2C, score: 200.6, steps: 1000000, source: "RL Zoo benchmark.md, Swimmer-v3"}
      ppo: {normalize: true, gamma: 0.9999, source: "RL Zoo hyperparams/ppo.yml, Swimmer-v3 (its MuJoCo defaults: SB3's, normalized)"}
    - env: InvertedDoublePendulum-v5
      dim: 9
      budget: 500000
      tuning_budget: 200000  # cost: two fifths of the budget
      seeds: 10               # cost: 10 evaluation seeds (20 x 2 methods would take most of a day here)
      extra: mujoco
      threshold: 9100
      threshold_from: "Gymnasium's reward_threshold"
      ppo: {normalize: true, n_envs: 1, batch_size: 512, n_steps: 128, gamma: 0.98, learning_rate: 0.000155454, ent_coef: 1.05057e-06, clip_range: 0.4, n_epochs: 10, gae_lambda: 0.8, max_grad_norm: 0.5, vf_coef: 0.695929, source: "RL Zoo hyperparams/ppo.yml, InvertedDoublePendulum-v3"}

ablation:            # `snakemake -j2 ablation` (paper_report/ablation.md), beyond the paper: actor trace x horizon x learner
  screen: false      # true: one seed per cell (a cheap first look; the full ablation reuses its runs)
  actor_trace: [false, true]
  # actor_lambda: 0.9  # the on cells' lambda_a (absent: the horizon's lambda)
  horizons:          # agent.gamma, agent.lambda per env step
    - {gamma: 0.9, lambda: 0.6}
    - {gamma: 0.99, lambda: 0.9}
  rungs:             # on the ladder's chosen cell of each rung and learner, its first `seeds` evaluation seeds
    - {env: InvertedPendulum-v5, seeds: 10}
    - {env: Swimmer-v5, seeds: 5}
    - {env: InvertedDoublePendulum-v5, seeds: 5}
  humanoid: {reading: rate-gl-s-dmax, seeds: 10, methods: [a, ae]}   # at the paper's protocol, the reading's own horizon
