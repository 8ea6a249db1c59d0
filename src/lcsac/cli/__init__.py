"""`lcsac train` and `lcsac eval`.

Config precedence: defaults < --config FILE.yaml < --algo/--env/--steps/--seed < --set key=value.
Every value is validated before anything is written; a bad one exits with status 2 and one line.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from lcsac import atomic
from lcsac.cli.trained import (
    adapt_command,
    eval_command,
    export_command,
    probe_command,
    report_command,
    rollout_command,
)
from lcsac.config import SB3_ALGOS, Config, ConfigError
from lcsac.config.help import describe_fields
from lcsac.envs import EnvError, describe
from lcsac.experiments import grid_state
from lcsac.experiments.sb3 import make_trainer
from lcsac.training import lock
from lcsac.training import run_dir as run_files
from lcsac.training.checkpoint import CheckpointError
from lcsac.training.logger import METRICS
from lcsac.training.trainer import Trainer, TrainingError


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, status 2 (argparse prints the whole usage otherwise)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="lcsac", description="Latent-Context Soft Actor-Critic (LC-SAC) and SAC.",
                     epilog="Run 'lcsac train --help' for every config field and its default.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    train = sub.add_parser("train", help="train LC-SAC or SAC and write a run directory",
                           formatter_class=argparse.RawDescriptionHelpFormatter,
                           description="Train LC-SAC or SAC. Writes OUT/config.yaml, eval.csv, train.csv, "
                                       "tb/ and checkpoint/.",
                           epilog="config fields (set with --set key=value or in --config FILE.yaml):\n"
                                  + describe_fields())
    train.add_argument("--preset", help="lcsac (the defaults) or paper (the published LC-SAC)")
    train.add_argument("--algo", help=f"lcsac, sac, rsac, {', '.join(SB3_ALGOS)} (default: lcsac)")
    train.add_argument("--env", help="environment id, see 'lcsac envs' (default: lcsac/PointGoal-v0)")
    train.add_argument("--steps", help="environment steps (default: 100000)")
    train.add_argument("--seed", help="random seed (default: 0)")
    train.add_argument("--device", help="cpu, cuda or cuda:N (default: cpu)")
    train.add_argument("--out", type=Path, help="run directory to write (default: none, nothing is saved)")
    train.add_argument("--config", type=Path, help="YAML file of config fields")
    train.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                       help="override one config field; repeatable")
    train.add_argument("--resume", type=Path, metavar="DIR",
                       help="continue the run in DIR from its checkpoint (--steps may extend it)")
    train.add_argument("--force", action="store_true", help="overwrite an existing run in --out")
    train.add_argument("--break-lock", action="store_true",
                       help="take the run directory's lock from a holder on another host that is gone")
    train.add_argument("--quiet", action="store_true", help="no progress bar")

    sub.add_parser("envs", help="list every environment family with examples and options")

    run = sub.add_parser("run", help="run an experiment grid (experiments/*.yaml) in local processes")
    run.add_argument("experiment", type=Path)
    run.add_argument("--out", type=Path, required=True, help="results directory (one run directory per run)")
    run.add_argument("--scale", type=float, default=1.0, help="multiply steps and eval_every (default: 1)")
    run.add_argument("--workers", type=int, default=None, help="runs at a time (default: one per core)")
    run.add_argument("--dry-run", action="store_true", help="list the runs and exit")
    run.add_argument("--only", action="append", default=[], metavar="PATTERN",
                     help="only the runs whose ENV/VARIANT/seedK (as --dry-run lists them) matches this shell "
                          "pattern, e.g. '*/LC-SAC/seed1' (repeatable: a run matching any is kept)")
    run.add_argument("--backend", choices=["local", "ray"], default="local",
                     help="local processes, or Ray (a local instance unless --address is given)")
    run.add_argument("--address", default=None, help="Ray cluster address (with --backend ray)")
    run.add_argument("--break-lock", action="store_true",
                     help="take the results directory's lock from a holder on another host that is gone")

    st = sub.add_parser("status", help="state of a run or of every run of a results directory: complete, "
                        "partial (last checkpointed step), failed (why), running (who holds it) or new")
    st.add_argument("directory", type=Path)
    st.add_argument("--json", action="store_true", help="one JSON object per run instead of a table")

    for name, what in (("plot", "draw mean ± ½ std curves of a results directory"),
                       ("summarize", "write summary.md, summary.csv and the figure into a results directory")):
        p = sub.add_parser(name, help=what)
        p.add_argument("results", type=Path)
        p.add_argument("--metric", choices=list(METRICS), default="return",
                       help="held_out_*: on the held-out tasks, where a Meta-World run evaluated them")
        p.add_argument("--threshold", type=float, default=None, help="report the first step the mean reaches it")
        if name == "plot":
            p.add_argument("--out", type=Path, default=None, help="figure path (.png; an .svg is written too)")
        else:
            p.add_argument("--targets", action="store_true", help="also targets.md: the suite's targets per env "
                           "(gap to the oracle closed, against rsac, live context, collapses)")
            p.add_argument("--reference", type=Path, action="append", default=[], help="a results directory "
                           "with the SAC, oracle or rsac runs this one lacks (repeatable; with --targets)")

    pr = sub.add_parser("probe", help="how much of the hidden task a run's contexts carry: probe_r2 (JSON) "
                        "and a PCA picture of the contexts coloured by task")
    pr.add_argument("run_dir", type=Path)
    pr.add_argument("--episodes", type=int, default=40, help="evaluation episodes to collect (default: 40)")
    pr.add_argument("--out", type=Path, default=None,
                    help="figure path (default: RUN_DIR/contexts.png, the report in RUN_DIR/probe.json, under the "
                         "run's lock); outside the run, the report goes beside it (OUT.json) and a run still "
                         "training can be probed")
    pr.add_argument("--device", default=None, help="torch device (default: the run's)")
    pr.add_argument("--env", default=None, help=ENV_HELP)
    pr.add_argument("--floor", action="store_true", help="also probe a frozen random encoder fed the same "
                    "episodes (probe_floor): what the task gives away untrained")

    ro = sub.add_parser("rollout", help="episodes of a trained agent to look at: trajectories coloured by hidden "
                        "task (point tasks) or an annotated MP4 (or GIF) rendered offscreen (MuJoCo, Meta-World)")
    ro.add_argument("run_dir", type=Path)
    ro.add_argument("--episodes", type=int, default=10, help="episodes (default: 10)")
    ro.add_argument("--out", type=Path, default=None,
                    help="figure (.png, point tasks) or video path: .mp4 (H.264) or .gif (default: "
                         "RUN_DIR/rollout.png or .mp4, under the run's lock; elsewhere, a run still training can "
                         "be rolled out)")
    ro.add_argument("--device", default=None, help="torch device (default: the run's)")
    ro.add_argument("--env", default=None, help=ENV_HELP)

    ex = sub.add_parser("export", help="the encoder step and the actor as one torch.export program (.pt2) "
                        "that runs with torch alone")
    ex.add_argument("run_dir", type=Path)
    ex.add_argument("--out", type=Path, required=True, help="the .pt2 file to write")

    ad = sub.add_parser("adapt", help="how fast trained agents adapt: the reward at each step after a hidden "
                        "change, on the same episodes for every run, and the steps until each acts like the oracle")
    ad.add_argument("runs", type=Path, nargs="+", help="run directories, or results directories of one env "
                    "(e.g. RESULTS/lcsac_PointGoal-v0): a SAC run, an oracle run (reveal=true) and the others")
    ad.add_argument("--out", type=Path, required=True, help="directory for adaptation.csv, curves.csv, .png, .md")
    ad.add_argument("--episodes", type=int, default=40, help="episodes per run (default: 40)")
    ad.add_argument("--seed", type=int, default=0, help="which seeded episodes (the same for every run)")
    ad.add_argument("--share", type=float, default=0.9, help="share of the SAC-to-oracle gap (default: 0.9)")
    ad.add_argument("--hold", type=int, default=5, help="steps the share must hold (default: 5)")
    ad.add_argument("--sac", default=None, help="the SAC reference's variant, where several qualify")
    ad.add_argument("--oracle", default=None, help="the oracle's variant, where several qualify")
    ad.add_argument("--name", default=None, help="the env's name in the tidy table (default: its id)")

    rp = sub.add_parser("report", help="regenerate the README's and docs' results tables and figures from the "
                                       "tidy tables in docs/results")
    rp.add_argument("--check", action="store_true", help="only compare: exit 1 naming each table that differs")
    rp.add_argument("--root", type=Path, default=Path("."), help="the repository (default: the current directory)")

    ev = sub.add_parser("eval", help="evaluate a run's final checkpoint; prints one JSON line")
    ev.add_argument("run_dir", type=Path)
    ev.add_argument("--episodes", type=int, default=None, help="episodes (default: the run's eval_episodes)")
    ev.add_argument("--device", default=None, help="torch device (default: the run's)")
    ev.add_argument("--env", default=None, help=ENV_HELP)
    ev.add_argument("--out", type=Path, default=None,
                    help="also write the result, with the step, env and episodes it came from, to this JSON "
                         "file (e.g. RUN/heldout.json)")
    ev.add_argument("--swap-contexts", action="store_true",
                    help="also evaluate as many episodes acting on other episodes' contexts (`swapped` in the "
                         "JSON): what the policy loses without its own context, i.e. whether it uses it")
    return parser


ENV_HELP = ("evaluate on this environment id instead of the run's (same observation and action spaces), "
            "e.g. metaworld/reach-v3-10?test_tasks=held_out for goals never trained on")


def config_from_args(args: argparse.Namespace) -> Config:
    preset = Config.from_dict({"preset": args.preset}) if args.preset else Config()
    config = Config.from_yaml(args.config, base=preset) if args.config else preset
    direct = {k: getattr(args, k) for k in ("algo", "env", "steps", "seed", "device")
              if getattr(args, k) is not None}
    values = {k: Config.parse_assignment(f"{k}={v}")[1] if k in ("steps", "seed") else v
              for k, v in direct.items()}
    values.update(Config.parse_assignment(text) for text in args.set)
    return Config.from_dict(values, base=config)




def _train(args: argparse.Namespace) -> int:
    """Locks the run directory before anything is read or written in it (a second writer exits 2)."""
    target = args.resume if args.resume is not None else args.out
    config = None if args.resume is not None else config_from_args(args)  # reported before a directory is made
    if target is None:
        return _train_locked(args, config)
    if args.resume is not None and not (args.resume / run_files.CONFIG).exists():
        raise ConfigError(f"--resume {args.resume}: not a run directory (no {run_files.CONFIG})")
    if args.resume is None and target.exists() and not target.is_dir():
        raise ConfigError(f"--out {target}: exists and is not a directory")
    with lock.hold(target, break_lock=args.break_lock):
        return _train_locked(args, config)


def _train_locked(args: argparse.Namespace, config: Config | None) -> int:
    """`config`: the new run's (None with --resume, which takes the run's own)."""
    if args.resume is not None:
        if args.out is not None and args.out.resolve() != args.resume.resolve():
            raise ConfigError("--resume DIR continues the run in DIR; leave out --out (or give the same DIR)")
        if args.config or args.algo or args.env or args.seed or args.preset:
            raise ConfigError("--resume takes the run's own config.yaml; only --steps, --device and "
                              "--set threads=N may change")
        changes = dict(Config.parse_assignment(text) for text in args.set)
        if args.steps is not None:
            changes["steps"] = Config.parse_assignment(f"steps={args.steps}")[1]
        model = Trainer.load(args.resume, device=args.device, resume=True, **changes)
        out = args.resume
    else:
        model = make_trainer(config)
        out = args.out
        if out is not None:
            _prepare_out(out, args.force, model.nbytes())
    rows = model.learn(out=out, progress=False if args.quiet else None)
    cfg = model.config
    print(json.dumps({"algo": cfg.algo, "env": cfg.env, "seed": cfg.seed, **rows[-1]}))
    if model.interrupted:
        print(f"lcsac: stopped at step {model.step} with a checkpoint; continue with: "
              f"lcsac train --resume {out}", file=sys.stderr)
        return 130
    return 0


def _prepare_out(out: Path, force: bool, checkpoint_bytes: int) -> None:
    """Refuse to overwrite a run without --force; report an unwritable or full location now."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a directory")
    if (out / run_files.CONFIG).exists() and not force:
        raise ConfigError(f"--out {out}: a run is already there; use --resume {out} to continue it "
                          "or --force to overwrite it")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".lcsac-write-test"
        probe.write_bytes(b"ok")
        probe.unlink()
    except OSError as e:
        raise ConfigError(f"--out {out}: cannot write there ({e.strerror or e})") from None
    free = shutil.disk_usage(out).free
    if free < 2 * checkpoint_bytes:  # the new checkpoint is written before the old one goes
        raise ConfigError(f"--out {out}: {free / 2**20:.0f} MiB free, checkpoints need about "
                          f"{2 * checkpoint_bytes / 2**20:.0f} MiB")
    if force:  # the caller holds out's lock: no live process is writing here
        for name in run_files.RUN_FILES:
            path = out / name
            shutil.rmtree(path) if path.is_dir() else path.unlink(missing_ok=True)


def _run(args: argparse.Namespace) -> int:
    from lcsac.experiments import grid as experiments
    from lcsac.training.trainer import available_cores

    spec = experiments.load(args.experiment)
    runs = experiments.select(experiments.expand(spec, args.scale), args.only)
    if args.dry_run:
        for r in runs:
            print(f"{r.path}  steps={r.config.steps} eval_every={r.config.eval_every}")
        return 0
    cores = available_cores()
    workers = args.workers or cores
    if workers < 1:
        raise ConfigError(f"--workers={workers}: must be >= 1")
    with lock.hold(args.out, break_lock=args.break_lock):  # one runner per results directory
        experiments.write_record(spec, args.scale, args.out, args.only)
        if args.backend == "ray":
            counts = experiments.run_ray(runs, args.out, workers, max(1, cores // workers), args.address)
        else:
            counts = experiments.run_local(runs, args.out, workers, cores)
    failed = counts.pop("failures")
    print(json.dumps({"runs": len(runs), **counts, "out": str(args.out)}))
    for path, why in failed:
        print(f"lcsac: run {path} failed: {why}", file=sys.stderr)
    if failed:
        print(f"lcsac: {len(failed)} of {len(runs)} runs failed (recorded as {run_files.FAILED} in each; "
              f"running the grid again retries them)", file=sys.stderr)
    if counts["stopped"]:
        print(f"lcsac: grid stopped: {counts['stopped']} runs not finished; the same `lcsac run` resumes them",
              file=sys.stderr)
        return 130
    return 1 if failed else 0


def _status(args: argparse.Namespace) -> int:
    if not args.directory.is_dir():
        raise ConfigError(f"{args.directory}: no such directory")
    rows = grid_state.grid_status(args.directory)
    if not rows:
        raise ConfigError(f"{args.directory}: no run directory (config.yaml) there or below")
    if args.json:
        for row in rows:
            print(json.dumps(row))
        return 0
    for row in rows:
        detail = {"partial": f"checkpoint at step {row.get('step')}", "complete": f"step {row.get('step')}",
                  "failed": row.get("error", ""), "running": f"held by {row.get('holder', '?')}"
                  + (f", checkpoint at step {row['step']}" if row.get("step") is not None else "")
                  + (f"; step {row['logged_step']:,} of {row['steps']:,}, {row['steps_per_s']:.0f} steps/s "
                     f"lately, about {_duration(row['eta_s'])} left" if "eta_s" in row else ""),
                  "new": ""}[row["state"]]
        if "lock" in row:
            detail = f"{detail}; {row['lock']}" if detail else row["lock"]
        print(f"{row['run']:<60} {row['state']:<9} {detail}")
    return 0


def _duration(seconds: float) -> str:
    minutes = round(seconds / 60)
    return f"{seconds:.0f} s" if seconds < 90 else f"{minutes} min" if minutes < 90 else f"{minutes / 60:.1f} h"


def _figure(args: argparse.Namespace):
    import yaml

    from lcsac.experiments import plotting

    curves = plotting.collect(args.results, args.metric)
    if not curves:
        raise ConfigError(f"{args.results}: no <env>/<variant>/seed*/eval.csv with {args.metric} values")
    record = args.results / "experiment.yaml"
    title = None
    if record.exists():
        spec = yaml.safe_load(record.read_text())
        title = f"{spec.get('name', args.results.name)} (scale {spec.get('scale', 1)})"
    rows = plotting.summary_rows(curves, args.threshold)
    return plotting.plot(curves, args.metric, title), rows, plotting.format_table(rows)


def _plot(args: argparse.Namespace) -> int:
    from lcsac import figures

    fig, _, table = _figure(args)
    out = args.out or args.results / f"{args.metric}.png"
    figures.save(fig, out)
    print(table)
    print(f"\nfigure: {out.with_suffix('.png')} and .svg")
    return 0


def _summarize(args: argparse.Namespace) -> int:
    import csv

    from lcsac import figures

    fig, rows, table = _figure(args)
    figures.save(fig, args.results / "summary.png")
    atomic.write_text(args.results / "summary.md", f"# {args.results.name}: {args.metric}\n\n{table}\n\n"
                                             "![curves](summary.png)\n\nMean over seeds with a band of ±½ std; "
                                             "the second-half mean is each seed's mean over its evaluations\n"
                                             "from half the last step on (steadier than one), then over seeds; "
                                             "AUC is the area under the mean curve divided by its step range.\n")
    with atomic.replacing(args.results / "summary.csv") as tmp, tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(table)
    if args.targets:
        from lcsac.experiments import suite_targets as targets

        found = targets.write(args.results, args.reference, args.metric)
        print(f"\n{found}" if found else "\nlcsac: no env with a SAC run: no targets to read", file=sys.stdout)
    return 0


def _envs(args: argparse.Namespace) -> int:
    print(describe())
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        commands = {"train": _train, "eval": eval_command, "probe": probe_command, "envs": _envs, "run": _run,
                    "plot": _plot, "summarize": _summarize, "status": _status, "rollout": rollout_command,
                    "export": export_command, "report": report_command, "adapt": adapt_command}
        return commands[args.command](args)
    except (ConfigError, EnvError, CheckpointError, lock.LockError) as e:
        print(f"lcsac: error: {e}", file=sys.stderr)
        return 2
    except TrainingError as e:
        print(f"lcsac: error: {e} (the last checkpoint is kept)", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("lcsac: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
