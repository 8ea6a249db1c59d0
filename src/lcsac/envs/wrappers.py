"""`RevealTask` appends `info["hidden_task"]` to the observation: SAC on it is the oracle, the ceiling a
context is measured against (the other reference, raw-history SAC, is `algo=sac` with `history_length=K`)."""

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
