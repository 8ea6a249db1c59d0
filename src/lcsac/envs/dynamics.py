"""Environments whose dynamics or reward change, hidden from the observation.

`NonStationaryDynamics` scales a MuJoCo model's body masses, joint damping, geom friction and gravity
by factors drawn log-uniformly from [low, high], once per episode or again every K steps (a change in
the middle of an episode); `gear` scales each actuator's gear by a factor of its own (weakened or
strengthened motors, the "crippled joint" family of meta-RL: which motor is weak changes the best action,
where a heavier body mostly changes how hard the task is). Each draw is applied to the nominal values,
so nothing drifts, and `info` carries the current factors. `CheetahTarget` changes HalfCheetah's reward
instead: a target velocity (`cheetah-vel`) or a direction (`cheetah-dir`) per episode. Both draw from
the env's own `np_random`, so they are seeded by `reset(seed=...)` and saved with the run's checkpoints.

`info["hidden_task"]` is the task in force for the next step (after any redraw): the log of each factor,
or the target velocity / direction.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

PARAMS = ("mass", "damping", "friction", "gravity", "gear")
DEFAULT_PARAMS = PARAMS[:4]  # without `params=`: the four bulk factors, as before `gear`
PER_ACTUATOR = ("gear",)  # one factor per actuator (a row of actuator_gear each); the others, one per param
_FIELDS = {"mass": ("body_mass",), "damping": ("dof_damping",), "friction": ("geom_friction",),
           "gravity": ("opt", "gravity"), "gear": ("actuator_gear",)}


def _field(model, param: str) -> np.ndarray:
    obj = model
    for name in _FIELDS[param]:
        obj = getattr(obj, name)
    return obj


class _Resampling(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Calls `resample()` at every reset and, with `every=K`, again after every K steps."""

    def __init__(self, env: gym.Env, every: int | None, **args) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, every=every, **args)
        gym.Wrapper.__init__(self, env)
        self.every = every
        self._t = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self.env.reset(seed=seed, options=options)  # seeds np_random when a seed is given
        self.resample()
        # Reset again under the new parameters, so that nothing computed under the old ones (MuJoCo's
        # derived quantities and solver warm start) leaks into the episode.
        obs, info = self.env.reset(options=options)
        self._t = 0
        info.update(self.describe())
        info["hidden_task"] = self.hidden_task()
        return obs, info

    def step(self, action):
        obs, rew, terminated, truncated, info = self.env.step(action)
        self._t += 1
        rew = self.reward(rew, info)
        info.update(self.describe())  # the factors that produced this step (new objects every call)
        if self.every and self._t % self.every == 0:
            self.resample()
        info["hidden_task"] = self.hidden_task()
        return obs, rew, terminated, truncated, info

    def resample(self) -> None:
        raise NotImplementedError

    def describe(self) -> dict:
        raise NotImplementedError

    def hidden_task(self) -> np.ndarray:
        raise NotImplementedError

    def reward(self, rew: float, info: dict) -> float:
        return rew


class NonStationaryDynamics(_Resampling):
    """Scale chosen physical parameters of a MuJoCo env by log-uniform factors in [low, high]."""

    def __init__(self, env: gym.Env, params: tuple[str, ...] = DEFAULT_PARAMS, low: float = 0.5, high: float = 2.0,
                 every: int | None = None) -> None:
        model = getattr(env.unwrapped, "model", None)
        if model is None:
            raise ValueError(f"{env.spec.id if env.spec else env}: not a MuJoCo environment (no .model)")
        super().__init__(env, every, params=tuple(params), low=low, high=high)
        self.params, self.low, self.high = tuple(params), low, high
        self.nominal = {p: _field(model, p).copy() for p in self.params}
        self.sizes = {p: model.nu if p in PER_ACTUATOR else 1 for p in self.params}
        self.factors = {p: np.ones(self.sizes[p]) for p in self.params}
        self.hidden_task_dim = sum(self.sizes.values())

    def resample(self) -> None:
        log_low, log_high = math.log(self.low), math.log(self.high)
        model = self.env.unwrapped.model
        for p in self.params:
            draws = self.np_random.uniform(log_low, log_high, size=self.sizes[p])
            self.factors[p] = np.array([math.exp(x) for x in draws])  # math.exp: the bulk factors of before, to the bit
            _field(model, p)[:] = self.nominal[p] * self._shaped(p, self.factors[p])

    def restore(self) -> None:
        """Put the nominal parameters back exactly."""
        model = self.env.unwrapped.model
        for p in self.params:
            _field(model, p)[:] = self.nominal[p]
            self.factors[p] = np.ones(self.sizes[p])

    def _shaped(self, param: str, factors: np.ndarray) -> np.ndarray | float:
        """A per-actuator factor scales its actuator's row; a bulk factor the whole field."""
        return factors[:, None] if param in PER_ACTUATOR else float(factors[0])

    def describe(self) -> dict:
        """The factors in force: a float per bulk param, a list (one per actuator) for `gear`."""
        return {"dynamics": {p: [float(f) for f in self.factors[p]] if p in PER_ACTUATOR
                             else float(self.factors[p][0]) for p in self.params}}

    def hidden_task(self) -> np.ndarray:
        return np.log(np.concatenate([self.factors[p] for p in self.params])).astype(np.float32)


class CheetahTarget(_Resampling):
    """HalfCheetah rewarded for a hidden target: velocity (`vel`, in [low, high]) or direction (`dir`, ±1)."""

    def __init__(self, env: gym.Env, kind: str, low: float = 0.0, high: float = 3.0, every: int | None = None
                 ) -> None:
        super().__init__(env, every, kind=kind, low=low, high=high)
        self.kind, self.low, self.high = kind, low, high
        self.target = 1.0
        self.hidden_task_dim = 1

    def resample(self) -> None:
        if self.kind == "vel":
            self.target = float(self.np_random.uniform(self.low, self.high))
        else:
            self.target = float(self.np_random.choice([-1.0, 1.0]))

    def reward(self, rew: float, info: dict) -> float:
        velocity, ctrl = info["x_velocity"], info["reward_ctrl"]  # reward_ctrl is minus the control cost
        if self.kind == "vel":
            return -abs(velocity - self.target) + ctrl
        return self.target * velocity + ctrl

    def describe(self) -> dict:
        return {"target": self.target}

    def hidden_task(self) -> np.ndarray:
        return np.array([self.target], dtype=np.float32)
