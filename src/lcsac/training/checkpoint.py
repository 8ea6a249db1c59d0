"""Checkpoints that resume a run exactly and load without executing code.

A checkpoint is a directory: `agent.pt` (tensors and plain containers only, read with
`torch.load(weights_only=True)`), `buffers.npz` (read with `allow_pickle=False`) and `meta.json`
(step, counters, every RNG state, the config). It is written whole into `NAME.tmp/`, each file fsynced,
then swapped in by renames; the previous checkpoint is kept as `NAME.old/` until the swap is done, so a
kill at any moment leaves one complete checkpoint that `load` finds.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from lcsac.training.run_dir import AGENT, BUFFERS, META, OLD, TMP

FORMAT_VERSION = 3  # meta.json holds the algorithm's own counters under "algorithm"


class CheckpointError(ValueError):
    """A checkpoint that is missing, unreadable, unsafe or from an incompatible run."""


def _fsync_write(path: Path, write) -> None:
    with path.open("wb") as handle:
        write(handle)
        handle.flush()
        os.fsync(handle.fileno())


def save(directory: Path, state: dict, meta: dict, arrays: dict[str, np.ndarray] | None = None,
         guard: Callable[[], None] | None = None) -> None:
    """Write a complete checkpoint to `directory`, atomically replacing any previous one; `guard` (the
    lock's check) is called before anything is written and again before the swap."""
    if guard is not None:
        guard()
    tmp, old = directory.with_name(directory.name + TMP), directory.with_name(directory.name + OLD)
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    _fsync_write(tmp / AGENT, lambda h: torch.save(state, h))
    if arrays is not None:
        _fsync_write(tmp / BUFFERS, lambda h: np.savez(h, **arrays))
    meta = {"format_version": FORMAT_VERSION, **meta}
    _fsync_write(tmp / META, lambda h: h.write(json.dumps(meta).encode()))
    _fsync_dir(tmp)
    if guard is not None:
        guard()
    if directory.exists():
        shutil.rmtree(old, ignore_errors=True)
        os.replace(directory, old)
    os.replace(tmp, directory)
    _fsync_dir(directory.parent)
    shutil.rmtree(old, ignore_errors=True)


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def find(directory: Path) -> Path | None:
    """The complete checkpoint at `directory`, or the previous one if a save was cut short."""
    for candidate in (directory, directory.with_name(directory.name + OLD)):
        if (candidate / META).exists():
            return candidate
    return None


def load(directory: Path, device: str = "cpu", with_arrays: bool = True
         ) -> tuple[dict, dict, dict[str, np.ndarray] | None]:
    """(state, meta, arrays). Never unpickles arbitrary objects; refuses other formats clearly."""
    found = find(directory)
    if found is None:
        raise CheckpointError(f"{directory}: no checkpoint there")
    try:
        meta = json.loads((found / META).read_text())
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise CheckpointError(f"{found / META}: not a JSON checkpoint description; refused") from None
    if not isinstance(meta, dict) or meta.get("format_version") != FORMAT_VERSION:
        version = meta.get("format_version") if isinstance(meta, dict) else None
        raise CheckpointError(f"{found}: checkpoint format {version} (written by lcsac "
                              f"{meta.get('lcsac_version') if isinstance(meta, dict) else '?'}) is not "
                              f"format {FORMAT_VERSION}, the one this lcsac reads")
    try:
        state = torch.load(found / AGENT, map_location=device, weights_only=True)
    except Exception as e:  # UnpicklingError for anything but tensors and plain containers
        raise CheckpointError(f"{found / AGENT}: refused to load ({type(e).__name__}): "
                              "not a plain tensor checkpoint") from None
    arrays = None
    if with_arrays and (found / BUFFERS).exists():
        try:
            with np.load(found / BUFFERS, allow_pickle=False) as npz:
                arrays = {key: npz[key] for key in npz.files}
        except Exception as e:  # ValueError for pickled object arrays or a pickle in disguise
            raise CheckpointError(f"{found / BUFFERS}: refused to load ({type(e).__name__}): "
                                  "not a plain array file") from None
    return state, meta, arrays


# ---------------------------------------------------------------------- RNG states as JSON
def generator_state(rng: np.random.Generator) -> dict[str, Any]:
    return rng.bit_generator.state


def set_generator_state(rng: np.random.Generator, state: dict[str, Any]) -> None:
    rng.bit_generator.state = state


def global_rng_state() -> dict[str, Any]:
    import random

    version, internal, gauss = random.getstate()
    name, keys, pos, has_gauss, cached = np.random.get_state()
    return {"python": [version, list(internal), gauss],
            "numpy": [name, keys.tolist(), int(pos), int(has_gauss), float(cached)]}


def set_global_rng_state(state: dict[str, Any]) -> None:
    import random

    version, internal, gauss = state["python"]
    random.setstate((version, tuple(internal), gauss))
    name, keys, pos, has_gauss, cached = state["numpy"]
    np.random.set_state((name, np.asarray(keys, dtype=np.uint32), pos, has_gauss, cached))
