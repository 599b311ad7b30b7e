# A small run of the whole pipeline (about a minute on 2 cores): for tests and quick looks.
#   snakemake -j2 --configfile configs/small.yaml
# Writes into results-small/, figures-small/ and paper_report-small/ so that the committed
# full-scale figures and report stay untouched.
seeds: 2
results_dir: results-small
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
