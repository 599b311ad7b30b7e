"""The maze: Eq. (14), termination, and walls that can never be crossed."""

import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from gsbfn.core import config as C
from gsbfn.run import spec as RS
from gsbfn.tasks.maze import ContinuousMaze, MazeParams, all_walls


def default_params(**kw) -> MazeParams:
    p = RS.maze_params(C.resolve({})["maze"])
    return MazeParams(**{**p.__dict__, **kw})


def crosses(p0, p1, wall) -> bool:
    """Does the closed segment p0-p1 properly intersect (or touch) the wall segment?"""
    (x1, y1, x2, y2) = wall

    def orient(ax, ay, bx, by, cx, cy):
        return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)

    d1 = orient(x1, y1, x2, y2, *p0)
    d2 = orient(x1, y1, x2, y2, *p1)
    d3 = orient(*p0, *p1, x1, y1)
    d4 = orient(*p0, *p1, x2, y2)
    return (d1 * d2 <= 0) and (d3 * d4 <= 0) and not (d1 == d2 == 0)


def test_gymnasium_api():
    env = ContinuousMaze(default_params())
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert obs.dtype == np.float64 and obs.shape == (2,)
    assert obs == pytest.approx(env.params.start)


def test_reward_eq14_both_signs_and_goal():
    for sign, factor in (("negative", -1.0), ("as_printed", 1.0)):
        env = ContinuousMaze(default_params(reward_sign=sign, walls=()))
        env.reset()
        obs, r, term, trunc, info = env.step(np.array([0.5, 0.0]))
        gx, gy = env.params.goal
        d = math.hypot(gx - obs[0], gy - obs[1])
        assert r == pytest.approx(factor * d)  # Eq. (14), at the state reached
        assert info["distance"] == pytest.approx(d) and not term


def test_goal_terminates_and_time_limit_truncates():
    p = default_params(walls=(), start=(3.5, 5.0), goal=(3.5, 6.0), goal_radius=0.5, max_steps=3)
    env = ContinuousMaze(p)
    env.reset()
    _, _, term, trunc, info = env.step(np.array([0.0, 0.4]))  # distance 0.6 > 0.5
    assert not term and not trunc
    _, _, term, trunc, info = env.step(np.array([0.0, 0.2]))  # distance 0.4
    assert term and not trunc and info["success"]
    env.reset()
    for _ in range(3):
        _, _, term, trunc, _ = env.step(np.array([0.0, -0.5]))
    assert trunc and not term


def test_actions_are_clipped_to_u_max():
    env = ContinuousMaze(default_params(walls=()))
    env.reset()
    obs, *_ = env.step(np.array([10.0, -10.0]))
    assert obs == pytest.approx(np.array(env.params.start) + [0.5, -0.5])


def test_stop_at_a_wall_head_on():
    p = default_params(walls=((0.0, 2.0, 7.0, 2.0),), start=(3.0, 1.8))
    env = ContinuousMaze(p)
    env.reset()
    obs, *_ = env.step(np.array([0.0, 0.5]))
    assert obs[1] < 2.0 and obs[1] == pytest.approx(2.0, abs=1e-5)
    for _ in range(20):  # pushing on stays in front of it
        obs, *_ = env.step(np.array([0.3, 0.5]))
        assert obs[1] < 2.0
    assert obs[0] == pytest.approx(3.0, abs=1e-5)  # 'stop' does not slide


def test_slide_along_a_wall():
    p = default_params(walls=((0.0, 2.0, 7.0, 2.0),), start=(3.0, 1.8), wall_contact="slide")
    env = ContinuousMaze(p)
    env.reset()
    obs, *_ = env.step(np.array([0.5, 0.5]))
    assert obs[1] < 2.0
    assert obs[0] == pytest.approx(3.0 + 0.5, abs=1e-5)  # the x part of the move survives


@pytest.mark.parametrize("mode", ["stop", "slide"])
def test_full_speed_into_a_corner(mode):
    # Two walls meeting at (4, 4); the agent aims exactly at the joint, and around it.
    walls = ((2.0, 4.0, 4.0, 4.0), (4.0, 4.0, 4.0, 2.0))
    for start in [(3.5, 3.5), (3.6, 3.6), (3.99, 3.5), (3.5, 3.99), (3.7, 3.7)]:
        env = ContinuousMaze(default_params(walls=walls, start=start, wall_contact=mode))
        env.reset()
        for _ in range(30):
            prev = env.s.copy()
            obs, *_ = env.step(np.array([0.5, 0.5]))
            assert obs[0] < 4.0 and obs[1] < 4.0, (start, obs)
            for w in walls:
                assert not crosses(prev, obs, w)


@pytest.mark.parametrize("mode", ["stop", "slide"])
def test_random_walk_never_tunnels(mode):
    env = ContinuousMaze(default_params(wall_contact=mode))
    walls = all_walls(env.params)
    rng = np.random.default_rng(0)
    env.reset()
    x0, y0, x1, y1 = env.params.arena
    for _ in range(20000):
        prev = env.s.copy()
        u = rng.choice([-0.5, 0.5], size=2) if rng.random() < 0.5 else rng.uniform(-0.5, 0.5, size=2)
        obs, *_ = env.step(u)
        assert x0 < obs[0] < x1 and y0 < obs[1] < y1
        for w in walls:
            assert not crosses(prev, obs, w), (prev, obs, w)
        if env.t >= 500:
            env.reset()


def test_default_layout_blocks_the_straight_route():
    p = default_params()
    walls = all_walls(p)
    assert any(crosses(p.start, p.goal, w) for w in walls)
    # Descending the distance from S ends at the wall: the local minimum of the paper.
    env = ContinuousMaze(p)
    env.reset()
    for _ in range(100):
        d = np.array(p.goal) - env.s
        env.step(0.5 * d / max(1e-9, np.abs(d).max()))
    assert np.hypot(*(np.array(p.goal) - env.s)) > 1.0
