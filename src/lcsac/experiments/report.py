"""Results as data, reports as code: tidy tables of evaluations, and the tables and figures of the README and
docs generated from them (`lcsac report`, `lcsac report --check`).

A tidy table is one CSV per experiment with a row per (env, algorithm, seed, step, metric): `value`, the
evaluation's mean over its episodes. A generated block in a Markdown file sits between
`<!-- report:NAME -->` and `<!-- /report -->`; `lcsac report` rewrites every block from the tables, and
`--check` says which block differs from what the data gives (exit 1), so that no number in the docs can
drift from its runs.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lcsac import atomic, figures
from lcsac.atomic import replacing
from lcsac.experiments.plotting import METRICS, Curve, plot, read_eval, run_dirs

COLUMNS = ("env", "algorithm", "seed", "step", "metric", "value")
BLOCK = re.compile(r"(<!-- report:(?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- /report -->)", re.S)


# ---------------------------------------------------------------------- tidy tables
def tidy_rows(results: Path, algorithms: dict[str, str], envs: dict[str, str] | None = None) -> list[dict]:
    """Every evaluation of the runs under `results` (<env>/<variant>/seed<k>/eval.csv) whose variant is a key
    of `algorithms`, named by its value (and the env directory by `envs`, where given), as tidy rows."""
    rows = []
    for env, variant, run in run_dirs(results):
        if variant not in algorithms or (envs is not None and env not in envs):
            continue
        seed = int(run.name.removeprefix("seed"))
        for metric, column in METRICS.items():
            steps, values = read_eval(run / "eval.csv", column)
            rows += [{"env": envs[env] if envs else env, "algorithm": algorithms[variant], "seed": seed,
                      "step": int(s), "metric": metric, "value": float(v)}
                     for s, v in zip(steps, values, strict=True) if np.isfinite(v)]
    return rows


def write_table(path: Path, rows: Iterable[dict]) -> None:
    """A tidy table, sorted, written atomically (a reader never sees half of it)."""
    rows = sorted(rows, key=lambda r: (r["env"], r["algorithm"], r["metric"], r["seed"], r["step"]))
    with replacing(path) as tmp, tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, COLUMNS)
        writer.writeheader()
        writer.writerows({**r, "value": f"{r['value']:.6g}"} for r in rows)


def read_table(path: Path) -> list[dict]:
    with path.open(newline="") as f:
        return [{**r, "seed": int(r["seed"]), "step": int(r["step"]), "value": float(r["value"])}
                for r in csv.DictReader(f)]


# ---------------------------------------------------------------------- what a cell says
@dataclass
class Final:
    """The seeds of one (env, algorithm) at the last step every seed reached."""

    values: np.ndarray
    step: int
    steps: int  # the furthest any seed of the env's algorithms reached

    def cell(self, digits: int) -> str:
        """mean ± std over seeds (population std, as numpy's default), the seed count, and the step where
        it is short of the env's."""
        n = len(self.values)
        text = f"{self.values.mean():.{digits}f}" + (f" ± {self.values.std():.{digits}f}" if n > 1 else "")
        text = text.replace("-", "−")
        where = f"{self.step // 1000}k" if self.step >= 1000 and self.step % 1000 == 0 else str(self.step)
        at = f" at {where}" if self.step < self.steps else ""
        return f"{text}{at} ({n})"


def seeds_of(rows: list[dict], env: str, metric: str) -> dict[str, dict[int, dict[int, float]]]:
    """algorithm -> seed -> step -> value, for one env and metric."""
    out: dict[str, dict[int, dict[int, float]]] = {}
    for r in rows:
        if r["env"] == env and r["metric"] == metric:
            out.setdefault(r["algorithm"], {}).setdefault(r["seed"], {})[r["step"]] = r["value"]
    return out


def finals(rows: list[dict], env: str, metric: str) -> dict[str, Final]:
    """algorithm -> its seeds' values at the last evaluation step all its seeds reached."""
    found = seeds_of(rows, env, metric)
    steps = max((max(run) for runs in found.values() for run in runs.values()), default=0)
    out = {}
    for algorithm, runs in found.items():
        common = min(max(run) for run in runs.values())
        out[algorithm] = Final(np.array([run[common] for _, run in sorted(runs.items())]), common, steps)
    return out


# ---------------------------------------------------------------------- the generated blocks
@dataclass
class Row:
    """One line of a results table: its label, the env in the tidy table, the metric and its digits."""

    label: str
    env: str
    metric: str = "return"
    digits: int = 2


RETIRED = ("rsac (old)",)  # columns whose code is gone: kept in suite.csv as they are, never rerun
SUITE_ALGORITHMS = ("oracle", "SAC", "SAC + history", *RETIRED, "rsac", "LC-SAC")
SUITE_VARIANTS = {"oracle": "oracle", "SAC": "SAC", "SAC-history-3": "SAC + history", "rsac": "rsac",
                  "LC-SAC": "LC-SAC"}  # the suite grids' variant -> the table's column
SUITE_ROWS = [
    Row("PointGoal (50k)", "PointGoal"),
    Row("PointDynamics, per episode (50k)", "PointDynamics"),
    Row("PointDynamics, every 25 steps (50k)", "PointDynamics, every 25 steps"),
    Row("Meta-World reach, object fixed (150k)", "reach, object fixed", "success"),
    Row("cheetah-vel (300k)", "cheetah-vel", digits=1),
    Row("HalfCheetah, motors weakened (200k)", "HalfCheetah, motors weakened", digits=0),
    Row("HalfCheetah-v5, nothing hidden (200k)", "HalfCheetah-v5", digits=0),
    Row("Hopper-v5, nothing hidden (200k)", "Hopper-v5", digits=0),
]


def results_table(rows: list[dict], lines: list[Row], algorithms: tuple[str, ...],
                  reference: tuple[str, ...] = ("oracle",)) -> str:
    """A Markdown table, env × algorithm, one cell per (env, algorithm): mean ± std (seeds); in bold the
    highest mean at the row's last step (at its digits) among the algorithms but the `reference` ones."""
    out = ["| env (steps) | " + " | ".join(algorithms) + " |", "| --- |" + " --- |" * len(algorithms)]
    for line in lines:
        found = finals(rows, line.env, line.metric)
        means = {a: round(float(f.values.mean()), line.digits) for a, f in found.items()
                 if a in algorithms and a not in reference and f.step == f.steps}
        best = max(means.values(), default=None)
        cells = []
        for algorithm in algorithms:
            cell = found[algorithm].cell(line.digits) if algorithm in found else "-"
            cells.append(f"**{cell}**" if best is not None and means.get(algorithm) == best else cell)
        out.append(f"| {line.label} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def suite_block(data: Path) -> str:
    return results_table(read_table(data / "suite.csv"), SUITE_ROWS, SUITE_ALGORITHMS)


def curves(rows: list[dict], env: str, metric: str) -> dict[str, Curve]:
    """algorithm -> its seeds' curves on the steps every seed reached."""
    out = {}
    for algorithm, runs in seeds_of(rows, env, metric).items():
        common = sorted(set.intersection(*(set(run) for run in runs.values())))
        values = [[run[s] for s in common] for _, run in sorted(runs.items())]
        out[algorithm] = Curve(np.array(common), np.array(values))
    return out


def suite_figure(data: Path) -> Path:
    """The suite at a glance: one panel per hidden-task row, every algorithm's mean curve ± ½ std."""
    rows = read_table(data / "suite.csv")
    hidden = [line for line in SUITE_ROWS if "nothing hidden" not in line.label]
    panels = {line.label: curves(rows, line.env, line.metric) for line in hidden}
    fig = plot(panels, {line.label: line.metric for line in hidden},
               title="The hidden-task suite: LC-SAC against SAC, the oracle, SAC + history and rsac")
    return figures.save(fig, data / "suite" / "today.png", formats=(".png",), dpi=110)


# Meta-World tables drawn with their held-out goals: table -> (its env, the figure's title)
META_WORLD = {"push-1m": ("metaworld_push-v3-10_object=fixed", "push-v3-10 at 1e6 steps, object fixed, goal hidden"),
              "reach-rerun": ("metaworld_reach-v3-10_object=fixed", "reach-v3-10, object fixed, goal hidden")}


def metaworld_figure(data: Path, name: str) -> Path | None:
    """A Meta-World table's runs as far as they got: success on the training and on the held-out goals, and
    the return, one line per algorithm (docs/results/metaworld/NAME.png; none while the table is not there)."""
    env, title = META_WORLD[name]
    path = data / "tables" / f"{name}.csv"
    if not path.exists():
        return None
    rows = read_table(path)
    metrics = {"success, training goals": "success", "success, held-out goals": "held_out_success",
               "return, training goals": "return"}
    panels = {panel: curves(rows, env, metric) for panel, metric in metrics.items()}
    fig = plot(panels, metrics, title=f"Meta-World ML1 {title}")
    (data / "metaworld").mkdir(exist_ok=True)
    return figures.save(fig, data / "metaworld" / f"{name}.png", formats=(".png",), dpi=110)


ADAPT_ALGORITHMS = ("LC-SAC", "rsac", "SAC-history-3", "SAC")
ADAPT_REFERENCE = "SAC"  # the gap is measured from its reward: it settles at 0 by definition
ADAPT_KINDS = {"adaptation_start": "episode start", "adaptation_within": "within an episode"}


def interval_text(lo: float, hi: float) -> str:
    """A time's range over resampled episodes as a table shows it: "episodes 60–150", "episodes 60–never";
    empty where no resample gets there."""
    if not np.isfinite(lo):
        return ""
    return f"episodes {lo:.0f}–{hi:.0f}" if np.isfinite(hi) else f"episodes {lo:.0f}–never"


def adaptation_cell(times: list[float], settled: list[float], lows: list[float], highs: list[float]) -> str:
    """One variant's adaptation after one kind of change, over its seeds (one value each): the mean ± std of
    the times that get there (NaN: never) or `never`, how many seeds got there where not all, the time's
    range over resampled episodes (the lowest seed's low to the highest seed's high) where given, and the
    mean share of the gap it settles at where given."""
    reached = [v for v in times if np.isfinite(v)]
    cell = f"{np.mean(reached):.1f} ± {np.std(reached):.1f}" if reached else "never"
    if reached and len(reached) < len(times):
        cell += f" ({len(reached)} of {len(times)} seeds)"
    spread = interval_text(min(lows), max(highs)) if lows and highs else ""
    if spread:
        cell += f" ({spread})"
    settled = [v for v in settled if np.isfinite(v)]
    if settled:
        cell += f", settles at {np.mean(settled):.0%}"
    return cell


def adaptation_block(data: Path) -> str:
    """Steps until each agent closes 90 % of the SAC-to-oracle gap after a hidden change (`lcsac adapt`
    tables under docs/results/adaptation/), env × kind of change × algorithm: mean ± std over the seeds
    that get there, `never`, or how many of the seeds got there, and where the table has it the time's
    range over resampled episodes; then the mean share of the gap it settles at (over the second half of
    the steps after the change)."""
    values: dict[tuple[str, str, str], list[float]] = {}  # (env, metric, algorithm) -> one value per seed
    for path in sorted((data / "adaptation").glob("*/adaptation.csv")):
        for r in read_table(path):
            values.setdefault((r["env"], r["metric"], r["algorithm"]), []).append(r["value"])
    order = [line.env for line in SUITE_ROWS]
    envs = sorted({env for env, _, _ in values}, key=lambda e: (order.index(e) if e in order else len(order), e))
    out = ["| env | after | " + " | ".join(ADAPT_ALGORITHMS) + " |", "| --- | --- |" + " --- |" * len(ADAPT_ALGORITHMS)]
    for env in envs:
        for metric, title in ADAPT_KINDS.items():
            cells = []
            for algorithm in ADAPT_ALGORITHMS:
                times = values.get((env, metric, algorithm), [])
                settled = [] if algorithm == ADAPT_REFERENCE else \
                    values.get((env, metric.replace("adaptation", "settled"), algorithm), [])
                cells.append(adaptation_cell(times, settled, values.get((env, metric + "_lo", algorithm), []),
                                             values.get((env, metric + "_hi", algorithm), [])) if times else "-")
            if any(c != "-" for c in cells):
                out.append(f"| {env} | {title} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def held_out_block(data: Path) -> str:
    """Success on ML1's held-out goals beside the training goals at each Meta-World run's last evaluation:
    every tidy table under docs/results/tables with held-out evaluations, a line per (table, env,
    algorithm), mean ± std over seeds, and the ratio of the two means."""
    out = ["| table | env (steps) | algorithm | training goals | held-out goals | held-out / training |",
           "| --- | --- | --- | --- | --- | --- |"]
    for path in sorted((data / "tables").glob("*.csv")):
        rows = [r for r in read_table(path) if r["metric"] in ("success", "held_out_success")]
        held = sorted({(r["env"], r["algorithm"]) for r in rows if r["metric"] == "held_out_success"})
        for env in sorted({e for e, _ in held}):
            train, test = finals(rows, env, "success"), finals(rows, env, "held_out_success")
            for algorithm in (a for e, a in held if e == env):
                t, h = train[algorithm], test[algorithm]
                ratio = f"{h.values.mean() / t.values.mean():.2f}" if t.values.mean() > 0 else "-"
                out.append(f"| {path.stem} | {env} ({h.step // 1000}k) | {algorithm} | {t.cell(2)} | "
                           f"{h.cell(2)} | {ratio} |")
    return "\n".join(out) + "\n"


# drawn by `lcsac report` (not checked)
FIGURES: dict[str, Callable[[Path], Path | None]] = {"suite": suite_figure} | {
    name: (lambda data, name=name: metaworld_figure(data, name)) for name in META_WORLD}
# name -> (the tidy tables' directory -> the block's text)
BLOCKS: dict[str, Callable[[Path], str]] = {"suite": suite_block, "adaptation": adaptation_block,
                                            "held-out": held_out_block}


def render(text: str, data: Path) -> tuple[str, list[str]]:
    """`text` with every known block regenerated, and the names of the blocks that changed."""
    changed = []

    def replace(m: re.Match) -> str:
        name = m.group("name")
        if name not in BLOCKS:
            raise KeyError(f"no report block named {name!r} (known: {', '.join(BLOCKS)})")
        body = BLOCKS[name](data)
        if body != m.group("body"):
            changed.append(name)
        return m.group(1) + body + m.group(4)

    return BLOCK.sub(replace, text), changed


def report(root: Path, check: bool) -> list[str]:
    """Regenerate (or with `check`, compare) every block of README.md and docs/**/*.md under `root` from
    the tidy tables in docs/results, and without `check` redraw the figures; returns 'file: block' for each
    block that differs."""
    data = root / "docs" / "results"
    if not check:
        for draw in FIGURES.values():
            draw(data)
    differs = []
    for path in [root / "README.md", *sorted((root / "docs").rglob("*.md"))]:
        text = path.read_text()
        if "<!-- report:" not in text:
            continue
        new, changed = render(text, data)
        differs += [f"{path.relative_to(root)}: {name}" for name in changed]
        if changed and not check:
            atomic.write_text(path, new)
    return differs
