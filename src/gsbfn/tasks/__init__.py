"""The tasks, each a Gymnasium environment, registered with Gymnasium when gsbfn is imported:

    import gymnasium, gsbfn
    env = gymnasium.make("gsbfn/ContinuousMaze-v0")   # the maze of the default configuration
    env = gymnasium.make("gsbfn/HumanoidStandUp-v0", config={"humanoid": {"env": {"t_total": 5.0}}})

`config` is a partial configuration of the shape of config.yaml, laid over the defaults. The
entry points are strings, so registering imports neither task (nor DART).
"""

import gymnasium

MAZE_ID = "gsbfn/ContinuousMaze-v0"
HUMANOID_ID = "gsbfn/HumanoidStandUp-v0"
# (The configuration becomes an env's parameters in the run spec: tasks/ read no configuration.)
ENTRY_POINTS = {MAZE_ID: "gsbfn.run.spec:maze_env", HUMANOID_ID: "gsbfn.run.spec:humanoid_env"}

for _id, _entry in ENTRY_POINTS.items():
    if _id not in gymnasium.registry:  # (a second import, e.g. a reload, finds them there)
        gymnasium.register(_id, entry_point=_entry)
