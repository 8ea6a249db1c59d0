"""`metaworld/TASK-v3-N`: N fixed Meta-World v3 tasks (object start and goal), one drawn per reset.

The tasks come from Meta-World's own ML1 distribution, drawn with `task_seed`, so the same seed gives the
same N tasks in every process. The goal is hidden from the observation (the paper's setting; Meta-World
zeroes its slots), `info["success"]` is passed on, and episodes truncate at `max_episode_steps`
(Meta-World's 500 by default) and are never stepped past it. `metaworld/TASK-v3` is the 50 MT1 tasks.
`info["hidden_task"]` is the goal position; `reveal=True` writes it into the goal slots (the oracle).

The object's start position is visible, and in ML1 each task draws its own: with a fixed list of tasks it
names the task, so a memoryless policy can learn where each goal is from it (on reach-v3-10 plain SAC
does). `fixed_object=True` starts every task's object at one position (the mean of the tasks' starts), so
that only the goal differs between tasks and nothing in the observation tells it.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


def _import_metaworld():
    try:
        import metaworld
    except ImportError:
        raise ImportError("Meta-World is not installed: pip install 'metaworld>=3'") from None
    return metaworld


def task_names() -> list[str]:
    """Every v3 task name, e.g. 'push', 'reach', 'pick-place'."""
    metaworld = _import_metaworld()
    return sorted(name.removesuffix("-v3") for name in metaworld.ALL_V3_ENVIRONMENTS)


def draw_tasks(task: str, n: int | None, task_seed: int, held_out: bool = False) -> list:
    """n tasks of `task` from its ML1 distribution (train or held-out side), or all 50 MT1 tasks."""
    metaworld = _import_metaworld()
    name = f"{task}-v3"
    if n is None:
        return list(metaworld.MT1(name, seed=task_seed).train_tasks)
    pool: list = []
    batch = 0
    while len(pool) < n:  # each ML1 instance offers 50 tasks; draw more batches for larger n
        ml1 = metaworld.ML1(name, seed=task_seed + 7919 * batch)
        pool += list(ml1.test_tasks if held_out else ml1.train_tasks)
        batch += 1
    order = np.random.default_rng(task_seed).permutation(len(pool))[:n]
    return [pool[i] for i in sorted(order)]


class MetaWorldTasks(gym.Env):
    """One Meta-World v3 environment cycling through a fixed list of tasks, chosen uniformly per reset."""

    metadata = {"render_modes": []}

    def __init__(self, task: str, n_tasks: int | None = None, task_seed: int = 0, test_tasks: str = "train",
                 max_episode_steps: int = 500, reveal: bool = False, fixed_object: bool = False) -> None:
        metaworld = _import_metaworld()
        self.tasks = draw_tasks(task, n_tasks, task_seed, held_out=test_tasks == "held_out")
        self._env = metaworld.ML1(f"{task}-v3", seed=task_seed).train_classes[f"{task}-v3"]()
        self._env._partially_observable = True  # hide the goal
        self._object: np.ndarray | None = None
        if fixed_object:
            self._object = self._common_object(task)
        self.max_episode_steps = min(max_episode_steps, self._env.max_path_length)
        self.observation_space = gym.spaces.Box(
            self._env.observation_space.low, self._env.observation_space.high, dtype=np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=self._env.action_space.shape, dtype=np.float32)
        self.task_index = 0
        self.reveal = reveal
        self.hidden_task_dim = 3  # info["hidden_task"]: the goal position
        self._t = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.task_index = int(self.np_random.integers(len(self.tasks)))
        self._set_task(self.tasks[self.task_index])
        inner_seed = int(self.np_random.integers(2**31)) if seed is not None else None
        obs, info = self._env.reset(seed=inner_seed)
        self._t = 0
        goal = self.goal
        return self._observe(obs, goal), {**info, "task": self.task_index, "hidden_task": goal}

    def _observe(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        obs = obs.astype(np.float64)
        if self.reveal:
            obs[-3:] = goal  # Meta-World's goal slots (zero while the goal is hidden)
        return obs

    def _common_object(self, task: str) -> np.ndarray:
        """The mean of the tasks' object starts; refused where a task's reset vector is not (object xyz,
        goal xyz), or where Meta-World would redraw (it needs object and goal 15 cm apart in x-y)."""
        vectors = []
        for t in self.tasks:
            self._set_task(t)
            vectors.append(np.array(self._env._last_rand_vec, dtype=np.float64))
        if any(v.shape != (6,) for v in vectors):
            raise ValueError(f"object=fixed: {task}'s tasks are not (object xyz, goal xyz); it suits reach, "
                             "push, pick-place and the like")
        common = np.mean([v[:3] for v in vectors], axis=0)
        close = [i for i, v in enumerate(vectors) if np.linalg.norm(common[:2] - v[3:5]) < 0.15]
        if close:
            raise ValueError(f"object=fixed: the common object start {np.round(common, 3).tolist()} lies within "
                             f"15 cm of the goal of task(s) {close}")
        return common

    def _set_task(self, task) -> None:
        """Meta-World's set_task, then hide the goal again (MT1 tasks arrive goal-observable); with a fixed
        object, the task's reset vector gets the common object start."""
        env = self._env
        _ = env.sawyer_observation_space  # cached; set_task may delete it when observability changes
        env.set_task(task)
        if self._object is not None:
            env._last_rand_vec = np.concatenate([self._object, env._last_rand_vec[3:]])
        if not env._partially_observable:
            env._partially_observable = True
            env.__dict__.pop("sawyer_observation_space", None)  # recomputed, goal-hidden, when next used

    def step(self, action):
        obs, rew, terminated, truncated, info = self._env.step(np.asarray(action, dtype=np.float32))
        self._t += 1
        truncated = bool(truncated) or self._t >= self.max_episode_steps
        goal = self.goal
        info = {**info, "task": self.task_index, "success": float(info.get("success", 0.0)), "hidden_task": goal}
        return self._observe(obs, goal), float(rew), bool(terminated), truncated, info

    @property
    def goal(self) -> np.ndarray:
        return np.array(self._env._target_pos, dtype=np.float64)  # also info["hidden_task"]

    def close(self) -> None:
        self._env.close()
