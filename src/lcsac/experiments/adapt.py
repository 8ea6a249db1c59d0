"""`lcsac adapt RUN...`: how fast trained agents adapt to the hidden changes of one env.

Every run is evaluated on the same seeded episodes (the oracle on its own `reveal=true` env, which draws
the same tasks), its rewards cut at each change (`evaluation.adaptation`), and its adaptation time read
against the pooled SAC and oracle runs. A run is labelled by its variant (the directory above `seedK`);
SAC is the run with algo=sac and no history or reveal, the oracle the one with `reveal=true` (`--sac`,
`--oracle` name them where several qualify). Written to OUT: `adaptation.csv` (a tidy table: the
adaptation time of each run, NaN where it never gets there), `curves.csv` (the reward at each step after a
change, per run), `adaptation.png` (one line per variant, the changes aligned at 0) and `adaptation.md`.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import parse_qsl

import numpy as np

from lcsac import atomic, figures
from lcsac.config import ConfigError
from lcsac.evaluation import adaptation
from lcsac.experiments.report import adaptation_cell, write_table
from lcsac.training import run_dir as run_files

EPISODE_SEED = 2_000_003  # episode i of every agent is reset with this plus the --seed, plus i
KIND_TITLES = {"start": "after the episode's start", "within": "after a change within the episode"}


@dataclass
class Measured:
    env: str
    share: float
    hold: int
    sac: str
    oracle: str
    steps: dict[tuple[str, int], int] = field(default_factory=dict)  # (label, seed) -> training step
    curves: dict[tuple[str, int], dict[str, np.ndarray]] = field(default_factory=dict)  # -> kind -> curve
    times: dict[tuple[str, int], dict[str, int | None]] = field(default_factory=dict)
    settled: dict[tuple[str, int], dict[str, float]] = field(default_factory=dict)  # -> kind -> share
    # -> kind -> the time's central range over resampled episodes (inf: never); all runs but the reference
    intervals: dict[tuple[str, int], dict[str, tuple[float, float]]] = field(default_factory=dict)
    kinds: tuple[str, ...] = ()

    @property
    def labels(self) -> list[str]:
        return list(dict.fromkeys(label for label, _ in self.curves))


def find_runs(paths: list[Path]) -> list[Path]:
    """Every run directory (with a config.yaml) given, or below a directory given."""
    runs = []
    for path in paths:
        if (path / run_files.CONFIG).exists():
            runs.append(path)
        elif path.is_dir():
            runs += sorted(p.parent for p in path.rglob(run_files.CONFIG) if p.parent != path)
        else:
            raise ConfigError(f"{path}: no such run or results directory")
    if not runs:
        raise ConfigError(f"{' '.join(map(str, paths))}: no run directory (config.yaml) there or below")
    return runs


def _label(run: Path) -> tuple[str, int]:
    if run.name.startswith("seed") and run.name[4:].isdigit():
        return run.parent.name, int(run.name[4:])
    return run.name, 0


def _base_env(env_id: str) -> tuple[str, bool]:
    """The env id without its reveal option, and whether it had reveal=true."""
    name, _, query = env_id.partition("?")
    options = dict(parse_qsl(query, keep_blank_values=True))
    reveal = options.pop("reveal", "false").lower() in ("1", "true", "yes")
    rest = "&".join(f"{k}={v}" for k, v in options.items())
    return f"{name}?{rest}" if rest else name, reveal


def measure(paths: list[Path], episodes: int = 40, seed: int = 0, share: float = adaptation.SHARE,
            hold: int = adaptation.HOLD, sac: str | None = None, oracle: str | None = None,
            progress=print) -> Measured:
    """Evaluate every run on the same episodes and read each one's adaptation time."""
    from lcsac.evaluation.evaluate import make_eval_env
    from lcsac.training.trainer import Trainer

    traces, roles, envs, steps = {}, {"sac": set(), "oracle": set()}, set(), {}
    for run in find_runs(paths):
        model = Trainer.load(run)
        key, (env, reveal) = _label(run), _base_env(model.config.env)
        if key in traces:
            raise ConfigError(f"{run}: two runs are {key[0]}/seed{key[1]}; give runs of one results directory")
        envs.add(env)
        if reveal:
            roles["oracle"].add(key[0])
        elif model.config.algo == "sac" and model.config.history_length == 0:
            roles["sac"].add(key[0])
        progress(f"lcsac adapt: {key[0]}/seed{key[1]} (step {model.step}): {episodes} episodes")
        traces[key] = adaptation.run_episodes(model.policy(), make_eval_env(model.config), episodes,
                                              EPISODE_SEED + seed)
        steps[key] = model.step
    if len(envs) > 1:
        raise ConfigError(f"the runs are on different envs ({', '.join(sorted(envs))}): give one env's runs")
    first = next(iter(traces))
    for key, trace in traces.items():
        unpaired = adaptation.paired(traces[first], trace)
        if unpaired is not None:
            raise ConfigError(f"{key[0]}/seed{key[1]}: episode {unpaired}'s hidden changes differ from "
                              f"{first[0]}/seed{first[1]}'s: this env's changes depend on the agent, so its "
                              "episodes cannot be paired")
    sac, oracle = _role(roles["sac"], sac, "SAC", "--sac"), _role(roles["oracle"], oracle, "oracle", "--oracle")
    return read(traces, Measured(env=envs.pop(), share=share, hold=hold, sac=sac, oracle=oracle, steps=steps), seed)


def read(traces: dict[tuple[str, int], list[adaptation.Trace]], m: Measured, seed: int = 0) -> Measured:
    """Fill `m` from paired traces, (variant, seed) -> episodes: each run's curves, adaptation times and
    settled shares against the pooled SAC and oracle runs, and the times' ranges over the episodes
    (`adaptation.RESAMPLES` resamples, drawn from `seed`, alike for every run so that they stay paired)."""
    sac, oracle = m.sac, m.oracle
    episodes = len(next(iter(traces.values())))
    parts = {key: [adaptation.segments([t]) for t in trace] for key, trace in traces.items()}  # per episode
    m.kinds = tuple(kind for kind in adaptation.KINDS if any(e[kind] for p in parts.values() for e in p))
    m.curves, pooled = _curves(m, parts, np.arange(episodes))
    m.times = _times(m, m.curves, pooled)
    m.settled = {key: {kind: adaptation.settled_share(m.curves[key][kind], pooled[sac][kind], pooled[oracle][kind])
                       for kind in m.kinds} for key in parts}
    rng = np.random.default_rng(seed)
    resampled = [_times(m, *_curves(m, parts, rng.integers(0, episodes, episodes)))
                 for _ in range(adaptation.RESAMPLES)]
    m.intervals = {key: {kind: adaptation.interval([r[key][kind] for r in resampled]) for kind in m.kinds}
                   for key in parts if key[0] != sac}
    return m


def _curves(m: Measured, parts: dict, episodes: np.ndarray) -> tuple[dict, dict]:
    """Each run's mean curve after each kind of change, and the pooled SAC and oracle curves, over the
    episodes at the indices `episodes` (repeats count again)."""
    def curve(keys, kind):
        return adaptation.mean_curve([s for key in keys for i in episodes for s in parts[key][i][kind]])

    curves = {key: {kind: curve([key], kind) for kind in m.kinds} for key in parts}
    pooled = {label: {kind: curve([key for key in parts if key[0] == label], kind) for kind in m.kinds}
              for label in (m.sac, m.oracle)}
    return curves, pooled


def _times(m: Measured, curves: dict, pooled: dict) -> dict:
    """Each run's adaptation time after each kind of change; the reference closes none of the gap from
    itself: never, by definition (where the oracle is no better for `hold` steps, a noisy row such as
    HalfCheetah's would otherwise give it a time)."""
    return {key: {kind: None if key[0] == m.sac else adaptation.adaptation_time(
        c[kind], pooled[m.sac][kind], pooled[m.oracle][kind], m.share, m.hold) for kind in m.kinds}
        for key, c in curves.items()}


def _role(found: set[str], given: str | None, name: str, option: str) -> str:
    if given is not None:
        return given
    if len(found) == 1:
        return found.pop()
    if name in found:
        return name
    what = f"several ({', '.join(sorted(found))})" if found else "none"
    raise ConfigError(f"the adaptation time is read against a {name} run: found {what}; name it with {option}")


def table(m: Measured) -> str:
    """Per variant, one cell per kind of change (`report.adaptation_cell`); SAC and the oracle marked as the
    references (their spread and settled share say nothing: the gap is theirs)."""
    head = " | ".join(f"steps {KIND_TITLES[kind]}" for kind in m.kinds)
    out = [f"| variant | seeds | {head} |", "| --- | --- |" + " --- |" * len(m.kinds)]
    for label in m.labels:
        keys = [key for key in m.times if key[0] == label]
        reference = label in (m.sac, m.oracle)
        cells = [adaptation_cell([np.nan if m.times[key][kind] is None else m.times[key][kind] for key in keys],
                                 [] if reference else [m.settled[key][kind] for key in keys],
                                 *([] if reference else [m.intervals[key][kind][end] for key in keys]
                                   for end in (0, 1)))
                 + (" (reference)" if reference else "") for kind in m.kinds]
        out.append(f"| {label} | {len(keys)} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def figure(m: Measured, name: str | None = None):
    plt = figures.pyplot()
    fig, axes = plt.subplots(1, len(m.kinds), figsize=(5.2 * len(m.kinds), 3.8), squeeze=False)
    for ax, kind in zip(axes[0], m.kinds, strict=True):
        for label in m.labels:
            curves = [m.curves[key][kind] for key in m.curves if key[0] == label]
            n = min(len(c) for c in curves)
            stacked = np.array([c[:n] for c in curves])
            mean, std = stacked.mean(0), stacked.std(0)
            line, = ax.plot(np.arange(n), mean, label=label, lw=1.6, ls="--" if label in (m.sac, m.oracle) else "-")
            ax.fill_between(np.arange(n), mean - std / 2, mean + std / 2, color=line.get_color(), alpha=0.2)
        ax.axvline(0, color="0.5", lw=0.8)
        ax.set_xlabel(f"steps {KIND_TITLES[kind]}")
        ax.set_ylabel("reward per step")
    axes[0][0].legend(fontsize=8)
    fig.suptitle(f"{name or m.env}:\nreward after each hidden change, mean over seeds ± ½ std\n(adaptation: "
                 f"{m.share:.0%} of the {m.sac}→{m.oracle} gap, held {m.hold} steps)", fontsize=9)
    fig.tight_layout()
    return fig


def tidy_rows(m: Measured, env_name: str | None = None) -> list[dict]:
    """The adaptation times as tidy rows (metric adaptation_start / adaptation_within, NaN: never), the
    share of the gap each run settles at (settled_start / settled_within), and the times' range over
    resampled episodes (adaptation_start_lo / _hi …, inf: never; not for the reference)."""
    times = {key: {kind: float("nan") if t is None else float(t) for kind, t in by_kind.items()}
             for key, by_kind in m.times.items()}
    ranges = [{key: {kind: r[end] for kind, r in by_kind.items()} for key, by_kind in m.intervals.items()}
              for end in (0, 1)]
    return [{"env": env_name or m.env, "algorithm": label, "seed": seed, "step": m.steps[(label, seed)],
             "metric": what.format(kind=kind), "value": v}
            for what, by_run in (("adaptation_{kind}", times), ("settled_{kind}", m.settled),
                                 ("adaptation_{kind}_lo", ranges[0]), ("adaptation_{kind}_hi", ranges[1]))
            for (label, seed), by_kind in by_run.items() for kind, v in by_kind.items()]


def write(m: Measured, out: Path, env_name: str | None = None) -> None:
    out.mkdir(parents=True, exist_ok=True)
    write_table(out / "adaptation.csv", tidy_rows(m, env_name))
    with atomic.replacing(out / "curves.csv") as tmp, tmp.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["variant", "seed", "kind", "offset", "reward"])
        for (label, seed), by_kind in m.curves.items():
            for kind, curve in by_kind.items():
                writer.writerows([label, seed, kind, k, f"{v:.6g}"] for k, v in enumerate(curve))
    figures.save(figure(m, env_name), out / "adaptation.png", formats=(".png",))
    atomic.write_text(out / "adaptation.md", f"# {env_name or m.env}: how fast each agent adapts\n\n{table(m)}\n"
                      f"![reward after each change](adaptation.png)\n\nAdaptation time: the first step after a "
                      f"change from which the variant's mean reward closes {m.share:.0%} of the gap from "
                      f"{m.sac}'s to {m.oracle}'s and keeps it for {m.hold} steps; mean ± std over the seeds that "
                      "get there, and in brackets the range of the time over the episodes (the central "
                      f"{adaptation.LEVEL:.0%} of the times that {adaptation.RESAMPLES} resamples of the episodes "
                      "give); it settles at the share of the gap it closes over the second half of the "
                      "steps shown. Every run played the same seeded episodes.\n")
