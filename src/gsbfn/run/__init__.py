"""One run: the typed run spec built once from the validated configuration (spec.py), the task
and agent it makes and the trial loop (trial.py), the training run with its checkpoints and
output files (train.py), and the Rerun recording of it (recording.py)."""
