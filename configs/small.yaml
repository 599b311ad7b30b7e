# A small run of the whole pipeline (about a minute on 2 cores): for tests and quick looks.
#   snakemake -j2 --configfile configs/small.yaml
# Writes into results-small/, figures-small/ and paper_report-small/ so that the committed
# full-scale figures and report stay untouched.
seeds: 2
results_dir: results-small
data_dir: data-small
examples: {humanoid_trials: 2}
figures_dir: figures-small
report_dir: paper_report-small
maze:
  trials: 40
  progress_every: 10
  recording:
    path_every: 10
humanoid:
  trials: 4
  progress_every: 2
  recording:
    path_every: 2
humanoid_map:          # `snakemake -j2 humanoid_map --configfile configs/small.yaml`: two cells, one at the protocol
  seeds: 1
  trials: 2
  cells:
    - {name: faithful, set: {}}
    - {name: rate-gamma-s, about: "the running term a rate, gamma per second", set: {env: {reward_scale: rate}, agent: {gamma_per: second}}}
  protocol: [rate-gamma-s]
ladder:                # `snakemake -j2 ladder --configfile configs/small.yaml`: a smoke ladder (a few minutes)
  seeds: 1
  ppo_seeds: 1
  ppo_checkpoint_every: 1000
  learner:
    checkpoint_every: 2
    calibration: {episodes: 3, seed: 0}
    evaluation: {episodes: 2, seed: 1000000}
  tuning:
    seeds: [1001]
    grid: [{key: shape_scale, values: [1.0]}, {key: agent.noise.sigma, values: [0.3, 1.0]}]
  learns: {margin: 0.1, random_episodes: 5}
  rungs:
    - {env: MountainCarContinuous-v0, dim: 2, budget: 2000, threshold: 90, ppo: {n_steps: 256, batch_size: 64}}
    - {env: Pendulum-v1, dim: 3, budget: 1000, threshold: -400, anchors: [{algorithm: TD3, score: -152, steps: 20000}], ppo: {n_steps: 256}}
    - {env: InvertedPendulum-v5, dim: 4, budget: 1000, extra: mujoco, threshold: 950, ppo: {n_steps: 256}}
    - {env: Swimmer-v5, dim: 8, budget: 2000, extra: mujoco, threshold: 360, ppo: {n_steps: 256}}
    - {env: InvertedDoublePendulum-v5, dim: 9, budget: 1000, extra: mujoco, threshold: 9100, ppo: {n_steps: 256}}
ablation:              # `snakemake -j2 ablation --configfile configs/small.yaml`: two of the smoke ladder's rungs, one seed
  rungs:
    - {env: Pendulum-v1, seeds: 1}
    - {env: InvertedPendulum-v5, seeds: 1}
  humanoid: {seeds: 1}
