"""Figures 8-11 of the paper: the learned stand-up motion, the robot model, the learning
stages, and the actor's number of basis functions per trial. Poses come from the runs'
motions.npz (pose vectors, see HumanoidStandUpEnv.pose), drawn from the model's own boxes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ...core.files import atomic_write_bytes
from ...tasks.humanoid import render
from ...tasks.humanoid.env import STAGES, transforms_from_pose
from .common import plt, save
from .maze import curve_figure

FRAMES = 8  # poses per strip
SPACING = 0.6  # metres between poses: room for a robot that falls forward off its chair


def _strip(ax, motion: np.ndarray, stride: int, dt: float, title: str):
    """FRAMES poses of one trial, evenly spaced in time, with their times."""
    idx = np.unique(np.linspace(0, len(motion) - 1, FRAMES).round().astype(int))
    render.pose_strip(ax, [transforms_from_pose(motion[k].astype(np.float64)) for k in idx], view="side",
                      spacing=SPACING)
    for i, k in enumerate(idx):
        ax.text(i * SPACING, 0.5, f"{k * stride * dt:.1f} s", ha="center", fontsize=7)
    ax.set_title(title, fontsize=9)


def _runs(summary_path: Path, method: str):
    s = json.loads(Path(summary_path).read_text())
    m = s["methods"].get(method)
    return [] if m is None else list(zip(m["seeds"], m["run_dirs"], m["success"]))


def _motions(run_dir) -> dict:
    return dict(np.load(Path(run_dir) / "motions.npz"))


def _reasons(mot: dict) -> dict[int, str]:
    return dict(zip(mot["trials"].tolist(), mot["reasons"].tolist()))


def fig8_standup(cfg, summary, out, **_):
    """The learned motion: the noise-free policy of the first successful AE run; else the first
    successful training trial of any run; else the greedy motion of the first AE run."""
    dt = cfg["humanoid"]["env"]["dt"]
    choice = None
    for method in ("ae", "a"):
        for seed, d, ok in _runs(summary, method):
            if ok:
                choice = (method, seed, d, "greedy", "the noise-free policy after training (a successful run)")
                break
        if choice:
            break
    if choice is None:
        for method in ("ae", "a"):
            for seed, d, _ok in _runs(summary, method):
                first = [t for t, r in _reasons(_motions(d)).items() if "first success" in r]
                if first:
                    choice = (method, seed, d, f"trial{first[0]}", f"trial {first[0]}, its first success")
                    break
            if choice:
                break
    if choice is None:
        method, (seed, d, _ok) = "ae", _runs(summary, "ae")[0]
        choice = (method, seed, d, "greedy", "NO run stood up; the noise-free policy of the first run")
    method, seed, d, key, what = choice
    mot = _motions(d)
    fig, ax = plt.subplots(figsize=(11, 2.2))
    _strip(ax, mot[key], int(mot["frame_stride"]), dt,
           f"Fig. 8: learned motion, {method.upper()}-GSBFN seed {seed}: {what}")
    save(fig, out)


def fig9_model(out, **_):
    fig = render.draw_model()
    fig.suptitle("Fig. 9: the HOAP-1-like DART model: 48 cm, 6 kg, 20 DOF (joints marked)")
    atomic_write_bytes(out, render.png_bytes(fig, dpi=150))


def fig10_stages(cfg, summary, out, **_):
    """The three stages the paper describes, each from the first AE run (by seed) whose history
    shows it, at the trial where it first appeared."""
    dt = cfg["humanoid"]["env"]["dt"]
    fig, axes = plt.subplots(3, 1, figsize=(11, 6.3))
    for ax, stage in zip(axes, (1, 2, 3)):
        found = None
        for method in ("ae", "a"):
            for seed, d, _ok in _runs(summary, method):
                mot = _motions(d)
                hit = [t for t, r in _reasons(mot).items() if f"first stage {stage}" in r]
                if hit:
                    found = (method, seed, hit[0], mot)
                    break
            if found:
                break
        label = f"{'i' * stage if stage < 3 else 'iii'}) {STAGES[stage]}"
        if found is None:
            ax.set_axis_off()
            ax.set_title(f"{label}: not observed in any run", fontsize=9)
            continue
        method, seed, trial, mot = found
        _strip(ax, mot[f"trial{trial}"], int(mot["frame_stride"]), dt,
               f"{label}: {method.upper()}-GSBFN seed {seed}, trial {trial}")
    fig.suptitle("Fig. 10: learning results", fontsize=10)
    save(fig, out)


def fig11_bases(curves, out, **_):
    curve_figure(curves, "n_actor", "basis functions of the actor",
                 "Fig. 11: number of basis functions at the actor network", out)
