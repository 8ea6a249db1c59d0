"""Environments: one factory, every family, hidden goals, changing physics, clear errors."""

import json
import re
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from lcsac import envs
from lcsac.cli import main
from lcsac.envs import POINT_GOAL_ID


@pytest.fixture(scope="module")
def push10():
    return envs.make("metaworld/push-v3-10")


def test_point_goal_passes_env_checker_and_behaves_as_specified():
    check_env(gym.make(POINT_GOAL_ID).unwrapped)
    env = envs.make(POINT_GOAL_ID)
    goals = env.unwrapped.goals
    assert goals.shape == (10, 2)
    assert np.allclose(np.linalg.norm(goals, axis=1), 1.0) and (goals[:, 1] >= -1e-9).all()
    seen = set()
    for episode in range(60):
        obs, info = env.reset(seed=episode)
        assert np.array_equal(obs, np.zeros(2, np.float32))  # the goal is not in the observation
        seen.add(info["goal"])
        goal = goals[info["goal"]]
        for t in range(50):
            obs, rew, terminated, truncated, _ = env.step(np.array([1.0, 5.0]))  # clipped to [-1, 1]
            assert np.allclose(obs, np.minimum(0.1 * (t + 1), 2.0), atol=1e-6)
            assert np.isclose(rew, -np.linalg.norm(obs.astype(np.float64) - goal), atol=1e-6)
            assert not terminated and truncated == (t == 49)
    assert seen == set(range(10))


@pytest.mark.parametrize("env_id", ["mujoco/HalfCheetah-v5", "nonstationary/Hopper-v5?every=20",
                                    "metarl/cheetah-vel-v5", "metarl/cheetah-dir-v5", "Pendulum-v1"])
def test_every_family_passes_env_checker(env_id):
    check_env(envs.make(env_id), skip_render_check=True)


def test_metaworld_push_10_hides_the_goal_and_cycles_through_10_tasks(push10):
    check_env(push10, skip_render_check=True)
    goals = set()
    obs, _ = push10.reset(seed=0)
    for _ in range(150):
        obs, info = push10.reset()
        assert not obs[-3:].any()  # the goal slots of the observation are zero
        goals.add(tuple(np.round(push10.goal, 6)))
    assert len(goals) == 10
    obs, rew, terminated, truncated, info = push10.step(push10.action_space.sample())
    assert "success" in info and not obs[-3:].any()


def _starts(env, resets: int = 40) -> dict[int, tuple]:
    """task index -> (object start in the observation, goal), over `resets` resets."""
    out = {}
    for seed in range(resets):
        obs, info = env.reset(seed=seed)
        out[info["task"]] = (tuple(np.round(obs[4:7], 6)), tuple(np.round(info["hidden_task"], 6)))
    return out


def test_object_fixed_leaves_only_the_hidden_goal_to_tell_tasks_apart(push10):
    own, fixed = _starts(push10), _starts(envs.make("metaworld/push-v3-10?object=fixed"))
    assert len(own) == len(fixed) == 10
    assert len({o for o, _ in own.values()}) == 10  # by default each task's visible object start names it
    assert len({o for o, _ in fixed.values()}) == 1  # fixed: one start for all
    assert {k: g for k, (_, g) in fixed.items()} == {k: g for k, (_, g) in own.items()}  # the same goals
    common = np.mean([o for o, _ in own.values()], axis=0)
    np.testing.assert_allclose(next(iter(fixed.values()))[0][:2], common[:2], atol=1e-5)


def test_metaworld_episodes_truncate_at_max_episode_steps_and_never_go_past(push10):
    assert push10.max_episode_steps == 500
    push10.max_episode_steps = 25
    try:
        push10.reset(seed=1)
        for t in range(25):
            *_, terminated, truncated, _ = push10.step(push10.action_space.sample())
            assert truncated == (t == 24)
    finally:
        push10.max_episode_steps = 500


def _goals_of(env_id: str) -> list:
    env = envs.make(env_id)
    out = []
    for task in env.tasks:
        env._set_task(task)
        env._env.reset(seed=0)
        out.append(np.round(env.goal, 6).tolist())
    return out


@pytest.mark.slow
def test_the_same_task_seed_gives_the_same_tasks_in_a_fresh_process(push10):
    here = _goals_of("metaworld/push-v3-4?task_seed=5")
    code = ("import json, sys; sys.path.insert(0, 'tests'); from test_envs import _goals_of; "
            "print(json.dumps(_goals_of('metaworld/push-v3-4?task_seed=5')))")
    there = json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                      check=True).stdout.strip().splitlines()[-1])
    assert here == there and len({tuple(g) for g in here}) == 4
    assert _goals_of("metaworld/push-v3-4?task_seed=6") != here
    held_out = _goals_of("metaworld/push-v3-4?task_seed=5&test_tasks=held_out")
    assert not {tuple(g) for g in held_out} & {tuple(g) for g in here}


def test_dynamics_wrapper_changes_the_physics_and_restores_it_exactly():
    env = envs.make("nonstationary/HalfCheetah-v5?params=mass,damping,friction,gravity&scale=0.5:2")
    wrapper, model = env, env.unwrapped.model
    nominal = {p: v.copy() for p, v in wrapper.nominal.items()}
    _, info = env.reset(seed=0)
    factors = info["dynamics"]
    assert set(factors) == {"mass", "damping", "friction", "gravity"}
    assert all(0.5 <= f <= 2.0 and f != 1.0 for f in factors.values())
    assert not np.array_equal(model.body_mass, nominal["mass"])
    np.testing.assert_allclose(model.body_mass, nominal["mass"] * factors["mass"])
    np.testing.assert_allclose(model.opt.gravity, nominal["gravity"] * factors["gravity"])

    actions = np.random.default_rng(0).uniform(-1, 1, size=(30, 6))
    data = env.unwrapped.data
    qpos, qvel = data.qpos.copy(), data.qvel.copy()
    changed = [env.step(a)[0] for a in actions]
    wrapper.restore()
    for p, value in nominal.items():
        assert np.array_equal(wrapper.nominal[p], value) and np.array_equal(getattr_path(model, p), value)
    env.unwrapped.set_state(qpos, qvel)
    original = [env.step(a)[0] for a in actions]
    assert np.abs(np.array(changed) - np.array(original)).max() > 1e-3  # another trajectory
    for seed in range(5):  # many draws, no drift
        env.reset(seed=seed)
    wrapper.restore()
    assert np.array_equal(model.body_mass, nominal["mass"])


def test_gear_weakens_each_motor_by_a_factor_of_its_own_and_the_oracle_sees_all_six():
    env = envs.make("nonstationary/HalfCheetah-v5?params=gear&scale=0.1:1")
    model, nominal = env.unwrapped.model, env.unwrapped.model.actuator_gear.copy()
    _, info = env.reset(seed=0)
    gears = np.array(info["dynamics"]["gear"])
    assert gears.shape == (6,) and len(set(gears)) == 6 and np.all((gears >= 0.1) & (gears <= 1))
    np.testing.assert_allclose(model.actuator_gear, nominal * gears[:, None])
    np.testing.assert_allclose(info["hidden_task"], np.log(gears), rtol=1e-6)

    # A motor's force is its gear times its control: halving motor 0 alone halves that joint's torque.
    env.unwrapped.data.ctrl[:] = 1.0
    import mujoco
    mujoco.mj_forward(model, env.unwrapped.data)
    torque = env.unwrapped.data.qfrc_actuator[3:].copy()  # the six hinge joints after the root's 3 dofs
    np.testing.assert_allclose(torque, nominal[:, 0] * gears, rtol=1e-6)

    oracle = envs.make("nonstationary/HalfCheetah-v5?params=gear,mass&scale=0.1:1&reveal=true")
    obs, info = oracle.reset(seed=1)
    assert obs.shape == (17 + 7,) and np.allclose(obs[-7:], info["hidden_task"])
    assert isinstance(info["dynamics"]["mass"], float)
    oracle.unwrapped.model.actuator_gear[:] = 0  # restore puts back the nominal gears, whatever happened
    oracle.get_wrapper_attr("restore")()
    np.testing.assert_array_equal(oracle.unwrapped.model.actuator_gear, nominal)


def getattr_path(model, param):
    from lcsac.envs.dynamics import _field

    return _field(model, param)


def test_with_every_k_the_change_happens_at_step_k():
    env = envs.make("nonstationary/Hopper-v5?params=mass&every=10")
    _, info = env.reset(seed=3)
    first = info["dynamics"]["mass"]
    masses = []
    for _ in range(25):
        *_, terminated, truncated, info = env.step(np.zeros(3))
        masses.append(info["dynamics"]["mass"])
        assert not terminated
    assert masses[:10] == [first] * 10  # steps 1..10 ran under the first draw
    assert masses[10] != first and masses[10:20] == [masses[10]] * 10 and masses[20] != masses[10]


def test_cheetah_targets_change_the_reward():
    env = envs.make("metarl/cheetah-vel-v5?scale=1:2")
    _, info = env.reset(seed=0)
    assert 1 <= info["target"] <= 2
    _, rew, *_, step_info = env.step(np.zeros(6))
    assert np.isclose(rew, -abs(step_info["x_velocity"] - info["target"]) + step_info["reward_ctrl"])
    directions = set()
    env = envs.make("metarl/cheetah-dir-v5")
    for seed in range(10):
        directions.add(env.reset(seed=seed)[1]["target"])
    assert directions == {-1.0, 1.0}


@pytest.mark.parametrize("env_id, expected", [
    ("metaworld/pushh-v3-10", "v3 tasks: assembly"),
    ("metaworld/push-v3-0", "N='0'"),
    ("metaworld/reach-v3-3?object=moving", "object='moving': allowed values are task, fixed"),
    ("metaworld/door-open-v3-3?object=fixed", "door-open's tasks are not (object xyz, goal xyz)"),
    ("mujoco/Foo-v5", "available: Hopper-v5"),
    ("nonstationary/HalfCheetah-v5?params=size", "choose from mass, damping, friction, gravity"),
    ("nonstationary/HalfCheetah-v5?every=-3", "every"),
    ("lcsac/PointGoal-v0?foo=1", "unknown option 'foo'; options: n_goals, episode_steps"),
    ("Nope-v9", "families: lcsac, metaworld, mujoco, nonstationary, metarl"),
])
def test_bad_ids_and_options_are_rejected_in_one_line(env_id, expected, capsys, tmp_path):
    with pytest.raises(envs.EnvError, match=re.escape(expected)):
        envs.make(env_id)
    assert main(["train", "--env", env_id, "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and expected in err and not (tmp_path / "run").exists()


def test_lcsac_envs_lists_every_family(capsys):
    assert main(["envs"]) == 0
    text = capsys.readouterr().out
    for family in envs.FAMILIES:
        assert f"{family}/" in text
    assert POINT_GOAL_ID in text and "metaworld/push-v3-10" in text


def test_training_on_metaworld_reports_success_rate(tiny, tmp_path):
    from lcsac import Trainer

    Trainer(tiny(env="metaworld/reach-v3-2", steps=300, update_start=100, max_episode_steps=100,
               eval_episodes=2)).learn(out=tmp_path / "run")
    rows = (tmp_path / "run" / "eval.csv").read_text().splitlines()
    assert len(rows) == 3  # header, step 0, step 300
    success = rows[-1].split(",")[3]
    assert success != "" and 0.0 <= float(success) <= 1.0


def test_held_out_id_names_the_test_side_of_a_metaworld_task_list_only():
    assert envs.held_out_id("metaworld/push-v3-10") == "metaworld/push-v3-10?test_tasks=held_out"
    assert (envs.held_out_id("metaworld/reach-v3-10?object=fixed&task_seed=3")
            == "metaworld/reach-v3-10?object=fixed&task_seed=3&test_tasks=held_out")
    for env_id in ("metaworld/push-v3-10?test_tasks=held_out", "metaworld/push-v3", "lcsac/PointGoal-v0",
                   "metarl/cheetah-vel-v5"):
        assert envs.held_out_id(env_id) is None, env_id


def test_a_short_push_run_writes_success_on_the_training_and_the_held_out_tasks(tiny, tmp_path):
    import csv

    from lcsac import Trainer

    cfg = tiny(algo="lcsac", env="metaworld/push-v3-10", steps=300, max_episode_steps=50, eval_every=150,
               eval_episodes=4, update_start=100, context_update_every=100)
    Trainer(cfg).learn(out=tmp_path / "run", progress=False)
    with open(tmp_path / "run" / "eval.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["step"]) for r in rows] == [0, 150, 300]
    for r in rows:
        for column in ("success_mean", "held_out_success_mean"):
            assert 0.0 <= float(r[column]) <= 1.0
    # other goals, so other returns: the held-out side is evaluated on its own tasks
    assert all(r["held_out_return_mean"] != r["return_mean"] for r in rows)
    resumed = Trainer.load(tmp_path / "run", resume=True, steps=450)
    resumed.learn(out=tmp_path / "run", progress=False)
    whole = tmp_path / "whole"
    Trainer(cfg.replace(steps=450)).learn(out=whole, progress=False)
    with open(tmp_path / "run" / "eval.csv") as f, open(whole / "eval.csv") as g:
        strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(rows)]  # noqa: E731
        assert strip(f) == strip(g)  # the held-out env's streams resume exactly too
