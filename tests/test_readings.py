"""The humanoid's readings of Sec. 4.2 against hand-computed values: the reward of a given state
(Eq. 17 per step or as a rate, the failure term's weight), the per-step discount (gamma per step
or per second), and the returns of sitting, falling at once and the scripted stand-up."""

import math
from dataclasses import replace

import numpy as np
import pytest

from gsbfn.core import config as C
from gsbfn.run import spec as RS
from gsbfn.pipeline.humanoid_map import behaviours
from gsbfn.tasks.humanoid.behaviours import BEHAVIOURS, behaviour_actions, rollout
from gsbfn.tasks.humanoid.env import HumanoidParams, HumanoidStandUpEnv


@pytest.fixture(scope="module")
def rollouts():
    """The three behaviours once under the default reading (their trajectories do not depend on
    the reward reading: only the rewards do)."""
    p = HumanoidParams(info_sensors=False)
    return {name: rollout(name, p) for name in BEHAVIOURS}


def env_with(**kw) -> HumanoidStandUpEnv:
    return HumanoidStandUpEnv(HumanoidParams(info_sensors=False, **kw))


def test_running_term_per_step_and_as_a_rate():
    # y = 0.26 m: |0.35 - 0.26| / 0.15 = 0.6 of the gain 20.
    assert env_with().reward(0.26, 1.0, False) == pytest.approx(-12.0)
    assert env_with(reward_scale="rate").reward(0.26, 1.0, False) == pytest.approx(-12.0 * 0.01)
    assert env_with(reward_scale="rate", dt=0.02, physics_dt=0.002).reward(0.26, 1.0, False) == pytest.approx(-0.24)
    assert env_with(reward_scale="rate", reward_reading="as_printed").reward(0.26, 1.0, False) == pytest.approx(0.12)


def test_failure_term_and_its_weight():
    # A fall at t = 2.5 s: 20 |10 - 2.5| = 150, the lump sum in either reading of the running term.
    for scale in ("per_step", "rate"):
        assert env_with(reward_scale=scale).reward(0.19, 2.5, True) == pytest.approx(-150.0)
        assert env_with(reward_scale=scale, failure_weight=100.0).reward(0.19, 2.5, True) == pytest.approx(-15000.0)
    # Weight 1/dt makes a fall cost what lying at l_down (running term 20 per step) would until t_total.
    e = env_with(failure_weight=100.0)
    lying = sum(e.reward(e.params.l_down, 2.5 + k * 0.01, False) for k in range(750))
    assert e.reward(0.19, 2.5, True) == pytest.approx(lying)
    assert env_with(failure_weight=0.0).reward(0.19, 2.5, True) == 0.0
    with pytest.raises(ValueError, match="reward_scale"):
        HumanoidParams(reward_scale="per_minute")
    with pytest.raises(ValueError, match="failure_weight"):
        HumanoidParams(failure_weight=-1.0)


def test_per_step_discount_and_trace_decay():
    tc = C.resolve({})["humanoid"]
    assert RS.step_discount(tc) == 0.9
    sec = C.resolve({"humanoid": {"agent": {"gamma_per": "second", "lambda_per": "second"}}})["humanoid"]
    assert RS.step_discount(sec) == pytest.approx(0.9 ** 0.01) and RS.step_discount(sec) == pytest.approx(0.998947, abs=1e-6)
    p = RS.agent_params(sec, (0.1, 0.1, 0.1))
    assert p.gamma == pytest.approx(math.exp(0.01 * math.log(0.9))) and p.lam == pytest.approx(0.6 ** 0.01)
    # The maze's dt is one step: both units agree.
    maze = C.resolve({"maze": {"agent": {"gamma_per": "second"}}})["maze"]
    assert RS.step_discount(maze) == 0.9
    with pytest.raises(C.ConfigError, match="gamma_per"):
        C.resolve({"humanoid": {"agent": {"gamma_per": "minute"}}})


def test_behaviours_end_as_described(rollouts):
    sit, fall, stand = rollouts["sit"], rollouts["fall"], rollouts["stand"]
    assert (sit.steps, sit.fell, sit.success) == (1000, False, False)
    assert fall.fell and fall.steps <= 30  # thrown backward off the chair within 0.3 s
    assert (stand.steps, stand.fell, stand.success) == (1000, False, True)
    assert stand.max_height > 0.34 and sit.max_height < 0.27
    assert behaviour_actions("fall", HumanoidParams())[0].tolist() == [math.pi / 36, 0.0, 0.0]
    with pytest.raises(ValueError, match="allowed: sit, fall, stand"):
        behaviour_actions("crawl", HumanoidParams())


def test_returns_of_the_behaviours_by_hand(rollouts):
    """Every reward of a rollout from its breast heights, then the returns under each reading."""
    sit = rollouts["sit"]
    # Sitting: the running term of the sitting breast height, every step (it barely moves).
    y_sit = 0.35 - 0.15 * (-sit.rewards[0]) / 20.0
    assert 0.24 < y_sit < 0.27
    assert sit.undiscounted() == pytest.approx(-20 * (0.35 - y_sit) / 0.15 * 1000, rel=1e-3)
    g = 0.9
    assert sit.discounted(g) == pytest.approx(sit.rewards[0] * (1 - g**1000) / (1 - g), rel=1e-3)
    # Falling: running terms, then the failure term on the last step.
    fall = rollouts["fall"]
    t_fall = fall.steps * 0.01
    assert fall.rewards[-1] == pytest.approx(-20 * (10.0 - t_fall))
    disc = sum(0.9**k * r for k, r in enumerate(fall.rewards))
    assert fall.discounted(0.9) == pytest.approx(disc)


def test_what_each_reading_makes_optimal():
    """The returns table of the pipeline: under gamma per second with the printed per-step reward,
    falling at once earns more than standing (the reading under which learning to fall is right);
    the failure term x 1/dt or the running term as a rate make the stand-up first."""
    def best(**over):
        tc = C.resolve({"humanoid": over})["humanoid"]
        return behaviours(tc)

    per_second = best(agent={"gamma_per": "second"})
    b = per_second["behaviours"]
    assert per_second["best_discounted"] == "fall" and b["fall"]["discounted"] > b["stand"]["discounted"] > b["sit"]["discounted"]
    assert per_second["gamma_per_step"] == pytest.approx(0.9 ** 0.01)
    heavy = best(agent={"gamma_per": "second"}, env={"failure_weight": 100.0})
    assert heavy["best_discounted"] == "stand" and heavy["behaviours"]["fall"]["discounted"] < heavy["behaviours"]["sit"]["discounted"]
    rate = best(agent={"gamma_per": "second"}, env={"reward_scale": "rate"})
    r = rate["behaviours"]
    assert rate["best_discounted"] == "stand" and r["stand"]["discounted"] > r["sit"]["discounted"] > r["fall"]["discounted"]
    # The rate reading scales the running terms by dt, not the failure term.
    assert rate["sit_first_reward"] == pytest.approx(per_second["sit_first_reward"] * 0.01)
    assert r["sit"]["return"] == pytest.approx(b["sit"]["return"] * 0.01)
    assert np.isclose(rate["behaviours"]["stand"]["steps"], 1000)


def test_behaviours_verdict_in_words():
    from gsbfn.pipeline.report import behaviours_table, behaviours_verdict

    def table(sit, fall, stand, whole):
        b = {k: {"discounted": v, "return": w, "steps": 25} for k, v, w in zip(BEHAVIOURS, (sit, fall, stand), whole)}
        return {"behaviours": b, "best_discounted": max(b, key=lambda k: b[k]["discounted"]), "gamma_per_step": 0.9,
                "sit_first_reward": -12.9}

    faithful = table(-129.3, -133.6, -127.0, (-12933.0, -521.0, -1612.0))
    assert behaviours_verdict(faithful) == (
        "By the discounted return, standing up is first, 1.8% above sitting still. Over a whole trial (undiscounted), "
        "falling at once (-521) earns more than standing up (-1,612): the behaviour the paper reports is worse than "
        "the one it calls a failure.")
    falls = table(-8000.0, -512.0, -1484.0, (-12933.0, -521.0, -1612.0))
    assert behaviours_verdict(falls).startswith(
        "By the discounted return, falling at once (-512) beats standing up (-1,484): a learner of this objective "
        "has no reason to stand.")
    stands = table(-80.0, -193.0, -14.8, (-129.0, -198.0, -16.1))
    assert behaviours_verdict(stands) == "By the discounted return, standing up is first, 81.5% above sitting still."
    row = behaviours_table([("x", "y", falls)])[-1]
    assert row == "| x | y | 0.9 | -12,933 (-8,000) | -521 (-512), 25 | -1,612 (-1,484) | **fall** | fall | -12.9 |"
