"""The humanoid's positive control: well-kept learners (PPO and SAC from Stable-Baselines3, ARS
from sb3-contrib) trained on the very same stand-up environment as the GSBFN learner, under named
readings of the paper.

If a control stands the robot up under a reading and GSBFN does not, GSBFN is what fails; if no
control does either, the task as modelled is the suspect. Three modules:

- :mod:`.spec`: the learners, readings, runs and the run specification, from the validated
  configuration (light: no torch, no Stable-Baselines3; the Snakefile imports it);
- :mod:`.train`: one (learner, reading, seed) run, with checkpoints (needs the ``control`` extra);
- :mod:`.summary`: runs -> summary.json and curves.npz -> the Markdown report and the figure
  (:func:`.summary.positive_control_section` gives the report's section on its own).
"""

from .spec import (  # noqa: F401
    LEARNERS,
    ControlExtraMissing,
    reading,
    reading_names,
    reading_task_config,
    require_control_extra,
    run_config,
    run_spec,
)
