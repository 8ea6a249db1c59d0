"""The context the agent acts with, step by step: one protocol shared with training.

Every algorithm acts through a `History`: `reset()` at an episode start returns c_0, `push(s, a, r)` after
each step returns the next context, `context` is the one in hand. Three kinds: `ContextHistory` (an
encoder's context), `RawHistory` (the last K transitions themselves) and `NoContext` (plain SAC). Each also
gives its step as a torch module (`torch_step`), for `lcsac export`.

`ContextHistory` follows the current episode and returns c_t, which summarises only the transitions
before step t. In `window` mode it is q(e_{t-l}, …, e_{t-1}) from a zero LSTM state, zero-padded before
the episode start; in `episode` mode the LSTM state is carried from a zero start step at the episode start.
These are exactly the windows `ContextBuffer.windows` cuts for training.

Window mode runs incrementally: it keeps the LSTM states of the l windows in flight (slot k has consumed
the last k transitions, or padding before the episode start) and advances all of them by one batched LSTM
step per transition, instead of re-running l steps for every new window. The slot that reaches l
transitions is the window q(e_{t-l+1}, …, e_t), computed from a zero state exactly as in training.

A step runs in NumPy on the encoder's weights as `refresh` last copied them (`StepWeights`): about twenty
operations on a few hundred numbers, where PyTorch's per-operation dispatch was most of the cost. Whatever
changes the encoder's weights must be followed by `refresh`: an algorithm keeps the histories it acts with
in a `Followers` and calls its `changed()` after every burst of updates to that encoder.
"""

from __future__ import annotations

import weakref

import numpy as np
import torch
from torch import Tensor, nn

from lcsac.context.encoder import LOG_STD_MAX, LOG_STD_MIN, ContextDistribution, ContextEncoder


def _numpy(t: torch.Tensor) -> np.ndarray:
    return t.detach().float().cpu().numpy()


def _copy(t: torch.Tensor, transpose: bool = False) -> np.ndarray:
    """A float32 NumPy copy of a parameter (not a view: later updates of the parameter do not reach it)."""
    a = _numpy(t)
    return np.ascontiguousarray(a.T) if transpose else a.copy()


def _first_row(dist: ContextDistribution) -> tuple[np.ndarray, np.ndarray | None]:
    """(mu, log σ or None) of the first row of a PyTorch context distribution, as NumPy arrays."""
    return _numpy(dist.mu)[0], None if dist.log_std is None else _numpy(dist.log_std)[0]


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 0.5 + 0.5 * np.tanh(0.5 * x)  # = 1 / (1 + e^-x), without overflow for large −x


class StepWeights:
    """The encoder's per-step equations in NumPy on a copy of its weights: `ContextEncoder.embed`, nn.LSTM's
    cell (gates i, f, g, o) and `ContextEncoder.heads`, as the PyTorch modules compute them
    (tests/test_context.py checks them against the modules to 1e-5)."""

    def __init__(self, encoder: ContextEncoder) -> None:
        lstm = encoder.lstm
        self.hidden, self.squash = lstm.hidden_size, encoder.squash
        self.w_in, self.b_in = _copy(encoder.input.weight, True), _copy(encoder.input.bias)
        self.w_ih, self.w_hh = _copy(lstm.weight_ih_l0, True), _copy(lstm.weight_hh_l0, True)
        self.b_gates = _copy(lstm.bias_ih_l0) + _copy(lstm.bias_hh_l0)
        self.headless = encoder.mu is None  # the context is the LSTM's output
        if not self.headless:
            self.w_out, self.b_out = _copy(encoder.output.weight, True), _copy(encoder.output.bias)
            self.w_mu, self.b_mu = _copy(encoder.mu.weight, True), _copy(encoder.mu.bias)
        head = encoder.log_std
        self.w_log_std, self.b_log_std = (None, None) if head is None else (_copy(head.weight, True),
                                                                             _copy(head.bias))

    def embed(self, e: np.ndarray) -> np.ndarray:
        """relu(W e + b) for one transition e [|e|]: [H]."""
        return np.maximum(e @ self.w_in + self.b_in, 0)

    def cell(self, x: np.ndarray, h: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One LSTM step of every slot (rows of h, c [k, H]) on the input x [H] they share, whose gate
        projection is taken once: c' = σ(f) c + σ(i) tanh(g), h' = σ(o) tanh(c')."""
        n = self.hidden
        gates = h @ self.w_hh + (x @ self.w_ih + self.b_gates)  # [k, 4H]
        s = _sigmoid(gates)  # every gate's σ (g's is not used)
        c = s[:, n : 2 * n] * c + s[:, :n] * np.tanh(gates[:, 2 * n : 3 * n])
        return s[:, 3 * n :] * np.tanh(c), c

    def heads(self, h: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The context's mu and log σ (None for a deterministic context) from one LSTM output h [H]."""
        if self.headless:
            return h.copy(), None
        z = np.maximum(h @ self.w_out + self.b_out, 0)
        mu = z @ self.w_mu + self.b_mu
        log_std = None
        if self.w_log_std is not None:
            log_std = np.clip(z @ self.w_log_std + self.b_log_std, LOG_STD_MIN, LOG_STD_MAX)
        return (np.tanh(mu) if self.squash else mu), log_std


class ContextHistory:
    """Context of the episode in progress; `reset` at each episode start, `push` after each step, `refresh`
    after any change of the encoder's weights (it acts on the copy the last `refresh` took)."""

    probed = True  # its contexts are what `probe_r2` reads

    def __init__(self, encoder: ContextEncoder, window: int, mode: str = "window",
                 sample: bool = False, device: torch.device | str = "cpu") -> None:
        self.encoder, self.window, self.mode, self.sample = encoder, window, mode, sample
        self.device = torch.device(device)
        self._episode: list[np.ndarray] = []  # every transition of the episode, for `refresh`
        self._state: tuple[np.ndarray, np.ndarray] | None = None  # LSTM (h, c): [1, H] or [l, H] slots
        self._weights: StepWeights | None = None  # copied by `refresh`
        # Window slots at an episode start and c_0; they depend on the weights only, so they are cached
        # and recomputed by `refresh` after an encoder update.
        self._padded: tuple[np.ndarray, np.ndarray] | None = None
        self._padded_context: tuple[np.ndarray, np.ndarray | None] | None = None
        self.context = np.zeros(encoder.context_dim, dtype=np.float32)

    def like(self, encoder: ContextEncoder) -> ContextHistory:
        """The same protocol on another encoder (the probe's frozen random floor)."""
        return ContextHistory(encoder, self.window, self.mode, False, self.device)

    def torch_step(self) -> nn.Module:
        return EncoderStep(self)

    @property
    def state(self) -> tuple[torch.Tensor, torch.Tensor] | None:
        """The LSTM state (h, c): the l window slots [l, H] in window mode, [1, H] in episode mode."""
        return None if self._state is None else (torch.from_numpy(self._state[0]), torch.from_numpy(self._state[1]))

    def reset(self) -> np.ndarray:
        """Forget the episode; returns c_0 (all padding, or the zero start step)."""
        self._episode.clear()
        if self.mode == "window" and self._padded is not None:
            self._state = self._padded
            return self._emit(*self._padded_context)
        return self.refresh()

    def push(self, obs: np.ndarray, act: np.ndarray, rew: float) -> np.ndarray:
        """Add e_t = (s_t, a_t, r_t); returns c_{t+1}, the context to act with at the next step."""
        if self._weights is None:
            raise RuntimeError("ContextHistory.push before reset(): start each episode with reset()")
        e = np.concatenate([np.asarray(obs, np.float32).ravel(), np.asarray(act, np.float32).ravel(),
                            np.array([rew], np.float32)])
        self._episode.append(e)
        return self._advance_windows(e) if self.mode == "window" else self._advance_episode(e)

    def refresh(self) -> np.ndarray:
        """Copy the encoder's current weights and recompute the current context with them (after an update)."""
        self._weights = StepWeights(self.encoder)
        if self.mode == "window":
            self._padded = self._padding_slots()
            self._state = self._padded
            recent = self._episode[-self.window:]
            if not recent:
                return self._emit(*self._padded_context)
            for e in recent:  # replaying the last l transitions from the padded slots rebuilds every slot
                context = self._advance_windows(e)
            return context
        start = np.zeros((1, self.encoder.transition_dim), dtype=np.float32)
        return self._encode(np.concatenate([start, *[e[None] for e in self._episode]]))

    @torch.inference_mode()
    def _padding_slots(self) -> tuple[np.ndarray, np.ndarray]:
        """Slot k = the LSTM state after k steps of zero padding (k = 0 … l-1); also c_0 (l steps). Run by
        the PyTorch modules, as training runs the padding."""
        encoder, hidden = self.encoder, self.encoder.lstm.hidden_size
        pad = encoder.embed(torch.zeros(1, 1, encoder.transition_dim, device=self.device))
        h = c = torch.zeros(1, 1, hidden, device=self.device)
        hs, cs = [h], [c]
        for _ in range(self.window):
            _, (h, c) = encoder.lstm(pad, (h, c))
            hs.append(h)
            cs.append(c)
        self._padded_context = _first_row(encoder.heads(hs[-1][0]))
        return _numpy(torch.cat(hs[: self.window], dim=1)[0]), _numpy(torch.cat(cs[: self.window], dim=1)[0])

    def _advance_episode(self, e: np.ndarray) -> np.ndarray:
        w = self._weights
        self._state = w.cell(w.embed(e), *self._state)
        return self._emit(*w.heads(self._state[0][0]))

    def _advance_windows(self, e: np.ndarray) -> np.ndarray:
        w = self._weights
        h, c = w.cell(w.embed(e), *self._state)  # every slot consumes e_t: one batched step
        context = self._emit(*w.heads(h[-1]))  # the oldest slot has now consumed l transitions
        # every slot moves one place on; slot 0 starts afresh
        self._state = tuple(np.concatenate([np.zeros_like(x[:1]), x[:-1]]) for x in (h, c))
        return context

    def _emit(self, mu: np.ndarray, log_std: np.ndarray | None) -> np.ndarray:
        """c = mu, or with `sample` mu + σ·ε (ε from torch's generator, as `ContextDistribution.sample`)."""
        c = mu
        if self.sample and log_std is not None:
            noise = _numpy(torch.randn(1, mu.shape[-1], device=self.device))[0]
            c = mu + np.exp(log_std) * noise
        self.context = np.array(c, dtype=np.float32)  # a copy: the caller may keep or change it
        return self.context

    @torch.inference_mode()
    def _encode(self, seq: np.ndarray) -> np.ndarray:
        """Episode mode: the whole sequence from a zero state; keeps the final state ([1, H])."""
        dist, (h, c) = self.encoder(torch.from_numpy(seq).to(self.device)[None])
        self._state = (_numpy(h[0]), _numpy(c[0]))
        return self._emit(*_first_row(dist[:, -1]))


class EncoderStep(nn.Module):
    """One `ContextHistory` step in torch, for export: (prev, h, c, first) -> (context, h, c). `h`, `c`
    [B, S, H] are the l window slots (S = l) or the carried LSTM state (S = 1); where `first`, the state and
    context of an episode start are put in place instead of consuming `prev`."""

    def __init__(self, history: ContextHistory) -> None:
        super().__init__()
        self.encoder, self.window = history.encoder, history.mode == "window"
        fresh = history.like(history.encoder)
        with torch.no_grad():
            start_context = torch.as_tensor(fresh.reset())
            h, c = fresh.state  # the l window slots [l, H], or [1, H] after the zero start step
        self.register_buffer("start_h", h.detach().clone().cpu())
        self.register_buffer("start_c", c.detach().clone().cpu())
        self.register_buffer("start_context", start_context.cpu())
        slots = "h[:, i] and c[:, i] are the LSTM states of the window started i steps ago (l slots)" if \
            self.window else "h[:, 0] and c[:, 0] are the LSTM state carried over the episode"
        self.layout = {"kind": "encoder", "mode": history.mode, "window": int(h.shape[0]) if self.window else None,
                       "state": slots}

    def forward(self, prev: Tensor, h: Tensor, c: Tensor, first: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        batch, slots = prev.shape[0], h.shape[1]
        lstm = self.encoder.lstm
        x = self.encoder.embed(prev)[:, None].expand(-1, slots, -1).reshape(batch * slots, -1)
        h_new, c_new = torch.lstm_cell(x, (h.reshape(batch * slots, -1), c.reshape(batch * slots, -1)),
                                       lstm.weight_ih_l0, lstm.weight_hh_l0, lstm.bias_ih_l0, lstm.bias_hh_l0)
        h_new, c_new = h_new.reshape(batch, slots, -1), c_new.reshape(batch, slots, -1)
        context = self.encoder.heads(h_new[:, -1]).mu  # window: the slot that has now seen l transitions
        if self.window:  # every slot moves one place on; a fresh (zero) slot starts
            zero = torch.zeros_like(h_new[:, :1])
            h_new, c_new = torch.cat([zero, h_new[:, :-1]], 1), torch.cat([zero, c_new[:, :-1]], 1)
        is_first = first.reshape(batch, 1, 1)
        start_h, start_c = self.start_h.expand(batch, -1, -1), self.start_c.expand(batch, -1, -1)
        h_out, c_out = torch.where(is_first, start_h, h_new), torch.where(is_first, start_c, c_new)
        context = torch.where(first.reshape(batch, 1), self.start_context.expand(batch, -1), context)
        return context, h_out, c_out


class RawHistory:
    """The context of raw-history SAC: concat(e_{t-K}, …, e_{t-1}) with e = (s, a, r), oldest first, zeros
    before the episode start (the simplest baseline that could carry a hidden task)."""

    probed = False

    def __init__(self, obs_dim: int, act_dim: int, length: int) -> None:
        self.length, self.transition_dim = length, obs_dim + act_dim + 1
        self._history = np.zeros((length, self.transition_dim), dtype=np.float32)
        self.context = self._history.ravel().copy()

    @property
    def state(self) -> tuple[torch.Tensor, torch.Tensor]:
        return torch.from_numpy(self._history.copy()), torch.zeros(1, 1)

    def like(self, encoder: ContextEncoder) -> ContextHistory:
        return ContextHistory(encoder, self.length, "episode")

    def reset(self) -> np.ndarray:
        self._history[:] = 0.0
        self.context = self._history.ravel().copy()
        return self.context

    def push(self, obs: np.ndarray, act: np.ndarray, rew: float) -> np.ndarray:
        e = np.concatenate([np.asarray(obs, np.float32).ravel(), np.asarray(act, np.float32).ravel(),
                            [np.float32(rew)]])
        self._history = np.concatenate([self._history[1:], e[None]])
        self.context = self._history.ravel().copy()
        return self.context

    def refresh(self) -> np.ndarray:
        return self.context

    def torch_step(self) -> nn.Module:
        return RawHistoryStep(self.length, self.transition_dim)


class RawHistoryStep(nn.Module):
    """`RawHistory` in torch: h [B, K, |e|] holds the last K transitions; c is unused ([B, 1, 1])."""

    def __init__(self, length: int, transition_dim: int) -> None:
        super().__init__()
        self.register_buffer("start_h", torch.zeros(length, transition_dim))
        self.register_buffer("start_c", torch.zeros(1, 1))
        self.layout = {"kind": "raw", "history_length": length,
                       "state": "h[:, i] is the transition (s, a, r) of step t-K+i, oldest first, zeros before "
                                "the episode's start; the context is h flattened; c is unused"}

    def forward(self, prev: Tensor, h: Tensor, c: Tensor, first: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        h = torch.cat([h[:, 1:], prev[:, None]], 1)
        h = torch.where(first.reshape(-1, 1, 1), self.start_h.expand_as(h), h)
        return h.flatten(1), h, c


class NoContext:
    """Plain SAC's history: the empty context at every step."""

    probed = False
    context = np.zeros(0, np.float32)
    state = None

    def like(self, encoder: ContextEncoder) -> ContextHistory:
        return ContextHistory(encoder, 1, "episode")

    def reset(self) -> np.ndarray:
        return self.context

    def push(self, obs: np.ndarray, act: np.ndarray, rew: float) -> np.ndarray:
        return self.context

    def refresh(self) -> np.ndarray:
        return self.context

    def torch_step(self) -> nn.Module:
        return NoContextStep()


class NoContextStep(nn.Module):
    def __init__(self) -> None:
        super().__init__()
        self.register_buffer("start_h", torch.zeros(1, 1))
        self.register_buffer("start_c", torch.zeros(1, 1))
        self.layout = {"kind": "none", "state": "h and c are unused (pass zeros)"}

    def forward(self, prev: Tensor, h: Tensor, c: Tensor, first: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        return prev[:, :0], h, c


History = ContextHistory | RawHistory | NoContext


class Followers:
    """The histories that act on an encoder's weights during training: after every change of those weights,
    `changed()` refreshes each (they step on a copy of the weights, `StepWeights`)."""

    def __init__(self) -> None:
        self._refs: list[weakref.ref] = []

    def add(self, history: History) -> History:
        self._refs.append(weakref.ref(history))
        return history

    def changed(self) -> None:
        self._refs = [r for r in self._refs if r() is not None]
        for ref in self._refs:
            ref().refresh()
