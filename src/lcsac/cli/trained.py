"""The commands that use a trained agent outside training: `lcsac eval`, `rollout` and `export`, and the
loading shared by every command that evaluates a run (`eval`, `probe`, `rollout`)."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path

import numpy as np

from lcsac import atomic
from lcsac.config import ConfigError
from lcsac.evaluation.rollout import VIDEO_FORMATS
from lcsac.training import lock
from lcsac.training import run_dir as run_files
from lcsac.training.trainer import Trainer


@contextlib.contextmanager
def writing(run_dir: Path, *outs: Path):
    """The run's lock where an output lies inside the run directory (a run in training refuses, naming its
    holder), nothing where every output lies elsewhere: reading a run never needs its lock."""
    run = run_dir.resolve()
    if not any(run == out.resolve() or run in out.resolve().parents for out in outs):
        yield
        return
    try:
        held = lock.hold(run_dir).acquire()
    except lock.LockError as e:
        raise lock.LockError(f"{e}; --out outside the run directory writes nothing into it") from None
    try:
        yield
    finally:
        held.release()


def load_for_eval(args: argparse.Namespace) -> Trainer:
    """The run's model, its evaluation environment replaced by `--env` where one is given."""
    from lcsac.evaluation.evaluate import make_eval_env

    model = Trainer.load(args.run_dir, device=args.device)
    if model.step < model.config.steps:  # a run stopped early, still going, or a stray copy: say so
        print(f"lcsac: {args.run_dir} stopped at step {model.step} of {model.config.steps}: this is its last "
              f"checkpoint, not a finished run", file=sys.stderr)
    if args.env:
        own, env = model.eval_env, make_eval_env(model.config, args.env)
        if (env.observation_space.shape, env.action_space.shape) != (own.observation_space.shape,
                                                                     own.action_space.shape):
            raise ConfigError(f"--env {args.env}: observations {env.observation_space.shape} and actions "
                              f"{env.action_space.shape}, the run's are {own.observation_space.shape} and "
                              f"{own.action_space.shape}")
        model.eval_env = env
    return model


def eval_command(args: argparse.Namespace) -> int:
    """`lcsac eval`: the final checkpoint's evaluation as one JSON line (with `--swap-contexts`, also the
    same episodes acting on other episodes' contexts), kept in `--out` with where it came from."""
    if args.episodes is not None and args.episodes < 1:
        raise ConfigError(f"--episodes={args.episodes}: must be >= 1")
    with writing(args.run_dir, *([args.out] if args.out is not None else [])):
        return _eval(args)


def _eval(args: argparse.Namespace) -> int:
    from lcsac.evaluation.evaluate import context_use, eval_reset_seed

    model = load_for_eval(args)
    episodes = args.episodes or model.config.eval_episodes
    if args.swap_contexts:
        result = context_use(model.algorithm, model.eval_env, episodes, eval_reset_seed(model.config))
    else:
        result = model.evaluate(episodes)
    print(json.dumps(result))
    if args.out is not None:
        where = {"step": model.step, "env": args.env or model.config.env, "episodes": episodes}
        atomic.write_text(args.out, json.dumps({**where, **result}, indent=1) + "\n")
    return 0


def rollout_command(args: argparse.Namespace) -> int:
    if args.episodes < 1:
        raise ConfigError(f"--episodes={args.episodes}: must be >= 1")
    if args.out is not None and args.out.suffix not in (".png", *VIDEO_FORMATS):
        raise ConfigError(f"--out {args.out}: a rollout is a figure (.png, point tasks) or a video "
                          f"({', '.join(VIDEO_FORMATS)})")
    with writing(args.run_dir, args.out or args.run_dir):
        return _rollout(args)


def _rollout(args: argparse.Namespace) -> int:
    from lcsac import figures
    from lcsac.evaluation import rollout

    model = load_for_eval(args)
    env, env_id = model.eval_env, args.env or model.config.env
    policy = model.policy()
    if rollout.is_point_task(env):
        episodes = rollout.run_episodes(policy, env, args.episodes)
        out = (args.out or args.run_dir / "rollout.png").with_suffix(".png")
        fig = rollout.plot_point_trajectories(episodes, env, f"{env_id}, {args.run_dir.name}, step {model.step}")
        figures.save(fig, out, formats=(".png",), bbox_inches="tight")
        print(json.dumps({"episodes": len(episodes), "return_mean": float(np.mean([e.total for e in episodes])),
                          "figure": str(out)}))
        return 0
    try:
        render = rollout.offscreen_renderer(env)
    except rollout.RenderingUnavailable as e:
        print(f"lcsac: cannot render {env_id}: {e}", file=sys.stderr)
        return 1
    episodes = rollout.run_episodes(policy, env, args.episodes, render)
    render.close()
    out = args.out or args.run_dir / "rollout.mp4"
    frames = rollout.write_video(episodes, out)
    print(json.dumps({"episodes": len(episodes), "return_mean": float(np.mean([e.total for e in episodes])),
                      "frames": frames, "video": str(out)}))
    return 0


def export_command(args: argparse.Namespace) -> int:
    from lcsac.evaluation.export import export_policy

    model = Trainer.load(args.run_dir, device="cpu")
    with writing(args.run_dir, args.out):
        meta = export_policy(model.algorithm, args.out)
    print(json.dumps({"out": str(args.out), **{k: meta[k] for k in ("algo", "obs_dim", "act_dim", "state_shape")}}))
    return 0


def probe_command(args: argparse.Namespace) -> int:
    if args.episodes < 2:
        raise ConfigError(f"--episodes={args.episodes}: the probe needs >= 2 (it fits on half, scores on half)")
    with writing(args.run_dir, args.out or args.run_dir):
        return _probe(args)


def _probe(args: argparse.Namespace) -> int:
    import torch

    from lcsac.context.encoder import ContextEncoder
    from lcsac.context.probe import context_spread, plot_contexts
    from lcsac.evaluation.evaluate import ContextSamples

    model = load_for_eval(args)
    env_id, cfg, algorithm = args.env or model.config.env, model.config, model.algorithm
    probed = algorithm.history(training=False).probed
    if not probed and not args.floor:
        raise ConfigError(f"{args.run_dir}: algo={cfg.algo} has no context to probe (--floor still gives "
                          "a random encoder's probe on its episodes)")
    samples = ContextSamples()
    if args.floor:  # a frozen random encoder of the run's encoder shape, fixed by the run's seed
        torch.manual_seed(cfg.seed + 7)
        encoder = getattr(algorithm.history(training=False), "encoder", None)  # its shape, or LC-SAC's
        floor = encoder.like() if encoder is not None else ContextEncoder(
            algorithm.obs_dim + algorithm.act_dim + 1, cfg.context_dim, cfg.encoder_hidden, squash=cfg.squash == "tanh")
        samples.floor = floor.to(algorithm.device)
    result = model.evaluate(args.episodes, samples)
    if not samples.tasks:
        raise ConfigError(f"{env_id}: reports no info['hidden_task'], so there is nothing to probe")
    floor = {"probe_floor": samples.floor_r2()} if args.floor else {}
    if not probed:
        _report_probe(args, {"step": model.step, "episodes": args.episodes, **result, **floor})
        return 0
    contexts, tasks, _ = samples.arrays()
    out = args.out or args.run_dir / "contexts.png"
    title = f"{env_id}, {args.run_dir.name}, step {model.step}: probe_r2 = {result['probe_r2']}"
    from lcsac import figures

    figures.save(plot_contexts(contexts, tasks, title), out)
    spread = context_spread(contexts, squashed=cfg.squash == "tanh")
    _report_probe(args, {"step": model.step, "episodes": args.episodes, **result, **floor, **spread,
                                 "figure": str(out.with_suffix(".png"))})
    return 0


def _report_probe(args: argparse.Namespace, report: dict) -> None:
    """Print the probe's figures and keep them in the run's probe.json (the suite's targets read it), or with
    --out elsewhere beside the figure (OUT.json), so that a run still training is probed without its lock."""
    print(json.dumps(report))
    inside = args.out is None or args.run_dir.resolve() in args.out.resolve().parents
    path = args.run_dir / run_files.PROBE if inside else args.out.with_suffix(".json")
    atomic.write_text(path, json.dumps(report, indent=1) + "\n")


def report_command(args: argparse.Namespace) -> int:
    """`lcsac report [--check]`: the generated results tables (and figures) of the README and docs."""
    from lcsac.experiments.report import report

    differs = report(args.root, check=args.check)
    for name in differs:
        print(f"lcsac report: {name} {'differs from its data' if args.check else 'regenerated'}")
    if args.check and differs:
        return 1
    print(f"lcsac report: {'every table matches its data' if args.check else 'done'}")
    return 0


def adapt_command(args: argparse.Namespace) -> int:
    """`lcsac adapt RUN...`: the adaptation report of one env's runs (lcsac.experiments.adapt)."""
    from lcsac.experiments import adapt

    if args.episodes < 1 or args.hold < 1 or not 0 < args.share <= 1:
        raise ConfigError("--episodes and --hold must be >= 1, --share in (0, 1]")
    measured = adapt.measure(args.runs, args.episodes, args.seed, args.share, args.hold, args.sac, args.oracle,
                             progress=lambda line: print(line, file=sys.stderr, flush=True))
    adapt.write(measured, args.out, args.name)
    print(adapt.table(measured))
    print(f"lcsac adapt: {args.out / 'adaptation.md'}, adaptation.png, adaptation.csv, curves.csv")
    return 0
