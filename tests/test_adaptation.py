"""The adaptation report: changes found where the env makes them, episodes paired across agents, and an
adaptation time that is the delay a scripted agent was given."""

import math

import gymnasium as gym
import numpy as np
import pytest

from lcsac.envs.point_dynamics import PointDynamicsEnv
from lcsac.evaluation import adaptation
from lcsac.evaluation.adaptation import Trace, adaptation_time, mean_curve, paired, run_episodes, segments


class Scripted:
    """A policy that reads the env's hidden dynamics (θ, g) and its goal: `delay=k` acts as the oracle from
    the k-th step after each change and pushes one fixed way before; `delay=None` ignores the dynamics
    (assumes θ = 0, g = 1); `random=True` acts at random (the weak reference, standing in for SAC)."""

    def __init__(self, env: PointDynamicsEnv, delay: int | None = 0, random: bool = False) -> None:
        self.env, self.delay, self.random = env, delay, random
        self.rng = np.random.default_rng(0)

    def reset(self, obs) -> None:
        self.task, self.since = None, 0

    def act(self, obs) -> np.ndarray:
        env = self.env
        task = (env._theta, env._gain)  # the dynamics in force at this step
        self.since = 0 if task != self.task else self.since + 1
        self.task = task
        if self.random:
            return self.rng.uniform(-1, 1, 2).astype(np.float32)
        want = (env._goal - env._pos) / env.step_size  # the displacement to the goal, in action units
        if self.delay is None:
            return np.clip(want, -1, 1).astype(np.float32)
        if self.since < self.delay:
            return np.array([0.5, 0.0], np.float32)
        c, s = math.cos(-env._theta), math.sin(-env._theta)
        return np.clip(np.array([c * want[0] - s * want[1], s * want[0] + c * want[1]]) / env._gain, -1, 1
                       ).astype(np.float32)

    def observe(self, reward, obs) -> None:
        pass


def curves(delay, random=False, episodes=40):
    env = PointDynamicsEnv(every=25, step_size=16.0)  # one step reaches any goal: the delay shows at once
    traces = run_episodes(Scripted(env, delay, random), env, episodes, seed=123)
    return traces, {kind: mean_curve(parts) for kind, parts in segments(traces).items()}


def test_an_agent_that_acts_as_the_oracle_k_steps_after_each_change_adapts_in_k_steps():
    sac_traces, sac = curves(0, random=True)
    oracle_traces, oracle = curves(0)
    assert paired(sac_traces, oracle_traces) is None  # the same changes for every agent
    for k in (1, 4, 9):
        traces, agent = curves(k)
        assert paired(traces, oracle_traces) is None
        for kind in ("start", "within"):
            found = adaptation_time(agent[kind], sac[kind], oracle[kind])
            assert found is not None and abs(found - k) <= 1, (k, kind, found)
    _, ignoring = curves(None)
    for kind in ("start", "within"):
        assert adaptation_time(ignoring[kind], sac[kind], oracle[kind]) is None
        assert adaptation_time(oracle[kind], sac[kind], oracle[kind]) == 0
        assert adaptation_time(sac[kind], sac[kind], oracle[kind]) is None


class KnownChanges(gym.Env):
    """A 30-step episode whose hidden task changes at steps 7 and 19 (the reward is the step's task)."""

    observation_space = gym.spaces.Box(-1, 1, (1,))
    action_space = gym.spaces.Box(-1, 1, (1,))
    schedule = {0: 1.0, 7: 2.0, 19: 3.0}

    def _task(self) -> float:
        return self.schedule[max(s for s in self.schedule if s <= self.t)]

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, np.float32), {"hidden_task": np.array([self._task()])}

    def step(self, action):
        reward = self._task()  # the task in force at this step
        self.t += 1
        return np.zeros(1, np.float32), reward, False, self.t >= 30, {"hidden_task": np.array([self._task()])}


def test_changes_are_marked_at_the_steps_the_env_makes_them():
    env = KnownChanges()

    class Still:
        def reset(self, obs): pass
        def act(self, obs): return np.zeros(1, np.float32)
        def observe(self, reward, obs): pass

    traces = run_episodes(Still(), env, 2, seed=0)
    assert [t.changes() for t in traces] == [[0, 7, 19], [0, 7, 19]]
    parts = segments(traces)
    assert [p.tolist() for p in parts["start"]] == [[1.0] * 7] * 2
    assert [len(p) for p in parts["within"]] == [12, 11, 12, 11]
    assert {float(v) for p in parts["within"][::2] for v in p} == {2.0}  # the step the change applies at is 0
    assert mean_curve(parts["within"]).tolist() == [2.5] * 11 + [2.0]


def test_episodes_whose_changes_depend_on_the_agent_are_not_paired():
    a = [Trace(np.zeros(3), np.array([[0.0], [0.0], [1.0]]))] * 2
    b = [a[0], Trace(np.zeros(3), np.array([[0.0], [1.0], [1.0]]))]
    assert paired(a, a) is None and paired(a, b) == 1


def test_a_gap_that_is_nowhere_needs_the_oracles_level():
    sac = oracle = np.full(10, -1.0)
    assert adaptation_time(np.full(10, -1.0), sac, oracle) == 0
    assert adaptation_time(np.full(10, -3.0), sac, oracle) is None


def test_the_clock_runs_until_the_gap_opens():
    """SAC and the oracle level for 4 steps (all on their way), then apart: an agent level with both
    early and at the oracle's from step 6 adapts at 6, not 0; the oracle itself at 4, where the gap opens."""
    sac = np.array([1.0, 2, 3, 4, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5])
    oracle = np.array([1.0, 2, 3, 4, 9, 9, 9, 9, 9, 9, 9, 9, 9, 9])
    agent = np.array([1.0, 2, 3, 4, 5, 5, 9, 9, 9, 9, 9, 9, 9, 9])
    assert adaptation_time(agent, sac, oracle) == 6
    assert adaptation_time(oracle, sac, oracle) == 4
    assert adaptation_time(sac, sac, oracle) is None
    with pytest.raises(ValueError, match="hidden_task"):
        run_episodes(None, gym.make("Pendulum-v1"), 1, seed=0)
    assert adaptation.KINDS == ("start", "within")


def test_lcsac_adapt_reads_a_grid_of_one_env_and_writes_its_report(tiny, tmp_path, capsys):
    from lcsac import Trainer
    from lcsac.cli import main
    from lcsac.experiments.report import adaptation_block, read_table

    env = "lcsac/PointDynamics-v0?every=25"
    for variant, fields in {"SAC": {"algo": "sac"}, "oracle": {"algo": "sac", "env": env + "&reveal=true"},
                            "LC-SAC": {"algo": "lcsac"}}.items():
        for seed in (0, 1):
            Trainer(tiny(**{"env": env, **fields, "seed": seed, "steps": 300})).learn(
                out=tmp_path / "grid" / variant / f"seed{seed}")
    out = tmp_path / "docs" / "results" / "adaptation" / "pd"
    argv = ["adapt", str(tmp_path / "grid"), "--episodes", "6", "--out", str(out), "--name", "PD"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    table = [line for line in printed.splitlines() if line.startswith("| ")]
    assert [line.split(" | ")[:2] for line in table[2:]] == [["| LC-SAC", "2"], ["| SAC", "2"], ["| oracle", "2"]]
    assert all(line.count("(reference)") == 2 for line in table[3:])  # untrained: their times are noise
    assert {p.name for p in out.iterdir()} == {"adaptation.csv", "curves.csv", "adaptation.png", "adaptation.md"}
    rows = read_table(out / "adaptation.csv")
    # variants × seeds × kinds of change × (time, settled share)
    # and the time's range over resampled episodes, low and high, for all but the reference
    assert len(rows) == 3 * 2 * 2 * 2 + 2 * 2 * 2 * 2 and {r["step"] for r in rows} == {300}
    assert {r["metric"] for r in rows} == {f"{m}_{kind}{end}" for kind in ("start", "within")
                                           for m, end in [("adaptation", ""), ("settled", ""), ("adaptation", "_lo"),
                                                          ("adaptation", "_hi")]}
    assert not any(r["algorithm"] == "SAC" and r["metric"].endswith(("_lo", "_hi")) for r in rows)
    for kind in ("start", "within"):  # the oracle's seeds settle, on average, at the pooled oracle's level
        oracle = [r["value"] for r in rows if r["algorithm"] == "oracle" and r["metric"] == f"settled_{kind}"]
        assert np.mean(oracle) == pytest.approx(1.0)
    block = adaptation_block(tmp_path / "docs" / "results")
    assert "| PD | episode start |" in block and "| PD | within an episode |" in block
    assert block.splitlines()[0] == "| env | after | LC-SAC | rsac | SAC-history-3 | SAC |"
    assert block.splitlines()[2].split(" | ")[3] == "-"  # no rsac run
    lines = (out / "curves.csv").read_text().splitlines()
    assert lines[0] == "variant,seed,kind,offset,reward" and len(lines) == 1 + 3 * 2 * 2 * 25

    assert main(["adapt", str(tmp_path / "grid" / "SAC"), str(tmp_path / "grid" / "LC-SAC"), "--episodes", "2",
                 "--out", str(tmp_path / "x")]) == 2
    assert "against a oracle run: found none; name it with --oracle" in capsys.readouterr().err
    Trainer(tiny(algo="sac", env="lcsac/PointGoal-v0", steps=300)).learn(out=tmp_path / "grid" / "other" / "seed0")
    assert main(argv) == 2
    assert "the runs are on different envs" in capsys.readouterr().err


SUITE_ENVS = ["lcsac/PointGoal-v0", "lcsac/PointDynamics-v0", "lcsac/PointDynamics-v0?every=25",
              "metarl/cheetah-vel-v5", "nonstationary/HalfCheetah-v5?params=gear&scale=0.1:1",
              pytest.param("metaworld/reach-v3-10?object=fixed", marks=pytest.mark.slow)]


@pytest.mark.parametrize("env", SUITE_ENVS)
def test_every_suite_env_with_a_hidden_change_gives_paired_episodes(tiny, tmp_path, env):
    """SAC, the oracle (on reveal=true) and LC-SAC draw the same tasks and changes on every suite env, so
    `measure` finds their episodes paired and reads an adaptation time for each."""
    from lcsac import Trainer
    from lcsac.experiments import adapt

    revealed = env + ("&" if "?" in env else "?") + "reveal=true"
    for variant, fields in {"SAC": {}, "oracle": {"env": revealed}, "LC-SAC": {"algo": "lcsac"}}.items():
        Trainer(tiny(**{"algo": "sac", "env": env, "steps": 20, "update_start": 1000, "eval_episodes": 1,
                        "max_episode_steps": 60, **fields})).learn(out=tmp_path / variant / "seed0")
    measured = adapt.measure([tmp_path], episodes=3, progress=lambda line: None)
    assert (measured.sac, measured.oracle) == ("SAC", "oracle")
    assert measured.kinds == (("start", "within") if "every" in env else ("start",))
    # the oracle closes its own gap from the step it opens (0 where it is open from the change on)
    assert all(t is not None for t in measured.times[("oracle", 0)].values())
    # and SAC, the reference, closes none of it, wherever the two happen to be level for a while
    assert all(t is None for t in measured.times[("SAC", 0)].values())


def test_an_agent_that_closes_the_gap_early_and_falls_back_settles_at_the_share_it_keeps():
    from lcsac.evaluation.adaptation import settled_share

    sac, oracle = np.zeros(10), np.ones(10)
    agent = np.array([1.0] * 5 + [0.25] * 5)
    assert adaptation_time(agent, sac, oracle) == 0  # it did close the gap for 5 steps
    assert settled_share(agent, sac, oracle) == pytest.approx(0.25)  # steps 5-9: a quarter of the gap
    assert settled_share(oracle, sac, oracle) == 1.0 and settled_share(sac, sac, oracle) == 0.0
    assert np.isnan(settled_share(agent, sac, sac))  # no gap: no share


def test_the_interval_is_the_central_share_of_the_resampled_times():
    from lcsac.experiments.report import interval_text

    times = [*range(1, 10), None]  # never counts as the longest time there is
    assert adaptation.interval(times, 0.8) == (1.0, 9.0)
    assert adaptation.interval(times, 0.9) == (1.0, math.inf)
    assert adaptation.interval([None] * 5) == (math.inf, math.inf)
    assert interval_text(1.0, 9.0) == "episodes 1–9" and interval_text(1.0, math.inf) == "episodes 1–never"
    assert interval_text(math.inf, math.inf) == ""


def test_the_time_spreads_over_the_episodes_when_the_episodes_disagree():
    """SAC earns 0 a step, the oracle 1, over 30-step episodes. An agent that earns 1 from step 5 of every
    episode adapts at 5 in every resample of the episodes; one whose delay differs from episode to episode
    (2 to 20) adapts when 90 % of the episodes have, which depends on which episodes were drawn."""
    from lcsac.experiments import adapt

    rng = np.random.default_rng(3)
    task = np.zeros((30, 1))

    def trace(delay):
        return Trace(np.where(np.arange(30) >= delay, 1.0, 0.0), task)

    delays = rng.integers(2, 21, 40)
    traces = {("SAC", 0): [trace(99)] * 40, ("oracle", 0): [trace(0)] * 40, ("steady", 0): [trace(5)] * 40,
              ("varied", 0): [trace(d) for d in delays]}
    m = adapt.read(traces, adapt.Measured(env="E", share=0.9, hold=5, sac="SAC", oracle="oracle"))
    assert m.times[("steady", 0)] == {"start": 5} and m.intervals[("steady", 0)] == {"start": (5.0, 5.0)}
    assert m.times[("varied", 0)]["start"] == int(np.sort(delays)[35])  # the 36th of 40 episodes adapted
    lo, hi = m.intervals[("varied", 0)]["start"]
    assert lo <= m.times[("varied", 0)]["start"] <= hi and hi - lo >= 2  # (16, 18) here: no resample, no range
    assert ("SAC", 0) not in m.intervals and m.intervals[("oracle", 0)] == {"start": (0.0, 0.0)}
