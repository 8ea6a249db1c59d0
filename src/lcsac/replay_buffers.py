"""The two replay buffers of Algorithm 1, preallocated float32 NumPy rings (FIFO).

`ContextBuffer` (D_c) keeps transitions e_t = (s_t, a_t, r_t) with s_{t+1} and episode bookkeeping, and
cuts windows of `l` transitions that never cross an episode boundary (zero padding before the start).
`RLBuffer` (D_rl) keeps (c, s, a, r, c', s', terminated) with the contexts stored at collection time.
Both are filled in the same order with the same capacity, so ring slot i holds the same env step in both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class _Ring:
    """Capacity, write position and the global step id of every slot, shared by both buffers."""

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self.total = 0  # transitions ever added; slot of global step g is g % capacity

    def __len__(self) -> int:
        return min(self.total, self.capacity)

    def _advance(self) -> int:
        slot = self.total % self.capacity
        self.total += 1
        return slot

    def global_step(self, slots: np.ndarray) -> np.ndarray:
        """Global step id held by each ring slot (the newest step written there)."""
        newest = self.total - 1
        return newest - ((newest - slots) % self.capacity)

    ARRAYS: tuple[str, ...] = ()

    def state_dict(self) -> dict[str, np.ndarray]:
        """The filled part of every array plus the counters, for a checkpoint."""
        state = {name: getattr(self, name)[: len(self)] for name in self.ARRAYS}
        state["total"] = np.array(self.total)
        return state

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        self.total = int(state["total"])
        for name in self.ARRAYS:
            target, value = getattr(self, name), state[name]
            if value.shape[1:] != target.shape[1:] or len(value) != len(self):
                raise ValueError(f"buffer array {name}: checkpoint shape {value.shape} does not fit {target.shape}")
            target[: len(value)] = value

    def sample_slots(self, n: int, rng: np.random.Generator) -> np.ndarray:
        if len(self) == 0:
            raise ValueError("cannot sample from an empty buffer")
        return rng.integers(0, len(self), size=n)


@dataclass
class WindowBatch:
    """Segments of consecutive transitions for the encoder update (see `ContextBuffer.windows`).

    seq    [N, L, |e|]  transitions, zeros where `valid` is False;  L = l + horizon
    valid  [N, L]       a real transition of the sampled transition's episode
    anchor [N]          position whose encoder output is the context c_t of the sampled transition t;
                        the output at position p predicts seq[:, p + k] for k = 1..horizon
    first  [N]          t is its episode's first step (c_t is the empty window's)
    obs, act, rew, next_obs, terminated: the sampled transition t itself (for the critic term)
    """

    seq: np.ndarray
    valid: np.ndarray
    anchor: np.ndarray
    first: np.ndarray
    obs: np.ndarray
    act: np.ndarray
    rew: np.ndarray
    next_obs: np.ndarray
    terminated: np.ndarray


class ContextBuffer(_Ring):
    """D_c: transitions with episode boundaries, sampled as windows for the context encoder."""

    ARRAYS = ("transition", "next_obs", "terminated", "truncated", "offset")

    def __init__(self, capacity: int, obs_dim: int, act_dim: int) -> None:
        super().__init__(capacity)
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.transition = np.zeros((capacity, obs_dim + act_dim + 1), dtype=np.float32)  # (s, a, r)
        self.next_obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.terminated = np.zeros(capacity, dtype=bool)
        self.truncated = np.zeros(capacity, dtype=bool)
        self.offset = np.zeros(capacity, dtype=np.int64)  # t: index of the step within its episode
        self._next_offset = 0

    def add(self, obs, act, rew: float, next_obs, terminated: bool, truncated: bool) -> None:
        slot = self._advance()
        self.transition[slot, : self.obs_dim] = obs
        self.transition[slot, self.obs_dim : -1] = act
        self.transition[slot, -1] = rew
        self.next_obs[slot] = next_obs
        self.terminated[slot], self.truncated[slot] = terminated, truncated
        self.offset[slot] = self._next_offset
        self._next_offset = 0 if (terminated or truncated) else self._next_offset + 1

    def state_dict(self) -> dict[str, np.ndarray]:
        return {**super().state_dict(), "next_offset": np.array(self._next_offset)}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        super().load_state_dict(state)
        self._next_offset = int(state["next_offset"])

    def windows(self, slots: np.ndarray, window: int, horizon: int = 1) -> WindowBatch:
        """The segment around each sampled transition t (in ring slot `slots`): seq = e_{t-l} … e_{t+horizon-1};
        anchor = l-1, so the encoder run over the first l positions from a zero state gives c_t (exactly
        what the agent acted with)."""
        step = self.global_step(slots)
        offset = self.offset[slots]
        rel = np.arange(-window, horizon)[None, :]  # relative to t
        anchor = np.full(len(slots), window - 1)
        target = step[:, None] + rel
        valid = (offset[:, None] + rel >= 0) & (target < self.total) & (target >= self.total - len(self))
        tslot = target % self.capacity
        # Later steps must belong to the same episode: their offset continues t's offset.
        valid &= self.offset[tslot] == offset[:, None] + rel
        seq = self.transition[tslot] * valid[..., None]
        return WindowBatch(seq=seq, valid=valid, anchor=anchor, first=offset == 0,
                           obs=self.transition[slots, : self.obs_dim], act=self.transition[slots, self.obs_dim : -1],
                           rew=self.transition[slots, -1], next_obs=self.next_obs[slots],
                           terminated=self.terminated[slots])

    def sample_windows(self, n: int, rng: np.random.Generator, window: int, horizon: int = 1) -> WindowBatch:
        """Uniformly sampled transitions with their windows."""
        return self.windows(self.sample_slots(n, rng), window, horizon)

    def segments(self, slots: np.ndarray, length: int) -> SegmentBatch:
        """The segment of `length` steps starting at each ring slot in `slots` (see `SegmentBatch`), fed from
        its episode's first stored step, so that a segment's first LSTM state is the one acting had there."""
        step0, offset0 = self.global_step(slots), self.offset[slots]
        oldest = self.total - len(self)
        k = np.arange(length)[None, :]
        steps = step0[:, None] + k
        tslot = steps % self.capacity
        valid = (steps < self.total) & (self.offset[tslot] == offset0[:, None] + k)
        length = int(valid.sum(1).max())  # no column that is padding in every segment
        steps, tslot, valid = steps[:, :length], tslot[:, :length], valid[:, :length]

        burn = np.minimum(offset0, step0 - oldest)  # the steps before it in its episode that are still stored
        first = step0 - burn
        # seq position p + 1 holds e_{first + p} while that step continues the episode (its offset follows)
        rel = np.arange(int(burn.max()) + length)[None, :]
        target = first[:, None] + rel
        in_episode = (target < self.total) & (self.offset[target % self.capacity] == (offset0 - burn)[:, None] + rel)
        seq = np.zeros((len(slots), rel.shape[1] + 1, self.transition.shape[1]), dtype=np.float32)
        seq[:, 1:] = self.transition[target % self.capacity] * in_episode[..., None]
        position = burn[:, None] + np.arange(length + 1)[None, :]
        mask = valid[..., None]  # past its episode's end a segment's slots hold other episodes: masked
        return SegmentBatch(seq=seq, position=position, valid=valid,
                            obs=self.transition[tslot, : self.obs_dim] * mask,
                            act=self.transition[tslot, self.obs_dim : -1] * mask,
                            rew=self.transition[tslot, -1] * valid,
                            next_obs=self.next_obs[tslot] * mask,
                            terminated=(self.terminated[tslot] & valid).astype(np.float32))

    def sample_segments(self, n: int, rng: np.random.Generator, length: int) -> SegmentBatch:
        """`n` chunks of `length` steps, each drawn with the same probability: episodes are cut into chunks
        of `length` from their start (the oldest stored steps of an episode whose start has left the FIFO
        make a chunk of their own), so every stored step is trained on equally often, the short last chunk
        of an episode included. A chunk is drawn as a uniform stored step, kept when it starts a chunk (a
        step drawn uniformly and taken with the chunk that holds it would pick chunks in proportion to their
        length)."""
        oldest = self.total - len(self)
        kept: list[np.ndarray] = []
        while sum(len(k) for k in kept) < n:
            slots = self.sample_slots(2 * n * length, rng)
            starts = (self.offset[slots] % length == 0) | (self.global_step(slots) == oldest)
            kept.append(slots[starts])
        return self.segments(np.concatenate(kept)[:n], length)


@dataclass
class SegmentBatch:
    """Segments of L consecutive env steps t0 … t0+L-1 of one episode each, for recurrent SAC.

    seq      [B, T, |e|]   encoder input: a zero start step, then e_first … e_{t0+L-1} (zeros after the
                           episode's end); first is the episode's first stored step
    position [B, L+1]      index of c_{t0+k} among the encoder's outputs (k = 0 … L; c_{t0+L} is the last
                           step's c'): the output after the start step and e_first … e_{t0+k-1}
    valid    [B, L]        step t0+k is a real step of the segment's episode (later steps are padding)
    obs, act, rew, next_obs, terminated: [B, L, …] the segment's steps (zeros where not valid)
    """

    seq: np.ndarray
    position: np.ndarray
    valid: np.ndarray
    obs: np.ndarray
    act: np.ndarray
    rew: np.ndarray
    next_obs: np.ndarray
    terminated: np.ndarray


@dataclass
class RLBatch:
    context: np.ndarray
    obs: np.ndarray
    act: np.ndarray
    rew: np.ndarray
    next_context: np.ndarray
    next_obs: np.ndarray
    terminated: np.ndarray


class RLBuffer(_Ring):
    """D_rl: (c, s, a, r, c', s', terminated); contexts as stored when the step was taken."""

    ARRAYS = ("context", "obs", "act", "rew", "next_context", "next_obs", "terminated")

    def __init__(self, capacity: int, obs_dim: int, act_dim: int, context_dim: int) -> None:
        super().__init__(capacity)
        self.context = np.zeros((capacity, context_dim), dtype=np.float32)
        self.obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.act = np.zeros((capacity, act_dim), dtype=np.float32)
        self.rew = np.zeros(capacity, dtype=np.float32)
        self.next_context = np.zeros((capacity, context_dim), dtype=np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.terminated = np.zeros(capacity, dtype=np.float32)

    def add(self, context, obs, act, rew: float, next_context, next_obs, terminated: bool) -> None:
        slot = self._advance()
        self.context[slot], self.obs[slot], self.act[slot], self.rew[slot] = context, obs, act, rew
        self.next_context[slot], self.next_obs[slot] = next_context, next_obs
        self.terminated[slot] = terminated

    def batch(self, slots: np.ndarray) -> RLBatch:
        return RLBatch(self.context[slots], self.obs[slots], self.act[slots], self.rew[slots],
                       self.next_context[slots], self.next_obs[slots], self.terminated[slots])

    def sample(self, n: int, rng: np.random.Generator) -> RLBatch:
        return self.batch(self.sample_slots(n, rng))
