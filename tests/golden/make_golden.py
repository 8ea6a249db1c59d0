"""Writes tests/golden/updates.npz: one update of SAC (both paths), LC-SAC (encoder and SAC) and rsac from
fixed weights and buffers, with the library as it was before the algorithm seam (run once, on that code).

Each case stores its initial weights, the buffers it samples from, and after the update its statistics and
weights; tests/test_golden.py loads the initial weights into today's classes and must reproduce the rest.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
import yaml
from lcsac.agent import Agent

from lcsac.config import Config
from lcsac.envs import make

HERE = Path(__file__).parent
SMALL = {"hidden_sizes": [32, 32], "encoder_hidden": 16, "batch_size": 32, "context_batch_size": 32,
         "buffer_size": 1000, "window": 5, "segment_length": 8, "burn_in": 8, "segment_batch_size": 3, "threads": 1}
CASES = {
    "sac_autograd": {"algo": "sac", "sac_update": "autograd"},
    "sac_fused": {"algo": "sac"},
    "lcsac": {"algo": "lcsac"},
    "paper": {"preset": "paper"},
    "rsac": {"algo": "rsac"},
}


def fill(agent: Agent, env_id: str, steps: int, seed: int) -> None:
    """`steps` env steps of uniform random actions, stored with the contexts a fresh history gives."""
    env = make(env_id)
    env.action_space.seed(seed)
    history = agent.history(training=True)
    obs, _ = env.reset(seed=seed)
    context = history.reset() if history is not None else np.zeros(0, np.float32)
    for _ in range(steps):
        act = env.action_space.sample()
        next_obs, rew, terminated, truncated, _ = env.step(act)
        next_context = history.push(obs, act, float(rew)) if history is not None else context
        agent.store(obs, act, float(rew), next_obs, terminated, truncated, context, next_context)
        obs, context = next_obs, next_context
        if terminated or truncated:
            obs, _ = env.reset()
            context = history.reset() if history is not None else context


def weights(agent: Agent, prefix: str) -> dict[str, np.ndarray]:
    out = {}
    for name, part in agent.modules().items():
        if isinstance(part, torch.nn.Module):
            for key, value in part.state_dict().items():
                out[f"{prefix}/{name}/{key}"] = value.detach().cpu().numpy().copy()
    return out


def main() -> None:
    arrays: dict[str, np.ndarray] = {}
    configs = {}
    for case, values in CASES.items():
        cfg = Config.from_dict({**values, **SMALL, "seed": 3})
        configs[case] = cfg.saved_dict()
        env = make(cfg.env)
        torch.manual_seed(11)
        agent = Agent(cfg, env.observation_space, env.action_space)
        arrays.update(weights(agent, f"{case}/init"))
        fill(agent, cfg.env, 260, seed=5)
        torch.manual_seed(12)
        stats = {}
        if agent.encoder is not None:
            stats.update({f"encoder/{k}": v for k, v in agent.update_encoder().items()})
            agent.refresh_contexts()
        for i, s in enumerate(agent.update_rl(2)):
            stats.update({f"rl{i}/{k}": v for k, v in s.items()})
        arrays.update({f"{case}/stats/{k}": v.detach().cpu().numpy() for k, v in stats.items()})
        arrays.update(weights(agent, f"{case}/after"))
        if agent.rl_buffer is not None:
            arrays[f"{case}/rl_context"] = agent.rl_buffer.context[: len(agent.rl_buffer)].copy()
    np.savez_compressed(HERE / "updates.npz", **arrays)
    (HERE / "configs.yaml").write_text(yaml.safe_dump(configs, sort_keys=False))
    paper = Config.from_dict({"preset": "paper"}).saved_dict()
    (HERE / "paper_preset.json").write_text(json.dumps(paper, indent=1) + "\n")



RUN = {"steps": 600, "update_start": 100, "rl_update_every": 25, "context_update_every": 200,
       "context_warmup_updates": 20, "eval_every": 300, "eval_episodes": 2, "seed": 4}


def runs() -> None:
    """The evaluation rows of short whole runs (the loop, acting, both update schedules, evaluation)."""
    from lcsac.trainer import LCSAC

    rows = {}
    for case, values in CASES.items():
        model = LCSAC(Config.from_dict({**values, **SMALL, **RUN}))
        rows[case] = [{k: v for k, v in r.items() if k != "wall_s"} for r in model.learn(progress=False)]
    (HERE / "runs.json").write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
    runs()
