$schema: "https://json-schema.org/draft/2020-12/schema"
title: gsbfn replication configuration
description: >
  Every key of config.yaml. Defaults are the paper's parameters and this project's readings of
  its ambiguities (each listed in paper_report/'s interpretation ledger). An empty file is a
  valid configuration: the defaults fill it.
type: object
additionalProperties: false
default: {}
$defs:
  map_axis:
    type: object
    additionalProperties: false
    required: [key, values]
    properties:
      key: {description: "A dotted key of the task's section, e.g. network.eps_max.", type: string}
      values: {type: array, minItems: 1, items: {type: [number, string, boolean]}}
  agent:
    type: object
    additionalProperties: false
    default: {}
    properties:
      gamma: {description: "Discount factor, Eq. (2).", type: number, minimum: 0, maximum: 1, default: 0.9}
      gamma_per:
        description: >
          The time unit of gamma. control_step: gamma discounts one control step (the paper's
          Eq. 2 as printed; for the humanoid, 0.9 per 0.01 s is a horizon of about 0.1 s).
          second: gamma discounts one second of task time, so one step of Delta t discounts by
          gamma^Delta t (0.9 per second: 0.99895 per 0.01 s step), as in the continuous-time
          actor-critic (Doya 2000) the paper builds on. The maze's Delta t is 1 step, where
          both readings agree.
        enum: [control_step, second]
        default: control_step
      beta: {description: "Actor learning rate, Eq. (4).", type: number, exclusiveMinimum: 0, default: 0.1}
      alpha: {description: "Critic learning rate, Eq. (5).", type: number, exclusiveMinimum: 0, default: 0.02}
      lambda: {description: "Trace decay, Eq. (6).", type: number, minimum: 0, maximum: 1, default: 0.6}
      lambda_per:
        description: "The time unit of lambda, as gamma_per: control_step (as printed) or second (lambda^Delta t per step)."
        enum: [control_step, second]
        default: control_step
      noise:
        description: "The exploration noise n_j(t) of Eq. (1), added inside g (the paper gives no model)."
        type: object
        additionalProperties: false
        default: {}
        properties:
          model:
            description: "gaussian: white N(0, sigma^2) each step; lowpass: first-order filtered, same stationary sigma."
            enum: [gaussian, lowpass]
            default: gaussian
          sigma: {description: Standard deviation of n_j., type: number, minimum: 0, default: 1.0}
          correlation: {description: "lowpass only: n(t) = rho n(t-1) + sqrt(1-rho^2) sigma xi.", type: number, minimum: 0, exclusiveMaximum: 1, default: 0.0}
      goal_value:
        description: "zero: V(s(t+dt)) = 0 when the trial terminates (maze: G reached; humanoid: fallen); a time-out always bootstraps. bootstrap: use the critic at termination too."
        enum: [zero, bootstrap]
        default: zero
      reset_activation_trace:
        description: "eps_i (Eq. 12) restarts at 0 with each trial, as the eligibility trace e_i does."
        type: boolean
        default: true
      actor_trace:
        description: >
          Beyond the paper. true: the actor gets an eligibility trace, z_ij <- gamma lambda_a z_ij
          + n_j b_i(s(t)) and omega_ij += beta delta z_ij (the actor-critic with traces of Sutton
          & Barto 2018, Sec. 13.5), so that a late TD error is credited to earlier actions;
          restarted with each trial like e_i. Absent or false: Eq. (4) as printed,
          omega_ij += beta delta n_j b_i(s(t)). No default is filled in, so that a configuration
          without the key resolves (and is hashed, in checkpoints and reports) as before the
          option existed.
        type: boolean
      actor_lambda:
        description: >
          Beyond the paper: lambda_a, the decay of the actor trace (actor_trace only), in the
          unit of lambda_per. Absent: the critic's lambda of Eq. (6). 0 gives Eq. (4) as printed.
        type: number
        minimum: 0
        maximum: 1
  network:
    type: object
    additionalProperties: false
    default: {}
    properties:
      shape:
        description: "Diagonal of M, Eq. (9), one entry per state dimension."
        type: array
        items: {type: number, exclusiveMinimum: 0}
        minItems: 1
      delta_max: {description: "Allocation threshold on |h|, Eqs. (10)-(11).", type: number, minimum: 0, default: 0.5}
      a_min: {description: "Allocation threshold on max a_i, Eqs. (10)-(11).", type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.4}
      allocation_test:
        description: >
          What the a_min test of Eqs. (10)-(11) takes the maximum of. a: the radial activations
          a_i(s) of Eq. (9), as printed; b: the normalized b_i(s) of Eq. (8). max_i b_i >= 1/N
          and a lone unit has b = 1 everywhere, so under b a network stops at one unit while
          a_min < 1.
        enum: [a, b]
        default: a
      T_add: {description: "Eq. (11), in task time units (steps for the maze).", type: number, minimum: 0}
      kappa: {description: "Activation trace discount, Eq. (12).", type: number, minimum: 0, exclusiveMaximum: 1, default: 0.9}
      eps_max: {description: "Elimination threshold on eps_i, Eq. (13).", type: number, exclusiveMinimum: 0, default: 5.0}
      T_erase: {description: "Eq. (13), in task time units.", type: number, minimum: 0}
      elimination_rule:
        description: "most_active: remove, of the units meeting Eq. (13), the one most active at s(t) (the abstract); all: remove every such unit (Definition 3.2 literally)."
        enum: [most_active, all]
        default: most_active
      eta_initial:
        description: "open: eta starts past T_add, so allocation can begin at once; closed: eta starts at 0 as after an elimination."
        enum: [open, closed]
        default: open
      initial_capacity: {description: Units preallocated per network., type: integer, minimum: 1, default: 512}
      growth_block: {description: Units added when the capacity is full., type: integer, minimum: 1, default: 512}
      max_units: {description: A network exceeding this stops the run with an error., type: integer, minimum: 1, default: 20000}
properties:
  seeds:
    description: Number of independent runs per (task, method); the paper uses 20.
    type: integer
    minimum: 1
    maximum: 10000
    default: 20
  first_seed:
    description: Seeds are first_seed, first_seed+1, ...
    type: integer
    minimum: 0
    default: 1
  tasks:
    description: Tasks the workflow runs.
    type: array
    items: {enum: [maze, humanoid]}
    minItems: 1
    uniqueItems: true
    default: [maze, humanoid]
  methods:
    description: "a = A-GSBFN (allocation only, Morimoto & Doya); ae = AE-GSBFN (allocation/elimination)."
    type: array
    items: {enum: [a, ae]}
    minItems: 1
    uniqueItems: true
    default: [a, ae]
  results_dir: {description: Where runs and aggregates go (not in git)., type: string, minLength: 1, default: results}
  data_dir: {description: "Where the finished runs are packed (committed: every figure and report is rebuilt from it, docs/data.md).", type: string, minLength: 1, default: data}
  examples:
    description: The example recordings in data/recordings (one run per task; the humanoid's first trials only, to stay small).
    type: object
    additionalProperties: false
    default: {}
    properties:
      method: {enum: [a, ae], default: ae}
      seed: {type: integer, minimum: 0, default: 1}
      humanoid_trials: {type: integer, minimum: 1, default: 300}
  humanoid_map:
    description: >
      `snakemake -j2 humanoid_map`: readings of Sec. 4.2 screened cheaply (seeds x methods x trials
      below), each cell a partial humanoid section laid over the main one like
      sensitivity.variants[].set; paper_report/humanoid_map.md tables each cell's outcome beside the
      returns that cell's reading gives sitting still, falling at once and the scripted stand-up.
      The cells named in `protocol` are also run at the paper's protocol (the main runs' seeds,
      both methods, humanoid.trials trials) and their claims re-tested by `snakemake -j2
      humanoid_protocol` (paper_report/humanoid_protocol.md).
    type: object
    additionalProperties: false
    default: {}
    properties:
      seeds: {description: Seeds per cell (first_seed onwards)., type: integer, minimum: 1, default: 3}
      trials: {description: "Trials per screening run (a cell's own `set: {trials: N}` overrides it).", type: integer, minimum: 1, default: 600}
      methods:
        description: Methods each cell is screened with (A-GSBFN by default; it does not eliminate, so it isolates the readings).
        type: array
        items: {enum: [a, ae]}
        minItems: 1
        uniqueItems: true
        default: [a]
      cells:
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [name, set]
          properties:
            name: {type: string, pattern: "^[a-z0-9][a-z0-9-]*$"}
            about: {description: What the cell changes and why it is a reading of the paper., type: string}
            set: {description: Keys of the humanoid section to change (a partial section)., type: object}
        default:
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
      protocol:
        description: >
          Cells run at the paper's protocol (the main seeds, both methods, humanoid.trials
          trials); a cell equal to a humanoid sensitivity variant is that variant's runs.
        type: array
        items: {type: string}
        uniqueItems: true
        default: [pitch-m-small]
  claim_map:
    description: >
      `snakemake -j2 claim_map`: AE-GSBFN over grids of two parameters each (the same seeds). The
      first map is rows x cols; `more` adds further maps. A cell is trained only where it differs
      from the main runs (a cell equal to the main configuration reuses them, and identical cells
      of two maps share their runs). Against each cell stand A-GSBFN runs of the same
      configuration: the main ones where the map's axes are elimination parameters only (A-GSBFN
      does not eliminate, so they do not touch it), else A-GSBFN trained with the cell's other
      changes.
    type: object
    additionalProperties: false
    default: {}
    properties:
      task: {enum: [maze], default: maze}
      rows:
        $ref: "#/$defs/map_axis"
        default: {key: network.eps_max, values: [2.5, 5.0, 10.0, 20.0]}
      cols:
        $ref: "#/$defs/map_axis"
        default: {key: network.kappa, values: [0.5, 0.7, 0.9]}
      more:
        description: Further maps, each with its own rows and cols, written to the same claim_map.md.
        type: array
        items:
          type: object
          additionalProperties: false
          required: [name, rows, cols]
          properties:
            name: {description: "Names the map's figure, figures/claim_map_{name}.png.", type: string, pattern: "^[a-z0-9][a-z0-9-]*$"}
            about: {type: string}
            rows: {$ref: "#/$defs/map_axis"}
            cols: {$ref: "#/$defs/map_axis"}
        default:
          - name: t-erase
            about: "T_erase (the age a unit must pass before it may be eliminated, Eq. 13) against eps_max, at the paper's kappa = 0.9"
            rows: {key: network.T_erase, values: [25, 100, 400]}
            cols: {key: network.eps_max, values: [2.5, 5.0, 20.0]}
          - name: walls
            about: "eps_max with moves that stop at walls (ours) or slide along them, at the paper's kappa and T_erase; A-GSBFN trained with sliding walls too"
            rows: {key: network.eps_max, values: [2.5, 5.0, 20.0]}
            cols: {key: env.wall_contact, values: [stop, slide]}
  baseline:
    description: >
      The fixed-grid baseline (method "grid", the "grid allocation" the paper argues against):
      on the maze both networks start with units on a regular grid over the arena, spaced so that
      every state has max_i a_i(s) >= a_min (the coverage A-GSBFN's allocation test guarantees),
      and never allocate or eliminate; its runs use the main runs' seeds. For the humanoid the
      same resolution is only counted, over humanoid_box.
    type: object
    additionalProperties: false
    default: {}
    properties:
      humanoid_box:
        description: >
          [low, high] of each entry of the humanoid's state (Eq. 15: th_W, dth_W, th_K, dth_K,
          th_A, dth_A, th_P, dth_P) over which the 8-D grid is counted [rad, rad/s]. Default:
          the joint angles within the model's joint limits (tasks/humanoid/model.py: hip pitch
          -115..70 deg, knee 0..120 deg, ankle pitch -60..60 deg); every rate, the trunk's
          included, within the commanded joint speed u_max/dt = 8.73 rad/s (with the feet flat
          the trunk can turn up to three times as fast, so the count is a lower bound); the
          trunk pitch within +-pi/2 (beyond it the robot lies on the floor).
        type: array
        minItems: 8
        maxItems: 8
        items:
          type: array
          items: {type: number}
          minItems: 2
          maxItems: 2
        default:
          - [-2.007128639793479, 1.2217304763960306]
          - [-8.726646259971647, 8.726646259971647]
          - [0.0, 2.0943951023931953]
          - [-8.726646259971647, 8.726646259971647]
          - [-1.0471975511965976, 1.0471975511965976]
          - [-8.726646259971647, 8.726646259971647]
          - [-1.5707963267948966, 1.5707963267948966]
          - [-8.726646259971647, 8.726646259971647]
  sensitivity:
    description: >
      The alternatives to this project's readings of the paper, run by `snakemake -j2 sensitivity`
      over the same seeds as the main runs and compared in paper_report/sensitivity.md.
    type: object
    additionalProperties: false
    default: {}
    properties:
      variants:
        type: array
        items:
          type: object
          additionalProperties: false
          required: [name, task, set]
          properties:
            name: {type: string, pattern: "^[a-z0-9][a-z0-9-]*$"}
            task: {enum: [maze, humanoid]}
            about: {description: What the variant changes and why it matters., type: string}
            set: {description: Keys of the task's section to change (a partial section)., type: object}
            methods:
              description: Methods to train (default both); A-GSBFN needs no runs where only elimination changes.
              type: array
              items: {enum: [a, ae]}
              minItems: 1
              uniqueItems: true
        default:
          - name: reward-as-printed
            task: maze
            about: "Eq. (14) with the printed sign, r = +distance"
            set: {env: {reward_sign: as_printed}}
          - name: eliminate-all
            task: maze
            about: "Definition 3.2 literally: every unit meeting Eq. (13) is removed"
            set: {network: {elimination_rule: all}}
          - name: noise-half
            task: maze
            about: "exploration noise sigma 0.5 instead of 1.0"
            set: {agent: {noise: {sigma: 0.5}}}
          - name: noise-double
            task: maze
            about: "exploration noise sigma 2.0 instead of 1.0"
            set: {agent: {noise: {sigma: 2.0}}}
          - name: wall-slide
            task: maze
            about: "moves slide along walls instead of stopping"
            set: {env: {wall_contact: slide}}
          - name: deep-pocket
            task: maze
            about: "a second layout: a pocket 2 deep and 3.5 wide, from which leaving costs more (discounted) than staying"
            set:
              layout:
                name: deep-pocket
                start: [3.5, 1.5]
                walls: [[1.75, 4.5, 5.25, 4.5], [1.75, 4.5, 1.75, 2.5], [5.25, 4.5, 5.25, 2.5]]
          - name: pitch-m-small
            task: humanoid
            about: "the pitch pair of M as (1.0, 0.3) instead of the joints' (2.0, 0.57)"
            set: {network: {shape: [2.0, 0.57, 2.0, 0.57, 2.0, 0.57, 1.0, 0.3]}}
  figures_dir: {description: Where the figures go., type: string, minLength: 1, default: figures}
  report_dir: {description: Where the Markdown report goes., type: string, minLength: 1, default: paper_report}
  maze:
    description: The continuous maze of Sec. 4.1.
    type: object
    additionalProperties: false
    default: {}
    properties:
      trials:
        description: >
          Trials per run. The paper does not say; chosen where the mean learning curves of both
          methods have flattened (see paper_report/).
        type: integer
        minimum: 1
        default: 1000
      progress_every:
        description: Print a progress line every this many trials.
        type: integer
        minimum: 1
        default: 100
      checkpoint_every: {description: Save the run's whole state every this many trials (a killed run resumes there)., type: integer, minimum: 1, default: 100}
      backend:
        description: >
          numba: the compiled trial loop (tasks/maze/compiled.py) with a spatial grid (about 3 us per step);
          numba-full: compiled, every unit in every sum; numpy: the plain reference (about 60 us).
          The same math, not the same last bits: runs of different backends drift apart.
        enum: [numba, numba-full, numpy]
        default: numba
      layout:
        description: >
          The maze (Fig. 3's picture is lost). Default: S below a U-shaped pocket that opens
          towards S with G above it, so that descending the distance to G leads into the
          pocket's dead end.
        type: object
        additionalProperties: false
        default: {}
        properties:
          name: {type: string, default: "u-trap"}
          arena:
            description: "[x_min, y_min, x_max, y_max]; its sides are walls."
            type: array
            items: {type: number}
            minItems: 4
            maxItems: 4
            default: [0.0, 0.0, 7.0, 7.0]
          start:
            description: S = [x, y].
            type: array
            items: {type: number}
            minItems: 2
            maxItems: 2
            default: [3.5, 1.0]
          goal:
            description: G = [x, y].
            type: array
            items: {type: number}
            minItems: 2
            maxItems: 2
            default: [3.5, 6.0]
          goal_radius:
            description: G is reached within this distance.
            type: number
            exclusiveMinimum: 0
            default: 0.5
          walls:
            description: Inner walls, each [x1, y1, x2, y2].
            type: array
            items:
              type: array
              items: {type: number}
              minItems: 4
              maxItems: 4
            default:
              - [2.0, 4.0, 5.0, 4.0]
              - [2.0, 4.0, 2.0, 3.25]
              - [5.0, 4.0, 5.0, 3.25]
      env:
        type: object
        additionalProperties: false
        default: {}
        properties:
          u_max: {description: "u_j^max of Eq. (1).", type: number, exclusiveMinimum: 0, default: 0.5}
          dt: {description: "Delta t of Eq. (7), in steps.", type: number, exclusiveMinimum: 0, default: 1.0}
          max_steps: {description: A trial ends after this many steps., type: integer, minimum: 1, default: 600}
          wall_contact:
            description: "stop: a move ends just before a wall; slide: it then continues along the wall."
            enum: [stop, slide]
            default: stop
          reward_sign:
            description: >
              Eq. (14) prints r = +distance, yet the text says a large reward is desirable;
              negative (r = -distance) follows the text.
            enum: [negative, as_printed]
            default: negative
      agent: {$ref: "#/$defs/agent"}
      network:
        $ref: "#/$defs/network"
        properties:
          shape: {default: [4.0, 4.0]}
          T_add: {default: 100}
          T_erase: {default: 100}
      success:
        type: object
        additionalProperties: false
        default: {}
        properties:
          criterion:
            description: >
              What "achieved G" in the paper's 18/20 vs 9/20 means. greedy_rollout: after training,
              the policy without noise reaches G from S within max_steps; final_trial: the last
              training trial reached G; last_tenth: G reached in at least half of the last 10 % of
              trials. All three are computed and reported; this one is the headline.
            enum: [greedy_rollout, final_trial, last_tenth]
            default: greedy_rollout
      recording:
        type: object
        additionalProperties: false
        default: {}
        properties:
          path_every: {description: Record the agent's path every this many trials (and the first and last)., type: integer, minimum: 1, default: 50}
  humanoid:
    description: The HOAP-1-like humanoid standing up from a chair, simulated in DART (Sec. 4.2).
    type: object
    additionalProperties: false
    default: {}
    properties:
      trials:
        description: Trials per run; the paper reports trial 2922, so the default passes it.
        type: integer
        minimum: 1
        default: 3000
      progress_every: {description: Print a progress line every this many trials., type: integer, minimum: 1, default: 100}
      checkpoint_every: {description: Save the run's whole state every this many trials (a killed run resumes there)., type: integer, minimum: 1, default: 20}
      backend:
        description: >
          The learner's implementation; DART steps the robot in every case. numba: the compiled
          learner of learner/compiled/ (a unit enters the sums where a_i >= e^-36 max_k a_k);
          numba-full: compiled, every unit in every sum; numpy: the plain reference. The same
          math, not the same last bits: runs of different backends drift apart.
        enum: [numba, numba-full, numpy]
        default: numba
      env:
        type: object
        additionalProperties: false
        default: {}
        properties:
          dt: {description: "Control step Delta t [s] (paper 0.01).", type: number, exclusiveMinimum: 0, default: 0.01}
          physics_dt: {description: "DART integration step [s]; must divide dt.", type: number, exclusiveMinimum: 0, default: 0.002}
          t_total: {description: "Trial length [s] (paper 10).", type: number, exclusiveMinimum: 0, default: 10.0}
          l_stand: {description: "Breast height upright [m] (paper 0.35).", type: number, exclusiveMinimum: 0, default: 0.35}
          l_down: {description: "Breast height of a fallen posture [m] (paper 0.20); below it the trial fails.", type: number, exclusiveMinimum: 0, default: 0.20}
          u_max: {description: "u_j^max [rad] (paper pi/36).", type: number, exclusiveMinimum: 0, default: 0.08726646259971647}
          u_max_per:
            description: "control_step: u is rad per 0.01 s control step (joint speed up to u_max/dt = 8.7 rad/s); second: rad/s (too slow to rise in 10 s)."
            enum: [control_step, second]
            default: control_step
          reward_reading:
            description: "Eq. (17) prints two non-negative terms, one a penalty. penalty: both negated (r <= 0, best 0 upright); as_printed: the printed signs."
            enum: [penalty, as_printed]
            default: penalty
          reward_gain: {description: "The factor 20 of Eq. (17).", type: number, exclusiveMinimum: 0, default: 20.0}
          reward_scale:
            description: >
              What the running term of Eq. (17) is per. per_step: the reward of one control step,
              as printed (sitting costs 12 per 0.01 s step); rate: a rate per second, earned
              times dt per step (the discretized continuous-time reward of Doya 2000). The
              failure term is a lump sum in both.
            enum: [per_step, rate]
            default: per_step
          failure_weight:
            description: >
              Factor on the failure term 20 |t_total - t| of Eq. (17); 1 as printed. With the
              running term a rate, the printed term equals lying at l_down for the rest of the
              trial; with it per step, that equivalence needs 1/dt = 100.
            type: number
            minimum: 0
            default: 1.0
          torque_limit:
            description: "Peak torque [N m] of the hip-pitch, knee and ankle-pitch servos (a small-robot servo class)."
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 3
            maxItems: 3
            default: [3.0, 3.0, 3.0]
          actuation:
            description: "servo: DART SERVO, velocity tracking within the torque limits; velocity: DART VELOCITY, unlimited torque."
            enum: [servo, velocity]
            default: servo
          collision_detector: {enum: [fcl, dart, bullet, ode], default: fcl}
          success_tol: {description: "Standing at t_total means |y - l_stand| <= success_tol [m], not fallen, both feet down.", type: number, exclusiveMinimum: 0, default: 0.02}
          rise_height: {description: "Fig. 10 stage ii ('stood up, fell forward') needs the breast to have reached this height [m].", type: number, exclusiveMinimum: 0, default: 0.30}
      agent:
        $ref: "#/$defs/agent"
        properties:
          noise:
            properties:
              sigma:
                description: >
                  Standard deviation of n_j. Smaller than the maze's 1.0: at 1.0 the networks
                  grew by ~80 units per trial (2,500 after 30 trials, 8-D state), at 0.3 by ~20,
                  at 0.1 by ~2 early on; the paper reports 72 units at trial 2922.
                default: 0.1
      network:
        $ref: "#/$defs/network"
        properties:
          shape:
            description: "M of Eq. (9) for s = (th_W, dth_W, th_K, dth_K, th_A, dth_A, th_P, dth_P). The paper lists 6 entries; the pitch pair takes the joints' (2.0, 0.57)."
            default: [2.0, 0.57, 2.0, 0.57, 2.0, 0.57, 2.0, 0.57]
          T_add: {description: "Eq. (11) [s] (paper 1 s).", default: 1.0}
          T_erase: {description: "Eq. (13) [s] (paper 3 s).", default: 3.0}
      success:
        type: object
        additionalProperties: false
        default: {}
        properties:
          criterion:
            description: "greedy_rollout: after training the noise-free policy stands at t_total; final_trial: the last training trial stood; last_tenth: at least half of the last 10 % of trials stood."
            enum: [greedy_rollout, final_trial, last_tenth]
            default: greedy_rollout
      recording:
        type: object
        additionalProperties: false
        default: {}
        properties:
          path_every: {description: "Record the robot's motion every this many trials (plus the first, the last, the first success and the first of each Fig. 10 stage).", type: integer, minimum: 1, default: 500}
          frame_stride: {description: Record every this many control steps of a recorded trial., type: integer, minimum: 1, default: 2}
  positive_control:
    description: >
      The humanoid's positive control, `snakemake -j2 positive_control` (needs the optional
      `control` extra: pip install -e '.[control]'): well-kept deep-RL and random-search learners
      (PPO and SAC from Stable-Baselines3, ARS from sb3-contrib) trained on the very same stand-up
      environment as the GSBFN learner, under the readings below, so that "the task is unlearnable
      as modelled" can be told from "GSBFN cannot learn it"; and a check that learns no policy, an
      open-loop CMA-ES search of the reward alone (`cma`, needs only the cma package). Not part of
      the default `snakemake -j2`.
    type: object
    additionalProperties: false
    default: {}
    properties:
      env_steps:
        description: >
          Control steps (10 ms each) of training per run: one number for every learner, or one
          per learner. PPO trains in whole rollouts of ppo.n_envs x ppo.n_steps and ARS in whole
          iterations of 2 x ars.n_delta episodes, so a run takes the next whole one (PPO:
          1,000,000 -> 1,001,472). A 3000-trial GSBFN run of the main configuration takes about
          0.6 million. The open-loop search (cma) tries whole plans, popsize per generation, and
          stops at the end of the generation that reaches its budget; a runs entry of cma needs
          its budget here (one number, or the key cma).
        oneOf:
          - {type: integer, minimum: 1}
          - type: object
            additionalProperties: false
            required: [ppo, sac, ars]
            properties:
              ppo: {type: integer, minimum: 1}
              sac: {type: integer, minimum: 1}
              ars: {type: integer, minimum: 1}
              cma: {type: integer, minimum: 1}
        default: {ppo: 1000000, sac: 500000, ars: 2000000, cma: 1200000}
      checkpoint_every:
        description: >
          Save the run's whole state every this many env steps (PPO, SAC: at the start of the next
          rollout; ARS: before the next iteration); the same command run again after a kill
          resumes there and gives the same files.
        type: integer
        minimum: 1
        default: 50000
      gamma:
        description: >
          PPO's and SAC's discount per control step. reading: the reading's own gamma of Eq. (2)
          as a per-step factor (gsbfn.config.step_discount: 0.9 under the main reading), the same
          objective as the GSBFN learner's; or a number (e.g. SB3's default 0.99). A reading's own
          `gamma` overrides it. ARS has none: it maximizes the undiscounted return.
        oneOf:
          - {const: reading}
          - {type: number, exclusiveMinimum: 0, maximum: 1}
        default: reading
      ppo:
        description: >
          PPO's hyper-parameters. SB3 2.9's defaults except where noted: the policy samples in
          [-1, 1] (the env's action, +-u_max = +-pi/36, is rescaled to it).
        type: object
        additionalProperties: false
        default: {}
        properties:
          learning_rate: {description: Adam's step size (constant)., type: number, exclusiveMinimum: 0, default: 0.0003}
          n_envs:
            description: >
              Copies of the env stepped one after the other in a rollout (SB3's DummyVecEnv); the
              policy then acts for all of them in one forward pass. Not an SB3 default (which is
              whatever env it is given): 8 copies with n_steps 256 keep SB3's 2048 samples per
              update and cost less per env step than one copy with n_steps 2048 (README).
            type: integer
            minimum: 1
            default: 8
          n_steps: {description: "Env steps per copy of the env per rollout (a rollout: n_envs x n_steps samples).", type: integer, minimum: 1, default: 256}
          batch_size: {description: Minibatch size of the updates., type: integer, minimum: 2, default: 64}
          n_epochs: {description: Passes over each rollout., type: integer, minimum: 1, default: 10}
          gae_lambda: {description: "GAE's lambda.", type: number, minimum: 0, maximum: 1, default: 0.95}
          clip_range: {description: "PPO's clipping of the probability ratio.", type: number, exclusiveMinimum: 0, default: 0.2}
          ent_coef: {description: Entropy bonus coefficient., type: number, minimum: 0, default: 0.0}
          vf_coef: {description: Value loss coefficient., type: number, minimum: 0, default: 0.5}
          max_grad_norm: {description: Gradient clipping norm., type: number, exclusiveMinimum: 0, default: 0.5}
          log_std_init: {description: "Initial log standard deviation of the Gaussian policy (in the [-1, 1] action scale).", type: number, default: 0.0}
          net_arch:
            description: Hidden layers of the policy and of the value network (separate, tanh).
            type: array
            items: {type: integer, minimum: 1}
            minItems: 1
            default: [64, 64]
          normalize_observation:
            description: >
              Not SB3's default: observations normalized by running statistics (SB3's VecNormalize,
              clipped at 10), as SB3's docs advise for PPO on continuous control and as its zoo's
              tuned MuJoCo settings do; the state mixes angles of about 1 rad with rates up to
              about 9 rad/s.
            type: boolean
            default: true
          normalize_reward:
            description: >
              Not SB3's default: rewards scaled by the running standard deviation of the discounted
              return (VecNormalize, with PPO's gamma); Eq. (17) gives about -12 per step while
              sitting and up to -200 on a fall, far from the unit scale PPO's value loss is tuned
              for. The episodes CSV and the evaluation keep the env's own rewards.
            type: boolean
            default: true
      sac:
        description: >
          SAC's hyper-parameters (Stable-Baselines3). The RL Baselines3 Zoo's MuJoCo settings
          (hyperparams/sac.yml: SB3's defaults with learning_starts 10000) except the networks:
          [64, 64] instead of [256, 256], since one gradient step of the larger networks costs about
          30-50 ms on one core of the 2-core machine (500k of them: several hours a run); the
          policy samples in [-1, 1] as PPO's.
        type: object
        additionalProperties: false
        default: {}
        properties:
          source: {description: Where the values come from., type: string, default: "RL Zoo hyperparams/sac.yml (MuJoCo: SB3 defaults, learning_starts 1e4), networks [64, 64] for the CPU"}
          learning_rate: {description: Adam's step size (constant)., type: number, exclusiveMinimum: 0, default: 0.0003}
          buffer_size: {description: Replay buffer size (transitions)., type: integer, minimum: 1, default: 1000000}
          learning_starts: {description: Env steps of uniformly random actions before the first update., type: integer, minimum: 0, default: 10000}
          batch_size: {description: Minibatch size., type: integer, minimum: 1, default: 256}
          tau: {description: Soft update coefficient of the target networks., type: number, exclusiveMinimum: 0, maximum: 1, default: 0.005}
          train_freq: {description: Env steps between updates., type: integer, minimum: 1, default: 1}
          gradient_steps: {description: Gradient steps per update., type: integer, minimum: 1, default: 1}
          ent_coef:
            description: "The entropy coefficient: auto (learned, SB3's default, starting at 1) or a number."
            oneOf:
              - {const: auto}
              - {type: number, minimum: 0}
            default: auto
          target_update_interval: {description: Gradient steps between target updates., type: integer, minimum: 1, default: 1}
          log_std_init: {description: "Initial log standard deviation of the policy (SB3's SAC default -3).", type: number, default: -3.0}
          net_arch:
            description: Hidden layers of the actor and of each critic (ReLU).
            type: array
            items: {type: integer, minimum: 1}
            minItems: 1
            default: [64, 64]
      ars:
        description: >
          ARS's hyper-parameters (sb3-contrib): a linear policy searched on the undiscounted
          return of whole episodes (no discount, no gradient step per env step). The RL Baselines3
          Zoo's Hopper-v3 settings (hyperparams/ars.yml), but alive_bonus_offset 0: our env pays
          no alive bonus to cancel.
        type: object
        additionalProperties: false
        default: {}
        properties:
          source: {description: Where the values come from., type: string, default: "RL Zoo hyperparams/ars.yml (Hopper-v3), alive_bonus_offset 0 (no alive bonus here)"}
          n_delta: {description: Random directions sampled per iteration (2 x n_delta episodes)., type: integer, minimum: 1, default: 8}
          n_top: {description: Best directions used in the update., type: integer, minimum: 1, default: 4}
          learning_rate: {description: Step size of the update., type: number, exclusiveMinimum: 0, default: 0.01}
          delta_std: {description: Standard deviation of the exploration noise on the weights., type: number, exclusiveMinimum: 0, default: 0.025}
          n_eval_episodes: {description: Episodes per candidate., type: integer, minimum: 1, default: 1}
          zero_policy: {description: Start from all weights zero., type: boolean, default: true}
          alive_bonus_offset: {description: Added to every step's reward in the search (not to the logged returns)., type: number, default: 0.0}
          normalize_observation: {description: "Observations normalized by running statistics (VecNormalize, clipped at 10), as the zoo does.", type: boolean, default: true}
      cma:
        description: >
          The reward-only check (pipeline/positive_control/open_loop.py): CMA-ES (the cma package)
          over an open-loop plan, `keyframes` joint-angle offsets of hip, knee and ankle from the
          sitting posture at evenly spaced times up to `horizon_s`, linear in between and held
          after; each action is the path's increment over a control step, clipped to u_max. It
          maximizes the reading's undiscounted return from the sitting start; it starts from
          sitting (all offsets 0) and knows nothing of the scripted stand-up.
        type: object
        additionalProperties: false
        default: {}
        properties:
          source: {description: Where the values come from., type: string, default: "cma's defaults (its popsize rule gives 12 for 15 parameters), sigma0 0.5 rad"}
          keyframes: {description: Keyframes per joint (3 x keyframes parameters)., type: integer, minimum: 1, default: 5}
          horizon_s: {description: "Time of the last keyframe [s]: the plan holds still after it.", type: number, exclusiveMinimum: 0, default: 2.5}
          popsize: {description: Plans tried per generation., type: integer, minimum: 2, default: 12}
          sigma0: {description: "The search's initial step size [rad] on every offset.", type: number, exclusiveMinimum: 0, default: 0.5}
      readings:
        description: >
          Named readings of the paper to train the controls under: each a partial humanoid section
          laid over the main one, exactly like sensitivity.variants[].set. `main` (set: {}) is the
          faithful reading, config.yaml's humanoid section as it is. Adding a reading is a config
          change.
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [name, set]
          properties:
            name: {type: string, pattern: "^[a-z0-9][a-z0-9-]*$"}
            about: {description: What the reading changes and why., type: string}
            set: {description: Keys of the humanoid section to change (a partial section)., type: object}
            gamma:
              description: "PPO's and SAC's discount under this reading, overriding positive_control.gamma (reading or a number)."
              oneOf:
                - {const: reading}
                - {type: number, exclusiveMinimum: 0, maximum: 1}
        default:
          - name: main
            about: "the faithful reading: config.yaml's humanoid section as it is"
            set: {}
          - name: main-gamma-0-99
            about: "main with gamma 0.99 per step"
            set: {}
            gamma: 0.99
          - name: rate-gl-s-dmax
            about: "the map's rate reading"
            set: {env: {reward_scale: rate}, agent: {gamma_per: second, lambda_per: second}, network: {delta_max: 0.005}}
      runs:
        description: >
          Which learner trains under which reading, and how many seeds (first_seed, first_seed +
          1, ...): one job per (learner, reading, seed). A screen runs one seed; the decisive
          rows at least 5.
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [learner, reading]
          properties:
            learner: {enum: [ppo, sac, ars, cma]}
            reading: {type: string}
            seeds: {type: integer, minimum: 1, default: 1}
        default:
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
  ladder:
    description: >
      `gsbfn train --env ID` and `snakemake -j2 ladder` (paper_report/ladder.md): A-GSBFN and
      AE-GSBFN on Gymnasium's continuous-control tasks of rising state dimension, beside published
      deep-RL scores and our own PPO. `learner` is how the learner meets a task the paper never
      saw (one rule for every task); `tuning` the grid its free parameters are chosen on, on
      seeds that are not the evaluation seeds; `rungs` the tasks.
    type: object
    additionalProperties: false
    default: {}
    properties:
      learner:
        description: >
          What a run on any Box/Box Gymnasium env reads. The state s(t) is the observation
          itself; M of Eq. (9) is diag(C / spread_i) with spread_i the standard deviation of
          state entry i over random-policy rollouts (an entry that does not vary there gets 0:
          it cannot tell states apart); the learner sees r(t) x reward_rms / RMS, RMS the
          root mean square of the random policy's per-step rewards, so that the paper's alpha,
          beta and delta_max act on rewards of one scale whatever the task's units (trials.csv
          and every return reported keep the env's own rewards); u_max of Eq. (1) is half the
          width of the action box. Times (T_add, T_erase) are in env steps (Delta t = 1 step).
          The other values are the paper's maze parameters.
        type: object
        additionalProperties: false
        default: {}
        properties:
          env_steps:
            description: "Env steps of training when neither --env-steps nor the env's rung gives a budget."
            type: integer
            minimum: 1
            default: 100000
          checkpoint_every: {description: Save the run's whole state every this many episodes., type: integer, minimum: 1, default: 20}
          progress_every: {description: Print a progress line every this many episodes., type: integer, minimum: 1, default: 50}
          backend:
            description: "numba: the compiled learner (as the humanoid's); numpy: the plain reference."
            enum: [numba, numba-full, numpy]
            default: numba
          shape_scale:
            description: "C of M_i = C / spread_i: the basis functions' width in units of the random policy's spread."
            type: number
            exclusiveMinimum: 0
            default: 1.0
          reward_rms:
            description: "The root mean square the random policy's per-step rewards have for the learner (the scale its rewards are put on)."
            type: number
            exclusiveMinimum: 0
            default: 1.0
          calibration:
            description: The random-policy rollouts the scales are measured on (their k-th episode reset with seed + k).
            type: object
            additionalProperties: false
            default: {}
            properties:
              episodes: {type: integer, minimum: 1, default: 20}
              seed: {type: integer, minimum: 0, default: 0}
          grid_width:
            description: >
              The fixed-grid baseline (method grid, states of at most ladder.grid_max_dim entries) covers
              mean_i +- grid_width x spread_i of the calibration's states, within the observation box.
            type: number
            exclusiveMinimum: 0
            default: 3.0
          evaluation:
            description: >
              After training, the policy without noise is run for `episodes` episodes, the k-th reset
              with seed + k (the same episodes for every run), as the RL Zoo evaluates; its mean return
              is the run's final return.
            type: object
            additionalProperties: false
            default: {}
            properties:
              episodes: {type: integer, minimum: 1, default: 10}
              seed: {type: integer, minimum: 0, default: 1000000}
          agent:
            $ref: "#/$defs/agent"
          network:
            $ref: "#/$defs/network"
            properties:
              T_add: {default: 100}
              T_erase: {default: 100}
          recording:
            type: object
            additionalProperties: false
            default: {}
            properties:
              path_every: {description: Keep the state path of every this many episodes (and the first and last)., type: integer, minimum: 1, default: 100}
      seeds:
        description: Evaluation runs per (rung, method), seeds first_seed, first_seed + 1, ... (the top-level first_seed).
        type: integer
        minimum: 1
        default: 20
      methods:
        description: GSBFN methods on every rung; grid is added on rungs whose state has at most grid_max_dim entries.
        type: array
        items: {enum: [a, ae]}
        minItems: 1
        uniqueItems: true
        default: [a, ae]
      grid_max_dim: {description: "The fixed grid (learner/grid.py) runs where the state has at most this many entries.", type: integer, minimum: 0, default: 4}
      tuning:
        description: >
          The learner's parameters the paper does not fix for a new task are chosen per rung and
          method on these seeds (never evaluation seeds) from this grid (the same grid for every
          method; cells a method cannot tell apart, e.g. T_erase for A-GSBFN, are trained once): the
          cell with the best mean final return over the tuning seeds.
        type: object
        additionalProperties: false
        default: {}
        properties:
          seeds:
            type: array
            items: {type: integer, minimum: 0}
            minItems: 1
            uniqueItems: true
            default: [1001, 1002]
          grid:
            description: >
              The grid's axes, each a dotted key of ladder.learner with its values (a list, so that a
              --configfile replaces the whole grid); the cells are every combination.
            type: array
            minItems: 1
            items: {$ref: "#/$defs/map_axis"}
            default:
              - {key: shape_scale, values: [0.5, 1.0, 2.0]}
              - {key: agent.noise.sigma, values: [0.3, 1.0]}
              - {key: agent.gamma, values: [0.9, 0.99]}
              - {key: network.delta_max, values: [0.5]}
              - {key: network.T_erase, values: [100, 1000]}
      ppo_seeds: {description: "Runs of our own PPO per rung (SB3, the positive control's machinery; needs the control extra).", type: integer, minimum: 0, default: 3}
      ppo_checkpoint_every: {description: "A PPO run saves its whole state every this many env steps.", type: integer, minimum: 1, default: 50000}
      learns:
        description: >
          A method learns a rung within its budget when the lower end of the 95 % bootstrap interval of
          (its mean final return - the baseline's mean return) exceeds margin x (reference - the
          baseline's mean), the reference being the best of the rung's anchors and our PPO's mean, the
          baseline the better of the random policy and the do-nothing policy (the action box's centre,
          on the evaluation's episodes).
        type: object
        additionalProperties: false
        default: {}
        properties:
          margin: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.1}
          random_episodes: {description: Episodes of the random policy per rung (reset like the evaluation's)., type: integer, minimum: 1, default: 100}
      project_rungs:
        description: The project's own tasks shown as rungs from their main runs (results/{task}/summary.json).
        type: array
        items: {enum: [maze, humanoid]}
        uniqueItems: true
        default: [maze, humanoid]
      rungs:
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [env, dim, budget]
          properties:
            env: {description: "A Gymnasium id (without a namespace: it names the rung's folder).", type: string, pattern: "^[A-Za-z0-9_.-]+$"}
            dim: {description: "The observation's length (checked against the env when it is made).", type: integer, minimum: 1}
            budget: {description: Env steps per evaluation run (and per PPO run)., type: integer, minimum: 1}
            tuning_budget: {description: "Env steps per tuning run (default: the budget).", type: integer, minimum: 1}
            seeds: {description: "Evaluation runs per GSBFN method on this rung (default: ladder.seeds; at least 10 where cost forces fewer).", type: integer, minimum: 1}
            extra: {description: "The optional extra the env needs (mujoco), if any.", type: string}
            threshold: {description: "A return that counts as solved, for the time to reach it.", type: number}
            threshold_from: {type: string}
            anchors:
              description: Published scores to stand beside ours.
              type: array
              items:
                type: object
                additionalProperties: false
                required: [algorithm, score]
                properties:
                  algorithm: {type: string}
                  score: {type: number}
                  std: {type: number}
                  steps: {type: integer}
                  source: {type: string}
            ppo:
              description: >
                Our PPO's hyper-parameters (SB3 2.9's names): the RL Zoo's published ones for this
                task where it has them (hyperparams/ppo.yml), SB3's defaults otherwise.
              type: object
              additionalProperties: false
              default: {}
              properties:
                normalize: {description: "SB3's VecNormalize on observations and rewards, as the Zoo's `normalize: true`.", type: boolean, default: false}
                n_envs: {type: integer, minimum: 1, default: 1}
                n_steps: {type: integer, minimum: 1, default: 2048}
                batch_size: {type: integer, minimum: 2, default: 64}
                n_epochs: {type: integer, minimum: 1, default: 10}
                gamma: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.99}
                gae_lambda: {type: number, minimum: 0, maximum: 1, default: 0.95}
                learning_rate: {type: number, exclusiveMinimum: 0, default: 0.0003}
                clip_range: {type: number, exclusiveMinimum: 0, default: 0.2}
                ent_coef: {type: number, minimum: 0, default: 0.0}
                vf_coef: {type: number, minimum: 0, default: 0.5}
                max_grad_norm: {type: number, exclusiveMinimum: 0, default: 0.5}
                use_sde: {type: boolean, default: false}
                sde_sample_freq: {type: integer, minimum: -1, default: -1}
                log_std_init: {type: number, default: 0.0}
                ortho_init: {type: boolean, default: true}
                net_arch:
                  type: array
                  items: {type: integer, minimum: 1}
                  minItems: 1
                  default: [64, 64]
                source: {type: string}
        default:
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
            tuning_budget: 200000
            seeds: 10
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
            tuning_budget: 200000
            seeds: 10
            extra: mujoco
            threshold: 9100
            threshold_from: "Gymnasium's reward_threshold"
            ppo: {normalize: true, n_envs: 1, batch_size: 512, n_steps: 128, gamma: 0.98, learning_rate: 0.000155454, ent_coef: 1.05057e-06, clip_range: 0.4, n_epochs: 10, gae_lambda: 0.8, max_grad_norm: 0.5, vf_coef: 0.695929, source: "RL Zoo hyperparams/ppo.yml, InvertedDoublePendulum-v3"}
  ablation:
    description: >
      `snakemake -j2 ablation` (paper_report/ablation.md), beyond the paper: which part of the
      method keeps GSBFN from learning the ladder's larger rungs. A cell is the ladder's chosen
      cell of a rung and learner (its tuning.json: C, sigma, T_erase as tuned there) with two
      factors laid over its agent section: the actor trace (agent.actor_trace) and the horizon
      (agent.gamma, agent.lambda). It trains at the rung's budget on the first `seeds` of the
      rung's evaluation seeds; the humanoid's cells are a positive-control reading at the paper's
      protocol, with and without the actor trace.
    type: object
    additionalProperties: false
    default: {}
    properties:
      screen:
        description: >
          true: one seed per cell (the first of each rung's and the humanoid's seeds), a cheap
          first look; the full ablation later reuses those runs.
        type: boolean
        default: false
      actor_trace:
        description: >
          The levels of the actor-trace factor. false leaves agent.actor_trace out (Eq. 4 as
          printed: an explicit false would train the same runs under another hash), true sets it.
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: boolean}
        default: [false, true]
      actor_lambda:
        description: >
          The on cells' agent.actor_lambda (lambda_a). Absent: the horizon's lambda, as the
          actor-critic with traces takes it.
        type: number
        minimum: 0
        maximum: 1
      horizons:
        description: >
          The levels of the horizon factor on the rungs: agent.gamma and agent.lambda per env step
          (the ladder's unit, ladder.learner.agent.gamma_per).
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [gamma, lambda]
          properties:
            gamma: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
            lambda: {type: number, minimum: 0, maximum: 1}
        default:
          - {gamma: 0.9, lambda: 0.6}
          - {gamma: 0.99, lambda: 0.9}
      rungs:
        description: >
          The rungs of ladder.rungs the ablation runs on, each on its first `seeds` evaluation
          seeds (at most the ladder's count there). The learners are the ladder's on that rung:
          A-GSBFN, AE-GSBFN and the fixed grid where the state has at most ladder.grid_max_dim entries.
        type: array
        items:
          type: object
          additionalProperties: false
          required: [env, seeds]
          properties:
            env: {type: string}
            seeds: {type: integer, minimum: 1}
        default:
          - {env: InvertedPendulum-v5, seeds: 10}
          - {env: Swimmer-v5, seeds: 5}
          - {env: InvertedDoublePendulum-v5, seeds: 5}
      humanoid:
        description: >
          The humanoid's part: a reading of positive_control.readings (the humanoid section with
          its `set` laid over it) at the paper's protocol (humanoid.trials), each level of the
          actor-trace factor at the reading's own horizon (its gamma and lambda are part of the
          reading), `seeds` seeds from first_seed per method. seeds 0: no humanoid part.
        type: object
        additionalProperties: false
        default: {}
        properties:
          reading: {type: string, default: rate-gl-s-dmax}
          seeds: {type: integer, minimum: 0, default: 10}
          methods:
            type: array
            minItems: 1
            uniqueItems: true
            items: {enum: [a, ae]}
            default: [a, ae]
