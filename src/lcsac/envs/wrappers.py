"""Observation wrappers for the two reference points a context must be measured against.

`RevealTask` appends `info["hidden_task"]` to the observation: SAC on it is the oracle ceiling (the task
is known). `TransitionHistory` appends the last K transitions (s, a, r), zero-padded before the episode
start: SAC on it is the simplest baseline a learned context has to beat (`history_length=K`).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np


class RevealTask(gym.Wrapper):
    """Observation = concat(plain observation, hidden task in force for the next step)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        try:
            k = int(env.get_wrapper_attr("hidden_task_dim"))
        except AttributeError:
            raise ValueError(f"{env}: reports no info['hidden_task'], so there is nothing to reveal") from None
        low, high = env.observation_space.low.ravel(), env.observation_space.high.ravel()
        dtype = env.observation_space.dtype
        self.observation_space = gym.spaces.Box(np.concatenate([low, np.full(k, -np.inf)]).astype(dtype),
                                                np.concatenate([high, np.full(k, np.inf)]).astype(dtype),
                                                dtype=dtype)

    def _observe(self, obs: np.ndarray, info: dict) -> np.ndarray:
        dtype = self.observation_space.dtype
        return np.concatenate([np.ravel(obs), np.ravel(info["hidden_task"])]).astype(dtype)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return self._observe(obs, info), info

    def step(self, action):
        obs, rew, terminated, truncated, info = self.env.step(action)
        return self._observe(obs, info), rew, terminated, truncated, info


class TransitionHistory(gym.Wrapper):
    """Observation at step t = concat(s_t, e_{t-K}, …, e_{t-1}) with e = (s, a, r), zeros before the start."""

    def __init__(self, env: gym.Env, length: int) -> None:
        if length < 1:
            raise ValueError(f"history length {length}: must be >= 1")
        super().__init__(env)
        self.length = length
        self.obs_dim = int(np.prod(env.observation_space.shape))
        self.act_dim = int(np.prod(env.action_space.shape))
        e_dim = self.obs_dim + self.act_dim + 1
        low = np.concatenate([env.observation_space.low.ravel(), np.full(length * e_dim, -np.inf)])
        high = np.concatenate([env.observation_space.high.ravel(), np.full(length * e_dim, np.inf)])
        self.observation_space = gym.spaces.Box(low.astype(np.float32), high.astype(np.float32),
                                                dtype=np.float32)
        self._history = np.zeros((length, e_dim), dtype=np.float32)
        self._obs = np.zeros(self.obs_dim, dtype=np.float32)

    def _observe(self) -> np.ndarray:
        return np.concatenate([self._obs, self._history.ravel()])

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._history[:] = 0.0
        self._obs = np.asarray(obs, np.float32).ravel()
        return self._observe(), info

    def step(self, action):
        obs, rew, terminated, truncated, info = self.env.step(action)
        e = np.concatenate([self._obs, np.asarray(action, np.float32).ravel(), [np.float32(rew)]])
        self._history = np.concatenate([self._history[1:], e[None]])  # oldest first
        self._obs = np.asarray(obs, np.float32).ravel()
        return self._observe(), rew, terminated, truncated, info
