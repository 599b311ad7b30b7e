"""Cost of simulating the humanoid stand-up task: µs per 10 ms control step.

Two numbers per configuration, both over the scripted stand-up motion (so the robot moves,
makes and breaks contacts, and then stands):

* bare DART: only the ``world.step()`` calls of one control step (commands set once per step);
* env.step: the whole ``HumanoidStandUpEnv.step`` (clipping, commands, physics, observation,
  contacts, foot pressures, reward, info).

Run: ``PYTHONPATH=src python benchmarks/bench_dart.py [--episodes N] [--detectors fcl,ode]``.
Not a test; numbers depend on the machine and its load (the best of N episodes is printed).
"""

from __future__ import annotations

import argparse
import itertools
import time

from gsbfn.tasks.humanoid.env import HumanoidParams, HumanoidStandUpEnv, _command, stand_up_actions


def bare_dart_us(params: HumanoidParams) -> float:
    """µs per control step spent in world.step() alone, commanding the scripted motion."""
    env = HumanoidStandUpEnv(params)
    actions = stand_up_actions(params)
    scale = 1.0 / params.dt if params.u_max_per == "control_step" else 1.0
    n_sub = int(round(params.dt / params.physics_dt))
    world, robot, cmd, idx = env._world, env._robot, env._cmd, env._cmd_idx
    total = 0.0
    for a in actions:
        _command(a, params.u_max, scale, idx, cmd)
        robot.setCommands(cmd)
        t0 = time.perf_counter()
        for _ in range(n_sub):
            world.step(False)
        total += time.perf_counter() - t0
    return total / len(actions) * 1e6


def env_step_us(params: HumanoidParams) -> tuple[float, bool]:
    """µs per env.step over one scripted episode, and whether it ended in success."""
    env = HumanoidStandUpEnv(params)
    actions = stand_up_actions(params)
    env.reset()
    info: dict = {}
    t0 = time.perf_counter()
    n = 0
    for a in actions:
        _, _, terminated, truncated, info = env.step(a)
        n += 1
        if terminated or truncated:
            break
    return (time.perf_counter() - t0) / n * 1e6, bool(info.get("success"))


def reset_ms(params: HumanoidParams, n: int = 20) -> float:
    env = HumanoidStandUpEnv(params)
    t0 = time.perf_counter()
    for _ in range(n):
        env.reset()
    return (time.perf_counter() - t0) / n * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=2, help="episodes per number (best is kept)")
    ap.add_argument("--detectors", default="fcl,ode,dart,bullet")
    ap.add_argument("--actuations", default="servo,velocity")
    ap.add_argument("--physics-dts", default="0.001,0.002")
    args = ap.parse_args()
    print(f"{'actuation':9} {'physics':>7} {'detector':8} {'bare DART':>10} {'env.step':>9} "
          f"{'reset':>8}  scripted stand-up")
    for act, pdt, det in itertools.product(
        args.actuations.split(","),
        [float(x) for x in args.physics_dts.split(",")],
        args.detectors.split(","),
    ):
        p = HumanoidParams(actuation=act, physics_dt=pdt, collision_detector=det)
        bare = min(bare_dart_us(p) for _ in range(args.episodes))
        runs = [env_step_us(p) for _ in range(args.episodes)]
        step = min(r[0] for r in runs)
        ok = all(r[1] for r in runs)
        print(f"{act:9} {pdt * 1e3:5.0f}ms {det:8} {bare:8.0f}us {step:7.0f}us "
              f"{reset_ms(p):6.1f}ms  {'stands' if ok else 'FAILS'}", flush=True)


if __name__ == "__main__":
    main()
