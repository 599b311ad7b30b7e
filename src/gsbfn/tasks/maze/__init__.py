"""The continuous 2-D maze of Sec. 4.1: the Gymnasium environment (env.py) and its compiled
trial (compiled.py, which numba and the compiled learner serve)."""

from .env import CLEARANCE, END_TOLERANCE, REWARD_SIGNS, WALL_CONTACT_MODES, ContinuousMaze, MazeParams, all_walls

__all__ = ["CLEARANCE", "END_TOLERANCE", "REWARD_SIGNS", "WALL_CONTACT_MODES", "ContinuousMaze", "MazeParams",
           "all_walls"]
