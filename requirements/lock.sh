#!/usr/bin/env bash
# Refreshes the lock: `bash requirements/lock.sh` (with pip-tools installed: pip install pip-tools).
#
# pip-compile resolves pyproject.toml into exact versions with the hashes of every file of each
# version, for the Python and platform it runs on (the committed files: CPython 3.11, x86-64 Linux):
#   requirements/run.txt      the dependencies: what `snakemake -j2` needs
#   requirements/test.txt     those and the `test` extra, at run.txt's versions
#   requirements/control.txt  those and the `control` extra (stable-baselines3, torch's CPU build),
#                             at test.txt's versions
#   requirements/ladder.txt   those and the `mujoco` extra (the ladder's MuJoCo rungs), at control.txt's
# then envs/gsbfn.yaml's pip section from run.txt. Existing pins are kept while they satisfy
# pyproject.toml; `bash requirements/lock.sh --upgrade` moves every pin to the newest release.
# torch's CPU build (2.13.0+cpu) is not on PyPI but on PyTorch's index,
# https://download.pytorch.org/whl/cpu: where pip is not configured to look there, set
# PIP_EXTRA_INDEX_URL to it, here and for `pip install -r requirements/control.txt`.
set -euo pipefail
cd "$(dirname "$0")/.."
opts=(--quiet --generate-hashes --allow-unsafe --strip-extras --no-emit-index-url --no-emit-find-links "$@")
pip-compile "${opts[@]}" --output-file=requirements/run.txt pyproject.toml
pip-compile "${opts[@]}" --extra=test --constraint=requirements/run.txt --output-file=requirements/test.txt pyproject.toml
pip-compile "${opts[@]}" --extra=test --extra=control --constraint=requirements/test.txt \
    --output-file=requirements/control.txt pyproject.toml
pip-compile "${opts[@]}" --extra=test --extra=control --extra=mujoco --constraint=requirements/control.txt \
    --output-file=requirements/ladder.txt pyproject.toml
python3 requirements/conda_env.py
