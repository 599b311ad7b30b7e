# The workflow profile Snakemake picks up by itself.
# A job killed mid-run leaves no finished outputs (they are written at its end, atomically) and
# a checkpoint that its rerun resumes from. After a kill -9 Snakemake's own directory lock would
# stay behind and stop the next `snakemake -j2` until `snakemake --unlock`; without the lock,
# the rerun just works -- so do not start two workflows on the same directory at once.
# rerun-incomplete lets Snakemake rerun a job without asking should a kill land between two of
# its output files.
rerun-incomplete: true
nolock: true
# The greedy scheduler: Snakemake's default ILP one solved a program at every job's end and held a
# quarter of a core over the ladder's 1,500 jobs (19.6 CPU minutes in 86 minutes, measured).
scheduler: greedy
# A `run:` job (the configurations' writers, packing a run into data/, three tables) in a thread of
# Snakemake's own process: by default each is spawned as a new Snakemake process that reads the
# whole workflow again first, seconds of CPU for milliseconds of work. Those that draw take a lock
# (rules/common.smk, drawn): pyplot's state is global.
force-use-threads: true
