"""The diagnostic scripts under scripts/ on tiny runs."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import torch

from lcsac.algorithms import losses
from lcsac.cli import main
from lcsac.training.trainer import Trainer

ROOT = Path(__file__).resolve().parents[1]


def script(name: str, folder: str = "scripts"):
    spec = importlib.util.spec_from_file_location(name, ROOT / folder / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def train(out: Path, env: str, algo: str = "sac", steps: int = 60, update_start: int = 1000) -> Path:
    fields = ["max_episode_steps=20", f"update_start={update_start}", "eval_every=1000", "hidden_sizes=[16,16]",
              "threads=1", "context_warmup_updates=20"]
    assert main(["train", "--algo", algo, "--env", env, "--steps", str(steps), "--out", str(out),
                 *[a for f in fields for a in ("--set", f)]]) == 0
    return out


def test_velocity_tracking_reads_each_episode_target_and_velocity(tmp_path: Path):
    t = script("velocity_tracking").tracking(train(tmp_path / "vel", "metarl/cheetah-vel-v5"), 4)
    assert t["step"] == 60 and len(t["target"]) == len(t["velocity"]) == 4
    assert np.all((t["target"] >= 0) & (t["target"] <= 3)) and len(set(t["target"])) == 4  # one draw an episode
    assert t["slope"] == pytest.approx(np.polyfit(t["target"], t["velocity"], 1)[0])
    assert t["error"] == pytest.approx(np.mean(np.abs(t["velocity"] - t["target"])))


def test_velocity_tracking_refuses_a_task_without_a_target_velocity(tmp_path: Path):
    with pytest.raises(SystemExit, match="not a target-velocity task"):
        script("velocity_tracking").tracking(train(tmp_path / "pg", "lcsac/PointGoal-v0"), 2)


def test_run_cost_splits_a_runs_wall_time_into_plain_steps_bursts_and_evaluation(tmp_path: Path):
    # 20 rows of 1000 steps: 2 s each, the start (random acting, then the warm-up burst) 1, 1 and 10 s, every
    # 5000th step's burst 3 s more, and the row after the evaluation at 10k 1.5 s more
    seconds = {step: 2.0 for step in range(1000, 20001, 1000)}
    seconds.update({1000: 1.0, 2000: 1.0, 3000: 10.0})
    for step in (5000, 10000, 15000, 20000):
        seconds[step] += 3.0
    seconds[11000] += 1.5
    elapsed = np.cumsum([seconds[s] for s in sorted(seconds)])
    rows = [f"{s},0.3,{s / t}" for s, t in zip(sorted(seconds), elapsed, strict=True)]
    rows.insert(0, "step,context_std,steps_per_s")
    (tmp_path / "train.csv").write_text("\n".join(rows) + "\n")
    (tmp_path / "eval.csv").write_text("step,return_mean\n0,1\n10000,2\n20000,3\n")
    (tmp_path / "config.yaml").write_text("algo: lcsac\neval_every: 10000\nupdate_start: 2000\n"
                                          "context_update_every: 5000\n")
    part = script("run_cost").breakdown(tmp_path)
    assert part["steps"] == 20000 and part["total"] == pytest.approx(sum(seconds.values()))
    assert part["plain_per_1000"] == pytest.approx(2.0) and part["n_bursts"] == 4
    assert part["bursts"] == pytest.approx(12.0) and part["evaluation"] == pytest.approx(1.5)
    assert part["start"] == pytest.approx(12.0)
    sac = dict(part, total=part["total"] / 2, plain_per_1000=1.0)
    assert "| 2.00 | 2.00 |" in script("run_cost").table([part], sac)  # against a baseline half as long


def test_critic_error_reads_each_stretch_of_the_runs_and_sets_it_against_the_oracle_and_sac(tmp_path: Path):
    # 10 rows of 1000 steps; loss_q = the row's step in thousands times the variant's factor, entropy 0.5
    def run(variant: str, seed: int, factor: float) -> None:
        directory = tmp_path / "env" / variant / f"seed{seed}"
        directory.mkdir(parents=True)
        rows = [f"{s},{factor * s / 1000},0.5" for s in range(1000, 10001, 1000)]
        (directory / "train.csv").write_text("step,loss_q,entropy\n" + "\n".join(rows) + "\n")
        (directory / "eval.csv").write_text("step,return_mean\n0,1\n")
    run("oracle", 0, 1.0)
    run("SAC", 0, 2.0)
    run("LC-SAC", 0, 4.0)
    run("LC-SAC", 1, 8.0)
    module = script("critic_error")
    # a quarter: steps 2000-3000; half: 5000 alone (4500-5500); the last tenth: 9000-10000
    assert module.at(tmp_path / "env/oracle/seed0/train.csv", "loss_q") == {"25%": 2.5, "50%": 5.0,
                                                                           "last 10%": 9.5}
    found = {r["variant"]: r for r in module.rows([tmp_path], ["LC-SAC"])}
    assert set(found) == {"LC-SAC"} and found["LC-SAC"]["seeds"] == 2
    assert found["LC-SAC"]["loss_q last 10%"] == pytest.approx(6 * 9.5)  # the seeds' mean of 4x and 8x
    assert found["LC-SAC"]["x oracle"] == pytest.approx(6.0) and found["LC-SAC"]["x SAC"] == pytest.approx(3.0)
    assert found["LC-SAC"]["entropy last 10%"] == pytest.approx(0.5)
    assert "| env | LC-SAC | 2 | 15 | 30 | 57 | 6 | 3 | 0.50 |" in module.table(list(found.values()))


def test_td_errors_average_to_the_critic_loss_and_its_rows_cover_the_sample(tmp_path: Path, capsys):
    run = train(tmp_path / "lcsac", "lcsac/PointGoal-v0", algo="lcsac", steps=200, update_start=100)
    module = script("td_errors")
    agent = Trainer.load(run, resume=True).algorithm
    b = agent.rl_buffer.batch(np.arange(64))
    torch.manual_seed(0)  # the same a' ~ π(·|s', c') for both
    per_transition = module.td_errors(agent, b, b.next_context)
    torch.manual_seed(0)
    t = agent.tensor
    batch = losses.Batch(t(b.context), t(b.obs), t(b.act), t(b.rew), t(b.next_context), t(b.next_obs),
                         t(b.terminated))
    with torch.no_grad():
        target = losses.td_target(agent.nets, batch, batch.next_context, batch.next_context)
        loss = losses.critic_loss(agent.nets, batch, batch.context, target)
    assert per_transition.shape == (64,) and per_transition.mean() == pytest.approx(loss.item(), rel=1e-5)
    module.report(run, recent=200, samples=50)
    out = capsys.readouterr().out
    trained = {"next": "with c' (trained)", "start": "with c (trained at step 0)"}[agent.config.bootstrap_context]
    assert trained in out
    rows = [line.split(" | ") for line in out.splitlines() if line[:3].strip()[:1].isdigit()]
    assert [r[0].strip() for r in rows] == ["0-0", "1-19"] and sum(int(r[1]) for r in rows) == 50


def test_the_cost_benchmarks_refuse_a_window_that_misprices_the_encoders_bursts():
    """context_cost.py and cost_breakdown.py time steps start+1 .. start+steps: 4000 after 2000 hold the burst
    at 5000, 500 updates in 4000 steps where a run does 500 in 5000 (1.25x); whole bursts are a run's share."""
    bench = script("context_cost", "benchmarks")
    lcsac, sac = {"algo": "lcsac"}, {"algo": "sac"}
    problem = bench.check_window({"sac": sac, "lcsac": lcsac}, 2000, 4000)
    assert "lcsac" in problem and "1 burst(s), 1.25x" in problem and "multiple of 5000" in problem
    assert "2 burst(s), 1.67x" in bench.check_window({"lcsac": lcsac}, 4000, 6000)  # 5000 and 10000 in 6000
    assert bench.check_window({"sac": sac, "lcsac": lcsac}, 2000, 5000) is None
    assert bench.check_window({"sac": sac}, 2000, 4000) is None  # no encoder, nothing to misprice
    assert bench.check_window({"lcsac": {**lcsac, "context_update_every": 2000}}, 2000, 4000) is None


def test_step_costs_whole_run_counts_the_starts_steps_once(monkeypatch):
    """A run of N steps is the start (its first 2000 steps, the warm-up burst in LC-SAC's) and N - 2000 more:
    SAC 8 ms and LC-SAC 12 ms a step, starts 0 and 48 s, 50,000 steps: (48 + 48000 * 0.012) / (48000 * 0.008)."""
    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))
    bench = script("step_cost", "benchmarks")
    ratio = bench.run_ratio({"SAC": 8.0, "LC-SAC": 12.0}, {"SAC": 0.0, "LC-SAC": 48.0}, 50_000)
    assert ratio == pytest.approx(624 / 384)
    assert bench.run_ratio({"SAC": 8.0, "LC-SAC": 12.0}, {"SAC": 0.0, "LC-SAC": 0.0}, 10**6) == pytest.approx(1.5)


def test_publish_results_writes_complete_runs_and_replaces_only_the_named_suite_cells(tmp_path, monkeypatch):
    from lcsac.experiments.report import read_table, write_table

    module = script("publish_results")
    monkeypatch.setattr(module, "ROOT", tmp_path / "repo")
    (tmp_path / "repo" / "docs" / "results" / "tables").mkdir(parents=True)
    for variant, seed, complete in [("rsac", 0, True), ("rsac", 1, False), ("SAC", 0, True)]:
        run = tmp_path / "results" / "lcsac_E-v0_every=5" / variant / f"seed{seed}"  # env dirs hold "="
        (run / "checkpoint").mkdir(parents=True)
        (run / "checkpoint" / "meta.json").write_text(f'{{"complete": {str(complete).lower()}}}')
        (run / "eval.csv").write_text(f"step,return_mean\n0,-{seed + 1}\n100,-{seed + 5}\n")
    suite = tmp_path / "repo" / "docs" / "results" / "suite.csv"
    old = [{"env": "E", "algorithm": a, "seed": 0, "step": 100, "metric": "return", "value": v}
           for a, v in [("rsac", -99.0), ("SAC", -42.0)]]
    write_table(suite, old)
    monkeypatch.setattr("sys.argv", ["publish", str(tmp_path / "results"), "rerun", "--suite", "lcsac_E-v0_every=5=E",
                                     "--variant", "rsac"])
    module.main()
    table = read_table(tmp_path / "repo" / "docs" / "results" / "tables" / "rerun.csv")
    assert {(r["algorithm"], r["seed"]) for r in table} == {("rsac", 0), ("SAC", 0)}  # seed 1 is partial
    cells = {(r["algorithm"], r["seed"], r["step"]): r["value"] for r in read_table(suite)}
    # the rsac cell is the complete rerun's (seed 0: -1, -5); SAC's cell is the old one, not the rerun's
    assert cells == {("rsac", 0, 0): -1.0, ("rsac", 0, 100): -5.0, ("SAC", 0, 100): -42.0}
    argv = ["publish", str(tmp_path / "results"), "rerun", "--suite", "lcsac_F-v0=F", "--variant", "rsac"]
    monkeypatch.setattr("sys.argv", argv)
    with pytest.raises(SystemExit, match="no complete rsac run for the suite rows"):
        module.main()  # no such env directory: said so, suite.csv untouched
    assert {(r["algorithm"], r["seed"], r["step"]): r["value"] for r in read_table(suite)} == cells
    monkeypatch.setattr("sys.argv", ["publish", str(tmp_path / "results"), "rerun", "--partial"])
    module.main()
    table = read_table(tmp_path / "repo" / "docs" / "results" / "tables" / "rerun.csv")
    assert {(r["algorithm"], r["seed"]) for r in table} == {("rsac", 0), ("rsac", 1), ("SAC", 0)}
    # --merge: a second results directory with rsac seed 2 adds its rows to both tables, keeping the rest
    run = tmp_path / "more" / "lcsac_E-v0_every=5" / "rsac" / "seed2"
    (run / "checkpoint").mkdir(parents=True)
    (run / "checkpoint" / "meta.json").write_text('{"complete": true}')
    (run / "eval.csv").write_text("step,return_mean\n0,-3\n100,-7\n")
    monkeypatch.setattr("sys.argv", ["publish", str(tmp_path / "more"), "rerun", "--merge", "--suite",
                                     "lcsac_E-v0_every=5=E", "--variant", "rsac"])
    module.main()
    table = read_table(tmp_path / "repo" / "docs" / "results" / "tables" / "rerun.csv")
    assert {(r["algorithm"], r["seed"]) for r in table} == {("rsac", 0), ("rsac", 1), ("rsac", 2), ("SAC", 0)}
    assert sorted(r["value"] for r in table if r["seed"] == 2) == [-7.0, -3.0]
    merged = {(r["algorithm"], r["seed"], r["step"]): r["value"] for r in read_table(suite)}
    assert merged == {**cells, ("rsac", 2, 0): -3.0, ("rsac", 2, 100): -7.0}
