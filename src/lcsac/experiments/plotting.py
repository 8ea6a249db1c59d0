"""Curves, tables and figures of a results directory (`lcsac plot`, `lcsac summarize`).

A results directory holds run directories at `<env>/<variant>/seed<k>/eval.csv` (what `lcsac run`
writes). Each curve is the mean over seeds with a shaded band of ±½ std (the paper's convention),
x = env steps, on the steps every seed has reached. Where one evaluation is noisy, read the second-half
mean (each seed's mean over its evaluations from half the last step on) beside the final step's.
"""

from __future__ import annotations

import csv
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lcsac.figures import pyplot
from lcsac.training import run_dir as run_files
from lcsac.training.logger import METRICS


@dataclass
class Curve:
    steps: np.ndarray
    values: np.ndarray  # [seeds, steps]: each seed's curve; mean, std and seeds come from it
    final_probe: list[float] = field(default_factory=list)  # each seed's last probe_r2 (where reported)
    wall_s: list[float] = field(default_factory=list)  # each seed's wall time at its last evaluation

    @property
    def mean(self) -> np.ndarray:
        return self.values.mean(0)

    @property
    def std(self) -> np.ndarray:
        return self.values.std(0)

    @property
    def seeds(self) -> int:
        return len(self.values)


def read_eval(path: Path, column: str) -> tuple[np.ndarray, np.ndarray]:
    with path.open() as f:
        rows = [row for row in csv.DictReader(f) if row.get(column) not in (None, "")]
    return np.array([int(r["step"]) for r in rows]), np.array([float(r[column]) for r in rows])


def _last(path: Path, column: str) -> float | None:
    steps, values = read_eval(path, column)
    return float(values[-1]) if len(values) else None


def run_dirs(results: Path) -> list[tuple[str, str, Path]]:
    """(env, variant, run dir) of every `<env>/<variant>/seed*/eval.csv` under `results`, by path; a run
    that failed (its failed.json) is left out, and said so on stderr."""
    found = []
    for path in sorted(Path(results).glob(f"*/*/seed*/{run_files.EVAL}")):
        if (path.parent / run_files.FAILED).exists():
            print(f"lcsac: leaving out {path.parent.relative_to(results)}: it failed "
                  f"(see its {run_files.FAILED})", file=sys.stderr)
            continue
        found.append((path.parts[-4], path.parts[-3], path.parent))
    return found


def collect(results: Path, metric: str = "return") -> dict[str, dict[str, Curve]]:
    """{env: {variant: Curve}} over every `<env>/<variant>/seed*/eval.csv` under `results`; a run that
    failed (its failed.json) is left out, and said so on stderr."""
    column = METRICS[metric]
    grouped: dict[tuple[str, str], list[tuple[np.ndarray, np.ndarray]]] = {}
    extras: dict[tuple[str, str], tuple[list[float], list[float]]] = {}
    for env, variant, run in run_dirs(results):
        path = run / run_files.EVAL
        steps, values = read_eval(path, column)
        if len(steps):
            grouped.setdefault((env, variant), []).append((steps, values))
            probe, wall = extras.setdefault((env, variant), ([], []))
            for target, name in ((probe, "probe_r2"), (wall, "wall_s")):
                value = _last(path, name)
                if value is not None:
                    target.append(value)
    curves: dict[str, dict[str, Curve]] = {}
    for (env, variant), seeds in grouped.items():
        common = sorted(set.intersection(*(set(s.tolist()) for s, _ in seeds)))
        table = np.array([[dict(zip(s.tolist(), v.tolist(), strict=True))[step] for step in common]
                          for s, v in seeds])
        curves.setdefault(env, {})[variant] = Curve(np.array(common), table, *extras[(env, variant)])
    return curves


def summary_rows(curves: dict[str, dict[str, Curve]], threshold: float | None = None) -> list[dict]:
    """Per env and variant: final mean ± std, the second-half mean ± std (each seed's mean over the
    evaluations from half the last step on, then over seeds), area under the curve (as the mean over the x range), the
    first step where the mean reaches `threshold`, the largest fall of the mean between two consecutive
    evaluations after the first fifth of the steps (a collapse), the final probe_r2 (mean ± std over seeds)
    and the mean wall time of a run."""
    rows = []
    for env, variants in curves.items():
        for variant, c in variants.items():
            span = c.steps[-1] - c.steps[0]
            auc = float(np.trapezoid(c.mean, c.steps) / span) if span > 0 else float(c.mean[0])
            reached = np.flatnonzero(c.mean >= threshold) if threshold is not None else []
            late = c.steps[1:] > c.steps[0] + span / 5
            falls = (c.mean[:-1] - c.mean[1:])[late]
            second_half = c.values[:, c.steps >= c.steps[-1] / 2].mean(1)
            rows.append({"env": env, "variant": variant, "seeds": c.seeds, "final_step": int(c.steps[-1]),
                         "final_mean": float(c.mean[-1]), "final_std": float(c.std[-1]),
                         "late_mean": float(second_half.mean()), "late_std": float(second_half.std()), "auc": auc,
                         "steps_to_threshold": int(c.steps[reached[0]]) if len(reached) else None,
                         "worst_drop": float(max(falls.max(), 0.0)) if len(falls) else None,
                         "probe_r2": float(np.mean(c.final_probe)) if c.final_probe else None,
                         "probe_r2_std": float(np.std(c.final_probe)) if c.final_probe else None,
                         "wall_s": float(np.mean(c.wall_s)) if c.wall_s else None})
    return rows


def format_table(rows: list[dict]) -> str:
    lines = ["| env | variant | seeds | final step | final mean ± std | second-half mean ± std | AUC "
             "| steps to threshold | worst drop | final probe_r2 | wall s/run |", "|---" * 11 + "|"]
    for r in rows:
        reached = "-" if r["steps_to_threshold"] is None else f"{r['steps_to_threshold']:,}"
        drop = "-" if r.get("worst_drop") is None else f"{r['worst_drop']:.2f}"
        probe = "-" if r.get("probe_r2") is None else f"{r['probe_r2']:.2f} ± {r['probe_r2_std']:.2f}"
        wall = "-" if r.get("wall_s") is None else f"{r['wall_s']:.0f}"
        lines.append(f"| {r['env']} | {r['variant']} | {r['seeds']} | {r['final_step']:,} "
                     f"| {r['final_mean']:.3f} ± {r['final_std']:.3f} | {r['late_mean']:.3f} ± {r['late_std']:.3f} "
                     f"| {r['auc']:.3f} | {reached} | {drop} | {probe} | {wall} |")
    return "\n".join(lines)


def plot(curves: dict[str, dict[str, Curve]], metric: str | dict[str, str] = "return", title: str | None = None):
    """One panel per environment, one curve per variant: mean ± ½ std over seeds. `metric` names what the
    curves are, one for every panel or {env: metric} (a panel not named is a return)."""
    plt = pyplot()

    envs = list(curves)
    cols = min(len(envs), 3)
    rows = (len(envs) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    for ax, env in zip(axes.flat, envs, strict=False):
        for variant, c in curves[env].items():
            (line,) = ax.plot(c.steps, c.mean, label=f"{variant} ({c.seeds})", linewidth=1.6)
            ax.fill_between(c.steps, c.mean - 0.5 * c.std, c.mean + 0.5 * c.std, alpha=0.2,
                            color=line.get_color(), linewidth=0)
        ax.set_title(env, fontsize=10)
        ax.set_xlabel("env steps", fontsize=9)
        shown = metric.get(env, "return") if isinstance(metric, dict) else metric
        ax.set_ylabel(("success rate" if "success" in shown else "return")
                      + (", held-out tasks" if shown.startswith("held_out") else ""), fontsize=9)
        if "success" in shown:
            ax.set_ylim(-0.03, 1.03)  # a rate: the whole range, so that 0.1 does not look like 1
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    for ax in list(axes.flat)[len(envs):]:
        ax.axis("off")
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig
