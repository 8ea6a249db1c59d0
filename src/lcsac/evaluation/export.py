"""`lcsac export`: one acting step (the history's step and the actor) as a `torch.export` program that runs
without lcsac.

    import torch
    policy = torch.export.load("policy.pt2").module()
    h = c = torch.zeros(1, *STATE)           # STATE from the file's lcsac.json (`state_shape`)
    prev = torch.zeros(1, OBS + ACT + 1)      # (s, a, r) of the previous step; ignored where first is True
    first = torch.ones(1, dtype=torch.bool)   # True at an episode's first step
    action, h, c = policy(obs[None], prev, h, c, first)

The recurrent state is explicit: `h`, `c` [B, *state_shape] go in and come out: for an encoder's context the
LSTM states of the l windows in flight (LC-SAC) or the carried LSTM state (rsac), for raw-history SAC the
last K transitions (in h), for SAC a dummy; `history` in lcsac.json says which, with the observation and
action spaces. The action is the deterministic one `lcsac eval` takes, and
equals `Policy.act`'s to 1e-6.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from lcsac.algorithms.base import Algorithm

META_FILE = "lcsac.json"


def export_policy(algorithm: Algorithm, out: str | Path) -> dict:
    """Write `out` (a .pt2 file) and return its description (also stored in it as lcsac.json)."""
    module = algorithm.acting_step().cpu().eval()
    obs_dim, act_dim, cfg = algorithm.obs_dim, algorithm.act_dim, algorithm.config
    state = module.state_shape
    example = (torch.zeros(2, obs_dim), torch.zeros(2, obs_dim + act_dim + 1), torch.zeros(2, *state),
               torch.zeros(2, *state), torch.ones(2, dtype=torch.bool))
    batch = torch.export.Dim("batch", min=1, max=4096)
    shapes = ({0: batch}, {0: batch}, {0: batch}, {0: batch}, {0: batch})
    with torch.no_grad():
        program = torch.export.export(module, example, dynamic_shapes=shapes)
    meta = {"algo": cfg.algo, "env": cfg.env, "obs_dim": obs_dim, "act_dim": act_dim,
            "observation_space": _box(algorithm.observation_space), "action_space": _box(algorithm.action_space),
            "history_length": cfg.history_length, "history": _layout(module.context_step),
            "state_shape": list(state),
            "prev": "concat(obs, action, [reward]) of the previous step: the env's raw observation (float32), "
                    "the action the policy gave, the reward the env returned; zeros where first",
            "inputs": ["obs [B, obs_dim]", "prev [B, obs_dim + act_dim + 1]", "h [B, *state_shape]",
                       "c [B, *state_shape]", "first [B] bool"], "outputs": ["action [B, act_dim]", "h", "c"]}
    from lcsac.atomic import replacing

    with replacing(out) as tmp:
        torch.export.save(program, str(tmp), extra_files={META_FILE: json.dumps(meta)})
    return meta


def _box(space) -> dict:
    return {"shape": list(space.shape), "dtype": str(space.dtype), "low": np.asarray(space.low).tolist(),
            "high": np.asarray(space.high).tolist()}


def _layout(step) -> dict:
    """How the recurrent state h, c is laid out for this history (the step's own description)."""
    return dict(getattr(step, "layout", {"kind": type(step).__name__}))
