"""How the config fields are explained: `lcsac train --help` grouped by section, and where the lcsac
defaults depart from the paper with the measurement that says why (README, "Defaults").

The fields themselves, their defaults and validation live in `lcsac.config`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import fields
from typing import Any

from lcsac.config import PAPER, Config, defaults

# `lcsac train --help` groups the fields: each section starts at its first field (fields are in section order).
SECTIONS = (("run", "preset"), ("SAC (paper eqs. 6-8)", "batch_size"),
            ("context encoder and its objective (paper eqs. 4-5)", "context_dim"),
            ("recurrent SAC (algo=rsac)", "segment_length"),
            ("schedule (Algorithm 1)", "update_start"), ("evaluation, logs and checkpoints", "eval_every"))


def sections() -> dict[str, list[dataclasses.Field]]:
    """section title -> its fields, in order."""
    starts = dict((first, title) for title, first in SECTIONS)
    grouped: dict[str, list[dataclasses.Field]] = {}
    title = SECTIONS[0][0]
    for f in fields(Config):
        title = starts.get(f.name, title)
        grouped.setdefault(title, []).append(f)
    return grouped


# Where the lcsac defaults depart from the paper, and the measurement that says why (README, "Defaults").
DEPARTURES: dict[str, str] = {
    "beta_state": "PointDynamics, 50k: every=25 -15.0 +- 2.3 (5 seeds) against -24.4 (seed 0), per episode -10.2 "
                  "+- 0.2 (5) against -13.0; PointGoal -9.13 +- 0.96 against -9.14 +- 0.81 (5 seeds; the paper "
                  "has none)",
    "encoder_objective": "PointGoal, 20k steps, 2 seeds, same schedule: reward decoding -11.7 +- 1.6, InfoNCE "
                         "-23.0 +- 2.7 (docs/results/screens)",
    "encoder_lr": "with 3e-4 no variant beat SAC in 20k steps (-30 to -38, screen 1); with 3e-3, -10 to -13",
    "encoder_hidden": "the LSTM is the encoder update's cost (21 ms at 128, 7 ms at 64, 1 thread); at 128 the "
                      "reward decoder did not learn in 2000 updates (loss 0.054 vs 0.007)",
    "context_warmup_updates": "no warm-up: -15.0 +- 3.6 at 20k; with it -11.7 +- 1.6 (screen 2)",
    "context_updates_per_step": "keeps LC-SAC within 2x SAC per env step; 500 updates every 5000 steps give "
                                "-10.5 +- 2.2 at 20k (screen 2)",
    "refresh_contexts": "contexts as stored at collection time: -18.6 +- 0.4 at 20k; refreshed -11.7 +- 1.6 "
                        "(screen 3)",
    "context_squash": "unbounded contexts make SAC diverge on PointGoal (|c| ~ 16 after one burst); auto is none "
                      "for rsac: its tanh head died on cheetah-vel (saturated 1.0 by 9k steps, seed 1)",
    "bootstrap_context": "at an episode's first step the window is empty and c' already names the task, so the "
                         "task's whole spread of values lands in that one target: cheetah-vel's TD error 12-20 (SAC, "
                         "the oracle 1.1-1.8), -155, -92 at 300k; with c there 3, and -69, -50 (the oracle -68, "
                         "-54: 98 % of the gap against 45 %); the point rows level or ahead on 5 seeds of 6; "
                         "reach seed 0 success 1.00 at 150k against 0.75; the gear row seed 0 1528 against 1452 "
                         "(screen 15)",
    "beta_presquash": "the defaults' contexts ended saturated on cheetah-vel (0.60), plain HalfCheetah (0.66, 0.60) "
                      "and the gear row (1.0, dead from the warm-up); with the hinge 0.00 on every seed, the return "
                      "level (cheetah-vel -155, -92 against -157, -82; gear 1452, 1742 against 1467, 1726; the point "
                      "rows within their spread; screen 14)",
    "critic_layer_norm": "auto: after the first hidden layer for LC-SAC, whose critic is steep in c (reach-fixed, "
                         "150k, 2 seeds: success 1.00, 0.80; without any the mean squared TD error is 78.6 at 50k "
                         "and LC-SAC collapses); after every layer (the default until screen 9) cheetah-vel never "
                         "learns to run (-396 at 300k; first layer only -157, -82 on seeds 0-1, SAC -199); "
                         "PointGoal -8.1, -9.8 (seeds 0-1); SAC with it: no better (reach 0.325 +- 0.025)",
}


def paper_differences() -> dict[str, tuple[Any, Any]]:
    """field -> (lcsac default, paper value) for every field where the two differ."""
    d = defaults()
    return {key: (d[key], value) for key, value in PAPER.items() if d[key] != value}


def describe_fields() -> str:
    """Every config field with its default and help, for `lcsac train --help`; where the paper's value
    differs, it is given with the measured reason for the departure."""
    lines = []
    differ, default_of = paper_differences(), defaults()
    for title, section in sections().items():
        lines.append(f"\n {title}:")
        for f in section:
            allowed = f" {{{'|'.join(f.metadata['choices'])}}}" if f.metadata["choices"] else ""
            lines.append(f"  {f.name}{allowed} = {default_of[f.name]!r}\n      {f.metadata['help']}")
            if f.name in differ:
                lines.append(f"      paper: {differ[f.name][1]!r} ({DEPARTURES.get(f.name, 'see README')})")
    return "\n".join(lines)
