"""Memory of a 1e6-transition pair of replay buffers for Meta-World (obs 39, act 4, context 5).

    python benchmarks/memory.py [--capacity N]

Target: resident memory of D_c + D_rl <= 1.1x their raw float32 bytes, i.e. D_c's (s, a, r, s') and
D_rl's (c, s, a, r, c', s', terminated) at 4 bytes a number.
"""

from __future__ import annotations

import argparse

import numpy as np

from lcsac.replay_buffers import ContextBuffer, RLBuffer


def rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--capacity", type=int, default=1_000_000)
    args = parser.parse_args()
    n, obs, act, ctx = args.capacity, 39, 4, 5
    raw = n * 4 * ((obs + act + 1 + obs) + (ctx + obs + act + 1 + ctx + obs + 1))
    before = rss_bytes()
    dc, rl = ContextBuffer(n, obs, act), RLBuffer(n, obs, act, ctx)
    rng = np.random.default_rng(0)
    o, a, c = rng.standard_normal(obs), rng.uniform(-1, 1, act), rng.standard_normal(ctx)
    for t in range(n):  # fill every slot through the public API, 500-step episodes
        done = t % 500 == 499
        dc.add(o, a, 0.5, o, False, done)
        rl.add(c, o, a, 0.5, c, o, False)
    used = rss_bytes() - before
    held = sum(getattr(b, name).nbytes for b in (dc, rl) for name in b.ARRAYS)
    print(f"capacity {n:,}: raw float32 {raw / 2**20:,.1f} MiB, arrays {held / 2**20:,.1f} MiB, "
          f"resident {used / 2**20:,.1f} MiB -> {used / raw:.3f}x raw")
    windows = dc.sample_windows(128, rng, 20)
    assert windows.seq.shape == (128, 21, obs + act + 1)


if __name__ == "__main__":
    main()
