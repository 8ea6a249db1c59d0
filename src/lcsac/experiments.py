"""Experiment files (`experiments/*.yaml`) and the local runner behind `lcsac run`.

An experiment names environments, variants (config fields that differ between curves), seeds and a
step budget. It expands into one ordinary run directory per (environment, variant, seed):
`OUT/<env>/<variant>/seed<k>/`. `--scale S` multiplies `steps` and `eval_every` for a quick look; the
scale is recorded in `OUT/experiment.yaml`. The runner skips complete runs and resumes interrupted ones.

    name: fig6_metaworld
    steps: 1000000
    eval_every: 10000
    seeds: 5                      # or a list: [0, 1, 2]
    base: {eval_episodes: 10}     # fields shared by every run (optional)
    envs: [metaworld/push-v3-10]
    variants:
      LC-SAC: {algo: lcsac}
      SAC: {algo: sac}
      oracle: {algo: sac, env_options: reveal=true}   # env options added to each env id
      paper: {algo: lcsac, preset: paper, seeds: 3}    # a preset first, then the grid's steps and evaluation;
                                                       # a variant may run its own seeds
"""

from __future__ import annotations

import concurrent.futures
import json
import multiprocessing
import re
from dataclasses import dataclass
from pathlib import Path

import yaml

from lcsac.config import Config, ConfigError

KEYS = {"name", "steps", "eval_every", "seeds", "base", "envs", "variants", "description"}


@dataclass(frozen=True)
class Run:
    env: str
    variant: str
    seed: int
    config: Config

    @property
    def path(self) -> Path:
        return Path(slug(self.env)) / slug(self.variant) / f"seed{self.seed}"


def slug(text: str) -> str:
    """A directory name for an env id or variant name ('metaworld/push-v3-10' -> 'metaworld_push-v3-10')."""
    return re.sub(r"[^A-Za-z0-9._=-]+", "_", text).strip("_")


def load(path: str | Path) -> dict:
    try:
        spec = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as e:
        raise ConfigError(f"{path}: cannot read the experiment ({e.__class__.__name__})") from None
    if not isinstance(spec, dict):
        raise ConfigError(f"{path}: expected a mapping with envs, variants, seeds, steps")
    unknown = set(spec) - KEYS
    if unknown:
        raise ConfigError(f"{path}: unknown key '{sorted(unknown)[0]}'; allowed: {', '.join(sorted(KEYS))}")
    for key in ("envs", "variants", "steps"):
        if key not in spec:
            raise ConfigError(f"{path}: missing '{key}'")
    return spec


def expand(spec: dict, scale: float = 1.0) -> list[Run]:
    """Every run the experiment names, with `steps` and `eval_every` multiplied by `scale`."""
    if not 0 < scale <= 1e6:
        raise ConfigError(f"--scale {scale}: must be > 0")
    seeds = spec.get("seeds", 5)
    seeds = list(range(seeds)) if isinstance(seeds, int) else list(seeds)
    steps = max(1, round(spec["steps"] * scale))
    eval_every = max(1, round(spec.get("eval_every", 10_000) * scale))
    shared = {**spec.get("base", {}), "steps": steps, "eval_every": eval_every}
    runs = []
    for env in spec["envs"]:
        for variant, fields in spec["variants"].items():
            fields = dict(fields or {})
            preset = fields.pop("preset", None)  # applied first, so the grid's steps and evaluation still hold
            options = fields.pop("env_options", None)  # e.g. reveal=true: the same task, in env's panel
            env_id = f"{env}{'&' if '?' in env else '?'}{options}" if options else env
            own = fields.pop("seeds", None)  # a slow variant may run fewer seeds
            for seed in seeds if own is None else (list(range(own)) if isinstance(own, int) else list(own)):
                try:
                    base = Config.from_dict(shared, base=Config.from_dict({"preset": preset}) if preset else None)
                    config = Config.from_dict({"env": env_id, **fields, "seed": seed}, base=base)
                except ConfigError as e:
                    raise ConfigError(f"variant {variant}: {e}") from None
                runs.append(Run(env, variant, seed, config))
    return runs


def status(run_dir: Path) -> str:
    """'complete', 'partial' (a checkpoint to resume from) or 'new'."""
    from lcsac import checkpoint, run_files

    found = checkpoint.find(run_dir / run_files.CHECKPOINT)
    if found is None:
        return "new"
    meta = json.loads((found / run_files.META).read_text())
    return "complete" if meta.get("complete") else "partial"


def run_one(run_dir: str, config: dict, threads: int) -> str:
    """Train (or resume) one run in its own process; returns its final status."""
    from lcsac.baselines import make_trainer
    from lcsac.trainer import LCSAC

    path = Path(run_dir)
    config = Config.from_dict({**config, "threads": threads})
    state = status(path)
    if state == "complete":
        return "skipped"
    model = LCSAC.load(path, resume=True, threads=threads) if state == "partial" else make_trainer(config)
    model.learn(out=path, progress=False)
    return "resumed" if state == "partial" else "trained"


def _plan(runs: list[Run], out: Path, progress: bool | None):
    """The runs still to do, the counts so far (complete runs are skipped) and a progress bar over all."""
    from tqdm import tqdm

    todo = [r for r in runs if status(out / r.path) != "complete"]
    counts = {"trained": 0, "resumed": 0, "skipped": len(runs) - len(todo)}
    bar = tqdm(total=len(runs), initial=counts["skipped"], unit="run",
               disable=None if progress is None else not progress)
    return todo, counts, bar


def run_local(runs: list[Run], out: Path, workers: int, cores: int, progress: bool | None = None) -> dict[str, int]:
    """Run the grid `workers` at a time in local processes, each with cores // workers torch threads."""
    threads = max(1, cores // workers)
    todo, counts, bar = _plan(runs, out, progress)
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures = [pool.submit(run_one, str(out / r.path), r.config.to_dict(), threads) for r in todo]
        for future in concurrent.futures.as_completed(futures):
            counts[future.result()] += 1
            bar.update(1)
    bar.close()
    return counts


def run_ray(runs: list[Run], out: Path, workers: int, cores_per_run: int = 1, address: str | None = None,
            progress: bool | None = None) -> dict[str, int]:
    """The same grid on a Ray cluster (`address`), or on a local Ray instance when it is None; the result
    layout is the same as `run_local`'s. `out` must be reachable from every node (a shared filesystem)."""
    try:
        import ray
    except ImportError:
        raise ConfigError("--backend ray needs Ray: pip install 'lcsac[ray]'") from None

    started = not ray.is_initialized()
    if started:
        ray.init(address=address, num_cpus=None if address else workers * cores_per_run,
                 include_dashboard=False, log_to_driver=False)
    try:
        remote = ray.remote(num_cpus=cores_per_run)(run_one)
        todo, counts, bar = _plan(runs, out, progress)
        pending = [remote.remote(str((out / r.path).resolve()), r.config.to_dict(), cores_per_run) for r in todo]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            counts[ray.get(done[0])] += 1
            bar.update(1)
        bar.close()
        return counts
    finally:
        if started:
            ray.shutdown()


def write_record(spec: dict, scale: float, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "experiment.yaml").write_text(yaml.safe_dump({**spec, "scale": scale}, sort_keys=False))
