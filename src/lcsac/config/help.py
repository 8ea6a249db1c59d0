"""How the config fields are explained: `lcsac train --help` grouped by section, and where the lcsac
defaults depart from the paper, with the reason in a phrase (docs/decisions.md has the measurements).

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


# Where the lcsac defaults depart from the paper, in a phrase each (docs/decisions.md has the measurements).
DEPARTURES: dict[str, str] = {
    "encoder_objective": "reward decoding carries the task where in-batch InfoNCE can be won by the position",
    "encoder_lr": "at 3e-4 the encoder did not learn a useful context within a short run",
    "encoder_hidden": "a third of the encoder update's cost; 128 units learned no better",
    "context_warmup_updates": "SAC starts from a context that already carries the task",
    "context_updates_per_step": "keeps LC-SAC's step within 1.5x SAC's at the same return",
    "refresh_contexts": "SAC learns from the contexts of the encoder it acts with",
    "context_squash": "an unbounded context grows until SAC diverges",
    "bootstrap_context": "at an episode's first step c' already names the task the empty window did not",
    "critic_layer_norm": "LC-SAC's critic is steep in c; LayerNorm after the first layer keeps it stable",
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
                lines.append(f"      paper: {differ[f.name][1]!r} ({DEPARTURES.get(f.name, 'docs/decisions.md')})")
    return "\n".join(lines)
