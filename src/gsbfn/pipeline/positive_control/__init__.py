"""The humanoid's positive control: a well-known deep-RL agent (Stable-Baselines3's PPO) trained on
the very same stand-up environment as the GSBFN learner, under named readings of the paper.

If PPO stands the robot up under a reading and GSBFN does not, GSBFN is what fails; if PPO does
not either, the task as modelled is the suspect. Three modules:

- :mod:`.spec`: the readings and the run specification, from the validated configuration (light:
  no torch, no Stable-Baselines3; the Snakefile imports it);
- :mod:`.train`: one (reading, seed) run, with checkpoints (needs the ``control`` extra);
- :mod:`.summary`: runs -> summary.json and curves.npz -> the Markdown report and the figure
  (:func:`.summary.positive_control_section` gives the report's section on its own).
"""

from .spec import (  # noqa: F401
    ALGORITHMS,
    ControlExtraMissing,
    reading,
    reading_names,
    reading_task_config,
    require_control_extra,
    run_config,
    run_spec,
)
