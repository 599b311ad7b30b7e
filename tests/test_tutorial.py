"""docs/tutorial.md's code, run as written (at a small budget) so that it cannot rot.

`python tests/test_tutorial.py` runs it at its own budget in docs/ and so draws the figure the
page shows (docs/tutorial_pendulum.png)."""

import os
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "tutorial.md"


def tutorial_code(budget: int | None = None) -> str:
    """The page's Python block, its `budget = ...` line set to budget (None: as written)."""
    code = re.findall(r"```python\n(.*?)```", PAGE.read_text(), flags=re.S)
    assert len(code) == 1, "the tutorial has one Python block"
    if budget is None:
        return code[0]
    changed, n = re.subn(r"^budget = [\d_]+", f"budget = {budget}", code[0], flags=re.M)
    assert n == 1, "the tutorial sets its budget on a line of its own"
    return changed


def run_tutorial(where: Path, budget: int | None = None) -> dict:
    """The tutorial's code run in the folder `where`; its variables."""
    here = os.getcwd()
    os.chdir(where)
    try:
        names: dict = {}
        exec(compile(tutorial_code(budget), str(PAGE), "exec"), names)
        return names
    finally:
        os.chdir(here)


def test_the_tutorial_runs_and_its_loaded_model_is_the_saved_one(tmp_path):
    # the tutorial evaluates with Stable-Baselines3, one of the ladder's extras: .ci/run runs this file with them
    pytest.importorskip("stable_baselines3", reason="the tutorial needs requirements/ladder.txt (Stable-Baselines3)")
    import numpy as np

    ns = run_tutorial(tmp_path, budget=1000)
    assert (tmp_path / "tutorial_pendulum.png").stat().st_size > 0 and (tmp_path / "pendulum-ae.zip").exists()
    models, model = ns["models"], ns["model"]
    assert sorted(models) == ["a", "ae"] and all(m.num_timesteps == 1000 for m in models.values())
    assert models["a"].episodes["elim_actor"].sum() == 0  # A-GSBFN never eliminates
    assert np.isfinite(ns["mean"]) and -2000 < ns["mean"] <= 0  # Pendulum's returns are costs
    obs = np.array([1.0, 0.0, 0.0])
    assert np.array_equal(model.predict(obs)[0], models["ae"].predict(obs)[0])
    assert model.trials_csv() == models["ae"].trials_csv()
    # The recording the page opens: written, and read back with AE-GSBFN's units and counts.
    from collections import Counter

    from rerun.chunk import RrdReader

    rows = Counter()
    for chunk in RrdReader(str(tmp_path / "pendulum-ae.rrd")).stream():
        rows[chunk.entity_path] += chunk.to_record_batch().num_rows
    episodes = len(models["ae"].episodes["trial"])
    assert rows["/counts/actor"] == rows["/trial/return"] == episodes == 5
    assert rows["/state/actor/units"] > 0 and rows["/events"] > 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "src"))
    os.environ.setdefault("MPLBACKEND", "Agg")
    run_tutorial(ROOT / "docs")
    for kept_out in ("pendulum-ae.zip", "pendulum-ae.rrd"):  # (the figure is the page's; these are not kept)
        (ROOT / "docs" / kept_out).unlink()
