"""How well each variant's critic fits its TD targets, read off train.csv: `loss_q` (the twin critics' mean
squared TD error over each logged interval) and the policy's `entropy`, at a quarter, half and the last tenth of
each run, seed means, and the loss against the oracle's and SAC's on the same env.

    python scripts/critic_error.py RESULTS [RESULTS ...] [--variants SAC oracle LC-SAC]

A context the critic reads as noise shows here as a TD error far above the oracle's (which is told the task,
so its targets carry no uncertainty about it) and SAC's (which is told nothing, and averages over tasks);
`scripts/td_errors.py` then says where in an episode the error sits. RESULTS: directories of
`<env>/<variant>/seed*/` runs, as `lcsac summarize` reads them.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from lcsac.experiments.plotting import read_eval
from lcsac.experiments.suite_targets import gather
from lcsac.training import run_dir as run_files

REFERENCES = ("oracle", "SAC")  # the variants every other one is read against (--references)

POINTS = {"25%": (0.2, 0.3), "50%": (0.45, 0.55), "last 10%": (0.9, 1.0)}  # shares of the run's last step


def at(train_csv: Path, column: str) -> dict[str, float]:
    """The mean of `column` over each of POINTS' stretches of the run (NaN where the run logs none)."""
    steps, values = read_eval(train_csv, column)
    if not len(steps):
        return {name: float("nan") for name in POINTS}
    found = {}
    for name, (lo, hi) in POINTS.items():
        inside = (steps >= lo * steps[-1]) & (steps <= hi * steps[-1])
        found[name] = float(values[inside].mean()) if inside.any() else float("nan")
    return found


def rows(dirs: list[Path], variants: list[str] | None = None, references: tuple[str, ...] = REFERENCES
         ) -> list[dict]:
    """One row per env and variant: seeds, seed means of loss_q and entropy at POINTS, and the last tenth's
    loss_q over each reference's (the oracle's and SAC's; None without them)."""
    out = []
    for env, found in gather(dirs).items():
        means = {}
        for variant, runs in found.items():
            runs = [r for r in runs if (r / run_files.TRAIN).exists()]
            if not runs or (variants and variant not in variants and variant not in references):
                continue
            loss = [at(r / run_files.TRAIN, "loss_q") for r in runs]
            entropy = [at(r / run_files.TRAIN, "entropy") for r in runs]
            means[variant] = {"env": env, "variant": variant, "seeds": len(runs),
                              **{f"loss_q {k}": float(np.nanmean([x[k] for x in loss])) for k in POINTS},
                              **{f"entropy {k}": float(np.nanmean([x[k] for x in entropy])) for k in POINTS}}
        reference = {name: means.get(name, {}).get("loss_q last 10%") for name in references}
        for variant, row in means.items():
            if variants and variant not in variants:
                continue
            for name, loss in reference.items():
                row[f"x {name}"] = row["loss_q last 10%"] / loss if loss else None
            out.append(row)
    return out


def table(found: list[dict], references: tuple[str, ...] = REFERENCES) -> str:
    head = ["env", "variant", "seeds", *(f"loss_q {k}" for k in POINTS), *(f"x {name}" for name in references),
            *(f"entropy {k}" for k in POINTS)]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for r in found:
        cells = [r["env"], r["variant"], str(r["seeds"])]
        cells += ["-" if r[k] is None else f"{r[k]:.2f}" if k.startswith("entropy") else f"{r[k]:.3g}"
                  for k in head[3:]]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results", nargs="+", type=Path)
    parser.add_argument("--variants", nargs="+", help="only these variants (the references are always read)")
    parser.add_argument("--references", nargs="+", default=list(REFERENCES),
                        help="the variants the others are read against (default: oracle SAC)")
    args = parser.parse_args()
    references = tuple(args.references)
    found = rows(args.results, args.variants, references)
    if not found:
        raise SystemExit("no runs with a train.csv under " + ", ".join(map(str, args.results)))
    print(table(found, references))


if __name__ == "__main__":
    main()
