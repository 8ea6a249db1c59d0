"""Training throughput of lcsac SAC and LC-SAC against Stable-Baselines3 SAC and a CleanRL-style reference.

    python benchmarks/throughput.py [--quick] [--steps N] [--threads T] [--repeats R]

One invocation times, on HalfCheetah-v5 with identical settings (MLPs 2x256, batch 256, one SAC update per
env step on average, fixed alpha 0.2, the same number of steps after learning starts):
  (a) lcsac SAC (its fused update; `benchmarks/sac_update.py` times it against the readable one),
  (b) lcsac LC-SAC at the paper's defaults (one encoder update per env step on average, on batches of 256
      windows, the SAC batch here),
  (c) Stable-Baselines3 SAC, (d) a plain CleanRL-style PyTorch SAC written below as the reference.
Each run is a fresh child process (so peak memory is its own); runs alternate, `--repeats` times each, and
the best is reported. It also prints the FLOPs of one update and its floor: the time of the matrix products
an update needs, each timed alone at its own shape on this machine, and each implementation's updates/s as
a fraction of that floor; the same for one encoder update. Needs `pip install -e .[bench]`.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import multiprocessing
import resource
import time

HIDDEN, BATCH, ENV_ID, ALPHA = 256, 256, "HalfCheetah-v5", 0.2


# ---------------------------------------------------------------------- the four implementations
def run_lcsac(algo: str, start: int, steps: int, threads: int, **overrides) -> dict:
    from lcsac import Config, Trainer

    # LC-SAC rows: the paper's encoder (InfoNCE, LSTM 128, one update per env step, in bursts short enough to
    # fall in the timed window), with the bounded head so that nothing diverges while it is timed.
    cfg = Config.from_dict({"preset": "paper", "context_squash": "tanh", "algo": algo, "env": ENV_ID,
                            "steps": start, "seed": 0, "threads": threads, "batch_size": BATCH,
                            "hidden_sizes": [HIDDEN, HIDDEN], "alpha": ALPHA, "update_start": start,
                            "eval_every": 10**9, "eval_episodes": 1, "buffer_size": start + steps,
                            "context_update_every": 50, **overrides})
    model = Trainer(cfg)
    began = time.perf_counter()
    model.learn(progress=False)  # random actions up to learning start, then the first burst
    warmup = time.perf_counter() - began
    model.config = cfg.replace(steps=start + steps)
    began = time.perf_counter()
    model.learn(progress=False)  # includes one 1000-step evaluation episode at the end (about 1 %)
    return {**_result(steps, time.perf_counter() - began), "warmup_s": warmup}


def run_sb3(start: int, steps: int, threads: int) -> dict:
    import gymnasium as gym
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(threads)

    class Clock(BaseCallback):
        began = 0.0

        def _on_step(self) -> bool:
            if self.num_timesteps == start:
                Clock.began = time.perf_counter()
            return True

    model = SAC("MlpPolicy", gym.make(ENV_ID), batch_size=BATCH, learning_starts=start, ent_coef=ALPHA,
                buffer_size=start + steps, train_freq=1, gradient_steps=1, device="cpu", seed=0,
                policy_kwargs={"net_arch": [HIDDEN, HIDDEN]})
    model.learn(total_timesteps=start + steps, callback=Clock())
    return _result(steps, time.perf_counter() - Clock.began)


def run_cleanrl(start: int, steps: int, threads: int) -> dict:
    """A straightforward single-file SAC in the CleanRL style: two critic modules, one update per step."""
    import gymnasium as gym
    import numpy as np
    import torch
    import torch.nn.functional as F
    from torch import nn

    torch.set_num_threads(threads)
    torch.manual_seed(0)
    env = gym.make(ENV_ID)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]

    def q_net():
        return nn.Sequential(nn.Linear(obs_dim + act_dim, HIDDEN), nn.ReLU(), nn.Linear(HIDDEN, HIDDEN), nn.ReLU(),
                             nn.Linear(HIDDEN, 1))

    class Policy(nn.Module):
        def __init__(self):
            super().__init__()
            self.body = nn.Sequential(nn.Linear(obs_dim, HIDDEN), nn.ReLU(), nn.Linear(HIDDEN, HIDDEN), nn.ReLU())
            self.mean, self.log_std = nn.Linear(HIDDEN, act_dim), nn.Linear(HIDDEN, act_dim)

        def forward(self, x):
            h = self.body(x)
            log_std = -5 + 3.5 * (torch.tanh(self.log_std(h)) + 1)
            normal = torch.distributions.Normal(self.mean(h), log_std.exp())
            u = normal.rsample()
            a = torch.tanh(u)
            return a, (normal.log_prob(u) - torch.log(1 - a.pow(2) + 1e-6)).sum(1)

    pi, q1, q2, q1_t, q2_t = Policy(), q_net(), q_net(), q_net(), q_net()
    q1_t.load_state_dict(q1.state_dict())
    q2_t.load_state_dict(q2.state_dict())
    q_opt = torch.optim.Adam([*q1.parameters(), *q2.parameters()], lr=3e-4)
    pi_opt = torch.optim.Adam(pi.parameters(), lr=3e-4)
    n = start + steps
    buf = {k: np.zeros((n, d), np.float32) for k, d in (("o", obs_dim), ("a", act_dim), ("r", 1), ("o2", obs_dim),
                                                         ("d", 1))}
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    began = 0.0
    for t in range(n):
        if t == start:
            began = time.perf_counter()
        if t < start:
            act = env.action_space.sample()
        else:
            with torch.no_grad():
                act = pi(torch.as_tensor(obs, dtype=torch.float32)[None])[0][0].numpy()
        obs2, rew, term, trunc, _ = env.step(act)
        for k, v in (("o", obs), ("a", act), ("r", rew), ("o2", obs2), ("d", term)):
            buf[k][t] = v
        obs = obs2
        if term or trunc:
            obs, _ = env.reset()
        if t >= start:
            idx = rng.integers(0, t + 1, BATCH)
            o, a, r, o2, d = (torch.as_tensor(buf[k][idx]) for k in ("o", "a", "r", "o2", "d"))
            with torch.no_grad():
                a2, logp2 = pi(o2)
                x2 = torch.cat([o2, a2], 1)
                target = r.flatten() + 0.99 * (1 - d.flatten()) * (
                    torch.min(q1_t(x2), q2_t(x2)).flatten() - ALPHA * logp2)
            x = torch.cat([o, a], 1)
            q_loss = F.mse_loss(q1(x).flatten(), target) + F.mse_loss(q2(x).flatten(), target)
            q_opt.zero_grad()
            q_loss.backward()
            q_opt.step()
            a_pi, logp = pi(o)
            xp = torch.cat([o, a_pi], 1)
            pi_loss = (ALPHA * logp - torch.min(q1(xp), q2(xp)).flatten()).mean()
            pi_opt.zero_grad()
            pi_loss.backward()
            pi_opt.step()
            with torch.no_grad():
                for net, tgt in ((q1, q1_t), (q2, q2_t)):
                    for p, p_t in zip(net.parameters(), tgt.parameters(), strict=True):
                        p_t.mul_(0.995).add_(0.005 * p)
    return _result(steps, time.perf_counter() - began)


def time_encoder_update(threads: int, updates: int = 30, rounds: int = 3, with_floor: bool = True,
                        **overrides) -> dict[str, float]:
    """Seconds per LC-SAC encoder update at the paper's defaults (128 windows of 20 steps, LSTM 128) and,
    with `with_floor`, its matrix-product floor, the LSTM's forward + backward alone (interleaved call by
    call with the updates) and the LSTM's own products alone; all in alternating rounds in one process
    (best round), so that the machine's drifting speed affects them alike."""
    import numpy as np
    import torch

    from lcsac import Config, Trainer

    model = Trainer(Config.from_dict({"preset": "paper", "env": ENV_ID, "steps": 1, "threads": threads,
                                      "buffer_size": 5000, **overrides}))
    torch.set_num_threads(threads)
    agent, rng = model.algorithm, np.random.default_rng(0)
    obs_dim, act_dim = agent.obs_dim, agent.act_dim
    for t in range(5000):
        agent.context_buffer.add(rng.standard_normal(obs_dim), rng.uniform(-1, 1, act_dim), rng.standard_normal(),
                                 rng.standard_normal(obs_dim), False, t % 1000 == 999)
    lstm = agent.encoder.lstm
    x = torch.randn(agent.config.batch_size, agent.config.window, lstm.input_size, requires_grad=True)

    def lstm_step():  # what the update asks of the LSTM: outputs, then gradients from the last step's
        h, _ = lstm(x)
        torch.autograd.grad(h[:, -1:].sum(), [x, *lstm.parameters()])

    def seconds(*fns) -> list[float]:  # interleaved call by call, so that they share the machine's speed
        total = [0.0] * len(fns)
        for _ in range(updates):
            for i, fn in enumerate(fns):
                began = time.perf_counter()
                fn()
                total[i] += time.perf_counter() - began
        return [t / updates for t in total]

    for _ in range(5):
        agent.update_encoder()
        lstm_step()
    gemms = encoder_gemms(obs_dim + act_dim + 1)
    lstm_gemms = [g for g in gemms if g[0].startswith("LSTM")]
    best = dict.fromkeys(("update", "floor", "lstm", "lstm_floor"), float("inf"))
    for _ in range(rounds):
        if not with_floor:
            best["update"] = min(best["update"], *seconds(agent.update_encoder))
            continue
        update_s, lstm_s = seconds(agent.update_encoder, lstm_step)
        if update_s < best["update"]:  # the LSTM's time from the same round as the update's
            best["update"], best["lstm"] = update_s, lstm_s
        best["floor"] = min(best["floor"], floor_seconds(gemms, threads, repeats=50))
        best["lstm_floor"] = min(best["lstm_floor"], floor_seconds(lstm_gemms, threads, repeats=50))
    return best


def _result(steps: int, seconds: float) -> dict:
    return {"steps_per_s": steps / seconds, "updates_per_s": steps / seconds,
            "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


# ---------------------------------------------------------------------- FLOPs and the floor
# A matrix product as (name, batch, M, K, N, A transposed): batch 0 is a plain mm, else a bmm.
Gemm = tuple[str, int, int, int, int, bool]


def sac_gemms(obs_dim: int, act_dim: int) -> tuple[list[Gemm], list[Gemm]]:
    """The matrix products one SAC update needs (twin critics as an ensemble of 2, the actor run once on
    [s'; s], no input gradients for the first layers, only the action columns of dQ/dx in the policy
    step), and the critic weight-gradients of the policy step that a plain autograd step also computes."""
    b, h, d = BATCH, HIDDEN, obs_dim + act_dim
    need: list[Gemm] = [("actor 1", 0, 2 * b, obs_dim, h, False), ("actor 2", 0, 2 * b, h, h, False),
                        ("actor mean", 0, 2 * b, h, act_dim, False), ("actor log std", 0, 2 * b, h, act_dim, False)]
    for phase in ("target", "critic", "policy-step critic"):
        need += [(f"{phase} 1", 2, b, d, h, False), (f"{phase} 2", 2, b, h, h, False),
                 (f"{phase} 3", 2, b, h, 1, False)]
    need += [("critic dW3", 2, h, b, 1, True), ("critic dh2", 2, b, 1, h, False), ("critic dW2", 2, h, b, h, True),
             ("critic dh1", 2, b, h, h, False), ("critic dW1", 2, d, b, h, True),
             ("policy dh2", 2, b, 1, h, False), ("policy dh1", 2, b, h, h, False),
             ("policy da", 2, b, h, act_dim, False)]
    need += [("actor dW mean", 0, act_dim, b, h, True), ("actor dW log std", 0, act_dim, b, h, True),
             ("actor dh (heads)", 0, b, 2 * act_dim, h, False), ("actor dW2", 0, h, b, h, True),
             ("actor dh1", 0, b, h, h, False), ("actor dW1", 0, h, b, obs_dim, True)]
    wasted: list[Gemm] = [("policy-step critic dW3", 2, h, b, 1, True), ("policy-step critic dW2", 2, h, b, h, True),
                          ("policy-step critic dW1", 2, d, b, h, True)]
    return need, wasted


def encoder_gemms(transition_dim: int, hidden: int = 128, windows: int = 128, length: int = 20,
                  context_dim: int = 5) -> list[Gemm]:
    """One encoder update at the paper's defaults: input Linear and the LSTM's input gates for the whole
    window at once, one recurrent product per step forward and backward, heads on the anchors only, the
    N x N InfoNCE scores, and the weight gradients of the whole window as single products."""
    n, t, e, h, d = windows, length, transition_dim, hidden, context_dim
    rows = n * t
    return [("input Linear", 0, rows, e, h, False), ("LSTM x W_ih", 0, rows, h, 4 * h, False),
            *[("LSTM h W_hh (per step)", 0, n, h, 4 * h, False)] * t,
            ("output Linear", 0, n, h, h, False), ("mu head", 0, n, h, d, False),
            ("positives W", 0, n, e, d, False), ("scores", 0, n, d, n, False),
            ("d scores", 0, n, n, d, False), ("d positives W", 0, e, n, d, True), ("d mu head", 0, d, n, h, True),
            ("d output dW", 0, h, n, h, True), ("d output dh", 0, n, h, h, False),
            *[("LSTM dgates W_hh (per step)", 0, n, 4 * h, h, False)] * t,
            ("LSTM dx", 0, rows, 4 * h, h, False), ("LSTM dW_ih", 0, 4 * h, rows, h, True),
            ("LSTM dW_hh", 0, 4 * h, rows, h, True), ("input Linear dW", 0, h, rows, e, True)]


def gemm_flops(gemms: list[Gemm]) -> float:
    return float(sum(2 * max(batch, 1) * m * k * n for _, batch, m, k, n, _ in gemms))


def floor_seconds(gemms: list[Gemm], threads: int, repeats: int = 200) -> float:
    """Seconds for these matrix products alone, each timed in isolation at its own shape (best of 3)."""
    import torch

    torch.set_num_threads(threads)
    cache: dict[tuple, float] = {}
    total = 0.0
    for _, batch, m, k, n, transposed in gemms:
        key = (batch, m, k, n, transposed)
        if key not in cache:
            lead = (batch,) if batch else ()
            a = torch.randn(*lead, k, m).mT if transposed else torch.randn(*lead, m, k)
            b = torch.randn(*lead, k, n)
            op = torch.bmm if batch else torch.mm
            for _ in range(20):
                op(a, b)
            best = float("inf")
            for _ in range(3):
                began = time.perf_counter()
                for _ in range(repeats):
                    op(a, b)
                best = min(best, (time.perf_counter() - began) / repeats)
            cache[key] = best
        total += cache[key]
    return total


# ---------------------------------------------------------------------- the table
RUNS = {  # name: (function, args, keyword overrides, what it is)
    "lcsac-sac": (run_lcsac, ("sac",), {}, "lcsac SAC, fused update (the default)"),
    "lcsac": (run_lcsac, ("lcsac",), {}, "LC-SAC at the paper's defaults"),
    "sb3": (run_sb3, (), {}, "Stable-Baselines3 SAC"),
    "cleanrl": (run_cleanrl, (), {}, "CleanRL-style reference"),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="fewer steps and one repeat (under 5 minutes)")
    parser.add_argument("--steps", type=int, default=None, help="timed env steps after learning starts")
    parser.add_argument("--start", type=int, default=1000, help="random steps before learning starts")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=None)
    parser.add_argument("--only", nargs="*", default=None, choices=list(RUNS), help="a subset of the runs")
    args = parser.parse_args()
    steps = args.steps or (1000 if args.quick else 5000)
    repeats = args.repeats or (1 if args.quick else 2)
    names = args.only or list(RUNS)
    import gymnasium as gym

    env = gym.make(ENV_ID)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    need, wasted = sac_gemms(obs_dim, act_dim)
    floor_s = float("inf")  # measured after every round (best kept): the machine's speed drifts
    best: dict[str, dict] = {}
    ctx = multiprocessing.get_context("spawn")
    for repeat in range(repeats):
        for name in names:  # alternate implementations within each repeat
            fn, extra, overrides, _ = RUNS[name]
            with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
                result = pool.submit(fn, *extra, args.start, steps, args.threads, **overrides).result()
            print(f"  repeat {repeat + 1}: {name:20} {result['steps_per_s']:8.1f} steps/s", flush=True)
            if name not in best or result["steps_per_s"] > best[name]["steps_per_s"]:
                best[name] = result
        floor_s = min(floor_s, floor_seconds(need, args.threads))
    floor = 1 / floor_s
    print(f"\n{ENV_ID}, {steps} timed steps after {args.start} random ones, {args.threads} threads, best of {repeats}")
    print(f"one SAC update: {gemm_flops(need + wasted) / 1e9:.3f} GFLOP of matrix products "
          f"({gemm_flops(need) / 1e9:.3f} without the critic weight-gradients of the policy step)")
    print(f"its {len(need)} matrix products, each timed alone at its shape: {floor_s * 1e3:.2f} ms = "
          f"{gemm_flops(need) / floor_s / 1e9:.0f} GFLOP/s -> floor {floor:.0f} SAC updates/s")
    base = best.get("sb3")
    print("warm-up: the untimed random steps and the first update burst")
    print(f"{'implementation':20} {'env steps/s':>12} {'updates/s':>10} {'of floor':>9} {'peak MiB':>9} "
          f"{'vs SB3':>7} {'warm-up s':>10}")
    for name in names:
        r = best[name]
        ratio = f"{r['steps_per_s'] / base['steps_per_s']:.2f}x" if base else "-"
        warmup = f"{r['warmup_s']:.1f}" if "warmup_s" in r else "-"
        print(f"{name:20} {r['steps_per_s']:>12.1f} {r['updates_per_s']:>10.1f} {r['updates_per_s'] / floor:>9.0%} "
              f"{r['peak_mib']:>9.0f} {ratio:>7} {warmup:>10}")
    with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        enc = pool.submit(time_encoder_update, args.threads).result()
    enc_flops = gemm_flops(encoder_gemms(obs_dim + act_dim + 1))
    print(f"one encoder update: {enc_flops / 1e9:.2f} GFLOP of matrix products; alone they take "
          f"{enc['floor'] * 1e3:.2f} ms ({enc_flops / enc['floor'] / 1e9:.0f} GFLOP/s); the update takes "
          f"{enc['update'] * 1e3:.2f} ms = {enc['floor'] / enc['update']:.0%} of that floor")
    rest, rest_floor = enc["update"] - enc["lstm"], enc["floor"] - enc["lstm_floor"]
    print(f"  of which the LSTM's forward + backward (oneDNN): {enc['lstm'] * 1e3:.2f} ms, its own products "
          f"alone {enc['lstm_floor'] * 1e3:.2f} ms ({enc['lstm_floor'] / enc['lstm']:.0%}); everything else "
          f"(sampling, input Linear, heads, InfoNCE, Adam): {rest * 1e3:.2f} ms for {rest_floor * 1e3:.2f} ms "
          "of products")
    if "lcsac" in best and "lcsac-sac" in best:
        cost = best["lcsac-sac"]["steps_per_s"] / best["lcsac"]["steps_per_s"]
        print(f"LC-SAC costs {cost:.2f}x lcsac SAC per env step (one encoder update per step on average)")


if __name__ == "__main__":
    main()
