"""A trained agent acting step by step in the user's own loop, with its context kept inside.

    policy = LCSAC.load("runs/pg").policy()
    obs, info = env.reset()
    policy.reset(obs)
    while True:
        action = policy.act(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
        policy.observe(reward, obs)

The context needs the previous step's action and reward; `observe` is where they go in, and the policy
refuses a call out of order (acting twice without observing, observing before acting), an observation
of the wrong shape, or a non-finite reward, with a message that says what to call. The actions are those
`lcsac eval` takes (deterministic, c = mu), step for step.
"""

from __future__ import annotations

import numpy as np

from lcsac.algorithms.base import Algorithm


class PolicyUsageError(RuntimeError):
    """A policy call out of order or with a bad argument; the message says what was expected."""


class Policy:
    """Acts like `evaluate` does: the deterministic action on the current observation and context."""

    def __init__(self, agent: Algorithm, deterministic: bool = True) -> None:
        self.agent, self.deterministic = agent, deterministic
        self.obs_shape = (agent.obs_dim,)
        self._history = None
        self._obs: np.ndarray | None = None
        self._context = np.zeros(0, np.float32)
        self._action: np.ndarray | None = None  # taken, awaiting `observe`
        self._started = False

    @property
    def context(self) -> np.ndarray:
        """The context the next action is taken with (empty for SAC)."""
        return self._context

    def reset(self, obs) -> None:
        """Start an episode at observation `obs` (a fresh context: nothing seen yet)."""
        self._obs = self._check_obs(obs, "reset")
        self._history = self.agent.history(training=False)
        self._context = self._history.reset()
        self._action, self._started = None, True

    def act(self, obs=None) -> np.ndarray:
        """The action for the current observation (`obs`, if given, must be the one last passed to `reset`
        or `observe`: the context has been built on it)."""
        if not self._started:
            raise PolicyUsageError("act() before reset(obs): start each episode with policy.reset(obs)")
        if self._action is not None:
            raise PolicyUsageError("act() twice without observe(reward, next_obs): the context needs the "
                                   "reward of the action already taken")
        if obs is not None and not np.array_equal(self._check_obs(obs, "act"), self._obs):
            raise PolicyUsageError("act(obs): obs differs from the observation given to reset/observe; "
                                   "pass the next observation to observe(reward, next_obs) first")
        self._action = self.agent.act(self._obs, self._context, deterministic=self.deterministic)
        return self._action.copy()

    def observe(self, reward: float, next_obs) -> None:
        """The reward of the action just taken and the observation it led to."""
        if self._action is None:
            raise PolicyUsageError("observe() before act(): call act(obs) first, then observe(reward, next_obs)")
        reward = float(reward)
        if not np.isfinite(reward):
            raise PolicyUsageError(f"observe(reward={reward}): the reward must be finite")
        next_obs = self._check_obs(next_obs, "observe")
        self._context = self._history.push(self._obs, self._action, reward)
        self._obs, self._action = next_obs, None

    def _check_obs(self, obs, where: str) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        if obs.shape != self.obs_shape:
            raise PolicyUsageError(f"{where}: observation of shape {obs.shape}, this agent takes {self.obs_shape}")
        if not np.isfinite(obs).all():
            raise PolicyUsageError(f"{where}: the observation is not finite: {obs.tolist()}")
        return obs
