"""The stand-up environment: spaces, Eqs. (15)-(17), stability, feasibility, determinism."""

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

from gsbfn.tasks.humanoid import model, render
from gsbfn.tasks.humanoid.env import HumanoidParams, HumanoidStandUpEnv, stand_up_actions

G = 9.81


@pytest.fixture(scope="module")
def env():
    return HumanoidStandUpEnv()


def _dof(env, name):
    robot = env._robot
    names = [robot.getDof(i).getName() for i in range(robot.getNumDofs())]
    return names.index(name)


def test_spaces_and_reset(env):
    obs, info = env.reset(seed=0)
    assert env.action_space.shape == (3,) and env.action_space.dtype == np.float64
    assert env.action_space.high == pytest.approx([math.pi / 36] * 3)
    assert obs.shape == (8,) and obs.dtype == np.float64 and obs in env.observation_space
    # the sitting pose, at rest (Eq. 15 order: hip, rate, knee, rate, ankle, rate, pitch, rate)
    assert obs == pytest.approx([-math.pi / 2, 0, math.pi / 2, 0, 0, 0, 0, 0], abs=1e-12)
    assert info["y"] == pytest.approx(0.253, abs=1e-12)  # seated breast: 0.140 + 0.113
    assert info["t"] == 0.0 and not info["fell"] and not info["success"]
    assert info["foot_pressure"].shape == (2, 4) and info["breast_rate"].shape == (3,)
    assert set(env.body_transforms()) == set(env.body_shapes()) == set(model.SHAPED_LINKS)
    assert set(env.scene_shapes()) == {"ground", "chair"}


def test_sitting_is_stable_with_zero_commands(env):
    env.reset()
    ys, pitches = [], []
    for _ in range(200):  # 2 s
        obs, r, terminated, truncated, info = env.step(np.zeros(3))
        assert not terminated and not truncated
        ys.append(info["y"])
        pitches.append(obs[6])
    assert np.ptp(ys) < 1e-4 and abs(ys[-1] - 0.253) < 1e-4
    assert np.max(np.abs(pitches)) < 1e-3
    assert info["t"] == pytest.approx(2.0)
    # feet on the floor, carrying part of the legs' weight (the seat carries the rest)
    assert np.all(info["foot_pressure"].sum(axis=1) > 0.5)
    # Eq. (17) while seated: -20 * (0.35 - 0.253) / 0.15
    assert r == pytest.approx(-20 * (0.35 - ys[-1]) / 0.15)


def test_observation_matches_simulator(env):
    env.reset()
    actions = stand_up_actions()
    for a in actions[:60]:
        obs, *_ = env.step(a)
    q, dq = env._robot.getPositions(), env._robot.getVelocities()
    for k, joint in enumerate(("hip_pitch", "knee", "ankle_pitch")):
        left, right = _dof(env, f"l_{joint}"), _dof(env, f"r_{joint}")
        assert q[left] == pytest.approx(q[right], abs=1e-9)  # the legs move together
        assert obs[2 * k] == pytest.approx((q[left] + q[right]) / 2, abs=1e-15)
        assert obs[2 * k + 1] == pytest.approx((dq[left] + dq[right]) / 2, abs=1e-15)
    trunk = env.body_transforms()["trunk"]
    assert obs[6] == pytest.approx(math.atan2(trunk[0, 2], trunk[2, 2]), abs=1e-15)
    assert obs[6] > 0.3  # leaning forward at 0.6 s
    omega = env._trunk.getAngularVelocity()
    assert obs[7] == pytest.approx(omega[1], abs=1e-15)
    breast = trunk @ np.r_[model.breast_point(), 1.0]
    _, _, _, _, info = env.step(np.zeros(3))
    assert info["breast_rate"] == pytest.approx(
        env._trunk.getWorldTransform().rotation().T @ env._trunk.getAngularVelocity(), abs=1e-12)
    assert breast[2] > 0.2


def test_action_is_velocity_per_control_step():
    for per, expected in (("control_step", 0.01 / 0.01), ("second", 0.01)):
        e = HumanoidStandUpEnv(HumanoidParams(u_max_per=per))
        e.reset()
        for _ in range(5):  # knee extension, unloaded leg lifting slowly: tracked
            obs, *_ = e.step(np.array([0.0, -0.01, 0.0]))
        assert obs[3] == pytest.approx(-expected, rel=0.02)
        obs, *_ = e.step(np.array([0.0, -1.0, 0.0]))  # clipped to -u_max
        assert obs[3] >= -math.pi / 36 * (1 / 0.01 if per == "control_step" else 1) - 1e-9


def test_reward_eq17_at_thresholds(env):
    p = env.params
    assert env.reward(p.l_stand, 1.0, False) == 0.0
    assert env.reward(p.l_down, 1.0, False) == pytest.approx(-20.0)
    assert env.reward(0.275, 1.0, False) == pytest.approx(-10.0)
    assert env.reward(0.40, 1.0, False) == pytest.approx(-20 * 0.05 / 0.15)  # |.|: above too
    assert env.reward(0.30, 2.5, True) == pytest.approx(-20 * 7.5)  # failure term only
    assert env.reward(0.30, 10.0, True) == 0.0
    printed = HumanoidStandUpEnv(HumanoidParams(reward_reading="as_printed"))
    assert printed.reward(p.l_down, 1.0, False) == pytest.approx(20.0)
    assert printed.reward(0.30, 2.5, True) == pytest.approx(20 * 7.5)


def test_fall_and_success_thresholds(env):
    p = env.params
    assert env.is_fall(p.l_down - 1e-9, False)
    assert not env.is_fall(p.l_down, False)
    assert env.is_fall(0.34, True)  # a body other than the feet on the floor
    on = (True, True)
    assert env.is_standing(p.l_stand - p.success_tol + 1e-12, False, on)
    assert not env.is_standing(p.l_stand - p.success_tol - 1e-9, False, on)
    assert env.is_standing(p.l_stand + p.success_tol - 1e-12, False, on)
    assert not env.is_standing(p.l_stand + p.success_tol + 1e-9, False, on)
    assert not env.is_standing(p.l_stand, True, on)
    assert not env.is_standing(p.l_stand, False, (True, False))


def test_falling_backward_terminates_with_failure_reward(env):
    env.reset()
    for k in range(1000):  # open the hips only: the trunk tips backward off the stool
        obs, r, terminated, truncated, info = env.step(np.array([env.params.u_max, 0, 0]))
        if terminated:
            break
    assert terminated and not truncated and info["fell"] and not info["success"]
    assert obs[6] < -0.5  # leaning backward
    t = info["t"]
    assert 0.05 < t < 3.0
    assert r == pytest.approx(-20 * (10.0 - t))


def test_servo_honours_torque_limit_velocity_does_not():
    """Opening the knees while seated pushes the planted feet into the floor and lifts the body.
    Commanded: 2 rad/s for 0.5 s, i.e. from 90 to 32.7 degrees."""
    def knee_after(actuation, tau):
        e = HumanoidStandUpEnv(HumanoidParams(actuation=actuation, torque_limits=(3.0, tau, 3.0)))
        e.reset()
        for _ in range(50):
            obs, *_ = e.step(np.array([0.0, -0.02, 0.0]))
        return math.degrees(obs[2])

    target = 90 - math.degrees(1.0)
    assert knee_after("velocity", 0.1) == pytest.approx(target, abs=0.5)  # limit ignored
    assert knee_after("servo", 0.1) > 89.0  # stalls: 0.1 N m cannot lift the body
    servo = knee_after("servo", 3.0)
    assert target < servo < target + 15  # moves, lagging where the load exceeds 3 N m
    assert knee_after("servo", 30.0) == pytest.approx(target, abs=0.5)


@pytest.mark.parametrize("physics_dt", [0.002, 0.001])
def test_scripted_motion_stands_up_and_stays_up(physics_dt):
    p = HumanoidParams(physics_dt=physics_dt)
    e = HumanoidStandUpEnv(p)
    e.reset()
    ys, ret = [], 0.0
    for k, a in enumerate(stand_up_actions(p)):
        obs, r, terminated, truncated, info = e.step(a)
        ys.append(info["y"])
        ret += r
        assert not terminated, f"fell at t={info['t']}"
    assert truncated and k == 999 and info["t"] == pytest.approx(10.0)
    assert info["success"] and info["standing"]
    ys = np.array(ys)
    assert ys[:20].max() < 0.27 < ys[300:].min()  # seated first, up from 3 s on
    assert np.abs(ys[300:] - 0.35).max() < 0.01  # and stays up to the end
    # standing still: both soles carry the whole 6 kg; the trunk is upright
    assert info["foot_pressure"].sum() == pytest.approx(6.0 * G, rel=0.01)
    assert info["foot_pressure"].sum(axis=1) == pytest.approx([3.0 * G] * 2, rel=0.05)
    assert abs(obs[6]) < 0.1 and np.abs(obs[1::2]).max() < 1e-3
    assert ret > -20 * 300  # far better than sitting for 10 s (-1293)


def test_sitting_still_is_at_rest_at_the_default_physics_step():
    # the ledger's reason for physics_dt = 2 ms: the seated pose does not creep over a whole trial
    e = HumanoidStandUpEnv(HumanoidParams(physics_dt=0.002))
    e.reset()
    ys = []
    for _ in range(1000):
        _, _, terminated, truncated, info = e.step(np.zeros(3))
        ys.append(info["y"])
        assert not terminated
    assert truncated and 0.25 < ys[0] < 0.26
    assert np.abs(np.array(ys) - ys[0]).max() < 1e-8


def test_same_seed_bit_identical_trajectory():
    def run(env, seed):
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        base = stand_up_actions(env.params)
        out = []
        for k in range(150):
            a = base[k] + rng.normal(0.0, 0.01, 3)
            obs, r, terminated, truncated, info = env.step(a)
            out.append(np.r_[obs, r, info["y"], info["foot_pressure"].ravel()])
            if terminated:
                break
        return np.array(out)

    e = HumanoidStandUpEnv()
    first = run(e, 7)
    second = run(e, 7)  # same env, after a reset
    third = run(HumanoidStandUpEnv(), 7)  # a fresh env
    assert first.shape == second.shape == third.shape
    assert np.array_equal(first, second) and np.array_equal(first, third)


def test_render_is_deterministic_and_draws(env):
    env.reset()
    poses = [env.body_transforms()]
    for a in stand_up_actions()[:100]:
        env.step(a)
    poses.append(env.body_transforms())

    def strip(view):
        fig = Figure(figsize=(4, 2))
        render.pose_strip(fig.add_subplot(), poses, view=view)
        return render.png_bytes(fig)

    for view in ("side", "front"):
        assert strip(view) == strip(view)
    assert strip("side") != strip("front")
    assert render.png_bytes(render.draw_model()) == render.png_bytes(render.draw_model())
    img = HumanoidStandUpEnv(render_mode="rgb_array").render()
    assert img.shape == (320, 320, 3) and img.dtype == np.uint8
    assert (img < 250).any()  # something was drawn


def test_params_validation():
    with pytest.raises(ValueError):
        HumanoidParams(physics_dt=0.003)
    with pytest.raises(ValueError):
        HumanoidParams(u_max_per="minute")
    with pytest.raises(ValueError):
        HumanoidParams(reward_reading="other")


def test_info_sensors_off_changes_nothing_but_info():
    """Without the pressures and the gyro, the trajectory, rewards and ends are bit-identical;
    the trunk pose read off the free joint equals DART's world transform."""
    full = HumanoidStandUpEnv(HumanoidParams())
    lean = HumanoidStandUpEnv(HumanoidParams(info_sensors=False))
    rng = np.random.default_rng(3)
    actions = np.vstack([stand_up_actions()[:300], rng.uniform(-0.09, 0.09, (700, 3))])
    for env in (full, lean):
        env.reset()
    for a in actions:
        a_full, a_lean = full.step(a), lean.step(a)
        assert a_full[0].tobytes() == a_lean[0].tobytes()
        assert a_full[1:4] == a_lean[1:4]
        assert {k: v for k, v in a_full[4].items() if k not in ("foot_pressure", "breast_rate")} == a_lean[4]
        np.testing.assert_allclose(lean.pose()[:12], lean.body_transforms()["trunk"][:3].ravel(), atol=1e-14)
        if a_full[2] or a_full[3]:
            break
    assert "foot_pressure" not in a_lean[4] and "breast_rate" not in a_lean[4]
    assert a_full[2]  # the random actions end in a fall: contacts of every kind were seen
