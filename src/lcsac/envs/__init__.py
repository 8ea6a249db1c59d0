"""Environments: one factory and one id grammar for every family `--env` accepts.

    FAMILY/NAME?key=value&key=value

    lcsac/PointGoal-v0                      n_goals, episode_steps, reveal
    lcsac/PointDynamics-v0                  angle, gain, every, goal=visible|fixed, episode_steps, reveal
    metaworld/TASK-v3-N, metaworld/TASK-v3  task_seed, test_tasks=train|held_out, object=task|fixed, reveal
    mujoco/Hopper-v5 (HalfCheetah, Ant, Humanoid, Walker2d)
    nonstationary/HalfCheetah-v5?params=mass,damping&scale=0.5:2&every=episode   (or every=K), reveal
    metarl/cheetah-vel-v5?scale=0:3, metarl/cheetah-dir-v5                         every, reveal

Families whose task is hidden report it as `info["hidden_task"]` (a float vector); `reveal=true` puts it
into the observation, which makes SAC the oracle that knows the task.

Any other registered Gymnasium id with Box spaces (`Pendulum-v1`, `HalfCheetah-v5`) works as it is.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from urllib.parse import parse_qsl

import gymnasium as gym

from lcsac.envs.point_dynamics import PointDynamicsEnv
from lcsac.envs.point_goal import PointGoalEnv

# MuJoCo picks its GL backend once, when it is first imported: lcsac renders offscreen only (`lcsac
# rollout`), so EGL unless the user chose another (MUJOCO_GL=osmesa where there is no EGL).
os.environ.setdefault("MUJOCO_GL", "egl")

POINT_GOAL_ID = "lcsac/PointGoal-v0"
POINT_DYNAMICS_ID = "lcsac/PointDynamics-v0"
MUJOCO_TASKS = ("Hopper-v5", "HalfCheetah-v5", "Ant-v5", "Humanoid-v5", "Walker2d-v5")

if POINT_GOAL_ID not in gym.registry:
    gym.register(POINT_GOAL_ID, entry_point="lcsac.envs.point_goal:PointGoalEnv")
if POINT_DYNAMICS_ID not in gym.registry:
    gym.register(POINT_DYNAMICS_ID, entry_point="lcsac.envs.point_dynamics:PointDynamicsEnv")


class EnvError(ValueError):
    """An environment id or option that cannot be made; the message says what would work."""


@dataclass(frozen=True)
class Family:
    name: str
    examples: tuple[str, ...]
    options: dict[str, str]  # option -> what it takes
    build: Callable[[str, dict[str, str], int], gym.Env]


def _int(key: str, value: str, low: int = 0) -> int:
    try:
        number = int(value)
    except ValueError:
        raise EnvError(f"option {key}={value!r}: expected an integer") from None
    if number < low:
        raise EnvError(f"option {key}={value!r}: must be >= {low}")
    return number


def _range(key: str, value: str, positive: bool) -> tuple[float, float]:
    low, sep, high = value.partition(":")
    try:
        lo, hi = float(low), float(high)
    except ValueError:
        raise EnvError(f"option {key}={value!r}: expected LOW:HIGH, e.g. 0.5:2") from None
    if not sep or lo > hi or (positive and lo <= 0):
        raise EnvError(f"option {key}={value!r}: expected LOW:HIGH with {'0 < ' if positive else ''}LOW <= HIGH")
    return lo, hi


def _flag(opts: dict[str, str], key: str = "reveal") -> bool:
    value = opts.pop(key, "false").lower()
    if value not in ("true", "false", "1", "0"):
        raise EnvError(f"option {key}={value!r}: expected true or false")
    return value in ("true", "1")


def _revealed(env: gym.Env, reveal: bool) -> gym.Env:
    from lcsac.envs.wrappers import RevealTask

    return RevealTask(env) if reveal else env


def _every(value: str) -> int | None:
    return None if value == "episode" else _int("every", value, low=1)


_POINT_OPTIONS = {"PointGoal-v0": ("n_goals", "episode_steps", "reveal"),
                  "PointDynamics-v0": ("angle", "gain", "every", "goal", "episode_steps", "reveal")}


def _build_point(name: str, opts: dict[str, str], max_steps: int) -> gym.Env:
    if name not in _POINT_OPTIONS:
        raise EnvError(f"unknown lcsac environment '{name}'; available: {', '.join(_POINT_OPTIONS)}")
    other = [k for k in opts if k not in _POINT_OPTIONS[name]]
    if other:
        raise EnvError(f"lcsac/{name}: unknown option '{other[0]}'; options: {', '.join(_POINT_OPTIONS[name])}")
    reveal = _flag(opts)
    kwargs: dict = {}
    if "episode_steps" in opts or max_steps:
        kwargs["episode_steps"] = max_steps or _int("episode_steps", opts.pop("episode_steps"), low=1)
        opts.pop("episode_steps", None)
    if name == "PointGoal-v0":
        kwargs.update({k: _int(k, v, low=1) for k, v in opts.items()})
        return _revealed(PointGoalEnv(**kwargs), reveal)  # passes check_env: no checker wrappers on the hot path
    if "angle" in opts:
        try:
            kwargs["angle"] = float(opts["angle"])
        except ValueError:
            raise EnvError(f"option angle={opts['angle']!r}: expected degrees, 0 to 180") from None
        if not 0 <= kwargs["angle"] <= 180:
            raise EnvError(f"option angle={opts['angle']!r}: must be within 0 to 180 (degrees)")
    if "gain" in opts:
        kwargs["gain_low"], kwargs["gain_high"] = _range("gain", opts["gain"], positive=True)
    kwargs["every"] = _every(opts.get("every", "episode"))
    goal = opts.get("goal", "visible")
    if goal not in ("visible", "fixed"):
        raise EnvError(f"option goal={goal!r}: allowed values are visible, fixed")
    return _revealed(PointDynamicsEnv(goal=goal, **kwargs), reveal)


def _build_metaworld(name: str, opts: dict[str, str], max_steps: int) -> gym.Env:
    from lcsac.envs.metaworld_tasks import MetaWorldTasks, task_names

    task, sep, n = name.rpartition("-v3-")
    if not sep:
        task, n = name.removesuffix("-v3"), None
        if task == name:
            raise EnvError(f"metaworld id '{name}': expected TASK-v3-N or TASK-v3, e.g. push-v3-10")
    names = task_names()
    if task not in names:
        raise EnvError(f"unknown Meta-World task '{task}'; v3 tasks: {', '.join(names)}")
    n_tasks = _int("N", n, low=1) if n is not None else None
    reveal = _flag(opts)
    test_tasks = opts.get("test_tasks", "train")
    if test_tasks not in ("train", "held_out"):
        raise EnvError(f"option test_tasks={test_tasks!r}: allowed values are train, held_out")
    obj = opts.get("object", "task")
    if obj not in ("task", "fixed"):
        raise EnvError(f"option object={obj!r}: allowed values are task, fixed")
    task_seed = _int("task_seed", opts.get("task_seed", "0"))
    try:
        return MetaWorldTasks(task, n_tasks, task_seed=task_seed,
                              test_tasks=test_tasks, max_episode_steps=max_steps or 500, reveal=reveal,
                              fixed_object=obj == "fixed")
    except ValueError as e:
        raise EnvError(f"metaworld/{name}: {e}") from None


def _build_mujoco(name: str, opts: dict[str, str], max_steps: int) -> gym.Env:
    if name not in MUJOCO_TASKS:
        raise EnvError(f"unknown MuJoCo task '{name}'; available: {', '.join(MUJOCO_TASKS)}")
    return _gym_make(name, max_steps)


def _build_nonstationary(name: str, opts: dict[str, str], max_steps: int) -> gym.Env:
    from lcsac.envs.dynamics import DEFAULT_PARAMS, PARAMS, NonStationaryDynamics

    reveal = _flag(opts)
    params = tuple(opts.get("params", ",".join(DEFAULT_PARAMS)).split(","))
    unknown = [p for p in params if p not in PARAMS]
    if unknown or not params:
        raise EnvError(f"option params={','.join(params)}: choose from {', '.join(PARAMS)}")
    low, high = _range("scale", opts.get("scale", "0.5:2"), positive=True)
    return _revealed(NonStationaryDynamics(_build_mujoco(name, {}, max_steps), params, low, high,
                                           _every(opts.get("every", "episode"))), reveal)


def _build_metarl(name: str, opts: dict[str, str], max_steps: int) -> gym.Env:
    from lcsac.envs.dynamics import CheetahTarget

    reveal = _flag(opts)
    kinds = {"cheetah-vel-v5": "vel", "cheetah-dir-v5": "dir"}
    if name not in kinds:
        raise EnvError(f"unknown metarl environment '{name}'; available: {', '.join(kinds)}")
    if "scale" in opts and kinds[name] == "dir":
        raise EnvError("option scale: only cheetah-vel-v5 takes a velocity range")
    low, high = _range("scale", opts.get("scale", "0:3"), positive=False)
    return _revealed(CheetahTarget(_gym_make("HalfCheetah-v5", max_steps), kinds[name], low, high,
                                   _every(opts.get("every", "episode"))), reveal)


_REVEAL = "true: append the hidden task to the observation (the oracle) (false)"
FAMILIES = {f.name: f for f in (
    Family("lcsac", (POINT_GOAL_ID, "lcsac/PointGoal-v0?n_goals=4", POINT_DYNAMICS_ID,
                     "lcsac/PointDynamics-v0?every=25", "lcsac/PointDynamics-v0?angle=90&gain=0.5:2&goal=fixed"),
           {"n_goals": "PointGoal: number of hidden goals (10)", "episode_steps": "steps per episode (50)",
            "angle": "PointDynamics: the hidden rotation is drawn from [-angle, angle] degrees (180)",
            "gain": "PointDynamics: LOW:HIGH range of the hidden log-uniform gain (0.5:2)",
            "every": "PointDynamics: episode, or K to redraw the dynamics every K steps (episode)",
            "goal": "PointDynamics: visible (drawn per episode, observed) or fixed at (0, 1) (visible)",
            "reveal": _REVEAL}, _build_point),
    Family("metaworld", ("metaworld/push-v3-10", "metaworld/reach-v3-1", "metaworld/pick-place-v3?task_seed=3",
                         "metaworld/push-v3-10?test_tasks=held_out", "metaworld/reach-v3-10?object=fixed"),
           {"task_seed": "seed of the N tasks drawn (0)",
            "test_tasks": "train (evaluate on the training tasks) or held_out",
            "object": "task (each task's own object start, visible: it tells the task apart) or fixed "
                      "(one start for all tasks: only the goal differs, and it is hidden) (task)",
            "reveal": "true: write the goal into its observation slots (the oracle) (false)"}, _build_metaworld),
    Family("mujoco", tuple(f"mujoco/{t}" for t in MUJOCO_TASKS), {}, _build_mujoco),
    Family("nonstationary", ("nonstationary/HalfCheetah-v5",
                             "nonstationary/Hopper-v5?params=mass,damping&scale=0.5:2&every=200"),
           {"params": "comma list of mass, damping, friction, gravity, gear (one factor per actuator) "
                      "(mass,damping,friction,gravity)",
            "scale": "LOW:HIGH range of the log-uniform factors (0.5:2)",
            "every": "episode, or K to redraw every K steps (episode)", "reveal": _REVEAL}, _build_nonstationary),
    Family("metarl", ("metarl/cheetah-vel-v5?scale=0:3", "metarl/cheetah-dir-v5"),
           {"scale": "LOW:HIGH target velocity range, cheetah-vel only (0:3)",
            "every": "episode, or K to redraw every K steps (episode)", "reveal": _REVEAL}, _build_metarl),
)}


def _gym_make(env_id: str, max_steps: int) -> gym.Env:
    try:
        return gym.make(env_id, **({"max_episode_steps": max_steps} if max_steps else {}))
    except gym.error.DependencyNotInstalled as e:
        raise EnvError(f"environment '{env_id}' needs a package that is not installed: {e}") from None
    except gym.error.Error as e:
        raise EnvError(f"cannot make environment '{env_id}': {e}; families: {', '.join(FAMILIES)} "
                       "(see 'lcsac envs'), or any registered Gymnasium id") from None


def _split(env_id: str) -> tuple[str, dict[str, str]]:
    """FAMILY/NAME and the options of an id."""
    base, _, query = env_id.partition("?")
    return base, dict(parse_qsl(query, keep_blank_values=True, strict_parsing=False)) if query else {}


def make(env_id: str, max_episode_steps: int = 0, **options) -> gym.Env:
    """Make `env_id` in the grammar above; `options` add to (and override) those in the id."""
    base, opts = _split(env_id)
    opts.update({k: str(v) for k, v in options.items()})
    family, slash, name = base.partition("/")
    if slash and family in FAMILIES:
        spec = FAMILIES[family]
        bad = [k for k in opts if k not in spec.options]
        if bad:
            allowed = ", ".join(spec.options) if spec.options else "none"
            raise EnvError(f"{family}: unknown option '{bad[0]}'; options: {allowed}")
        try:
            env = spec.build(name, opts, max_episode_steps)
        except ImportError as e:
            raise EnvError(f"environment '{env_id}': {e}") from None
    elif opts:
        raise EnvError(f"'{base}' takes no options; families with options: {', '.join(FAMILIES)}")
    else:
        env = _gym_make(base, max_episode_steps)
    if not isinstance(env.action_space, gym.spaces.Box) or not isinstance(env.observation_space, gym.spaces.Box):
        raise EnvError(f"environment '{env_id}': SAC needs Box observation and action spaces, got "
                       f"{env.observation_space} and {env.action_space}")
    return env


def held_out_id(env_id: str) -> str | None:
    """The same env on its held-out tasks, where it has them (`metaworld/TASK-v3-N` on its training
    tasks: ML1's test side, the same task_seed); else None."""
    base, opts = _split(env_id)
    family, _, name = base.partition("/")
    if family != "metaworld" or "-v3-" not in name or opts.get("test_tasks", "train") != "train":
        return None
    return f"{base}?{'&'.join(f'{k}={v}' for k, v in {**opts, 'test_tasks': 'held_out'}.items())}"


def describe() -> str:
    """Every family with its examples and options, for `lcsac envs`."""
    lines = ["Environment ids: FAMILY/NAME?key=value&key=value, or any registered Gymnasium id.", ""]
    for f in FAMILIES.values():
        lines.append(f"{f.name}")
        lines += [f"  {example}" for example in f.examples]
        lines += [f"    {key}: {what}" for key, what in f.options.items()]
    lines.append("gymnasium\n  Pendulum-v1\n  HalfCheetah-v5")
    return "\n".join(lines)


__all__ = ["FAMILIES", "POINT_DYNAMICS_ID", "POINT_GOAL_ID", "EnvError", "PointDynamicsEnv", "PointGoalEnv",
            "describe", "make"]
