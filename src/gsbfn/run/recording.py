"""Rerun recording of a run's allocation history (`rerun DIR/recording.rrd` replays it).

Common to every task:
  events                          a text line per allocation / elimination
  counts/actor, counts/critic     units per network, per trial
  trial/return, trial/steps       per trial
Maze:
  maze/walls, maze/start, maze/goal      static scene
  maze/actor/units, maze/critic/units    basis centres, logged anew after each trial in which
                                         that network allocated or eliminated a unit (at the
                                         step of its last event; each event has its text line)
  maze/path, maze/greedy_path            the agent's path in recorded trials / after training
Humanoid:
  world/scene/{ground,chair}      static boxes
  world/robot/{body}              each body's transform per recorded frame, its boxes static
  units/actor, units/critic       basis centres projected to (theta_W, theta_K, theta_A), logged
                                  as the maze's
  motion/height/{trial,greedy}, motion/reward/{trial,greedy}   per step of recorded trials
  motion/height/final_per_trial
A Gymnasium env (`gsbfn train --env ID`):
  units/actor, units/critic       basis centres projected to the state's first three entries
                                  (two for a 2-D state), logged as the maze's
  path/trial, path/greedy         the state path of recorded episodes / of the first evaluation
                                  episode, in the same projection
Timelines: `trial` (1, 2, ...) and `step` (global control step, continuing over trials).
The log_time timeline is off and chunks are cut by size (and at a flush every FLUSH_EVERY
trials, which bounds the memory waiting for the encoder), so the same run gives the same data
(`rerun rrd compare` agrees; the bytes differ only in the row ids, which embed the wall clock).
"""

from __future__ import annotations

from datetime import timedelta
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

FLUSH_EVERY = 100  # trials (every 10: a maze recording 4x the size)
NET_COLORS = {"actor": (230, 120, 30), "critic": (40, 110, 220)}
SUCCESS_COLOR, FAIL_COLOR = (20, 160, 60), (120, 120, 120)


class Recorder:
    """Streams one run's history into an .rrd file; subclasses draw the task's scene."""

    def __init__(self, task: str, method: str, seed: int, env, path: Path):
        self.path = Path(path)
        self.tmp = self.path.with_name(self.path.name + ".tmp")
        # Chunks are cut by size only (not every 200 ms), so the same run gives the same chunks.
        batching = rr.ChunkBatcherConfig(flush_tick=timedelta(days=365), flush_num_bytes=1 << 20)
        self.rec = rr.RecordingStream("gsbfn", recording_id=f"{task}-{method}-seed{seed}", send_properties=False,
                                      batcher_config=batching)
        self.rec.set_log_time_enabled(False)
        self.rec.save(self.tmp, default_blueprint=self.blueprint())
        self.scene(env)

    # ---------------------------------------------------------------- task-specific parts
    def blueprint(self) -> rrb.Blueprint:
        raise NotImplementedError

    def scene(self, env):
        raise NotImplementedError

    def units(self, name: str, centres: np.ndarray):
        raise NotImplementedError

    def motion(self, row: dict, path: np.ndarray, step: int, stride: int, greedy: bool = False, rewards=None):
        raise NotImplementedError

    def side_panels(self) -> list:
        return [rrb.TimeSeriesView(origin="counts", name="Basis functions per network"),
                rrb.Horizontal(rrb.TimeSeriesView(origin="trial/return", name="Return per trial"),
                               rrb.TimeSeriesView(origin="trial/steps", name="Steps per trial")),
                rrb.TextLogView(origin="events", name="Allocation / elimination events")]

    # ---------------------------------------------------------------- history
    def _at(self, trial: int, step: int):
        self.rec.set_time("trial", sequence=trial)
        self.rec.set_time("step", sequence=step)

    def events(self, events, trial: int, step: int, live: dict) -> set:
        """One step's allocations / eliminations: a text line each at that step; `live` (network
        -> {unit id: centre}) is updated. Returns the networks that changed."""
        self._at(trial, step)
        changed = set()
        for net, kind, uid, centre, detail in events:
            where = ", ".join(f"{v:.3f}" for v in centre)
            level = rr.TextLogLevel.INFO if kind == "allocate" else rr.TextLogLevel.WARN
            self.rec.log("events", rr.TextLog(f"{net}: {kind} unit {uid} at ({where}); {detail}", level=level))
            if kind == "allocate":
                live[net][uid] = centre
            else:
                del live[net][uid]
            changed.add(net)
        return changed

    def live_units(self, trial: int, step: int, live: dict, changed: set):
        """The changed networks' live centres, logged anew at (trial, step)."""
        self._at(trial, step)
        for name in sorted(changed):
            units = live[name]
            self.units(name, np.array(list(units.values())) if units else np.zeros((0, self.dim)))

    def trial(self, row: dict, step: int, motion: np.ndarray | None = None, reason: str | None = None,
              stride: int = 1, rewards: np.ndarray | None = None):
        """A finished trial that started at global step `step`: its scalars, and its motion if
        it is one of the recorded trials."""
        self._at(row["trial"], step + row["steps"])
        for key in ("n_actor", "n_critic"):
            self.rec.log(f"counts/{key[2:]}", rr.Scalars([row[key]]))
        self.rec.log("trial/return", rr.Scalars([row["return"]]))
        self.rec.log("trial/steps", rr.Scalars([row["steps"]]))
        if motion is not None:
            self.rec.log("events", rr.TextLog(f"trial {row['trial']} recorded ({reason}): "
                                              f"{'success' if row['success'] else 'no success'}, {row['steps']} steps"))
            self.motion(row, motion, step, stride, rewards=rewards)

    def evaluation(self, path: np.ndarray, success: bool, n_steps: int, step: int, stride: int = 1, rewards=None):
        """The noise-free policy after training (`path`: every stride-th pose)."""
        self.rec.set_time("step", sequence=step)
        self.rec.log("events", rr.TextLog(f"greedy rollout after training: {'success' if success else 'failed'} "
                                          f"in {n_steps} steps"))
        self.motion({"success": success, "steps": n_steps}, path, step, stride, greedy=True, rewards=rewards)

    def flush(self):
        """Wait until what was logged is written (bounds what waits in memory for the encoder)."""
        self.rec.flush()

    def close(self):
        """Flush and move the finished file into place (a killed run leaves only *.tmp)."""
        self.flush()
        self.rec.disconnect()
        self.tmp.replace(self.path)


class MazeRecorder(Recorder):
    """Rerun's 2-D views draw y downwards: the maze is logged with y negated, so that it
    appears as in Fig. 3 (G above S). Event texts give the true coordinates."""

    FLIP = np.array([1.0, -1.0], dtype=np.float32)

    def blueprint(self):
        return rrb.Blueprint(
            rrb.Horizontal(rrb.Spatial2DView(origin="maze", name="Maze: basis centres and paths"),
                           rrb.Vertical(*self.side_panels()), column_shares=[3, 2]),
            collapse_panels=True)

    def scene(self, env):
        from ..tasks.maze import all_walls

        p = env.params
        walls = all_walls(p).reshape(-1, 2, 2).astype(np.float32) * self.FLIP
        self.rec.log("maze/walls", rr.LineStrips2D(walls, colors=(160, 160, 160), radii=0.03), static=True)
        self.rec.log("maze/start", rr.Points2D([np.array(p.start) * self.FLIP], radii=0.12, colors=SUCCESS_COLOR,
                                               labels="S"), static=True)
        self.rec.log("maze/goal", rr.Points2D([np.array(p.goal) * self.FLIP], radii=p.goal_radius,
                                              colors=(220, 40, 40, 90), labels="G"), static=True)

    def units(self, name, centres):
        # The actor's points are drawn larger, so that both networks show where they coincide.
        self.rec.log(f"maze/{name}/units", rr.Points2D(centres.astype(np.float32) * self.FLIP,
                                                       radii=0.07 if name == "actor" else 0.035,
                                                       colors=NET_COLORS[name],
                                                       draw_order=10.0 if name == "actor" else 11.0))

    def motion(self, row, path, step, stride, greedy=False, rewards=None):
        color = SUCCESS_COLOR if row["success"] else (FAIL_COLOR if not greedy else (200, 0, 200))
        self.rec.log("maze/greedy_path" if greedy else "maze/path",
                     rr.LineStrips2D([path.astype(np.float32) * self.FLIP], colors=color,
                                     radii=0.035 if greedy else 0.02, draw_order=20.0))


class HumanoidRecorder(Recorder):
    def blueprint(self):
        return rrb.Blueprint(
            rrb.Horizontal(
                rrb.Vertical(
                    rrb.Spatial3DView(origin="world", name="Robot (recorded trials)",
                                      eye_controls=rrb.EyeControls3D(position=(0.35, -1.1, 0.45),
                                                                     look_target=(0.05, 0.0, 0.2), eye_up=(0, 0, 1))),
                    rrb.Spatial3DView(origin="units", name="Basis centres in (θ_W, θ_K, θ_A) [rad]")),
                rrb.Vertical(*self.side_panels(),
                             rrb.Horizontal(rrb.TimeSeriesView(origin="motion/height", name="Breast height [m]"),
                                            rrb.TimeSeriesView(origin="motion/reward", name="Reward r(t)"))),
                column_shares=[3, 2]),
            collapse_panels=True)

    def scene(self, env):
        from ..tasks.humanoid.env import HumanoidStandUpEnv

        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for name, shapes in HumanoidStandUpEnv.scene_shapes().items():
            self._boxes(f"world/scene/{name}", shapes, (200, 185, 150))
        self.bodies = sorted(HumanoidStandUpEnv.body_shapes())
        for name, shapes in HumanoidStandUpEnv.body_shapes().items():
            color = (140, 155, 176) if name == "trunk" else ((77, 107, 138) if name.startswith("l") else (181, 199, 217))
            self._boxes(f"world/robot/{name}", shapes, color)
        self.rec.log("units", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    def _boxes(self, entity, shapes, color):
        centres = [s["transform"][:3, 3] for s in shapes]
        half = [np.asarray(s["size"]) / 2 for s in shapes]
        self.rec.log(entity, rr.Boxes3D(centers=centres, half_sizes=half, colors=color, fill_mode="solid"),
                     static=True)

    def units(self, name, centres):
        self.rec.log(f"units/{name}", rr.Points3D(centres[:, [0, 2, 4]].astype(np.float32), radii=0.02,
                                                  colors=NET_COLORS[name]))

    def trial(self, row, step, motion=None, reason=None, stride=1, rewards=None):
        super().trial(row, step, motion, reason, stride, rewards)
        self.rec.log("motion/height/final_per_trial", rr.Scalars([row["final_height"]]))

    def motion(self, row, path, step, stride, greedy=False, rewards=None):
        from ..tasks.humanoid.env import transforms_from_pose
        from ..tasks.humanoid.model import breast_point

        poses = [transforms_from_pose(np.asarray(p, dtype=np.float64)) for p in path]  # every stride-th step
        steps = rr.TimeColumn("step", sequence=step + stride * np.arange(len(path)))
        for body in self.bodies:
            mats = np.stack([p[body] for p in poses])
            self.rec.send_columns(f"world/robot/{body}", indexes=[steps],
                                  columns=rr.Transform3D.columns(translation=mats[:, :3, 3], mat3x3=mats[:, :3, :3]))
        breast = np.append(breast_point(), 1.0)
        heights = np.array([(p["trunk"] @ breast)[2] for p in poses])
        kind = "greedy" if greedy else "trial"
        self.rec.send_columns(f"motion/height/{kind}", indexes=[steps], columns=rr.Scalars.columns(scalars=heights))
        if rewards is not None and len(rewards):
            # r(t) belongs to the step that ends at frame t + 1
            self.rec.send_columns(f"motion/reward/{kind}", indexes=[rr.TimeColumn("step", sequence=step + 1 + np.arange(len(rewards)))],
                                  columns=rr.Scalars.columns(scalars=rewards))


class GymRecorder(Recorder):
    """A Gymnasium env's run: the units and the recorded state paths in the state's first three
    entries (Points2D and LineStrips2D for a 2-D state)."""

    def blueprint(self):
        view = rrb.Spatial2DView if self.dim <= 2 else rrb.Spatial3DView
        axes = ", ".join(f"s{i}" for i in range(min(3, self.dim)))
        return rrb.Blueprint(
            rrb.Horizontal(view(origin="state", name=f"{self.env_id}: basis centres and paths in ({axes})"),
                           rrb.Vertical(*self.side_panels()), column_shares=[3, 2]),
            collapse_panels=True)

    def __init__(self, task, method, seed, env, path):
        self.dim = env.observation_space.shape[0]
        self.env_id = env.env_id
        super().__init__(self.env_id, method, seed, env, path)

    def scene(self, env):
        if self.dim > 2:
            self.rec.log("state", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    def _xyz(self, points: np.ndarray) -> np.ndarray:
        """The first three entries (two of a state of at most two; a 1-D state on the line y = 0)."""
        pts = np.asarray(points, dtype=np.float32).reshape(len(points), self.dim)[:, : min(3, self.dim)]
        return np.pad(pts, ((0, 0), (0, max(0, 2 - pts.shape[1]))))

    def units(self, name, centres):
        pts = self._xyz(centres)
        kind = rr.Points2D if self.dim <= 2 else rr.Points3D
        self.rec.log(f"state/{name}/units", kind(pts, radii=0.03 if name == "actor" else 0.015, colors=NET_COLORS[name]))

    def motion(self, row, path, step, stride, greedy=False, rewards=None):
        color = (200, 0, 200) if greedy else FAIL_COLOR
        strips = rr.LineStrips2D if self.dim <= 2 else rr.LineStrips3D
        self.rec.log("state/path/greedy" if greedy else "state/path/trial",
                     strips([self._xyz(path)], colors=color, radii=0.01))


def write_recording(task: str, method: str, seed: int, env, rows, events, motions, greedy, stride: int, path: Path):
    """The whole recording of a finished run from its history (train.History): the trial rows,
    the events (trial, global step, network, kind, unit id, centre, detail), the kept motions
    (trial -> (reason, every stride-th pose, rewards)) and the greedy rollout (None: there is none,
    as for the Python API's model, whose evaluation would draw from the env it learns on). Written
    at the end, so that a resumed run records exactly what an uninterrupted one does."""
    rec = {"maze": MazeRecorder, "humanoid": HumanoidRecorder, "gym": GymRecorder}[task](task, method, seed, env, path)
    rec.dim = env.observation_space.shape[0]
    live = {"actor": {}, "critic": {}}
    i = 0
    step0 = 0
    for row in rows:
        changed, last_step = set(), None
        while i < len(events) and events[i][0] == row["trial"]:
            j = i
            while j < len(events) and events[j][:2] == events[i][:2]:
                j += 1
            last_step = events[i][1]
            changed |= rec.events([e[2:] for e in events[i:j]], row["trial"], last_step, live)
            i = j
        if changed:  # once per trial: logged at every event step, a 3000-trial humanoid run
            rec.live_units(row["trial"], last_step, live, changed)  # held ~40 M points
        if row["trial"] % FLUSH_EVERY == 0:
            rec.flush()
        motion = motions.get(row["trial"])
        if motion is None:
            rec.trial(row, step0)
        else:
            reason, frames, rewards = motion
            rec.trial(row, step0, motion=frames, reason=reason, stride=stride, rewards=rewards)
        step0 += row["steps"]
    if greedy is not None:
        rec.evaluation(greedy.path[::stride], greedy.success, greedy.steps, step0, stride=stride,
                       rewards=greedy.rewards)
    rec.close()
