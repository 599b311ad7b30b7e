"""The interpretation ledger's rows: each ambiguity of the paper, the configuration key that
decides it, our choice and the reason (paper_report/README.md's ledger, written by report.py, which
adds each row's measured effect from the runs)."""

HUMANOID_LEDGER = [
    ("Simulator", "ODE", None, "DART 6 through dartpy; a HOAP-1-like URDF built from one table of published figures"),
    ("Unit of u_max = pi/36 [rad]", "'u_max = pi/36 [rad]' for joint velocities", "env.u_max_per",
     {"control_step": "rad per 0.01 s control step: joint speeds up to 8.7 rad/s",
      "second": "rad/s: too slow to rise from the chair within 10 s"}),
    ("Actuation", "not stated (ODE)", "env.actuation",
     {"servo": "DART SERVO: velocity tracking within the torque limits", "velocity": "DART VELOCITY: unlimited torque"}),
    ("Torque limits", "not stated", "env.torque_limit",
     "a small-robot servo class (about 3.7 N m at stall), above the ~2.3 N m static knee load of a deep squat; a "
     "scripted motion stands the model up within them (tests/test_humanoid_env.py)"),
    ("Reward, Eq. (17)", "20|(l_stand - y)/(l_stand - l_down)| during the trial, 20|t_total - t| on failure, both "
     "printed non-negative", "env.reward_reading",
     {"penalty": "both negated: r <= 0, 0 when upright, a large penalty for falling early",
      "as_printed": "the printed signs"}),
    ("Time unit of the running reward, Eq. (17)", "r(t) per control step, with Δt = 0.01 s written into Eq. (2)",
     "env.reward_scale",
     {"per_step": "as printed: the term is one control step's reward, so sitting through a trial costs 1000 times "
                  "the term and far more than falling at once (returns of the three behaviours below)",
      "rate": "a rate per second, earned x Δt per step (Doya 2000's discretization of a continuous-time reward)"}),
    ("Weight of the failure term, Eq. (17)", "20|t_total - t| on failure, the same factor 20 as the running term",
     "env.failure_weight",
     "as printed. The printed term equals lying at l_down for the rest of the trial only when the running term is a "
     "rate; per step, that equivalence needs a weight of 1/Δt = 100"),
    ("Time unit of gamma (and lambda)", "gamma = 0.9, lambda = 0.6 with Δt = 0.01 s, no unit given",
     "agent.gamma_per",
     {"control_step": "as printed, per 0.01 s step: a horizon of about 0.1 s, while a stand-up takes 1-2 s",
      "second": "per second of task time (0.9^Δt per step), as the continuous-time actor-critic (Doya 2000) "
                "discounts"}),
    ("Allocation test, Eq. (10)", "max_i a_i(s(t)) < a_min, a_i the radial activation of Eq. (9)",
     "network.allocation_test",
     {"a": "as printed, on a_i", "b": "on the normalized b_i (Eq. 8): a lone unit has b = 1 everywhere, so each "
                                      "network stops at one unit"}),
    ("M for an 8-D state", "M = diag(2.0, 0.57, 2.0, 0.57, 2.0, 0.57): six entries", "network.shape",
     "the pitch pair (theta_P, its rate) takes the joints' widths (2.0, 0.57): angles in rad, rates in rad/s alike"),
    ("Fall", "'the robot fell down'", None,
     "a body other than the feet touches the floor, or the breast drops below l_down"),
    ("Success (stands)", "'stood up while maintaining its balance'", "env.success_tol",
     "not fallen at t_total, breast within this many metres of l_stand, both feet on the floor"),
    ("Fig. 10 stages", "i) falls backward, ii) stands up but falls forward, iii) stands and keeps balance", "env.rise_height",
     "i) fell with the trunk pitched back; ii) the breast rose to this height [m], then fell pitched forward; "
     "iii) success"),
    ("Physics step", "not stated", "env.physics_dt",
     "2 ms: sitting still for 10 s moves the breast by less than 1e-8 m, and the scripted stand-up stands as at 1 ms "
     "(tests/test_humanoid_env.py), with half the physics steps"),
    ("Exploration noise", "not stated", "agent.noise",
     "white Gaussian inside g; sigma 0.1, not the maze's 1.0: the larger the noise, the faster the 8-D networks "
     "allocate (the map's noise cells measure by how much: their actor units and units per trial); the paper "
     "reports 72 units at trial 2922"),
    ("'Learning succeeded'", "'learning with both AE-GSBFN and A-GSBFN succeeded'", "success.criterion",
     {"greedy_rollout": "after training, the policy without noise stands at t_total",
      "final_trial": "the last training trial stood", "last_tenth": "at least half of the last 10 % of trials stood"}),
    ("Box of the 8-D grid count (baseline)", "'grid or incremental allocation method[s] ... may cause the curse "
     "of dimensionality' (abstract); no count given", "baseline.humanoid_box",
     "joint angles within the model's joint limits (the reachable range); rates within the commanded joint speed "
     "u_max/dt, which the servos track; the trunk's rate too, though with the feet flat it can reach three times that "
     "(so the count is a lower bound); trunk pitch within ±π/2, beyond which the robot lies on the floor"),
]

# One row per ambiguity: (topic, what the paper says, config key under maze., how to describe a value)
LEDGER = [
    ("Reward sign, Eq. (14)", "r = sqrt((G_x-s_x)^2+(G_y-s_y)^2), yet 'it is desirable that the value is large'",
     "env.reward_sign", {"negative": "r = -distance: larger is better, as the text says",
                         "as_printed": "r = +distance, as printed"}),
    ("Reward timing", "r(t) 'received' after the action", None,
     "r(t) is the distance at the state s(t+1) the action led to"),
    ("Exploration noise n_j(t), Eq. (1)", "a 'noise function', no model or size given", "agent.noise",
     "white Gaussian added inside g, where Eq. (1) puts n_j; sigma = 1 spreads u over most of its range"),
    ("Actor's h(t) with two outputs, Eq. (10)", "h(t) = delta(t) n_j(t)", None,
     "|h| = |delta| max_j |n_j|: a unit is added when any output's |h_j| exceeds delta_max"),
    ("Elimination rule, Def. 3.2 vs abstract", "Def. 3.2: 'b_i is eliminated if' Eq. (13); abstract: "
     "'eliminates a basis function which affects the state most'", "network.elimination_rule",
     {"most_active": "of the units meeting Eq. (13), the one with the largest a_i(s(t)) is removed, one per step",
      "all": "every unit meeting Eq. (13) is removed"}),
    ("Initial eta", "'eta is initialized at 0, when a basis function is eliminated'; no start value",
     "network.eta_initial", {"open": "eta starts past T_add, so the empty networks can allocate at once",
                             "closed": "eta starts at 0: no unit for the first T_add steps"}),
    ("Unit age tau_i and eta", "'existing time' and 'additional control time'", None,
     "both count control steps and run on across trials"),
    ("Traces at trial start", "not stated", "agent.reset_activation_trace",
     {True: "e_i = 0 and eps_i = 0 at each trial start", False: "e_i = 0; eps_i carries over"}),
    ("Order within a step", "not stated", None,
     "TD error, actor and critic updates, then eps/tau/eta and elimination, then allocation at s(t)"),
    ("V at the goal", "not stated", "agent.goal_value",
     {"zero": "V = 0 after G is reached (the trial ends); a 600-step time-out bootstraps V(s(t+1))",
      "bootstrap": "the critic's V is used at G too"}),
    ("Walls", "a 'continuous two-dimensional maze'", "env.wall_contact",
     {"stop": "a move that would cross a wall ends just in front of it",
      "slide": "the rest of the move continues along the wall"}),
    ("Maze layout (Fig. 3 lost)", "S, G, walls shown only in the lost picture", "layout",
     "S below a shallow U-shaped pocket, G above it: descending the distance ends at the pocket's bar (the local "
     "minimum); shallow, because with gamma = 0.9 and r = -distance a deep pocket makes staying in it the "
     "discounted optimum (both methods then fail; see the sensitivity target). The 7 x 7 scale makes a_min = 0.4 and "
     "M = 4 give unit counts of the paper's order, so our counts are no independent evidence"),
    ("Number of trials", "not stated", "trials", "long enough for both methods' mean curves to flatten (Figs. 4-5 above)"),
    ("'Achieved G' (18/20 vs 9/20)", "'AE-GSBFN achieved G 18 times for 20 repetitions'", "success.criterion",
     {"greedy_rollout": "after training, the policy without noise reaches G from S within the step limit",
      "final_trial": "the last training trial reached G",
      "last_tenth": "G reached in at least half of the last 10 % of the trials"}),
    ("Resolution of the grid baseline", "'prepare and allocate basis functions in advance ... If dimensionality "
     "increases, these approaches easily break down' (Sec. 1); no grid given", None,
     "units at the midpoints of a regular grid over the whole arena, spaced so that every state has max_i a_i(s) >= "
     "a_min (A-GSBFN's coverage, Eq. 10), the budget split equally over the dimensions (the fewest units for a "
     "large box); walls ignored; zero weights; a_min = 0 inside the learner so that Eq. (10) never fires"),
]

# The ladder's rule for a task the paper never saw (keys under ladder.): shown where the ladder's
# summary is given (the section "Is the learner sound?").
LADDER_LEDGER = [
    ("The state of a task the paper never saw", "Eq. (15)'s state is the humanoid's; no rule for another task", None,
     "s(t) is the Gymnasium env's observation, as it is"),
    ("M of Eq. (9) for a task the paper never saw", "M = diag(4, 4) (maze), diag(2.0, 0.57, ...) (humanoid)",
     "learner.shape_scale", "C of M_i = C / spread_i, spread_i the standard deviation of state entry i over "
     "random-policy rollouts (0 where an entry never moves); C tuned per rung"),
    ("delta_max against the task's reward scale", "delta_max = 0.5 with rewards of 1-20 per step",
     "learner.reward_rms", "the learner's rewards are r(t) x reward_rms / RMS, RMS the random policy's per-step "
     "rewards' root mean square; delta_max 0.5 (the paper's) on those"),
    ("u_max of Eq. (1) for a task the paper never saw", "u_max = 0.5 (maze), pi/36 (humanoid)", None,
     "half the width of the env's action box, the action centred on the box"),
    ("The noise, gamma and T_erase of a task the paper never saw", "the maze's sigma (ours), gamma = 0.9 and "
     "T_erase = 100 steps", "learner.agent.gamma",
     "chosen per rung and method from ladder.tuning.grid on the tuning seeds (the value here is the default)"),
    ("The final return of a Gymnasium task", "(the paper has none)", "learner.evaluation",
     "the policy without noise for 10 episodes reset with fixed seeds, as the RL Zoo evaluates"),
]
