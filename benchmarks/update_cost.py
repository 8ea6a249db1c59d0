"""LC-SAC's two extra costs per update, measured interleaved in one process: the encoder update, and the SAC
update with LC-SAC's LayerNorm critic against SAC's plain one (with and without the context's inputs).

    python benchmarks/update_cost.py [--env lcsac/PointDynamics-v0] [--rounds 8] [--updates 60]

Each model is trained to the benchmarks' common start (`context_cost.started`: 2000 random steps, the
encoder's warm-up burst, a SAC burst); then rounds of `--updates` updates of each model alternate, and the
median and the fastest round are printed as CPU ms per update (one thread). Interleaving in one process
keeps the machine's drift out of the comparison, which separate processes (`cost_breakdown.py`) do not: on
2 CPU cores their SAC updates have differed by 1-2 ms between two processes of the same code. To compare
two versions of lcsac, run this under each, side by side or one after the other on a quiet machine:

    git worktree add /tmp/lcsac-old REV && PYTHONPATH=/tmp/lcsac-old/src python benchmarks/update_cost.py
"""

from __future__ import annotations

import argparse
import time

from context_cost import started

MODELS = {  # name: (config fields, what is timed)
    "LC-SAC encoder": ({"algo": "lcsac"}, "encoder"),
    "SAC": ({"algo": "sac"}, "sac"),
    "SAC, LayerNorm critic": ({"algo": "sac", "critic_layer_norm": "first"}, "sac"),
    "LC-SAC": ({"algo": "lcsac"}, "sac"),
    "LC-SAC, plain critic": ({"algo": "lcsac", "critic_layer_norm": "none"}, "sac"),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="lcsac/PointDynamics-v0")
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--updates", type=int, default=60, help="updates of one model per round")
    args = parser.parse_args()
    import torch

    torch.set_num_threads(1)
    agents: dict[str, object] = {}  # one started model per configuration (LC-SAC's serves both its timings)
    for fields, _ in MODELS.values():
        key = str(sorted(fields.items()))
        if key not in agents:
            agents[key] = started(args.env, fields, 2000, 1, 5000).algorithm
    rounds: dict[str, list[float]] = {name: [] for name in MODELS}
    for _ in range(args.rounds):
        for name, (fields, timed) in MODELS.items():
            agent = agents[str(sorted(fields.items()))]
            began = time.process_time()
            if timed == "encoder":
                for _ in range(args.updates):
                    agent.update_encoder()
            else:  # a burst: its mini-batches drawn at once, then the updates
                for batch in agent.batches(args.updates):
                    agent.sac_update(batch)
            rounds[name].append(1e3 * (time.process_time() - began) / args.updates)
    print(f"{args.env}: CPU ms per update, one thread, {args.rounds} interleaved rounds of {args.updates}")
    for name, times in rounds.items():
        times.sort()
        print(f"{name:24} median {times[len(times) // 2]:6.2f}   fastest {times[0]:6.2f}")


if __name__ == "__main__":
    main()
