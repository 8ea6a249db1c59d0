"""The context the agent acts with: one protocol shared with training (SPEC §1, "When a context exists").

`ContextHistory` follows the current episode and returns c_t, which summarises only the transitions
before step t. In `window` mode it is q(e_{t-l}, …, e_{t-1}) from a zero LSTM state, zero-padded before
the episode start; in `episode` mode the LSTM state is carried from a zero start step at the episode start.
These are exactly the windows `ContextBuffer.windows` cuts for training.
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
        self._recent = np.zeros((window, encoder.transition_dim), dtype=np.float32)  # window mode
        self._episode: list[np.ndarray] = []  # every transition of the episode, for `refresh`
        self._state: tuple[torch.Tensor, torch.Tensor] | None = None  # episode mode LSTM state
        self.context = np.zeros(encoder.context_dim, dtype=np.float32)

    def reset(self) -> np.ndarray:
        """Forget the episode; returns c_0 (all padding, or the zero start step)."""
        self._recent[:] = 0.0
        self._episode.clear()
        return self.refresh()

    def push(self, obs: np.ndarray, act: np.ndarray, rew: float) -> np.ndarray:
        """Add e_t = (s_t, a_t, r_t); returns c_{t+1}, the context to act with at the next step."""
        e = np.concatenate([np.asarray(obs, np.float32).ravel(), np.asarray(act, np.float32).ravel(),
                            np.array([rew], np.float32)])
        self._episode.append(e)
        if self.mode == "window":
            self._recent[:-1] = self._recent[1:]
            self._recent[-1] = e
            return self._encode(self._recent)
        return self._encode(e[None], self._state)

    def refresh(self) -> np.ndarray:
        """Recompute the current context with the encoder's current weights (after an update)."""
        if self.mode == "window":
            return self._encode(self._recent)
        start = np.zeros((1, self.encoder.transition_dim), dtype=np.float32)
        return self._encode(np.concatenate([start, *[e[None] for e in self._episode]]), None)

    @torch.inference_mode()
    def _encode(self, seq: np.ndarray, state=None) -> np.ndarray:
        x = torch.from_numpy(seq).to(self.device)[None]
        dist, new_state = self.encoder(x, state)
        if self.mode == "episode":
            self._state = new_state
        last: ContextDistribution = dist[:, -1]
        c = last.sample() if self.sample else last.mu
        self.context = c[0].cpu().numpy()
        return self.context
