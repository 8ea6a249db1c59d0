"""Environments: the built-in hidden-goal task and one factory for every id `--env` accepts."""

from __future__ import annotations

import gymnasium as gym

from lcsac.envs.point_goal import PointGoalEnv

POINT_GOAL_ID = "lcsac/PointGoal-v0"

if POINT_GOAL_ID not in gym.registry:
    gym.register(POINT_GOAL_ID, entry_point="lcsac.envs.point_goal:PointGoalEnv")


class EnvError(ValueError):
    """An environment id that cannot be made; the message says why and what would work."""


def make(env_id: str, max_episode_steps: int = 0) -> gym.Env:
    """Make `env_id` (any registered Gymnasium id), truncating at `max_episode_steps` when it is > 0."""
    try:
        kwargs = {"max_episode_steps": max_episode_steps} if max_episode_steps > 0 else {}
        env = gym.make(env_id, **kwargs)
    except gym.error.Error as e:
        raise EnvError(f"cannot make environment '{env_id}': {e}") from None
    except ImportError as e:
        raise EnvError(f"environment '{env_id}' needs a package that is not installed: {e}") from None
    if not isinstance(env.action_space, gym.spaces.Box) or not isinstance(env.observation_space,
                                                                          gym.spaces.Box):
        raise EnvError(f"environment '{env_id}': SAC needs Box observation and action spaces, got "
                       f"{env.observation_space} and {env.action_space}")
    return env


__all__ = ["POINT_GOAL_ID", "EnvError", "PointGoalEnv", "make"]
