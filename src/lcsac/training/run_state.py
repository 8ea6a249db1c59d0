"""A run's progress in one place, and the one pair of functions that saves and restores a whole run.

`RunState` is every counter of the training loop: the single list of what a checkpoint holds besides
the networks, optimisers, replay buffers and RNG states. Adding a counter means adding one field below;
`save_run` writes every field whose metadata does not say `saved=False` into meta.json under its own
name (the update statistics, tensors, go into agent.pt), and `restore_run` reads them back.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import Tensor

from lcsac.algorithms.base import Algorithm
from lcsac.config import Config
from lcsac.training import checkpoint

_TRANSIENT = {"saved": False}  # rebuilt on resume: a resumed run starts a new episode


@dataclass
class RunState:
    """The loop's counters; the field names are the keys of meta.json."""

    step: int = 0  # env steps taken
    seeded: bool = False  # the training env's first reset (the one with config.seed) has happened
    next_checkpoint: int = 0  # the next periodic checkpoint is at the first episode end after this step
    episode_returns: list[float] = field(default_factory=list)  # finished since the last train.csv row
    eval_history: list[dict] = field(default_factory=list)  # every evaluation row so far
    log_rows: list[int] | None = None  # data rows of eval.csv and train.csv the checkpoint knows about
    wall_s: float = 0.0  # wall-clock seconds of training before the current session
    stats: dict[str, list[Tensor]] = field(default_factory=dict)  # update statistics since the last row
    needs_reset: bool = field(default=True, metadata=_TRANSIENT)  # the episode has ended
    episode_return: float = field(default=0.0, metadata=_TRANSIENT)  # of the episode under way

    @classmethod
    def json_fields(cls) -> list[str]:
        """The fields meta.json holds: all but the transient ones and `stats` (saved with the tensors)."""
        return [f.name for f in dataclasses.fields(cls) if f.metadata.get("saved", True) and f.name != "stats"]

    def saved_fields(self) -> dict:
        """The JSON part of a checkpoint."""
        return {name: getattr(self, name) for name in self.json_fields()}


def save_run(directory: Path, run: RunState, algorithm: Algorithm, config: Config,
             generators: dict[str, np.random.Generator], guard: Callable[[], None]) -> None:
    """A full checkpoint: the algorithm (networks, optimisers, its counters, its replay buffers), the run
    state and every RNG state; `guard` raises where the directory's lock is no longer ours."""
    from lcsac import __version__

    state = {"agent": algorithm.state_dict(), "torch_rng": torch.get_rng_state(),
             "stats": {key: torch.cat(values) for key, values in run.stats.items()}}
    rng = {"global": checkpoint.global_rng_state(), "agent": checkpoint.generator_state(algorithm.rng),
           **{name: checkpoint.generator_state(gen) for name, gen in generators.items()}}
    meta = {"lcsac_version": __version__, "config": config.saved_dict(), "complete": run.step >= config.steps,
            "mid_episode": not run.needs_reset, **run.saved_fields(), "algorithm": algorithm.extra_state(),
            "rng": rng}
    arrays = {f"{name}/{k}": v for name, buffer in algorithm.replay_buffers().items()
              for k, v in buffer.state_dict().items()}
    checkpoint.save(directory, state, meta, arrays, guard)


def restore_run(state: dict, meta: dict, arrays: dict[str, np.ndarray] | None, algorithm: Algorithm,
                generators: dict[str, np.random.Generator]) -> RunState:
    """The run state of a checkpoint, with the RNG states, the algorithm's counters and its buffers put back
    in place; the networks are loaded by the caller. A checkpoint may be mid-episode (taken at the very end):
    the resumed run starts a new episode."""
    torch.set_rng_state(state["torch_rng"].cpu())  # map_location may have moved it to the GPU
    rng = meta["rng"]
    checkpoint.set_global_rng_state(rng["global"])
    checkpoint.set_generator_state(algorithm.rng, rng["agent"])
    for name, gen in generators.items():
        checkpoint.set_generator_state(gen, rng[name])
    algorithm.load_extra_state(meta["algorithm"])
    if arrays is not None:
        for name, buffer in algorithm.replay_buffers().items():
            prefix = f"{name}/"
            buffer.load_state_dict({k[len(prefix):]: v for k, v in arrays.items() if k.startswith(prefix)})
    run = RunState(**{name: meta[name] for name in RunState.json_fields()})
    run.stats = {key: [values] for key, values in state["stats"].items()}
    return run
