"""Checkpoints that load without executing code: tensors via `torch.load(weights_only=True)`, metadata
in JSON. Files are written to a temporary name and renamed, so a crash never leaves a half-written one."""

from __future__ import annotations

import json
import os
from pathlib import Path

import torch

FORMAT_VERSION = 1


def _atomic_write(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("wb") as handle:
        write(handle)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def save(directory: Path, state: dict, meta: dict) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    _atomic_write(directory / "agent.pt", lambda h: torch.save(state, h))
    meta = {"format_version": FORMAT_VERSION, **meta}
    _atomic_write(directory / "meta.json", lambda h: h.write(json.dumps(meta, indent=2).encode()))


def load(directory: Path, device: str = "cpu") -> tuple[dict, dict]:
    """(state, meta); refuses a checkpoint of another format, and never unpickles arbitrary objects."""
    meta = json.loads((directory / "meta.json").read_text())
    if meta.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"{directory}: checkpoint format {meta.get('format_version')} is not "
                         f"{FORMAT_VERSION}, the one this lcsac reads")
    try:
        state = torch.load(directory / "agent.pt", map_location=device, weights_only=True)
    except Exception as e:  # torch raises UnpicklingError for anything but tensors and containers
        raise ValueError(f"{directory / 'agent.pt'}: refused to load ({type(e).__name__}): not a plain "
                         "tensor checkpoint") from None
    return state, meta
