"""A run's progress in one place, and the one pair of functions that saves and restores a whole run.

`RunState` is every counter of the training loop: the single list of what a checkpoint holds besides
the networks, optimisers, replay buffers and RNG states. Adding a counter means adding one field below;
`save_run` writes every field whose metadata does not say `saved=False` into meta.json under its own
name (the update statistics, tensors, go into agent.pt), and `restore_run` reads them back.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import Tensor

from lcsac.training import checkpoint
from lcsac.algorithms.agent_old import Agent
from lcsac.config import Config

_TRANSIENT = {"saved": False}  # rebuilt on resume: a resumed run starts a new episode
FORMAT_2 = ("step", "seeded", "next_checkpoint", "episode_returns", "eval_history", "log_rows", "wall_s")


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
    refreshed: int = 0  # stored steps whose contexts were refreshed, over the run (refresh_budget)
    skipped_bursts: int = 0  # encoder bursts skipped because their refresh was over refresh_budget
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


def save_run(directory: Path, run: RunState, agent: Agent, config: Config,
             generators: dict[str, np.random.Generator]) -> None:
    """A full checkpoint: agent (networks, optimisers), the run state, every RNG state and both buffers."""
    from lcsac import __version__

    state = {"agent": agent.state_dict(), "torch_rng": torch.get_rng_state(),
             "stats": {key: torch.cat(values) for key, values in run.stats.items()}}
    rng = {"global": checkpoint.global_rng_state(), "agent": checkpoint.generator_state(agent.rng),
           **{name: checkpoint.generator_state(gen) for name, gen in generators.items()}}
    meta = {"lcsac_version": __version__, "config": config.saved_dict(), "complete": run.step >= config.steps,
            "mid_episode": not run.needs_reset, **run.saved_fields(), "rng": rng}
    arrays = None
    if config.save_buffers:
        arrays = {}
        if agent.rl_buffer is not None:
            arrays.update({f"rl/{k}": v for k, v in agent.rl_buffer.state_dict().items()})
        if agent.context_buffer is not None:
            arrays.update({f"dc/{k}": v for k, v in agent.context_buffer.state_dict().items()})
    checkpoint.save(directory, state, meta, arrays)


def restore_run(state: dict, meta: dict, arrays: dict[str, np.ndarray] | None, agent: Agent,
                generators: dict[str, np.random.Generator]) -> RunState:
    """The run state of a checkpoint, with the RNG states and (when saved) the buffers put back in place;
    the agent's networks are loaded by the caller. A checkpoint may be mid-episode (taken at the very end):
    the resumed run starts a new episode."""
    torch.set_rng_state(state["torch_rng"].cpu())  # map_location may have moved it to the GPU
    rng = meta["rng"]
    checkpoint.set_global_rng_state(rng["global"])
    checkpoint.set_generator_state(agent.rng, rng["agent"])
    for name, gen in generators.items():
        checkpoint.set_generator_state(gen, rng[name])
    if arrays is not None:
        if agent.rl_buffer is not None:
            agent.rl_buffer.load_state_dict({k[3:]: v for k, v in arrays.items() if k.startswith("rl/")})
        if agent.context_buffer is not None:
            agent.context_buffer.load_state_dict({k[3:]: v for k, v in arrays.items() if k.startswith("dc/")})
    # counters added after format 2 (refreshed, skipped_bursts) take their defaults in older checkpoints
    run = RunState(**{name: meta[name] for name in RunState.json_fields() if name in meta or name in FORMAT_2})
    run.stats = {key: [values] for key, values in state["stats"].items()}
    return run
