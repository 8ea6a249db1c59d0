"""`lcsac/PointDynamics-v0`: the point of PointGoal with its goal in view and its dynamics hidden.

Each action is rotated by an angle θ and scaled by a gain g before it moves the point:
    p' = clip(p + g · R(θ) · clip(a, -1, 1) · step_size, -2, 2)
θ is drawn uniformly from [-angle, angle] (degrees; 180 by default, so that a memoryless policy cannot know
which way an action moves it) and g log-uniformly from [gain_low, gain_high], at every reset and, with
`every=K`, again after every K steps (steps 1…K under one draw, K+1…2K under the next: dynamics that change
within an episode). The goal is drawn per episode on the upper half of the unit circle and observed
(obs = (x, y, goal_x, goal_y)); `goal=fixed` keeps it at (0, 1) and observes (x, y) only. The reward is
minus the distance to the goal; episodes truncate after `episode_steps`. `info["hidden_task"]` is
(cos θ, sin θ, log g), continuous across θ = ±180°.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np


class PointDynamicsEnv(gym.Env):
    """2-D point, visible goal, hidden rotation and gain of the action."""

    metadata = {"render_modes": []}

    def __init__(self, angle: float = 180.0, gain_low: float = 0.5, gain_high: float = 2.0,
                 every: int | None = None, goal: str = "visible", episode_steps: int = 50,
                 step_size: float = 0.1) -> None:
        if not 0 <= angle <= 180 or not 0 < gain_low <= gain_high or episode_steps < 1 or step_size <= 0:
            raise ValueError("PointDynamics needs 0 <= angle <= 180, 0 < gain_low <= gain_high, "
                             "episode_steps >= 1 and step_size > 0")
        if goal not in ("visible", "fixed"):
            raise ValueError(f"goal={goal!r}: allowed values are visible, fixed")
        if every is not None and every < 1:
            raise ValueError("every must be >= 1 (or None: once per episode)")
        self.max_angle = math.radians(angle)
        self.log_gain = (math.log(gain_low), math.log(gain_high))
        self.every, self.visible_goal = every, goal == "visible"
        self.episode_steps, self.step_size = episode_steps, step_size
        dim = 4 if self.visible_goal else 2
        self.observation_space = gym.spaces.Box(-2.0, 2.0, shape=(dim,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.hidden_task_dim = 3  # info["hidden_task"]: (cos θ, sin θ, log g)
        self._pos, self._goal = np.zeros(2), np.array([0.0, 1.0])
        self._theta, self._gain, self._t = 0.0, 1.0, 0

    def _draw_dynamics(self) -> None:
        self._theta = float(self.np_random.uniform(-self.max_angle, self.max_angle))
        self._gain = math.exp(float(self.np_random.uniform(*self.log_gain)))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if self.visible_goal:
            angle = float(self.np_random.uniform(0.0, math.pi))
            self._goal = np.array([math.cos(angle), math.sin(angle)])
        self._draw_dynamics()
        self._pos, self._t = np.zeros(2), 0
        return self._obs(), self._info()

    def _obs(self) -> np.ndarray:
        parts = [self._pos, self._goal] if self.visible_goal else [self._pos]
        return np.concatenate(parts).astype(np.float32)

    def _info(self) -> dict[str, Any]:
        task = [math.cos(self._theta), math.sin(self._theta), math.log(self._gain)]
        return {"hidden_task": np.array(task, dtype=np.float32), "angle": math.degrees(self._theta),
                "gain": self._gain}

    def step(self, action):
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        c, s = math.cos(self._theta), math.sin(self._theta)
        move = self._gain * self.step_size * np.array([c * a[0] - s * a[1], s * a[0] + c * a[1]])
        self._pos = np.clip(self._pos + move, -2.0, 2.0)
        self._t += 1
        reward = -float(np.linalg.norm(self._pos - self._goal))
        truncated = self._t >= self.episode_steps
        if self.every and self._t % self.every == 0 and not truncated:
            self._draw_dynamics()  # the next step runs under a new draw; info reports the task in force next
        return self._obs(), reward, False, truncated, self._info()
