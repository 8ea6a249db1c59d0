"""The context the agent acts with: one protocol shared with training (SPEC §1, "When a context exists").

`ContextHistory` follows the current episode and returns c_t, which summarises only the transitions
before step t. In `window` mode it is q(e_{t-l}, …, e_{t-1}) from a zero LSTM state, zero-padded before
the episode start; in `episode` mode the LSTM state is carried from a zero start step at the episode start.
These are exactly the windows `ContextBuffer.windows` cuts for training.

Window mode runs incrementally: it keeps the LSTM states of the l windows in flight (slot k has consumed
the last k transitions, or padding before the episode start) and advances all of them by one batched LSTM
step per transition, instead of re-running l steps for every new window. The slot that reaches l
transitions is the window q(e_{t-l+1}, …, e_t), computed from a zero state exactly as in training.
"""

from __future__ import annotations

import numpy as np
import torch

from lcsac.encoder import ContextDistribution, ContextEncoder


class ContextHistory:
    """Context of the episode in progress; `reset` at each episode start, `push` after each step."""

    def __init__(self, encoder: ContextEncoder, window: int, mode: str = "window",
                 sample: bool = False, device: torch.device | str = "cpu") -> None:
        self.encoder, self.window, self.mode, self.sample = encoder, window, mode, sample
        self.device = torch.device(device)
        self._episode: list[np.ndarray] = []  # every transition of the episode, for `refresh`
        self._state: tuple[torch.Tensor, torch.Tensor] | None = None  # LSTM (h, c): [1, H] or [l, H] slots
        # Window slots at an episode start and c_0; they depend on the weights only, so they are cached
        # and recomputed by `refresh` after an encoder update.
        self._padded: tuple[torch.Tensor, torch.Tensor] | None = None
        self._padded_context: ContextDistribution | None = None
        self.context = np.zeros(encoder.context_dim, dtype=np.float32)

    @property
    def state(self) -> tuple[torch.Tensor, torch.Tensor] | None:
        """The LSTM state (h, c): the l window slots [l, H] in window mode, [1, H] in episode mode."""
        return self._state

    def reset(self) -> np.ndarray:
        """Forget the episode; returns c_0 (all padding, or the zero start step)."""
        self._episode.clear()
        if self.mode == "window" and self._padded is not None:
            self._state = self._padded
            return self._emit(self._padded_context)
        return self.refresh()

    def push(self, obs: np.ndarray, act: np.ndarray, rew: float) -> np.ndarray:
        """Add e_t = (s_t, a_t, r_t); returns c_{t+1}, the context to act with at the next step."""
        e = np.concatenate([np.asarray(obs, np.float32).ravel(), np.asarray(act, np.float32).ravel(),
                            np.array([rew], np.float32)])
        self._episode.append(e)
        return self._advance_windows(e) if self.mode == "window" else self._advance_episode(e)

    def refresh(self) -> np.ndarray:
        """Recompute the current context with the encoder's current weights (after an update)."""
        if self.mode == "window":
            self._padded = self._padding_slots()
            self._state = self._padded
            recent = self._episode[-self.window:]
            if not recent:
                return self._emit(self._padded_context)
            for e in recent:  # replaying the last l transitions from the padded slots rebuilds every slot
                context = self._advance_windows(e)
            return context
        start = np.zeros((1, self.encoder.transition_dim), dtype=np.float32)
        return self._encode(np.concatenate([start, *[e[None] for e in self._episode]]))

    @torch.inference_mode()
    def _padding_slots(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Slot k = the LSTM state after k steps of zero padding (k = 0 … l-1); also c_0 (l steps)."""
        encoder, hidden = self.encoder, self.encoder.lstm.hidden_size
        pad = encoder.embed(torch.zeros(1, 1, encoder.transition_dim, device=self.device))
        h = c = torch.zeros(1, 1, hidden, device=self.device)
        hs, cs = [h], [c]
        for _ in range(self.window):
            _, (h, c) = encoder.lstm(pad, (h, c))
            hs.append(h)
            cs.append(c)
        self._padded_context = encoder.heads(hs[-1][0])
        return torch.cat(hs[: self.window], dim=1)[0], torch.cat(cs[: self.window], dim=1)[0]  # [l, H]

    def _cell(self, e: np.ndarray, slots: int) -> tuple[torch.Tensor, torch.Tensor]:
        """One LSTM step of e_t for `slots` states at once (the same weights nn.LSTM uses)."""
        encoder, lstm = self.encoder, self.encoder.lstm
        x = encoder.embed(torch.from_numpy(e).to(self.device))
        return torch.lstm_cell(x.expand(slots, -1), self._state, lstm.weight_ih_l0, lstm.weight_hh_l0,
                               lstm.bias_ih_l0, lstm.bias_hh_l0)

    @torch.inference_mode()
    def _advance_episode(self, e: np.ndarray) -> np.ndarray:
        self._state = self._cell(e, 1)
        return self._emit(self.encoder.heads(self._state[0]))

    @torch.inference_mode()
    def _advance_windows(self, e: np.ndarray) -> np.ndarray:
        h, c = self._cell(e, self.window)  # every slot consumes e_t: one batched step
        full = self.encoder.heads(h[-1:])  # the oldest slot has now consumed l transitions
        zero = torch.zeros_like(h[:1])
        self._state = (torch.cat([zero, h[:-1]]), torch.cat([zero, c[:-1]]))
        return self._emit(full)

    def _emit(self, dist: ContextDistribution) -> np.ndarray:
        c = dist.sample() if self.sample else dist.mu
        self.context = c[0].cpu().numpy()
        return self.context

    @torch.inference_mode()
    def _encode(self, seq: np.ndarray) -> np.ndarray:
        """Episode mode: the whole sequence from a zero state; keeps the final state ([1, H])."""
        dist, (h, c) = self.encoder(torch.from_numpy(seq).to(self.device)[None])
        self._state = (h[0], c[0])
        return self._emit(dist[:, -1])
