"""The `gsbfn` command: what the Snakefile calls, and what a user runs by hand.

  gsbfn train --task maze --method {a,ae,grid} --seed N --out DIR [--config FILE] [--set KEY=VALUE]... [--trials N]
  gsbfn train --env Pendulum-v1 --method {a,ae,grid} --seed N --out DIR [--config FILE] [--set KEY=VALUE]... [--env-steps N]
  gsbfn aggregate --task maze --config FILE --runs DIR... --out-summary FILE --out-curves FILE
  gsbfn figure NAME --config FILE [--summary FILE --curves FILE] --out FILE
  gsbfn report --config FILE --summary FILE... --figures-dir DIR --out FILE [--baseline FILE] [--variant NAME FILE]...
  gsbfn readme [--readme FILE] [--report FILE]
  gsbfn api-page [--out FILE]
  gsbfn costs --target NAME DIR... [--target ...] --out FILE
  gsbfn positive-control train --reading NAME --seed N --out DIR [--learner ppo|sac|ars|cma] [--config FILE] [--env-steps N]
  gsbfn positive-control snapshot --reading NAME --seed N --run DIR --out DIR [--learner ppo|sac|ars] [--config FILE]
  gsbfn positive-control behaviours --reading NAME --out FILE [--learner ppo|sac|ars|cma] [--config FILE]
  gsbfn positive-control aggregate --runs DIR... --out-summary FILE --out-curves FILE
  gsbfn positive-control report --summary FILE --curves FILE --out-md FILE --out-figure FILE [--gsbfn-summary FILE] [--gsbfn-map READING CELL FILE]... [--note TEXT]
  gsbfn ladder select --runs DIR... --out-config FILE --out-table FILE
  gsbfn ladder random --env ID --out FILE [--config FILE]
  gsbfn ladder idle --env ID --out FILE [--config FILE]
  gsbfn ladder ppo --env ID --seed N --out DIR [--config FILE] [--env-steps N]
  gsbfn ladder aggregate --root DIR --out-summary FILE --out-curves FILE [--config FILE]
  gsbfn ladder report --summary FILE --curves FILE --out-md FILE --out-figure FILE [--project TASK SUMMARY]...
  gsbfn ablation plan [--config FILE]... [--data DIR]
  gsbfn ablation report --config FILE --ladder FILE --root DIR --out-md FILE --out-figure FILE

Bad arguments and bad configuration values end with a one-paragraph message and exit status 2;
a numerical fault (NaN, a unit cap, a diverged simulation) with one naming trial, step and network, status 3.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from .core import config as C


class UsageError(ValueError):
    """A command-line argument is wrong."""


# The names of figures.FAMILY, written out so that the parser does not import every figure
# module (the humanoid's imports DART); tests/test_cli_startup.py checks them against it.
FIGURE_NAMES = ("fig3_maze", "fig4_reward", "fig5_steps", "fig6_bases_ae", "fig7_bases_a", "fig8_standup",
                "fig9_model", "fig10_stages", "fig11_bases")


def _notice(path: Path | None) -> str:
    """The stale-results notice's text from its file (none: no notice)."""
    if path is None:
        return ""
    if not path.exists():
        raise UsageError(f"--notice {path}: no such file")
    return path.read_text()


def _nonneg_int(name: str):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a non-negative integer, got {text!r}") from None
        if value < 0:
            raise argparse.ArgumentTypeError(f"{name} must be a non-negative integer, got {value}")
        return value

    return parse


def _pos_int(name: str):
    def parse(text: str) -> int:
        value = _nonneg_int(name)(text)
        if value < 1:
            raise argparse.ArgumentTypeError(f"{name} must be at least 1, got {value}")
        return value

    return parse


def _writable_dir(path: Path):
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--out {path}: cannot create the directory ({exc.strerror})") from None
    if not os.access(path, os.W_OK):
        raise UsageError(f"--out {path}: the directory is not writable")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="gsbfn", description="AE-GSBFN / A-GSBFN replication (Iida et al.)")
    sub = ap.add_subparsers(dest="command", required=True)

    t = sub.add_parser("train", help="train one (task, method, seed) run")
    which = t.add_mutually_exclusive_group(required=True)
    which.add_argument("--task", choices=C.TASKS, help="one of the paper's tasks")
    which.add_argument("--env", metavar="ID", help="any Gymnasium env with Box observations and actions "
                                                  "(ladder.learner of the configuration)")
    t.add_argument("--method", required=True, choices=C.METHODS, help="a: A-GSBFN, ae: AE-GSBFN, grid: fixed-grid baseline (maze)")
    t.add_argument("--seed", required=True, type=_nonneg_int("--seed"))
    t.add_argument("--out", required=True, type=Path, help="run directory to write")
    t.add_argument("--config", type=Path, default=None, help="YAML of the shape of config.yaml (default: the defaults)")
    t.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="one key of config.yaml, dotted (e.g. maze.agent.gamma=0.95, ladder.learner.agent.gamma=0.99), "
                        "over --config; typed by the schema; repeatable")
    t.add_argument("--trials", type=_pos_int("--trials"), default=None, help="override the task's trial count")
    t.add_argument("--env-steps", type=_pos_int("--env-steps"), default=None,
                   help="--env: env steps of training (default: the env's ladder rung, else ladder.learner.env_steps)")
    t.add_argument("--no-record", action="store_true", help="skip the Rerun recording")
    t.add_argument("--quiet", action="store_true", help="no progress lines")
    t.add_argument("--checkpoint-every", type=_pos_int("--checkpoint-every"), default=None,
                   help="save the run's state every N trials (default: the task's checkpoint_every)")

    ag = sub.add_parser("aggregate", help="collect the runs of one task into a summary and learning curves")
    ag.add_argument("--task", required=True, choices=C.TASKS)
    ag.add_argument("--runs", required=True, nargs="+", type=Path, help="run directories")
    ag.add_argument("--out-summary", required=True, type=Path)
    ag.add_argument("--out-curves", required=True, type=Path)

    fg = sub.add_parser("figure", help="draw one of the paper's figures from results")
    fg.add_argument("name", choices=FIGURE_NAMES)
    fg.add_argument("--config", type=Path, default=None)
    fg.add_argument("--summary", type=Path, default=None)
    fg.add_argument("--curves", type=Path, default=None)
    fg.add_argument("--out", required=True, type=Path)

    rp = sub.add_parser("report", help="write paper_report/ from the aggregates")
    rp.add_argument("--config", type=Path, nargs="+", default=None, help="the tasks' resolved configurations")
    rp.add_argument("--config-name", default="config.yaml", help="how the report names the configuration")
    rp.add_argument("--summary", required=True, nargs="+", type=Path)
    rp.add_argument("--figures-dir", required=True, type=Path)
    rp.add_argument("--out", required=True, type=Path)
    rp.add_argument("--baseline", type=Path, default=None, help="summary.json of the fixed-grid runs")
    rp.add_argument("--variant", nargs=2, action="append", default=[], metavar=("NAME", "SUMMARY"),
                    help="a sensitivity variant's summary.json, for the ledger's measured effects (repeatable)")
    rp.add_argument("--behaviours", type=Path, default=None,
                    help="the humanoid's behaviours.json (gsbfn behaviours): what the main reading makes optimal")
    rp.add_argument("--ladder", type=Path, default=None, help="the ladder's summary.json: 'Is the learner sound?'")
    rp.add_argument("--control", type=Path, default=None,
                    help="the positive control's summary.json: the headline's row 'the humanoid as modelled is learnable'")
    rp.add_argument("--ablation", type=Path, default=None,
                    help="the ablation's summary.json: its finding beside the ladder's headline row (with --ladder)")
    rp.add_argument("--notice", type=Path, default=None, help="a file whose text (the stale-results notice) goes first")
    rm = sub.add_parser("readme", help="copy the report's bottom line and headline into the README's marked blocks")
    rm.add_argument("--readme", type=Path, default=Path("README.md"))
    rm.add_argument("--report", type=Path, default=Path("paper_report/README.md"))
    page = sub.add_parser("api-page", help="write docs/api.md from the Python API's docstrings (run/model.py)")
    page.add_argument("--out", type=Path, default=Path("docs/api.md"))
    co = sub.add_parser("costs", help="write paper_report/costs.md: what each target's committed runs cost")
    co.add_argument("--target", nargs="+", action="append", required=True, metavar="NAME_THEN_GROUPS",
                    help="a target's name, then the data/ folders of its runs (repeatable)")
    co.add_argument("--out", required=True, type=Path)
    bh = sub.add_parser("behaviours", help="the humanoid's returns of sitting, falling at once and the scripted stand-up")
    bh.add_argument("--config", type=Path, default=None, help="YAML of the shape of config.yaml (default: the defaults)")
    bh.add_argument("--out", required=True, type=Path, help="JSON file to write")
    un = sub.add_parser("units", help="where the humanoid runs' actor units lie, and which trials allocated them")
    un.add_argument("--runs", required=True, nargs="+", type=Path, help="run directories")
    un.add_argument("--out", required=True, type=Path, help="JSON file to write")
    _add_positive_control(sub)
    _add_ladder(sub)
    _add_ablation(sub)
    _add_data(sub)
    return ap


def _add_data(sub):
    """`gsbfn pack` and `gsbfn data ...`: the committed results data (data/, docs/data.md)."""
    pk = sub.add_parser("pack", help="finished runs into their compact, committed form")
    pk.add_argument("--group", required=True, type=Path, help="the results folder the runs (and files) are under")
    pk.add_argument("--out", required=True, type=Path, help="the data folder it becomes")
    pk.add_argument("--runs", nargs="*", type=Path, default=[], help="run folders to pack whole")
    pk.add_argument("--runs-without-trials", nargs="*", type=Path, default=[], help="run folders to pack without trials")
    pk.add_argument("--network", action="store_true", help="keep the GSBFN runs' network.npz")
    pk.add_argument("--motions", action="store_true", help="keep the GSBFN runs' motions the figures draw")
    pk.add_argument("--files", nargs="*", type=Path, default=[],
                    help="small results to copy beside the runs (random, tuning, behaviours, config.yaml)")
    dt = sub.add_parser("data", help="the data folder's manifest, fingerprints and staleness notice")
    dts = dt.add_subparsers(dest="data_command", required=True)
    mf = dts.add_parser("manifest", help="sha256 of every file, and what made each run")
    mf.add_argument("--data", required=True, type=Path)
    mf.add_argument("--out", required=True, type=Path)
    ck = dts.add_parser("check", help="compare the data folder with its manifest (exit 1 on a difference)")
    ck.add_argument("--data", required=True, type=Path)
    ck.add_argument("--manifest", required=True, type=Path)
    fp = dts.add_parser("fingerprint", help="the current code's fingerprint of one kind of task")
    fp.add_argument("--kind", required=True, choices=("maze", "humanoid", "gym"))
    fp.add_argument("--out", required=True, type=Path)
    fp.add_argument("--runs", nargs="*", type=Path, default=[],
                    help="packed runs the fingerprint stands for: each other revision that made some must give the same")
    nt = dts.add_parser("notice", help="the stale-results notice (empty when no fingerprint moved)")
    # none while data/ holds no fingerprint yet: nothing is stale, the notice is empty
    nt.add_argument("--data-fingerprints", required=True, nargs="*", type=Path)
    nt.add_argument("--now", required=True, nargs="*", type=Path)
    nt.add_argument("--out", required=True, type=Path)


def _add_ladder(sub):
    """`gsbfn ladder ...`: the steps of `snakemake -j2 ladder` after and beside the training runs."""
    ld = sub.add_parser("ladder", help="GSBFN on Gymnasium tasks of rising dimension (paper_report/ladder.md)")
    lds = ld.add_subparsers(dest="ladder_command", required=True)
    se = lds.add_parser("select", help="each method's tuning cell with the best mean final return")
    se.add_argument("--runs", required=True, nargs="+", type=Path, help="tuning run directories (.../CELL/seedN)")
    se.add_argument("--out-config", required=True, type=Path)
    se.add_argument("--out-table", required=True, type=Path)
    rd = lds.add_parser("random", help="the random policy's returns on a rung's evaluation episodes")
    rd.add_argument("--env", required=True, metavar="ID")
    rd.add_argument("--config", type=Path, default=None)
    rd.add_argument("--out", required=True, type=Path, help="JSON file to write")
    dn = lds.add_parser("idle", help="the do-nothing policy's returns (the action box's centre) on a rung's evaluation episodes")
    dn.add_argument("--env", required=True, metavar="ID")
    dn.add_argument("--config", type=Path, default=None)
    dn.add_argument("--out", required=True, type=Path, help="JSON file to write")
    pp = lds.add_parser("ppo", help="our PPO on a rung (needs the 'control' extra)")
    pp.add_argument("--env", required=True, metavar="ID")
    pp.add_argument("--seed", required=True, type=_nonneg_int("--seed"))
    pp.add_argument("--config", type=Path, default=None)
    pp.add_argument("--out", required=True, type=Path, help="run directory to write")
    pp.add_argument("--env-steps", type=_pos_int("--env-steps"), default=None, help="override the rung's budget")
    pp.add_argument("--quiet", action="store_true", help="no progress lines")
    ag = lds.add_parser("aggregate", help="every rung's runs into summary.json and curves.npz")
    ag.add_argument("--config", type=Path, default=None, help="the ladder's configuration")
    ag.add_argument("--root", required=True, type=Path, help="the folder holding one folder per rung")
    ag.add_argument("--out-summary", required=True, type=Path)
    ag.add_argument("--out-curves", required=True, type=Path)
    rp = _page_parser(lds, "report", "write ladder.md and its figure")
    rp.add_argument("--project", nargs=2, action="append", default=[], metavar=("TASK", "SUMMARY"),
                    help="a project task's main summary.json, shown as a rung (repeatable)")
    rp.add_argument("--positive-control", nargs="+", type=Path, default=[], metavar="RUN",
                    help="the positive control's PPO runs on the humanoid (data/positive_control/ppo/main/seedN)")
    rp.add_argument("--ablation", type=Path, default=None, metavar="SUMMARY",
                    help="the ablation's summary.json: its finding goes into 'In short'")


def _add_ablation(sub):
    """`gsbfn ablation ...`: the plan of `snakemake -j2 ablation` and its page."""
    ab = sub.add_parser("ablation", help="actor trace x horizon x learner, beyond the paper (paper_report/ablation.md)")
    abs_ = ab.add_subparsers(dest="ablation_command", required=True)
    pl = abs_.add_parser("plan", help="the ablation's runs, those data/ holds, and what the rest cost (from the "
                         "ablation's committed runs, else from the ladder's and the humanoid's it repeats)")
    pl.add_argument("--config", nargs="+", type=Path, default=[], help="YAML files of the shape of config.yaml, "
                    "laid over one another (default: the defaults)")
    pl.add_argument("--data", type=Path, default=Path("data"), help="the committed results data (default: data)")
    rp = abs_.add_parser("report", help="write ablation.md and its figure")
    rp.add_argument("--config", required=True, type=Path, help="the ablation's configuration (results/ablation/config.yaml)")
    rp.add_argument("--ladder", required=True, type=Path, help="the ladder's summary.json")
    rp.add_argument("--root", required=True, type=Path, help="the folder of the packed ablation runs (data/ablation)")
    rp.add_argument("--out-md", required=True, type=Path)
    rp.add_argument("--out-figure", required=True, type=Path)
    rp.add_argument("--out-summary", type=Path, default=None,
                    help="JSON file of what the ablation found (the headline's and ladder.md's sentence)")
    rp.add_argument("--notice", type=Path, default=None, help="a file whose text (the stale-results notice) goes first")


def _ablation(args) -> int:
    from .pipeline.ablation import report as AR
    from .pipeline.ablation import spec as AS

    if args.ablation_command == "plan":
        cfg = C.load_many(args.config) if args.config else C.resolve({})
        AS.check(cfg)
        if not args.data.is_dir():
            raise UsageError(f"--data {args.data}: no such folder (the committed results data, data/)")
        est = AS.cost_estimate(cfg, args.data / "ladder", args.data / "humanoid", args.data / "ablation")
        print(f"{len(AS.rung_runs(cfg))} rung runs, {len(AS.humanoid_runs(cfg))} humanoid runs"
              f"{' (a screen: one seed per cell)' if cfg['ablation']['screen'] else ''}; estimated from {args.data}:")
        print("\n".join(AR.cost_lines(est)))
        return 0
    for flag, path in (("--config", args.config), ("--ladder", args.ladder), ("--root", args.root)):
        if not path.exists():
            raise UsageError(f"{flag} {path}: no such file or folder")
    cfg = C.load(args.config)
    AS.check(cfg)
    try:
        AR.write_report(cfg, args.ladder, args.root, args.out_md, args.out_figure, notice=_notice(args.notice),
                        out_summary=args.out_summary)
    except (FileNotFoundError, ValueError) as exc:
        raise UsageError(f"--root {args.root}: {exc}") from None
    return 0


def _page_parser(subparsers, name: str, help_text: str):
    """A command that writes a page of paper_report/ and its figure from an aggregate."""
    rp = subparsers.add_parser(name, help=help_text)
    rp.add_argument("--summary", required=True, type=Path)
    rp.add_argument("--curves", required=True, type=Path)
    rp.add_argument("--out-md", required=True, type=Path)
    rp.add_argument("--out-figure", required=True, type=Path)
    rp.add_argument("--notice", type=Path, default=None, help="a file whose text (the stale-results notice) goes first")
    return rp


def _add_positive_control(sub):
    """`gsbfn positive-control ...`: PPO, SAC and ARS on the humanoid (positive_control in config.yaml)."""
    LEARNERS = C.CONTROL_LEARNERS
    pc = sub.add_parser("positive-control", help="the humanoid's positive control: PPO, SAC, ARS on the same env, "
                                                  "and an open-loop CMA-ES search of the reward alone (cma)")
    pcs = pc.add_subparsers(dest="pc_command", required=True)
    t = pcs.add_parser("train", help="train one (learner, reading, seed) run (needs the 'control' extra)")
    t.add_argument("--learner", choices=LEARNERS, default="ppo",
                   help="the control learner (default: ppo; cma: the open-loop search, which needs only cma)")
    t.add_argument("--reading", required=True, help="a name in positive_control.readings")
    t.add_argument("--seed", required=True, type=_nonneg_int("--seed"))
    t.add_argument("--out", required=True, type=Path, help="run directory to write")
    t.add_argument("--config", type=Path, default=None, help="YAML of the shape of config.yaml (default: the defaults)")
    t.add_argument("--env-steps", type=_pos_int("--env-steps"), default=None,
                   help="override positive_control.env_steps (the learner's)")
    t.add_argument("--quiet", action="store_true", help="no progress lines")
    sn = pcs.add_parser("snapshot", help="a run under way as it stands at its checkpoint, written elsewhere")
    sn.add_argument("--learner", choices=LEARNERS, default="ppo", help="the control learner (default: ppo)")
    sn.add_argument("--reading", required=True, help="a name in positive_control.readings")
    sn.add_argument("--seed", required=True, type=_nonneg_int("--seed"))
    sn.add_argument("--run", required=True, type=Path, help="the run's directory (holding checkpoint.pkl)")
    sn.add_argument("--out", required=True, type=Path, help="directory for the interim files (not the run's)")
    sn.add_argument("--config", type=Path, default=None, help="the run's configuration")
    bh = pcs.add_parser("behaviours", help="what a reading makes optimal, discounted with a learner's own gamma")
    bh.add_argument("--learner", choices=LEARNERS, default="ppo", help="the control learner (default: ppo)")
    bh.add_argument("--reading", required=True, help="a name in positive_control.readings")
    bh.add_argument("--config", type=Path, default=None, help="YAML of the shape of config.yaml (default: the defaults)")
    bh.add_argument("--out", required=True, type=Path, help="JSON file to write")
    ag = pcs.add_parser("aggregate", help="collect the runs into a summary and curves")
    ag.add_argument("--runs", required=True, nargs="+", type=Path, help="run directories")
    ag.add_argument("--out-summary", required=True, type=Path)
    ag.add_argument("--out-curves", required=True, type=Path)
    rp = _page_parser(pcs, "report", "write positive_control.md and its figure")
    rp.add_argument("--gsbfn-summary", type=Path, default=None,
                    help="summary.json of the GSBFN humanoid runs, shown beside PPO's if it exists")
    rp.add_argument("--gsbfn-map", nargs=3, action="append", default=[], metavar=("READING", "CELL", "SUMMARY"),
                    help="a humanoid map cell's summary.json under a control's reading (repeatable)")
    rp.add_argument("--gsbfn-protocol", nargs=2, action="append", default=[], metavar=("READING", "SUMMARY"),
                    help="summary.json of GSBFN runs at the paper's protocol under a control's reading "
                         "(the ablation's humanoid runs without the actor trace; repeatable)")
    rp.add_argument("--note", default=None, help="a Markdown paragraph put first (e.g. runs still missing)")


def _positive_control(args) -> int:
    from .pipeline import positive_control as PC

    if args.pc_command == "train":
        cfg = C.load(args.config)
        if args.env_steps is not None:
            cfg["positive_control"]["env_steps"] = args.env_steps
        PC.spec.check_readings(cfg)
        spec = PC.run_spec(cfg, args.reading, args.seed, args.learner)
        _writable_dir(args.out)
        PC.require_control_extra(args.learner)
        if args.learner == "cma":  # the open-loop search of the reward alone: no policy, no torch
            from .pipeline.positive_control.open_loop import train_open_loop as train_control
        else:
            from .pipeline.positive_control.train import train_control

        run = train_control(spec, args.out, progress=None if args.quiet else sys.stderr)
        ev = run["evaluation"]
        print(f"positive_control/{args.learner}/{args.reading}/seed{args.seed}: stands={ev['success']} steps={ev['steps']} "
              f"max height={ev['max_height']:.3f} m stage={ev['stage']}; {run['env_steps']} env steps, "
              f"{run['episodes']} episodes, wall={run['wall_time_s']} s ({run['us_per_step']} us/step)")
        return 0
    if args.pc_command == "snapshot":
        if args.out.resolve() == args.run.resolve():
            raise UsageError(f"--out {args.out}: must not be the run's own directory")
        if args.learner == "cma":
            raise UsageError("--learner cma: the open-loop search has no policy to snapshot (its run is short)")
        cfg = C.load(args.config)
        spec = PC.run_spec(cfg, args.reading, args.seed, args.learner)
        _writable_dir(args.out)
        PC.require_control_extra(args.learner)
        from .pipeline.positive_control.train import snapshot

        try:
            snapshot(spec, args.run, args.out)
        except FileNotFoundError as exc:
            raise UsageError(f"--run: {exc}") from None
        return 0
    if args.pc_command == "behaviours":
        from .pipeline.positive_control.summary import write_behaviours

        cfg = C.load(args.config)
        table = write_behaviours(cfg, args.reading, args.learner, args.out)
        print("  ".join(f"{k}: {v['discounted']:.4g}" for k, v in table["behaviours"].items()))
        return 0
    from .pipeline.positive_control import summary as S

    if args.pc_command == "aggregate":
        for d in args.runs:
            if not (d / "run.json").exists():
                raise UsageError(f"--runs {d}: no run.json there (not a finished positive-control run)")
        try:
            S.aggregate(args.runs, args.out_summary, args.out_curves)
        except ValueError as exc:  # runs that do not belong together
            raise UsageError(f"--runs: {exc}") from None
        return 0
    if args.pc_command == "report":
        for flag, path in (("--summary", args.summary), ("--curves", args.curves),
                           *(("--gsbfn-protocol", Path(p)) for _, p in args.gsbfn_protocol)):
            if not path.exists():
                raise UsageError(f"{flag} {path}: no such file")
        S.write_report(args.summary, args.curves, args.out_md, args.out_figure, gsbfn_summary=args.gsbfn_summary,
                       gsbfn_map={r: (c, Path(p)) for r, c, p in args.gsbfn_map},
                       gsbfn_protocol={r: Path(p) for r, p in args.gsbfn_protocol},
                       note=args.note, notice=_notice(args.notice))
        return 0
    raise UsageError(f"unknown positive-control command {args.pc_command!r}")


def _data(args) -> int:
    from .core.files import atomic_write_bytes, atomic_write_json
    from .pipeline import data as D

    if args.data_command == "manifest":
        m = D.write_manifest(args.data, args.out)
        print(f"{args.data}: {m['file_count']} files, {m['bytes'] / 1e6:.2f} MB")
        return 0
    if args.data_command == "check":
        diff = D.check_manifest(args.data, args.manifest)
        for line in diff:
            print(line)
        return 1 if diff else 0
    if args.data_command == "fingerprint":
        from .core.provenance import git_revision
        from .run.fingerprint import fingerprint

        fps, current = fingerprint(args.kind), git_revision()
        wrong = D.check_revisions(args.kind, args.runs, current, fps)
        if wrong:
            raise UsageError(f"--runs: the {args.kind} data mix code revisions: " + "; ".join(wrong))
        atomic_write_json(args.out, {"kind": args.kind, "code_revision": current, "fingerprints": fps})
        return 0
    if args.data_command == "notice":
        kind = lambda p: D.read_fingerprints(p)["kind"]  # noqa: E731
        made = {kind(p): p for p in args.data_fingerprints}
        now = {kind(p): p for p in args.now}
        if set(made) != set(now):
            raise UsageError(f"--now: fingerprints of {sorted(now)}, the data's are of {sorted(made)}")
        atomic_write_bytes(args.out, D.notice(made, now).encode())
        return 0
    raise UsageError(f"unknown data command {args.data_command!r}")


def _ladder(args) -> int:
    if args.ladder_command == "select":
        from .pipeline.ladder.tuning import write_selection

        for d in args.runs:
            if not (d / "run.json").exists():
                raise UsageError(f"--runs {d}: no run.json there (not a finished run)")
        try:
            table = write_selection(args.runs, args.out_config, args.out_table)
        except ValueError as exc:
            raise UsageError(f"--runs: {exc}") from None
        print(f"{table['env']}/{table['method']}: {table['selected']}")
        return 0
    if args.ladder_command == "report":
        from .pipeline.ladder.report import write_report

        for flag, path in [("--summary", args.summary), ("--curves", args.curves)] + \
                [(f"--project {t}", Path(p)) for t, p in args.project] + \
                ([("--ablation", args.ablation)] if args.ablation else []):
            if not path.exists():
                raise UsageError(f"{flag} {path}: no such file")
        bad = [t for t, _ in args.project if t not in C.TASKS]
        if bad:
            raise UsageError(f"--project {bad[0]}: not a task ({', '.join(C.TASKS)})")
        write_report(args.summary, args.curves, args.out_md, args.out_figure,
                     project_summaries={t: Path(p) for t, p in args.project}, notice=_notice(args.notice),
                     positive_control=args.positive_control, ablation=args.ablation)
        return 0
    cfg = C.load(args.config)
    if args.ladder_command == "aggregate":
        from .pipeline.ladder.summary import aggregate

        try:
            aggregate(cfg, args.root, args.out_summary, args.out_curves)
        except FileNotFoundError as exc:
            raise UsageError(f"--root {args.root}: a run is missing ({exc.filename})") from None
        return 0
    rung = C.ladder_rung(cfg, args.env)
    if rung is None:
        raise UsageError(f"--env {args.env}: not a rung of ladder.rungs "
                         f"({', '.join(r['env'] for r in cfg['ladder']['rungs'])})")
    from .tasks.external import make_box_env

    env = make_box_env(args.env)
    C.check_rung_dim(rung, env.observation_space.shape[0])
    if args.ladder_command == "random":
        from .core.files import atomic_write_json
        from .tasks.external import random_policy_returns

        ev, n = cfg["ladder"]["learner"]["evaluation"], cfg["ladder"]["learns"]["random_episodes"]
        returns = random_policy_returns(env, n, ev["seed"])
        atomic_write_json(args.out, {"env": args.env, "dim": rung["dim"], "episodes": n, "seed": ev["seed"],
                                     "returns": returns, "mean_return": sum(returns) / n})
        return 0
    if args.ladder_command == "idle":
        from .core.files import atomic_write_json
        from .tasks.external import idle_policy_returns

        ev = cfg["ladder"]["learner"]["evaluation"]
        returns = idle_policy_returns(env, ev["episodes"], ev["seed"])
        atomic_write_json(args.out, {"env": args.env, "dim": rung["dim"], "episodes": ev["episodes"], "seed": ev["seed"],
                                     "policy": "the centre of the action box at every step", "returns": returns,
                                     "mean_return": sum(returns) / len(returns)})
        return 0
    if args.ladder_command == "ppo":
        env.close()
        from .pipeline import positive_control as PC

        spec = PC.spec.ladder_spec(cfg, args.env, args.seed, args.env_steps)
        _writable_dir(args.out)
        PC.require_control_extra()
        from .pipeline.positive_control.train import train_control

        run = train_control(spec, args.out, progress=None if args.quiet else sys.stderr)
        ev = run["evaluation"]
        print(f"ppo/{args.env}/seed{args.seed}: final return={ev['mean_return']:.6g}; {run['env_steps']} env steps, "
              f"{run['episodes']} episodes, wall={run['wall_time_s']} s ({run['us_per_step']} us/step)")
        return 0
    raise UsageError(f"unknown ladder command {args.ladder_command!r}")


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)  # argparse exits 2 with a message on bad arguments
    from .core.errors import EnvError, NumericalFault
    from .pipeline.positive_control.spec import ControlExtraMissing

    try:
        return _dispatch(args)
    except (C.ConfigError, UsageError, ControlExtraMissing, EnvError) as exc:
        print(f"gsbfn {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except NumericalFault as exc:
        print(f"gsbfn {args.command}: numerical fault, run stopped (no result files written): {exc}",
              file=sys.stderr)
        return 3


def _train(args) -> int:
    from .run.spec import GYM, make_run_spec
    from .run.train import train

    if args.env is not None and args.trials is not None:
        raise UsageError("--trials: a run on --env is measured in env steps: use --env-steps")
    if args.task is not None and args.env_steps is not None:
        raise UsageError("--env-steps: only for --env (a task's runs are measured in trials: use --trials)")
    cfg = C.resolve(C.with_settings({} if args.config is None else C.load_raw(args.config), args.set))
    task = GYM if args.env is not None else args.task
    spec = make_run_spec(cfg, task, args.method, args.seed, trials=args.trials, checkpoint_every=args.checkpoint_every,
                         env_id=args.env, env_steps=args.env_steps)  # (a bad env id stops here)
    _writable_dir(args.out)  # (after the spec: nothing is made for a run that cannot start)
    run = train(spec, args.out, progress=None if args.quiet else sys.stderr, record=not args.no_record)
    s = run["summary"]
    what = f"final return={s['eval_return']:.6g}" if task == GYM else f"success={s['success']}"
    print(f"{args.env or args.task}/{args.method}/seed{args.seed}: {what} "
          f"units actor={s['n_actor']} critic={s['n_critic']} wall={run['wall_time_s']} s "
          f"({run['us_per_step']} us/step)")
    return 0


def _dispatch(args) -> int:
    if args.command == "train":
        return _train(args)
    if args.command == "aggregate":
        from .pipeline.aggregate import aggregate

        aggregate(args.task, args.runs, args.out_summary, args.out_curves)
        return 0
    if args.command == "figure":
        from .pipeline.figures import figure

        cfg = C.load(args.config)
        figure(args.name)(cfg=cfg, summary=args.summary, curves=args.curves, out=args.out)
        return 0
    if args.command == "report":
        from .pipeline.report import write_report

        cfg = C.load_many(args.config or [])
        known = {v["name"] for v in cfg["sensitivity"]["variants"]}
        for name, _ in args.variant:
            if name not in known:
                raise UsageError(f"--variant {name}: not in sensitivity.variants ({', '.join(sorted(known))})")
        if args.ablation is not None and args.ladder is None:
            raise UsageError("--ablation: needs --ladder (the finding is said beside the ladder's headline row)")
        write_report(cfg, args.summary, args.figures_dir, args.out, cfg_name=args.config_name,
                     baseline=args.baseline, variants={n: Path(p) for n, p in args.variant},
                     behaviours=args.behaviours, ladder=args.ladder, notice=_notice(args.notice),
                     control=args.control, ablation=args.ablation)
        return 0
    if args.command == "readme":
        from .pipeline.readme import write_readme

        print(f"{args.readme}: {'rewritten' if write_readme(args.readme, args.report) else 'already up to date'}")
        return 0
    if args.command == "api-page":
        from .pipeline.api_page import write_api_page

        print(f"{args.out}: {'rewritten' if write_api_page(args.out) else 'already up to date'}")
        return 0
    if args.command == "costs":
        from .pipeline.costs import write_costs

        write_costs([(t[0], [Path(g) for g in t[1:]]) for t in args.target], args.out)
        return 0
    if args.command == "behaviours":
        from .pipeline.humanoid_map import write_behaviours

        table = write_behaviours(C.load(args.config)["humanoid"], args.out)
        print("  ".join(f"{k}: {v['discounted']:.4g}" for k, v in table["behaviours"].items())
              + f"  (discounted; first: {table['best_discounted']})")
        return 0
    if args.command == "units":
        from .pipeline.units import write_unit_spread

        write_unit_spread(args.runs, args.out)
        return 0
    if args.command == "positive-control":
        return _positive_control(args)
    if args.command == "ladder":
        return _ladder(args)
    if args.command == "ablation":
        return _ablation(args)
    if args.command == "pack":
        from .pipeline.data import pack

        for d in [*args.runs, *args.runs_without_trials]:
            if not (d / "run.json").exists():
                raise UsageError(f"--runs {d}: no run.json there (not a finished run)")
        try:
            pack(args.group, args.out, args.runs, args.runs_without_trials, args.network, args.motions, args.files)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        return 0
    if args.command == "data":
        return _data(args)
    raise UsageError(f"unknown command {args.command!r}")


if __name__ == "__main__":
    sys.exit(main())
