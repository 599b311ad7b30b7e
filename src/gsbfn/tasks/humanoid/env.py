"""Gymnasium environment: the HOAP-1-like humanoid stands up from a chair (paper Sec. 4.2)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import dartpy as dart
import gymnasium as gym
import numpy as np
from numba import njit

from . import model

_ACT = dart.dynamics.ActuatorType
_DETECTORS = {
    "fcl": dart.collision.FCLCollisionDetector,
    "dart": dart.collision.DARTCollisionDetector,
    "bullet": dart.collision.BulletCollisionDetector,
    "ode": dart.collision.OdeCollisionDetector,
}
# The three driven joint pairs, in action order (Eq. 16): waist (hip pitch), knee, ankle pitch.
_DRIVEN = ("hip_pitch", "knee", "ankle_pitch")
_GROUND, _CHAIR = -1, -2  # codes of the static bodies in contact bookkeeping


@dataclass(frozen=True)
class HumanoidParams:
    """Physical and task parameters of :class:`HumanoidStandUpEnv` (SI units, angles in rad)."""

    dt: float = 0.01
    """Control step Δt [s]: one action per step (paper Sec. 4.2, Δt = 0.01 s)."""

    physics_dt: float = 0.002
    """DART integration step [s]; must divide ``dt``. 2 ms is stable here (sitting drifts < 1e-6
    m in 10 s; random actions give no blow-up, contact penetration <= 2 mm vs 0.5 mm at 1 ms)
    and costs ~40 % less than 1 ms (benchmarks/bench_dart.py); the scripted stand-up succeeds
    with both."""

    t_total: float = 10.0
    """Trial length [s] (paper: t_total = 10 s); reaching it truncates the episode."""

    l_stand: float = 0.35
    """Breast height in the upright posture [m] (paper: 35 cm); the model puts the breast point
    exactly there when all joints are 0."""

    l_down: float = 0.20
    """Breast height of a fallen posture [m] (paper: 20 cm); below it the trial has failed."""

    u_max: float = math.pi / 36
    """Action bound u_max (paper: π/36 rad): each action entry is clipped to [-u_max, u_max]."""

    u_max_per: str = "control_step"
    """Unit of an action entry. "control_step" (default): rad per control step, so the commanded
    joint velocity is u/dt and at most u_max/dt = 8.73 rad/s (the paper writes u_max in [rad];
    at π/36 rad/s the knee could not open its 90° within the 10 s trial). "second": rad/s."""

    reward_reading: str = "penalty"
    """How to read Eq. (17), printed with two non-negative absolute values although one term is
    a penalty. "penalty" (default): r = -20|(l_stand - y)/(l_stand - l_down)| during the trial
    and r = -20|t_total - t| on the failing step. "as_printed": the same terms with + signs."""

    reward_gain: float = 20.0
    """The factor 20 of Eq. (17)."""

    reward_scale: str = "per_step"
    """What the running term of Eq. (17) is per. "per_step" (default, as printed): the term is
    the reward of one control step, so sitting (y = 0.26 m) costs 12 per 0.01 s step, 1,200 per
    second. "rate": the term is a rate per second, and one step of Δt earns it times Δt (the
    discretization of a continuous-time reward, Doya 2000). The failure term is a lump sum in
    both readings."""

    failure_weight: float = 1.0
    """Factor on the failure term of Eq. (17) (1: as printed). 20 |t_total - t| is what lying at
    l_down (a running term of 20) for the rest of the trial earns when the running term is a
    rate per second; when it is per step, the same equivalence needs a factor 1/Δt = 100."""

    torque_limits: tuple[float, float, float] = (model.HOAP1.servo_torque,) * 3
    """Peak torque [N m] of the hip-pitch, knee and ankle-pitch servos (see
    ``model.Hoap1Figures.servo_torque`` for the reasoning: a ~3 N m small-robot servo covers the
    ~2.3 N m static knee load of a deep squat). Only the "servo" actuation honours it."""

    actuation: str = "servo"
    """DART actuation of the six driven joints. "servo" (default): DART SERVO, a velocity-
    tracking constraint whose impulse is bounded by ``torque_limits`` — it reaches the commanded
    velocity only if that takes no more torque. "velocity": DART VELOCITY, which imposes the
    commanded velocity with whatever torque it takes (unlimited; kept for comparison only)."""

    collision_detector: str = "fcl"
    """DART collision detector: "fcl", "dart", "bullet" or "ode"."""

    info_sensors: bool = True
    """Put the sole pressures and the gyro (``foot_pressure``, ``breast_rate``) into every
    step's ``info``. Nothing the learner sees depends on them; training turns them off, which
    saves the foot transforms and the per-contact force arithmetic (~25 µs per control step)."""

    success_tol: float = 0.02
    """Success needs |y - l_stand| <= success_tol [m] at t_total (plus: not fallen, both feet
    on the ground)."""

    sitting_pose: tuple[tuple[str, float], ...] = field(
        default=tuple(sorted(model.SITTING_POSE.items()))
    )
    """Initial joint angles (name, rad); joints not listed start at 0. The driven joints start
    here; every other joint is LOCKED at its value for the whole trial."""

    def __post_init__(self) -> None:
        n = self.dt / self.physics_dt
        if abs(n - round(n)) > 1e-9 or round(n) < 1:
            raise ValueError("physics_dt must divide dt")
        if self.u_max_per not in ("control_step", "second"):
            raise ValueError(f"unknown u_max_per {self.u_max_per!r}")
        if self.reward_reading not in ("penalty", "as_printed"):
            raise ValueError(f"unknown reward_reading {self.reward_reading!r}")
        if self.reward_scale not in ("per_step", "rate"):
            raise ValueError(f"unknown reward_scale {self.reward_scale!r}")
        if not self.failure_weight >= 0.0:
            raise ValueError(f"failure_weight must be >= 0, got {self.failure_weight!r}")
        if self.actuation not in ("servo", "velocity"):
            raise ValueError(f"unknown actuation {self.actuation!r}")
        if self.collision_detector not in _DETECTORS:
            raise ValueError(f"unknown collision_detector {self.collision_detector!r}")


class HumanoidStandUpEnv(gym.Env):
    """A 20-DOF HOAP-1-like humanoid learns to stand up from a chair (Iida et al., Sec. 4.2).

    ## Description

    The robot (48 cm, 6 kg, 20 DOF; :mod:`gsbfn.tasks.humanoid.model`) sits on a backless box
    stool with its thighs horizontal and its feet flat on the floor. It drives its hip-pitch
    ("waist"), knee and ankle-pitch joints, left and right together; every other joint (hip yaw
    and roll, ankle roll, arms) is locked at its sitting angle. It must rise to the upright
    posture and stay up, without falling, until t_total. Physics: DART, ``physics_dt`` steps per
    control step, gravity 9.81 m/s², no self-collision.

    Actuation: the six driven joints use DART SERVO motors, a velocity constraint whose
    impulse is bounded by ``torque_limits`` (3 N m each). A servo CAN exert up to its limit in
    either direction to reach the commanded velocity; it CANNOT exceed it: under a heavier load
    the joint lags, stalls or is back-driven (measured: a 0.98 N m pendulum load falls against a
    0.5 N m servo and is held by a 2 N m one; seated knees stall at 0.1 N m and lag at 3 N m,
    tests/test_humanoid_env.py). DART VELOCITY actuation (``actuation="velocity"``) imposes the
    commanded velocity with unbounded torque. The held joints are DART LOCKED: ideal, unbounded
    holding torque. Joint position limits are enforced as constraints. Feasibility: the open-
    loop :func:`stand_up_actions` stands the robot up within 1.9 s and it stays up to t_total.

    ## Action Space

    ``Box(-u_max, u_max, (3,), float64)``, Eq. (16): u = (θ̇_W, θ̇_K, θ̇_A), the commanded
    velocities of hip pitch, knee and ankle pitch, in rad per control step by default
    (``u_max_per``), so the servo command is u/dt rad/s. Applied identically to both legs.
    Out-of-range actions are clipped.

    ## Observation Space

    ``Box(-inf, inf, (8,), float64)``, Eq. (15): s = (θ_W, θ̇_W, θ_K, θ̇_K, θ_A, θ̇_A, θ_P, θ̇_P).
    Joint entries are the mean of the left and right joints (they receive the same command).

    | Index | Symbol | Meaning                                             | Unit  | Sitting |
    |-------|--------|-----------------------------------------------------|-------|---------|
    | 0     | θ_W    | hip pitch; negative = thigh forward of trunk        | rad   | -π/2    |
    | 1     | θ̇_W    | hip pitch rate                                      | rad/s | 0       |
    | 2     | θ_K    | knee; positive = shank bent backward                | rad   | π/2     |
    | 3     | θ̇_K    | knee rate                                           | rad/s | 0       |
    | 4     | θ_A    | ankle pitch; negative = shank tilted forward        | rad   | 0       |
    | 5     | θ̇_A    | ankle pitch rate                                    | rad/s | 0       |
    | 6     | θ_P    | trunk pitch in the world; positive = leaning forward | rad   | 0       |
    | 7     | θ̇_P    | trunk pitch rate (world y angular velocity)         | rad/s | 0       |

    ## Rewards

    Eq. (17), y = breast height, with the default ``reward_reading="penalty"``::

        r = -20 |(l_stand - y) / (l_stand - l_down)| (x dt)   on every step that does not fail
        r = -20 w_f |t_total - t|                             on the step that fails (fall)

    ``"as_printed"`` uses the same terms with positive signs, as printed in the paper. The
    factor dt applies with ``reward_scale="rate"`` (the running term read as a rate per
    second); w_f is ``failure_weight`` (1 as printed).

    ## Starting State

    Always the same sitting pose (``sitting_pose``): hips -90°, knees 90°, ankles 0, trunk
    upright, arms 45° forward, at rest; a fresh DART world is built on every reset, so equal
    actions give bit-identical trajectories. ``seed`` only seeds ``self.np_random`` (unused).

    ## Episode End

    * Terminated (failure, "fell"): a body other than the feet touches the floor, or the breast
      height y falls below l_down. Contacts are checked at the end of each control step.
    * Truncated: t reaches t_total without a fall. ``info["success"]`` is then True if the robot
      stands: |y - l_stand| <= success_tol and both feet touch the floor.

    ``info`` holds: ``y`` breast height [m], ``t`` time [s], ``fell``, ``success``, ``standing``
    (the success test evaluated now), ``foot_pressure`` (2, 4) normal force [N] on the sole
    corners (rows left, right foot; columns toe-left, toe-right, heel-left, heel-right: each
    contact's force split bilinearly by where it acts on the sole, like HOAP-1's 4 sensors per
    sole), ``breast_rate`` (3,) trunk angular velocity in the trunk frame [rad/s] (the gyro).

    ## Arguments

    ``HumanoidStandUpEnv(params=HumanoidParams(), render_mode=None)``; ``render_mode`` may be
    ``"rgb_array"`` (a matplotlib side view). See :class:`HumanoidParams` for every parameter.
    For drawing and recording, :meth:`body_transforms` gives each shaped body's 4x4 world pose
    and :meth:`body_shapes` / :meth:`scene_shapes` the boxes to draw, as plain numpy arrays.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(self, params: HumanoidParams | None = None, render_mode: str | None = None):
        self.params = p = params if params is not None else HumanoidParams()
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"unsupported render_mode {render_mode!r}")
        self.render_mode = render_mode
        self.action_space = gym.spaces.Box(-p.u_max, p.u_max, (3,), np.float64)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (8,), np.float64)
        self._n_sub = int(round(p.dt / p.physics_dt))
        self._n_steps = int(round(p.t_total / p.dt))
        self.max_episode_steps = self._n_steps  # the trial's time limit, in control steps
        self._vel_scale = 1.0 / p.dt if p.u_max_per == "control_step" else 1.0
        self._breast = model.breast_point()
        f = model.HOAP1
        self._sole_x0 = -f.foot_heel  # heel edge, foot frame
        self._sole_len = f.foot_length
        self._sole_y0 = -f.foot_width / 2
        self._sole_wid = f.foot_width
        self._world: Any = None
        self._make_skeletons()
        self.reset()

    # ------------------------------------------------------------------ world construction

    def _make_skeletons(self) -> None:
        """The floor, the chair and the robot in its sitting pose with its actuators set up:
        made once, cloned into each fresh world (a clone costs a quarter of parsing the URDF)."""
        p = self.params
        self._statics = [_static_box(name, box) for name, box in model.scene_boxes().items()]
        robot = dart.utils.DartLoader().parseSkeleton(str(model.URDF_PATH))
        dof_names = [robot.getDof(i).getName() for i in range(robot.getNumDofs())]
        q = np.zeros(robot.getNumDofs())
        for name, angle in p.sitting_pose:
            q[dof_names.index(name)] = angle
        q[5] = model.HOAP1.sitting_hip_height  # free joint: rotation (3) then translation (3)
        robot.setPositions(q)

        driven = {f"{s}_{j}" for j in _DRIVEN for s in "lr"}
        act = _ACT.SERVO if p.actuation == "servo" else _ACT.VELOCITY
        limit = dict(zip(_DRIVEN, p.torque_limits))
        for joint in robot.getJoints():
            name = joint.getName()
            if name == "rootJoint":
                continue
            joint.setLimitEnforcement(True)
            if name in driven:
                joint.setActuatorType(act)
                tau = limit[name[2:]]
                joint.setForceLowerLimit(0, -tau)
                joint.setForceUpperLimit(0, tau)
            else:
                joint.setActuatorType(_ACT.LOCKED)
        self._template = robot
        idx = {n: i for i, n in enumerate(dof_names)}
        # Command slots in action order, each joint pair left then right.
        self._cmd_idx = np.array([idx[f"{s}_{j}"] for j in _DRIVEN for s in "lr"])
        self._obs_l = np.array([idx[f"l_{j}"] for j in _DRIVEN])
        self._obs_r = np.array([idx[f"r_{j}"] for j in _DRIVEN])
        self._joint_idx = np.array([idx[n] for n in model.JOINT_NAMES])  # for pose()
        self._cmd = np.zeros(robot.getNumDofs())
        assert robot.getRootBodyNode().getName() == "trunk"  # _observe reads it off the free joint
        self._trunk_pose = np.zeros((3, 4))  # its world pose, written by _observe

    def _build_world(self) -> None:
        """A fresh world with clones of the skeletons (FACTS: world.reset() + setPositions is
        not bit-identical; a fresh world of clones is, and equals one of freshly parsed ones)."""
        p = self.params
        world = dart.simulation.World()
        world.setTimeStep(p.physics_dt)
        world.setGravity([0.0, 0.0, -9.81])
        world.setCollisionDetector(_DETECTORS[p.collision_detector]())
        opts = world.getDeactivationOptions()  # resting bodies would fall asleep and ignore
        opts.mEnabled = False  # commands; the seated robot rests at first
        world.setDeactivationOptions(opts)
        for skel in self._statics:
            world.addSkeleton(skel.clone())
        robot = self._template.clone()
        world.addSkeleton(robot)

        # Handles the step loop uses, fetched once per world.
        self._world, self._robot = world, robot
        self._trunk = robot.getBodyNode("trunk")
        self._object_code: dict[Any, int] = {}  # see _contacts
        self._feet = [robot.getBodyNode(n) for n in model.FEET]
        self._shaped = [(n, robot.getBodyNode(n)) for n in model.SHAPED_LINKS]
        # Shape -> contact code: body index (feet are 0 and 1), or a static body. Keyed by the
        # shape objects themselves: pybind11 hands back the same Python object for a shape while
        # one is alive (these keys keep them alive), so a contact's body costs one dict lookup,
        # not a name string (measured: ~5 µs per contact by name, ~1 µs by shape).
        self._shape_code: dict[Any, int] = {}
        for skel, code in ((world.getSkeleton(0), _GROUND), (world.getSkeleton(1), _CHAIR)):
            self._shape_code[skel.getBodyNode(0).getShapeNode(0).getShape()] = code
        order = list(model.FEET) + [n for n in model.SHAPED_LINKS if n not in model.FEET]
        for code, name in enumerate(order):
            for sn in robot.getBodyNode(name).getShapeNodes():
                self._shape_code[sn.getShape()] = code

    # ------------------------------------------------------------------ gymnasium API

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._world = None  # drop the old world before building the next
        self._build_world()
        self._k = 0
        self._fell = False
        self._sense()
        return self._obs.copy(), self._info(success=False)

    def step(self, action):
        p = self.params
        _command(np.asarray(action, dtype=np.float64), p.u_max, self._vel_scale, self._cmd_idx, self._cmd)
        self._robot.setCommands(self._cmd)
        world = self._world
        for _ in range(self._n_sub):
            world.step(False)  # False: keep the commands (step() would zero them after one step)
        self._k += 1
        t = self._k * p.dt
        self._sense()
        fell = self.is_fall(self._y, self._ground_touch)
        self._fell = fell
        truncated = (not fell) and self._k >= self._n_steps
        reward = self.reward(self._y, t, fell)
        info = self._info(success=truncated and self._standing())
        return self._obs.copy(), reward, fell, truncated, info

    def reward(self, y: float, t: float, fell: bool) -> float:
        """Eq. (17) for breast height ``y`` [m] at time ``t`` [s], under the configured reading
        (sign: ``reward_reading``; running term per step or per second: ``reward_scale``;
        weight of the failure term: ``failure_weight``)."""
        p = self.params
        if fell:
            r = p.failure_weight * p.reward_gain * abs(p.t_total - t)  # Eq. (17), on failure
        else:
            r = p.reward_gain * abs((p.l_stand - y) / (p.l_stand - p.l_down))  # Eq. (17), trial
            if p.reward_scale == "rate":
                r *= p.dt  # a rate per second, earned for one step of dt
        return -r if p.reward_reading == "penalty" else r

    def is_fall(self, y: float, body_on_floor: bool) -> bool:
        """The failure test: a body other than the feet touches the floor, or y < l_down."""
        return body_on_floor or y < self.params.l_down

    def is_standing(self, y: float, fell: bool, feet_on_floor: tuple[bool, bool]) -> bool:
        """The success test (applied at t_total): not fallen, |y - l_stand| <= success_tol,
        both feet on the floor."""
        p = self.params
        return not fell and abs(y - p.l_stand) <= p.success_tol and all(feet_on_floor)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from . import render

        return render.rgb_array(self.body_transforms(), view="side")

    def close(self) -> None:
        self._world = None
        self._robot = None

    # ------------------------------------------------------------------ sensing

    def _sense(self) -> None:
        """Read the state after a control step into ``_obs``, ``_y``, contacts and pressures."""
        robot = self._robot
        self._q = q = robot.getPositions()
        dq = robot.getVelocities()
        obs = np.empty(8)
        self._y = _observe(q, dq, self._obs_l, self._obs_r, self._breast, obs, self._trunk_pose)
        self._obs = obs
        if not self.params.info_sensors:
            self._contacts_only()
            return
        self._breast_rate = dq[:3].copy()  # the free joint's angular velocity is in the trunk frame
        pressure = [[0.0] * 4, [0.0] * 4]
        foot_on_ground = [False, False]
        ground_touch = False
        feet = None
        for c, body, other in self._contacts():
            if body < 0:
                continue  # floor against chair
            if body >= 2:  # not a foot
                ground_touch |= other == _GROUND
                continue
            if other == _GROUND:
                foot_on_ground[body] = True
            if feet is None:  # foot poses as nested lists: float math beats tiny numpy ops
                feet = [f.getWorldTransform().matrix().tolist() for f in self._feet]
            (r0, r1, r2) = feet[body][:3]
            px, py, pz = c.point.tolist()
            dx, dy, dz = px - r0[3], py - r1[3], pz - r2[3]
            lx = r0[0] * dx + r1[0] * dy + r2[0] * dz  # contact point in the foot frame
            ly = r0[1] * dx + r1[1] * dy + r2[1] * dz
            fx, fy, fz = c.force.tolist()
            nx, ny, nz = c.normal.tolist()
            fn = abs(fx * nx + fy * ny + fz * nz)  # normal force [N]
            u = min(max((lx - self._sole_x0) / self._sole_len, 0.0), 1.0)  # 1 at the toe
            v = min(max((ly - self._sole_y0) / self._sole_wid, 0.0), 1.0)  # 1 at the left
            cell = pressure[body]
            cell[0] += fn * u * v  # toe-left
            cell[1] += fn * u * (1.0 - v)  # toe-right
            cell[2] += fn * (1.0 - u) * v  # heel-left
            cell[3] += fn * (1.0 - u) * (1.0 - v)  # heel-right
        self._pressure = np.array(pressure)
        self._foot_on_ground = foot_on_ground
        self._ground_touch = ground_touch

    def _contacts(self):
        """The last step's contacts as (contact, body, other): body the robot's body code (feet
        0 and 1) or a static body's (< 0) when no robot body is involved, other the code of
        what it touches. Codes are cached by collision object: pybind11 hands back one Python
        object per live collision object, and this world's dict keeps them alive, so a contact
        costs two lookups instead of two getShape() calls (~1 µs)."""
        code, obj_code = self._shape_code, self._object_code
        out = []
        for c in self._world.getLastCollisionResult().getContacts():
            o1, o2 = c.collisionObject1, c.collisionObject2
            a = obj_code.get(o1)
            if a is None:
                a = obj_code[o1] = code[o1.getShape()]
            b = obj_code.get(o2)
            if b is None:
                b = obj_code[o2] = code[o2.getShape()]
            out.append((c, b, a) if a < 0 else (c, a, b))
        return out

    def _contacts_only(self) -> None:
        """The contact tests of _sense without the pressures (``info_sensors=False``)."""
        foot_on_ground = [False, False]
        ground_touch = False
        for _, body, other in self._contacts():
            if other != _GROUND or body < 0:
                continue  # against the chair, or floor against chair
            if body >= 2:
                ground_touch = True
            else:
                foot_on_ground[body] = True
        self._foot_on_ground = foot_on_ground
        self._ground_touch = ground_touch

    def _standing(self) -> bool:
        return self.is_standing(self._y, self._fell, self._foot_on_ground)

    def _info(self, success: bool) -> dict[str, Any]:
        info = {
            "y": self._y,
            "t": self._k * self.params.dt,
            "pitch": float(self._obs[6]),
            "fell": self._fell,
            "success": success,
            "standing": self._standing(),
        }
        if self.params.info_sensors:
            info["foot_pressure"] = self._pressure
            info["breast_rate"] = self._breast_rate
        return info

    # ------------------------------------------------------------------ poses for recording

    def body_transforms(self) -> dict[str, np.ndarray]:
        """World pose (4x4) of every body that carries shapes (see :meth:`body_shapes`)."""
        return {name: body.getWorldTransform().matrix() for name, body in self._shaped}

    @staticmethod
    def body_shapes() -> dict[str, tuple[dict, ...]]:
        """Boxes of each shaped body in its own frame: ``{"type", "size", "transform"}``."""
        return model.shape_table()

    @staticmethod
    def scene_shapes() -> dict[str, tuple[dict, ...]]:
        """The static floor and chair, same format as :meth:`body_shapes`, in world frame."""
        return {
            name: ({"type": "box", "size": np.array(b.size), "transform": b.transform()},)
            for name, b in model.scene_boxes().items()
        }

    def pose(self, out: np.ndarray | None = None) -> np.ndarray:
        """The robot's configuration as plain numbers: the trunk's world pose (the top 3 rows of
        its 4x4 transform, 12 values) then the 20 joint angles in model.JOINT_NAMES order (into
        ``out`` if given). :func:`transforms_from_pose` turns it back into every body's transform."""
        if out is None:
            out = np.empty(12 + len(self._joint_idx))
        out[:12] = self._trunk_pose.ravel()
        np.take(self._q, self._joint_idx, out=out[12:])
        return out

    def joint_positions(self) -> dict[str, float]:
        """All 20 joint angles [rad] by name (for recording)."""
        q = self._robot.getPositions()
        return {self._robot.getDof(i).getName(): float(q[i]) for i in range(6, len(q))}


STAGES = {1: "falls backward", 2: "stands up but falls forward", 3: "stands up and keeps balance"}


def trial_stage(fell: bool, final_pitch: float, max_height: float, success: bool, rise_height: float) -> int:
    """The learning stage a trial shows, as the paper's Fig. 10 describes them: 1 fell with the
    trunk leaning back; 2 rose (breast reached `rise_height`) and then fell leaning forward;
    3 stood at t_total (success); 0 anything else (e.g. fell forward without rising, or timed
    out without standing)."""
    if success:
        return 3
    if fell and final_pitch < 0.0:
        return 1
    if fell and final_pitch > 0.0 and max_height >= rise_height:
        return 2
    return 0


def transforms_from_pose(pose: np.ndarray) -> dict[str, np.ndarray]:
    """Every link's world transform from a :meth:`HumanoidStandUpEnv.pose` vector (pure numpy
    forward kinematics, no simulator): what the recording and the figures draw."""
    root = np.eye(4)
    root[:3] = np.asarray(pose[:12]).reshape(3, 4)
    return model.forward_kinematics(dict(zip(model.JOINT_NAMES, pose[12:])), root)


@njit(cache=True)
def _command(u, u_max, scale, idx, cmd):
    """Eq. (16) applied to both legs: action entry k, clipped to [-u_max, u_max], times scale
    (1/dt for rad per control step), commands the joints idx[2k] (left) and idx[2k + 1] (right)."""
    for k in range(3):
        v = min(max(u[k], -u_max), u_max) * scale
        cmd[idx[2 * k]] = v
        cmd[idx[2 * k + 1]] = v


@njit(cache=True)
def _observe(q, dq, obs_l, obs_r, breast, obs, trunk):
    """Eq. (15) from the robot's coordinates. The trunk is the root body on a free joint with
    identity offsets: its world rotation is the exponential map of q[0:3] (Rodrigues, as DART's
    math::expMapRot), its position q[3:6], and dq[0:3] its angular velocity in its own frame.
    Writes obs (8,) and trunk (3 x 4, the trunk's world pose); returns the breast height."""
    for k in range(3):
        l, r = obs_l[k], obs_r[k]
        obs[2 * k] = 0.5 * (q[l] + q[r])  # Eq. (15): θ_W, θ_K, θ_A
        obs[2 * k + 1] = 0.5 * (dq[l] + dq[r])  # Eq. (15): their rates
    x, y, z = q[0], q[1], q[2]
    th2 = x * x + y * y + z * z
    if th2 < 1e-14:  # series, as DART below its epsilon
        s_, c_ = 1.0, 0.5
    else:
        th = math.sqrt(th2)
        s_, c_ = math.sin(th) / th, (1.0 - math.cos(th)) / th2
    # R = I + s [w]x + c [w]x^2
    trunk[0, 0] = 1.0 - c_ * (y * y + z * z)
    trunk[0, 1] = -s_ * z + c_ * x * y
    trunk[0, 2] = s_ * y + c_ * x * z
    trunk[1, 0] = s_ * z + c_ * x * y
    trunk[1, 1] = 1.0 - c_ * (x * x + z * z)
    trunk[1, 2] = -s_ * x + c_ * y * z
    trunk[2, 0] = -s_ * y + c_ * x * z
    trunk[2, 1] = s_ * x + c_ * y * z
    trunk[2, 2] = 1.0 - c_ * (x * x + y * y)
    for k in range(3):
        trunk[k, 3] = q[3 + k]
    obs[6] = math.atan2(trunk[0, 2], trunk[2, 2])  # Eq. (15): θ_P, forward lean of the trunk axis
    # Eq. (15): θ̇_P, the world y component of the angular velocity R dq[0:3]
    obs[7] = trunk[1, 0] * dq[0] + trunk[1, 1] * dq[1] + trunk[1, 2] * dq[2]
    return trunk[2, 0] * breast[0] + trunk[2, 1] * breast[1] + trunk[2, 2] * breast[2] + trunk[2, 3]


def _static_box(name: str, box: model.Box):
    """An immobile one-box skeleton (floor or chair); its shape node is named ``<name>_box``."""
    skel = dart.dynamics.Skeleton(name)
    joint, body = skel.createWeldJointAndBodyNodePair(None)
    body.setName(name)
    node = body.createShapeNode(dart.dynamics.BoxShape(np.array(box.size, dtype=float)))
    node.setName(f"{name}_box")
    node.createVisualAspect()
    node.createCollisionAspect()
    node.createDynamicsAspect()
    pose = dart.math.Isometry3()
    pose.set_translation(np.array(box.center, dtype=float))
    joint.setTransformFromParentBodyNode(pose)
    skel.setMobile(False)
    return skel


# Open-loop stand-up motion, as (time [s], thigh pitch, trunk pitch, shank pitch) keyframes in
# degrees, world pitch angles with the feet flat: lean the trunk 25° forward against the hip
# limit (-115°), then swing the thighs up while the trunk leans to 45° and the knees travel 20°
# over the toes, then straighten by 1.9 s and hold. Chosen from a coarse grid search (lean time,
# rise time, peak lean, knee travel) as the middle of a region of settings that stand up and stay
# up with every collision detector and with 1 ms and 2 ms physics steps: the task is feasible
# with the servo torque limits, and not only on a knife edge.
STAND_UP_KEYFRAMES: tuple[tuple[float, float, float, float], ...] = (
    (0.00, -90.0, 0.0, 0.0),
    (0.30, -90.0, 25.0, 0.0),
    (0.78, -60.0, 45.0, 20.0),
    (1.26, -30.0, 40.0, 15.0),
    (1.90, 0.0, 0.0, 0.0),
)


def stand_up_actions(
    params: HumanoidParams | None = None,
    keyframes: tuple[tuple[float, float, float, float], ...] = STAND_UP_KEYFRAMES,
) -> np.ndarray:
    """Actions (n_steps, 3) that follow :data:`STAND_UP_KEYFRAMES` open loop, then hold still.

    World pitch angles map to joints by hip = thigh - trunk, knee = shank - thigh,
    ankle = -shank (feet flat); each action is the keyframe path's increment over one step.
    """
    p = params if params is not None else HumanoidParams()
    key = np.array(keyframes)
    thigh, trunk, shank = np.radians(key[:, 1:]).T
    joints = np.stack([thigh - trunk, shank - thigh, -shank], axis=1)
    n = int(round(p.t_total / p.dt))
    t = np.arange(n + 1) * p.dt
    path = np.stack([np.interp(t, key[:, 0], joints[:, i]) for i in range(3)], axis=1)
    du = np.diff(path, axis=0)  # rad per control step
    if p.u_max_per == "second":
        du = du / p.dt
    return np.clip(du, -p.u_max, p.u_max)
