"""The continuous two-dimensional maze of Sec. 4.1 as a Gymnasium environment."""

from __future__ import annotations

import math
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

WALL_CONTACT_MODES = ("stop", "slide")
REWARD_SIGNS = ("negative", "as_printed")

# The agent stops this far in front of a wall (in arena units), so it is never on a wall and
# rounding can never carry it across one.
CLEARANCE = 1e-6
# A wall's ends are extended by this fraction of its length in the crossing test, so that a
# motion through the exact joint of two walls (a corner) still hits one of them.
END_TOLERANCE = 1e-9


@dataclass(frozen=True)
class MazeParams:
    """Geometry and rules of the maze (config.yaml: maze.layout and maze.env)."""

    arena: tuple[float, float, float, float]
    """(x_min, y_min, x_max, y_max): the outer boundary, itself a wall."""
    start: tuple[float, float]
    """S, where every trial starts."""
    goal: tuple[float, float]
    """G, the centre of the goal disk."""
    goal_radius: float
    """A trial reaches G when |s - G| <= goal_radius after a move."""
    walls: tuple[tuple[float, float, float, float], ...]
    """Inner walls as line segments (x1, y1, x2, y2)."""
    u_max: float = 0.5
    """Largest |u_j| per step (Eq. 1); larger actions are clipped."""
    dt: float = 1.0
    """Control interval: s <- s + u dt."""
    max_steps: int = 600
    """A trial is truncated after this many steps."""
    wall_contact: str = "stop"
    """'stop': a move ends just before the first wall it would cross; 'slide': the remainder of
    the move then continues along that wall (one slide, stopping at the next wall)."""
    reward_sign: str = "negative"
    """Eq. (14): 'negative' gives r = -|G - s|, so that a larger reward is better as the text
    says; 'as_printed' gives r = +|G - s|."""

    def __post_init__(self):
        if self.wall_contact not in WALL_CONTACT_MODES:
            raise ValueError(f"wall_contact={self.wall_contact!r}; allowed: {', '.join(WALL_CONTACT_MODES)}")
        if self.reward_sign not in REWARD_SIGNS:
            raise ValueError(f"reward_sign={self.reward_sign!r}; allowed: {', '.join(REWARD_SIGNS)}")


def all_walls(p: MazeParams) -> np.ndarray:
    """Inner walls plus the four sides of the arena, as an (K, 4) array of segments."""
    x0, y0, x1, y1 = p.arena
    box = [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]
    return np.array(list(p.walls) + box, dtype=np.float64).reshape(-1, 4)


class ContinuousMaze(gym.Env):
    """
    ## Description
    A point agent moves in a 2-D arena with walls from the start S towards the goal G (Sec. 4.1,
    Fig. 3 of the paper; the picture is lost, so the layout is configurable and the default one
    is reconstructed so that the straight route from S to G runs into a dead end).

    ## Action Space
    `Box(-u_max, u_max, (2,))`: u = (u_x, u_y). Values beyond u_max are clipped.

    ## Observation Space
    `Box(arena, (2,))`:

    | index | observation | min   | max   |
    |-------|-------------|-------|-------|
    | 0     | s_x         | x_min | x_max |
    | 1     | s_y         | y_min | y_max |

    ## Rewards
    Eq. (14): d = sqrt((G_x - s_x)^2 + (G_y - s_y)^2) at the state reached by the step;
    r = -d (`reward_sign: negative`, the default) or r = +d (`as_printed`).

    ## Motion
    s <- s + u dt, except that the agent never crosses a wall: the move ends CLEARANCE in front
    of the first wall on its path ('stop'), or then slides along it ('slide').

    ## Starting State
    s = S.

    ## Episode End
    Terminated when |s - G| <= goal_radius; truncated after `max_steps` steps.

    ## Arguments
    `ContinuousMaze(params: MazeParams)`. Registered with Gymnasium as `gsbfn/ContinuousMaze-v0`:
    `gymnasium.make(id, config=...)` builds the maze of the default configuration with `config` (a
    partial configuration of the shape of config.yaml, e.g. `{"maze": {"env": {"wall_contact":
    "slide"}}}`) laid over it (gsbfn.run.spec.maze_env).
    """

    metadata = {"render_modes": []}

    def __init__(self, params: MazeParams):
        self.params = params
        x0, y0, x1, y1 = params.arena
        self.observation_space = gym.spaces.Box(
            low=np.array([x0, y0]), high=np.array([x1, y1]), dtype=np.float64
        )
        self.action_space = gym.spaces.Box(-params.u_max, params.u_max, shape=(2,), dtype=np.float64)
        self.max_episode_steps = params.max_steps
        w = all_walls(params)
        # Per-wall constants of the crossing test, as plain Python floats: with ~10 walls a
        # float loop is faster than numpy on arrays this small.
        self._walls = [tuple(float(v) for v in row) for row in w]
        self._goal = (float(params.goal[0]), float(params.goal[1]))
        self._sign = -1.0 if params.reward_sign == "negative" else 1.0
        self._slide = params.wall_contact == "slide"
        self.s = np.array(params.start, dtype=np.float64)
        self.t = 0

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.s = np.array(self.params.start, dtype=np.float64)
        self.t = 0
        return self.s.copy(), {}

    def step(self, action):
        p = self.params
        ux = min(max(float(action[0]), -p.u_max), p.u_max) * p.dt
        uy = min(max(float(action[1]), -p.u_max), p.u_max) * p.dt
        x, y = self.move(float(self.s[0]), float(self.s[1]), ux, uy)
        self.s[0] = x
        self.s[1] = y
        self.t += 1
        d = math.hypot(self._goal[0] - x, self._goal[1] - y)
        reward = self._sign * d  # Eq. (14)
        terminated = d <= p.goal_radius
        truncated = (not terminated) and self.t >= p.max_steps
        return self.s.copy(), reward, terminated, truncated, {"distance": d, "success": terminated}

    # ------------------------------------------------------------------ physics
    def first_hit(self, x: float, y: float, dx: float, dy: float) -> tuple[float, int]:
        """Smallest t in [0, 1] at which p + t d meets a wall, and that wall's index (-1: none)."""
        t_min, hit = 2.0, -1
        for k, (ax, ay, bx, by) in enumerate(self._walls):
            ex, ey = bx - ax, by - ay
            den = dx * ey - dy * ex  # cross(d, e)
            if den == 0.0:
                continue  # parallel: the agent is never on a wall, so it cannot touch it
            wx, wy = ax - x, ay - y
            t = (wx * ey - wy * ex) / den  # along the move
            u = (wx * dy - wy * dx) / den  # along the wall
            if -END_TOLERANCE <= u <= 1.0 + END_TOLERANCE and -1e-12 <= t <= 1.0 and t < t_min:
                t_min, hit = t, k
        return t_min, hit

    def move(self, x: float, y: float, dx: float, dy: float) -> tuple[float, float]:
        """Where a move by (dx, dy) from (x, y) ends, honouring the walls."""
        t, k = self.first_hit(x, y, dx, dy)
        if k < 0:
            return x + dx, y + dy
        length = math.hypot(dx, dy)
        f = max(0.0, t - CLEARANCE / length)
        nx, ny = x + f * dx, y + f * dy
        if not self._slide:
            return nx, ny
        # Slide: the rest of the move, projected on the wall's direction, once.
        ax, ay, bx, by = self._walls[k]
        ex, ey = bx - ax, by - ay
        rest = 1.0 - f
        proj = (dx * ex + dy * ey) * rest / (ex * ex + ey * ey)
        sx, sy = proj * ex, proj * ey
        if sx == 0.0 and sy == 0.0:
            return nx, ny
        t2, k2 = self.first_hit(nx, ny, sx, sy)
        if k2 < 0:
            return nx + sx, ny + sy
        f2 = max(0.0, t2 - CLEARANCE / math.hypot(sx, sy))
        return nx + f2 * sx, ny + f2 * sy
