"""Is lcsac's SAC as good a learner as Stable-Baselines3's with the same hyperparameters? Returns, not speed.

    python benchmarks/sb3_learning.py [--env HalfCheetah-v5] [--steps 50000] [--seed 0] [--defaults]

Trains Stable-Baselines3 SAC with lcsac's SAC settings (the paper's: MLPs 2x256, lr 3e-4, batch 128, fixed
alpha 0.2, 2000 random steps, 50 updates every 50 env steps, tau 0.005, gamma 0.99; `--defaults`: SB3's own
instead) and prints its deterministic evaluation (5 episodes) every 10,000 steps, to set beside an lcsac
`--algo sac` run's eval.csv on the same env. One thread. Needs `pip install -e .[bench]`.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import torch


def lcsac_settings() -> dict:
    """lcsac's SAC defaults (`lcsac.Config`, read there so that they cannot drift apart) in SB3's names."""
    from lcsac import Config

    cfg = Config(algo="sac")
    if cfg.autotune_alpha:
        raise SystemExit("lcsac's default alpha is tuned now: set ent_coef='auto_<alpha>' here to match")
    return dict(learning_rate=cfg.lr, buffer_size=cfg.buffer_size, learning_starts=cfg.update_start,
                batch_size=cfg.batch_size, tau=cfg.tau, gamma=cfg.gamma, train_freq=cfg.rl_update_every,
                gradient_steps=cfg.burst(cfg.rl_update_every, cfg.rl_updates_per_step), ent_coef=cfg.alpha,
                policy_kwargs=dict(net_arch=list(cfg.hidden_sizes)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="HalfCheetah-v5")
    parser.add_argument("--steps", type=int, default=50_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--every", type=int, default=10_000, help="env steps between evaluations")
    parser.add_argument("--defaults", action="store_true", help="SB3's own hyperparameters instead of lcsac's")
    args = parser.parse_args()
    from stable_baselines3 import SAC
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor

    torch.set_num_threads(1)
    settings = {} if args.defaults else lcsac_settings()
    model = SAC("MlpPolicy", gym.make(args.env), seed=args.seed, device="cpu", **settings)
    evaluation = Monitor(gym.make(args.env))
    evaluation.reset(seed=args.seed + 1)
    print("step,return_mean,return_std,wall_s")
    began = time.perf_counter()
    for step in range(args.every, args.steps + 1, args.every):
        model.learn(args.every, reset_num_timesteps=False)
        mean, std = evaluate_policy(model, evaluation, n_eval_episodes=5, deterministic=True)
        print(f"{step},{mean:.1f},{std:.1f},{time.perf_counter() - began:.0f}", flush=True)


if __name__ == "__main__":
    main()
