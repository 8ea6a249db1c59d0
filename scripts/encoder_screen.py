"""Offline encoder screen: can the context encoder learn the hidden task from a finished run's data?

A cheap screen that separates the objective from the training loop's dynamics. It takes a finished LC-SAC
run, records probe episodes with the run's own policy and contexts (with the hidden task of each step),
then, for each variant (config fields set over the run's config), trains a fresh encoder and objective on
the run's D_c alone (no SAC, no new data) and scores `probe_r2` of its contexts on the recorded episodes
after each number of updates in `--updates`. The run's own encoder is scored on the same episodes first,
as the reference. One JSON line per (variant, seed, updates) on stdout, and a table at the end.

    python scripts/encoder_screen.py results/metaworld/metaworld_reach-v3-10/LC-SAC/seed2 \\
        --episodes 40 --updates 500,2000,8000 --variant base: --variant window50:window=50
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass

import numpy as np
import torch

from lcsac.algorithms.agent_old import Agent
from lcsac.config import Config
from lcsac.context.history import ContextHistory
from lcsac.context.encoder import ContextEncoder
from lcsac.context.probe import context_spread, probe_r2
from lcsac.training.trainer import LCSAC


@dataclass
class ProbeEpisodes:
    """Each recorded episode's observations, actions and rewards, and the hidden task at each step."""

    episodes: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]  # (obs, act, rew, task)
    returns: list[float]


def record(model: LCSAC, episodes: int, random_actions: bool = False) -> ProbeEpisodes:
    """Episodes of the run's deterministic policy acting with its own contexts (the evaluation protocol),
    or of uniformly random actions: then no policy steers towards the task, and only the rewards (or the
    dynamics) can tell it."""
    agent, env = model.agent, model.eval_env
    out = ProbeEpisodes([], [])
    for _ in range(episodes):
        obs, info = env.reset()
        history = agent.history(training=False)
        context = history.reset()
        steps, done = [], False
        while not done:
            task = np.ravel(info["hidden_task"]).astype(np.float32)
            act = (env.action_space.sample() if random_actions
                   else agent.act(obs, context, deterministic=True))
            next_obs, rew, terminated, truncated, info = env.step(act)
            steps.append((np.ravel(obs), np.ravel(act), float(rew), task))
            context = history.push(obs, act, float(rew))
            obs, done = next_obs, terminated or truncated
        obs_, act_, rew_, task_ = (np.array(x, np.float32) for x in zip(*steps, strict=True))
        out.episodes.append((obs_, act_, rew_, task_))
        out.returns.append(float(rew_.sum()))
    return out


def score(encoder: ContextEncoder, window: int, mode: str, data: ProbeEpisodes, first: int
          ) -> dict[str, float | None]:
    """`probe_r2` of the contexts c_1 … c_{T-1} this encoder gives on the recorded episodes, and of
    c_1 … c_first alone: late in an episode a policy that heads for the goal reveals it in the state
    itself, so a context that only encodes the state scores well there; early on it cannot."""
    contexts, tasks, ids, steps = [], [], [], []
    for k, (obs, act, rew, task) in enumerate(data.episodes):
        history = ContextHistory(encoder, window, mode)
        history.reset()
        for t in range(len(obs) - 1):
            contexts.append(history.push(obs[t], act[t], float(rew[t])))  # c_{t+1}
            tasks.append(task[t + 1])
            ids.append(k)
            steps.append(t + 1)
    contexts, tasks, ids, early = map(np.array, (contexts, tasks, ids, np.array(steps) <= first))
    r2 = (probe_r2(contexts, tasks, ids), probe_r2(contexts[early], tasks[early], ids[early]))
    return {"probe_r2": r2[0], f"probe_r2_first{first}": r2[1], **context_spread(contexts, encoder.squash)}


def parse_variant(text: str) -> tuple[str, dict[str, str]]:
    """'name:key=value,key=value' (an empty field list is the run's own config)."""
    name, _, fields = text.partition(":")
    if not name:
        raise SystemExit(f"--variant {text!r}: expected NAME:key=value,key=value")
    return name, dict(Config.parse_assignment(f) for f in fields.split(",") if f)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir")
    parser.add_argument("--episodes", type=int, default=40, help="probe episodes to record (default: 40)")
    parser.add_argument("--updates", default="500,2000,8000", help="encoder updates at which to score")
    parser.add_argument("--seeds", type=int, default=2, help="encoder initialisations per variant")
    parser.add_argument("--variant", action="append", default=[], help="NAME:key=value,... (repeatable)")
    parser.add_argument("--actions", choices=["policy", "random"], default="policy",
                        help="who acts in the probe episodes: the run's policy or uniform random actions")
    parser.add_argument("--first", type=int, default=50, help="also score steps 1 … FIRST alone (default: 50)")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    checkpoints = sorted(int(u) for u in args.updates.split(","))

    source = LCSAC.load(args.run_dir, resume=True, threads=args.threads)
    cfg0 = source.config
    t0 = time.perf_counter()
    data = record(source, args.episodes, args.actions == "random")
    own = score(source.agent.encoder, cfg0.window, cfg0.context_mode, data, args.first)
    rows = [{"variant": "run's own encoder", "seed": "-", "updates": "-", **own}]
    print(json.dumps({**rows[0], "return_mean": float(np.mean(data.returns)),
                      "record_s": round(time.perf_counter() - t0, 1)}), flush=True)

    for name, fields in map(parse_variant, args.variant or ["base:"]):
        for seed in range(args.seeds):
            cfg = cfg0.replace(**fields, seed=seed)
            torch.manual_seed(seed)
            agent = Agent(cfg, source.env.observation_space, source.env.action_space)
            agent.context_buffer.load_state_dict(source.agent.context_buffer.state_dict())
            agent.update_input_statistics()  # encoder_input_norm: the statistics of this D_c, as in training
            done, busy = 0, 0.0
            for target in checkpoints:
                start = time.perf_counter()
                for _ in range(target - done):
                    stats = agent.update_encoder()
                done, busy = target, busy + time.perf_counter() - start
                row = {"variant": name, "seed": seed, "updates": target,
                       **score(agent.encoder, cfg.window, cfg.context_mode, data, args.first),
                       "ms_per_update": round(1000 * busy / target, 2),
                       **{k: round(float(v), 4) for k, v in stats.items()}}
                rows.append(row)
                print(json.dumps(row), flush=True)

    early = f"probe_r2_first{args.first}"
    print(f"\n| variant | seed | updates | probe_r2 | probe_r2, steps 1-{args.first} | context_std | saturated |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        cells = ["-" if r.get(k) is None else f"{r[k]:.3f}" for k in ("probe_r2", early, "context_std", "saturated")]
        print(f"| {r['variant']} | {r['seed']} | {r['updates']} | {' | '.join(cells)} |")


if __name__ == "__main__":
    main()
