"""`lcsac export`: the encoder step and the actor as one `torch.export` program that runs without lcsac.

    import torch
    policy = torch.export.load("policy.pt2").module()
    h = c = torch.zeros(1, *STATE)           # STATE from the file's lcsac.json (or `state_shape` below)
    prev = torch.zeros(1, OBS + ACT + 1)      # (s, a, r) of the previous step; ignored where first is True
    first = torch.ones(1, dtype=torch.bool)   # True at an episode's first step
    action, h, c = policy(obs[None], prev, h, c, first)

The recurrent state is explicit: `h`, `c` [B, S, H] go in and come out. S is the window l in `window` mode
(the LSTM states of the l windows in flight, as `ContextHistory` keeps them) and 1 in `episode` mode (and
for rsac); SAC has no encoder and a dummy [B, 1, 1] state. The action is the deterministic one `lcsac eval`
takes, and equals `Policy.act`'s to 1e-6.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch
from torch import Tensor, nn

from lcsac.algorithms.agent_old import Agent
from lcsac.context.history import ContextHistory

META_FILE = "lcsac.json"


class PolicyStep(nn.Module):
    """One acting step: consume the previous transition (unless `first`), then act on obs and the context."""

    def __init__(self, agent: Agent) -> None:
        super().__init__()
        self.actor = agent.sac.actor
        encoder = agent.acting_encoder
        self.encoder = encoder
        self.window = agent.config.context_mode == "window" and agent.rsac is None
        if encoder is None:
            self.register_buffer("start_h", torch.zeros(1, 1))
            self.register_buffer("start_c", torch.zeros(1, 1))
            self.register_buffer("start_context", torch.zeros(0))
            return
        history = agent.history(training=False)
        assert isinstance(history, ContextHistory)
        with torch.no_grad():
            start_context = torch.as_tensor(history.reset())
            h, c = history.state  # the l window slots [l, H], or [1, H] after the zero start step
        self.register_buffer("start_h", h.detach().clone().cpu())
        self.register_buffer("start_c", c.detach().clone().cpu())
        self.register_buffer("start_context", start_context.cpu())

    @property
    def state_shape(self) -> tuple[int, int]:
        return tuple(self.start_h.shape)

    def forward(self, obs: Tensor, prev: Tensor, h: Tensor, c: Tensor, first: Tensor
                ) -> tuple[Tensor, Tensor, Tensor]:
        batch = obs.shape[0]
        start_h = self.start_h.expand(batch, -1, -1)
        start_c = self.start_c.expand(batch, -1, -1)
        if self.encoder is None:
            return self.actor.deterministic(obs, obs[:, :0]), start_h, start_c
        lstm, slots = self.encoder.lstm, h.shape[1]
        x = self.encoder.embed(prev)[:, None].expand(-1, slots, -1).reshape(batch * slots, -1)
        h_new, c_new = torch.lstm_cell(x, (h.reshape(batch * slots, -1), c.reshape(batch * slots, -1)),
                                       lstm.weight_ih_l0, lstm.weight_hh_l0, lstm.bias_ih_l0, lstm.bias_hh_l0)
        h_new, c_new = h_new.reshape(batch, slots, -1), c_new.reshape(batch, slots, -1)
        context = self.encoder.heads(h_new[:, -1]).mu  # window: the slot that has now seen l transitions
        if self.window:  # every slot moves one place on; a fresh (zero) slot starts
            zero = torch.zeros_like(h_new[:, :1])
            h_new, c_new = torch.cat([zero, h_new[:, :-1]], 1), torch.cat([zero, c_new[:, :-1]], 1)
        is_first = first.reshape(batch, 1, 1)
        h_out, c_out = torch.where(is_first, start_h, h_new), torch.where(is_first, start_c, c_new)
        context = torch.where(first.reshape(batch, 1), self.start_context.expand(batch, -1), context)
        return self.actor.deterministic(obs, context), h_out, c_out


def export_policy(agent: Agent, out: str | Path) -> dict:
    """Write `out` (a .pt2 file) and return its description (also stored in it as lcsac.json)."""
    module = PolicyStep(agent).cpu().eval()
    obs_dim, act_dim = agent.obs_dim, agent.act_dim
    state = module.state_shape
    example = (torch.zeros(2, obs_dim), torch.zeros(2, obs_dim + act_dim + 1), torch.zeros(2, *state),
               torch.zeros(2, *state), torch.ones(2, dtype=torch.bool))
    batch = torch.export.Dim("batch", min=1, max=4096)
    shapes = ({0: batch}, {0: batch}, {0: batch}, {0: batch}, {0: batch})
    with torch.no_grad():
        program = torch.export.export(module, example, dynamic_shapes=shapes)
    meta = {"algo": agent.config.algo, "env": agent.config.env, "obs_dim": obs_dim, "act_dim": act_dim,
            "state_shape": list(state), "prev": "concat(obs, action, [reward]) of the previous step",
            "inputs": ["obs [B, obs_dim]", "prev [B, obs_dim + act_dim + 1]", "h [B, *state_shape]",
                       "c [B, *state_shape]", "first [B] bool"], "outputs": ["action [B, act_dim]", "h", "c"]}
    torch.export.save(program, str(out), extra_files={META_FILE: json.dumps(meta)})
    return meta
