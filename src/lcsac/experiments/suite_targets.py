"""The hidden-task suite's targets read off results directories (`lcsac summarize DIR --targets`).

Per env and candidate variant: how much of the gap from SAC to the oracle it closes at the final step, its
distance to recurrent SAC in standard deviations, whether every seed's context is alive at the end
(`saturated` in train.csv) and whether any seed collapsed. The grid's yaml names which of its variants
play the references (`roles:`, see `Roles`); every other variant (LC-SAC, a lever) is a candidate, and so
is the recurrent peer itself. An env without an oracle (plain MuJoCo, nothing hidden) reads a
candidate as a fraction of SAC's final mean instead. Where the env also has `SAC-ln` (SAC with LC-SAC's
LayerNorm critic), each candidate is read against it too (*over SAC-ln*, for information, not a target):
what a candidate adds over SAC with the same critic, the context's own share, up to `oracle-ln` (the
oracle with that critic) where the env has it, else the oracle. Reference directories supply
the roles a screen did not run (the first directory holding an (env, variant) wins).
"""

from __future__ import annotations

import csv
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from lcsac import atomic
from lcsac.config import ConfigError
from lcsac.experiments.plotting import METRICS, read_eval, run_dirs
from lcsac.figures import pyplot, save
from lcsac.training import run_dir as run_files


@dataclass(frozen=True)
class Roles:
    """Which variants of a grid are its references: SAC, the oracle, the recurrent peer, and SAC and the
    oracle with LC-SAC's LayerNorm critic (all but SAC optional). A grid's yaml names them, e.g.
    `roles: {sac: SAC, oracle: oracle, peer: rsac}`."""

    sac: str
    oracle: str | None = None
    peer: str | None = None
    sac_ln: str | None = None
    oracle_ln: str | None = None

    @classmethod
    def of(cls, results: Path) -> Roles:
        """The roles in `results/experiment.yaml` (the grid's record of its yaml)."""
        path = results / "experiment.yaml"
        spec = yaml.safe_load(path.read_text()) if path.exists() else {}
        roles = (spec or {}).get("roles")
        if not isinstance(roles, dict) or "sac" not in roles:
            raise ConfigError(f"{path}: --targets needs the grid's roles, e.g. roles: {{sac: SAC, oracle: oracle, "
                              "peer: rsac}")
        return cls(**roles)
GAP_TARGET = 0.6  # a candidate closes at least this fraction of the SAC-to-oracle gap
PLAIN_TARGET = 0.9  # where nothing is hidden: at least this fraction of SAC's final mean
SATURATED_LIMIT = 0.5  # every seed's last encoder update has fewer saturated context entries than this
COLLAPSE_FRACTION = 0.25  # a fall between two evaluations of more than this fraction of the gap


def gather(dirs: list[Path]) -> dict[str, dict[str, list[Path]]]:
    """{env: {variant: [run dirs]}} over `<env>/<variant>/seed*/eval.csv`, failed runs left out; for each
    (env, variant) the runs of the first directory that has any."""
    found: dict[str, dict[str, list[Path]]] = {}
    for results in dirs:
        here: dict[tuple[str, str], list[Path]] = {}
        for env, variant, run in run_dirs(Path(results)):
            here.setdefault((env, variant), []).append(run)
        for (env, variant), runs in here.items():
            found.setdefault(env, {}).setdefault(variant, runs)
    return found


def finals(runs: list[Path], column: str, step: int | None = None) -> tuple[np.ndarray, list[Path], int]:
    """Each seed's value at `step` (by default the last evaluation step of the variant's furthest seed), the
    runs it comes from and the step; seeds short of it (still running, or stopped) are left out, and said so
    on stderr."""
    curves = [(run, *read_eval(run / run_files.EVAL, column)) for run in runs]
    if step is None:
        step = max((int(steps[-1]) for _, steps, _ in curves if len(steps)), default=0)
    short = [run for run, steps, _ in curves if not np.any(steps == step)]
    for run in short:
        print(f"lcsac: leaving out {run}: it has not reached step {step}", file=sys.stderr)
    kept = [(run, values[steps == step][0]) for run, steps, values in curves if np.any(steps == step)]
    return np.array([value for _, value in kept]), [run for run, _ in kept], step


def worst_fall(steps: np.ndarray, values: np.ndarray) -> float:
    """The largest fall from one evaluation to the next after the first fifth of the steps (0: none)."""
    if len(steps) < 2:
        return 0.0
    late = steps[1:] > steps[0] + (steps[-1] - steps[0]) / 5
    falls = (values[:-1] - values[1:])[late]
    return float(max(falls.max(), 0.0)) if len(falls) else 0.0


def collapsed(steps: np.ndarray, values: np.ndarray, gap: float) -> bool:
    """After the first fifth of the steps, an evaluation more than COLLAPSE_FRACTION x gap below the one
    before (the issue's definition, per seed)."""
    return gap > 0 and worst_fall(steps, values) > COLLAPSE_FRACTION * gap


def reference_falls(dirs: list[Path], roles: Roles, metric: str = "return") -> list[dict]:
    """The collapse rule applied to the references (SAC, the oracle) of each env with both: how many of
    their seeds it would flag and their worst fall, against the rule's limit. Where the oracle itself is
    flagged, the rule is measuring the evaluation's noise as much as a candidate's collapses."""
    column = METRICS[metric]
    out = []
    for env, variants in gather(dirs).items():
        if roles.sac not in variants or roles.oracle not in variants:
            continue
        sac, _, step = finals(variants[roles.sac], column)  # the oracle read at SAC's final step, as in `rows`
        gap = float(finals(variants[roles.oracle], column, step)[0].mean() - sac.mean())
        if gap <= 0:
            continue
        for role in (roles.oracle, roles.sac):
            curves = [read_eval(r / run_files.EVAL, column) for r in variants[role]]
            out.append({"env": env, "variant": role, "seeds": len(curves), "limit": COLLAPSE_FRACTION * gap,
                        "flagged": sum(collapsed(*curve, gap) for curve in curves),
                        "worst_fall": max(worst_fall(*curve) for curve in curves)})
    return out


def final_saturation(run: Path) -> float | None:
    """`saturated` of the run's last encoder update logged in train.csv (None: no context, or no log)."""
    path = run / run_files.TRAIN
    if not path.exists():
        return None
    with path.open() as f:
        values = [row["saturated"] for row in csv.DictReader(f) if row.get("saturated") not in (None, "")]
    return float(values[-1]) if values else None


def probe_figures(runs: list[Path]) -> tuple[float | None, float | None]:
    """Mean probe_r2 and probe_floor over the seeds' probe.json (`lcsac probe RUN --floor`), where present."""
    found = [json.loads((r / run_files.PROBE).read_text()) for r in runs if (r / run_files.PROBE).exists()]
    means = []
    for key in ("probe_r2", "probe_floor"):
        values = [f[key] for f in found if f.get(key) is not None]
        means.append(float(np.mean(values)) if values else None)
    return means[0], means[1]


def rows(dirs: list[Path], roles: Roles, metric: str = "return") -> list[dict]:
    """One row per env and candidate, with the targets it misses in `missed` (empty: all met)."""
    column = METRICS[metric]
    out = []
    for env, variants in gather(dirs).items():
        if roles.sac not in variants:
            continue
        # every variant is read at SAC's final step: one stopped short is left out, never compared at its own
        sac, _, step = finals(variants[roles.sac], column)
        oracle, rsac, sac_ln, oracle_ln = (finals(variants[r], column, step)[0] if r in variants else None
                                           for r in (roles.oracle, roles.peer, roles.sac_ln, roles.oracle_ln))
        sac_ln = None if sac_ln is None else float(sac_ln.mean())
        oracle_ln = (float(oracle_ln.mean()) if oracle_ln is not None
                     else None if oracle is None else float(oracle.mean()))  # else the oracle, read above
        gap = float(oracle.mean() - sac.mean()) if oracle is not None else None
        for variant, runs in variants.items():
            if variant in (roles.sac, roles.oracle, roles.oracle_ln):
                continue
            x, runs, _ = finals(runs, column, step)
            if not len(x):
                continue
            row = {"env": env, "variant": variant, "seeds": len(x), "final_mean": float(x.mean()),
                   "final_std": float(x.std()), "sac": float(sac.mean()),
                   "oracle": None if oracle is None else float(oracle.mean()), "gap_closed": None,
                   "of_sac": None, "over_sac_ln": None, "of_sac_ln": None, "vs_rsac_sd": None, "max_saturated": None,
                   "collapsed_seeds": 0, "missed": [], "seed_scores": []}
            row["probe_r2"], row["probe_floor"] = probe_figures(runs)
            if gap is not None and gap > 0:
                row["gap_closed"] = (row["final_mean"] - row["sac"]) / gap
                row["seed_scores"] = [(float(v) - row["sac"]) / gap for v in x]
                if row["gap_closed"] < GAP_TARGET:
                    row["missed"].append(f"gap {row['gap_closed']:.0%} < {GAP_TARGET:.0%}")
                row["collapsed_seeds"] = sum(collapsed(*read_eval(r / run_files.EVAL, column), gap) for r in runs)
                if row["collapsed_seeds"]:
                    row["missed"].append(f"collapse in {row['collapsed_seeds']}/{len(runs)} seeds")
            elif oracle is None and row["sac"] != 0:
                row["of_sac"] = row["final_mean"] / row["sac"] if row["sac"] > 0 else None
                row["seed_scores"] = [float(v) / row["sac"] for v in x] if row["sac"] > 0 else []
                if row["of_sac"] is not None and row["of_sac"] < PLAIN_TARGET:
                    row["missed"].append(f"{row['of_sac']:.2f} x SAC < {PLAIN_TARGET}")
            if sac_ln is not None and variant != roles.sac_ln:
                if oracle_ln is not None and oracle_ln > sac_ln:
                    row["over_sac_ln"] = (row["final_mean"] - sac_ln) / (oracle_ln - sac_ln)
                elif sac_ln > 0:  # no oracle above it (plain MuJoCo, or an oracle it beats): a fraction
                    row["of_sac_ln"] = row["final_mean"] / sac_ln
            if rsac is not None and variant != roles.peer and min(len(rsac), len(x)) >= 2:  # a spread to measure in
                sd = float(np.sqrt((x.var() + rsac.var()) / 2))  # pooled over the two variants' seeds
                if sd > 0:
                    row["vs_rsac_sd"] = (row["final_mean"] - float(rsac.mean())) / sd
                    if row["vs_rsac_sd"] < -1:
                        row["missed"].append(f"{-row['vs_rsac_sd']:.1f} sd behind rsac")
            saturation = [s for s in map(final_saturation, runs) if s is not None]
            if saturation:
                row["max_saturated"] = max(saturation)
                if row["max_saturated"] >= SATURATED_LIMIT:
                    row["missed"].append(f"saturated {row['max_saturated']:.2f}")
            out.append(row)
    return out


def format_rows(table: list[dict]) -> str:
    def f(value, spec):
        return "-" if value is None else format(value, spec)

    def over(r):  # a share of the gap from SAC-ln to the oracle, else a fraction of SAC-ln's mean
        if r["over_sac_ln"] is not None:
            return f(r["over_sac_ln"], ".0%")
        return "-" if r["of_sac_ln"] is None else f"{r['of_sac_ln']:.2f}×"

    ln = any(r["over_sac_ln"] is not None or r["of_sac_ln"] is not None for r in table)  # where SAC-ln ran
    lines = ["| env | variant | seeds | final mean ± std | SAC | oracle | gap closed | × SAC | "
             + ("over SAC-ln | " if ln else "") + "vs rsac (sd) | max saturated | probe (floor) | targets |",
             "|---" * (13 if ln else 12) + "|"]
    for r in table:
        verdict = "met" if not r["missed"] else "; ".join(r["missed"])
        lines.append(f"| {r['env']} | {r['variant']} | {r['seeds']} | {r['final_mean']:.2f} ± {r['final_std']:.2f} "
                     f"| {r['sac']:.2f} | {f(r['oracle'], '.2f')} | {f(r['gap_closed'], '.0%')} "
                     f"| {f(r['of_sac'], '.2f')} | " + (f"{over(r)} | " if ln else "")
                     + f"{f(r['vs_rsac_sd'], '+.1f')} | {f(r['max_saturated'], '.2f')} "
                     f"| {f(r['probe_r2'], '.2f')} ({f(r['probe_floor'], '.2f')}) | {verdict} |")
    return "\n".join(lines)


def figure(table: list[dict]):
    """One panel per env: each candidate's score against its target, a bar for the seeds' mean and a dot per
    seed; the score is the share of the SAC-to-oracle gap closed (0: SAC, 1: the oracle), or, where there is
    no oracle, the fraction of SAC's final mean."""
    plt = pyplot()

    envs = list(dict.fromkeys(r["env"] for r in table))
    fig, axes = plt.subplots(len(envs), 1, figsize=(6.4, 0.9 + 0.42 * max(len(table), 2)), squeeze=False,
                             gridspec_kw={"height_ratios": [sum(r["env"] == e for r in table) for e in envs]})
    for ax, env in zip(axes[:, 0], envs, strict=True):
        here = [r for r in table if r["env"] == env]
        plain = here[0]["gap_closed"] is None
        score, target = ("of_sac", PLAIN_TARGET) if plain else ("gap_closed", GAP_TARGET)
        for i, r in enumerate(here):
            value = r[score]
            if value is None:
                continue
            ax.barh(i, value, color="tab:green" if not r["missed"] else "tab:orange", alpha=0.6, height=0.6)
            ax.plot(r["seed_scores"], [i] * len(r["seed_scores"]), "k.", markersize=5)
            label = f"{value:.2f}" if plain else f"{value:.0%}"
            ax.text(max([value, 0, *r["seed_scores"]]) + 0.02, i, label, va="center", fontsize=8)
        ax.axvline(target, color="k", linestyle="--", linewidth=1)
        scores = [v for r in here for v in [r[score] or 0, *r["seed_scores"]]]
        ax.set_xlim(min(0, *scores) - 0.05, max(1, *scores) + 0.15)
        ax.axvline(0, color="gray", linewidth=0.8)
        ax.set_yticks(range(len(here)), [f"{r['variant']} ({r['seeds']})" for r in here], fontsize=8)
        ax.invert_yaxis()
        ax.set_title(env, fontsize=9)
        ax.set_xlabel("× SAC's final mean" if plain else "share of the gap from SAC (0) to the oracle (1) closed",
                      fontsize=8)
        ax.tick_params(labelsize=8)
        ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    return fig


def write(results: Path, references: list[Path], metric: str = "return", roles: Roles | None = None) -> str:
    """targets.md in `results`; returns its table ('' when no env has a SAC run to measure against). `roles`:
    by default the grid's (`Roles.of(results)`)."""
    roles = roles or Roles.of(results)
    table = rows([results, *references], roles, metric)
    if not table:
        return ""
    text = format_rows(table)
    references_table = "\n".join(
        ["| env | reference | seeds | flagged by the collapse rule | worst fall | limit |", "|---" * 6 + "|"]
        + [f"| {r['env']} | {r['variant']} | {r['seeds']} | {r['flagged']} | {r['worst_fall']:.3g} | {r['limit']:.3g} |"
           for r in reference_falls([results, *references], roles, metric)])
    save(figure(table), results / "targets.png", formats=(".png",))
    refs = "".join(f" `{r}`" for r in references)
    atomic.write_text(results / "targets.md",
        f"# {results.name}: the suite's targets ({metric})\n\n{text}\n\n![targets](targets.png)\n\n"
        f"Values at SAC's final step (seeds and variants short of it are left out). *gap closed*: (candidate − SAC) / "
        f"(oracle − SAC), target "
        f"{GAP_TARGET:.0%}; *× SAC*: where there is no oracle, target {PLAIN_TARGET}; *over SAC-ln* (where "
        f"the env has it): the gap read from SAC with LC-SAC's LayerNorm critic (`SAC-ln`) to the oracle with it "
        f"(`oracle-ln`, else the oracle), the context's own share, not a target (a fraction, ×, where no "
        f"oracle is above SAC-ln); *vs rsac*: difference in "
        f"the two variants' pooled seed std (each with ≥ 2 seeds), target ≥ −1; *max saturated*: the worst "
        f"seed's last encoder update, "
        f"target < {SATURATED_LIMIT}; *probe (floor)*: the seeds' mean probe_r2 and a frozen random "
        f"encoder's on the same episodes (`lcsac probe RUN --floor`, where it was run); a collapse: after a "
        f"fifth of the steps, a seed's evaluation more than "
        f"{COLLAPSE_FRACTION:.0%} of the gap below the one before. In the figure, a bar per candidate "
        f"(green: every target met, orange: one missed), a dot per seed, the target dashed."
        + (f" Roles from{refs}." if refs else "") + "\n\n"
        "The collapse rule applied to the references themselves (where the oracle is flagged too, a "
        "flag says as much about the evaluation's noise as about a collapse):\n\n" + references_table + "\n")
    return text
