"""Experiment grids, the local runner, plots and summaries."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from lcsac import Trainer, figures
from lcsac.cli import main
from lcsac.config import ConfigError
from lcsac.experiments import grid as experiments
from lcsac.experiments import grid_state, plotting
from lcsac.training import checkpoint

ROOT = Path(__file__).resolve().parents[1]


def test_every_experiment_file_expands_to_the_runs_it_names():
    expected = {"fig5_mujoco": 4 * 5 * 5, "fig6_metaworld": 4 * 2 * 5, "fig7_context_type": 4 * 5,
                "fig8_buffer_size": 2 * 5, "fig9_context_update_every": 3 * 5, "fig10_beta_critic": 3 * 5,
                "fig11_dim_window": 4 * 5, "nonstationary": 4 * 2 * 5, "pointgoal": 5 * 5 + 3,
                "metaworld_hidden_goal": 2 * 3 * 3, "suite/point": 2 * 5 * 5, "push_1m": 3,
                "suite/reach_fixed": 4 * 3 + 2, "suite/cheetah_vel": 4 * 3 + 2,
                "suite/cheetah_dynamics": 4 * 3 + 2 + 2 + 2, "suite/mujoco_plain": 2 * 2 * 5,
                "metaworld_fixed_object": 3 * 3, "suite/cheetah_dynamics_search": 2 * 2}
    files = (ROOT / "experiments").rglob("*.yaml")
    assert {str(p.relative_to(ROOT / "experiments").with_suffix("")) for p in files} == set(expected)
    for name, count in expected.items():
        runs = experiments.expand(experiments.load(ROOT / "experiments" / f"{name}.yaml"))
        assert len(runs) == count, name
        assert len({r.path for r in runs}) == count, name


def test_grid_field_values_and_scale():
    runs = experiments.expand(experiments.load(ROOT / "experiments" / "fig9_context_update_every.yaml"), scale=0.05)
    assert sorted({r.config.context_update_every for r in runs}) == [50, 500, 5000]
    assert {r.config.steps for r in runs} == {50_000} and {r.config.eval_every for r in runs} == {500}
    assert sorted({r.seed for r in runs}) == [0, 1, 2, 3, 4]
    fig7 = experiments.expand(experiments.load(ROOT / "experiments" / "fig7_context_type.yaml"))
    prob_s = [r for r in fig7 if r.variant == "probabilistic-s"]
    assert prob_s and all(r.config.context_type == "probabilistic" and r.config.encoder_objective == "infonce-s"
                          and r.config.beta_kl == 0.2 for r in prob_s)


def test_a_bad_variant_is_named_in_the_error():
    spec = {"steps": 10, "envs": ["lcsac/PointGoal-v0"], "variants": {"broken": {"window": 0}}}
    with pytest.raises(ConfigError, match="variant broken: window=0"):
        experiments.expand(spec)


def test_only_keeps_the_runs_its_patterns_match(tmp_path, capsys):
    runs = experiments.expand(experiments.load(ROOT / "experiments" / "suite" / "cheetah_dynamics.yaml"))
    assert [(r.variant, r.seed) for r in experiments.select(runs, ["*/LC-SAC/seed1"])] == [("LC-SAC", 1)]
    kept = experiments.select(runs, ["*/oracle*/seed1", "*/SAC/seed0"])  # a run matching any is kept
    assert sorted((r.variant, r.seed) for r in kept) == [("SAC", 0), ("oracle", 1), ("oracle-ln", 1)]
    assert experiments.select(runs, []) == runs
    with pytest.raises(ConfigError, match=f"matches none of the {len(runs)} runs"):
        experiments.select(runs, ["*/LC-SAC/seed7"])
    grid = tiny_grid(tmp_path)
    assert main(["run", str(grid), "--out", str(tmp_path / "r"), "--dry-run", "--only", "*/SAC/*"]) == 0
    listed = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in listed] == ["lcsac_PointGoal-v0/SAC/seed0", "lcsac_PointGoal-v0/SAC/seed1"]
    assert main(["run", str(grid), "--out", str(tmp_path / "r"), "--only", "nothing"]) == 2
    assert "matches none of the 4 runs" in capsys.readouterr().err and not (tmp_path / "r").exists()


def tiny_grid(tmp_path: Path) -> Path:
    spec = {"name": "tiny", "steps": 300, "eval_every": 150, "seeds": 2, "envs": ["lcsac/PointGoal-v0"],
            "base": {"hidden_sizes": [16, 16], "encoder_hidden": 8, "update_start": 100, "batch_size": 16,
                     "buffer_size": 1000, "context_update_every": 100,
                     "eval_episodes": 2, "checkpoint_every": 100},
            "variants": {"LC-SAC": {"algo": "lcsac"}, "SAC": {"algo": "sac"}}}
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


@pytest.mark.slow
def test_local_runner_completes_skips_and_resumes(tmp_path, capsys):
    grid, out = tiny_grid(tmp_path), tmp_path / "results"
    # one run interrupted the way Ctrl-C does it: stopped at an episode end with a checkpoint
    runs = experiments.expand(experiments.load(grid))
    first = runs[0]
    model = Trainer(first.config)
    model._stop.set()
    model.learn(out=out / first.path, progress=False)
    assert model.interrupted and grid_state.status(out / first.path) == "partial"

    assert main(["run", str(grid), "--out", str(out), "--workers", "2"]) == 0
    printed = capsys.readouterr().out
    counts = json.loads(printed.strip().splitlines()[-1])
    # no terminal (a log file): one line per finished run, numbered, with its path and result
    finished = [line.split() for line in printed.splitlines() if line.startswith("lcsac: ")]
    assert sorted(line[2] for line in finished) == ["1/4", "2/4", "3/4", "4/4"]
    assert sorted(line[-1] for line in finished) == ["resumed", "trained", "trained", "trained"]
    assert f"{first.path}:" in {line[3] for line in finished if line[-1] == "resumed"}
    assert counts == {"runs": 4, "trained": 3, "resumed": 1, "skipped": 0, "failed": 0, "busy": 0, "stopped": 0,
                      "out": str(out)}
    for r in runs:
        rows = list(csv.DictReader((out / r.path / "eval.csv").open()))
        assert [int(row["step"]) for row in rows] == [0, 150, 300]
        assert checkpoint.load(out / r.path / "checkpoint", with_arrays=False)[1]["complete"]
    assert yaml.safe_load((out / "experiment.yaml").read_text())["scale"] == 1.0

    assert main(["run", str(grid), "--out", str(out), "--workers", "2"]) == 0
    counts = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert counts["skipped"] == 4 and counts["trained"] == counts["resumed"] == 0

    # the experiment changes under finished runs (as when a default changes): those runs are not the grid's
    spec = yaml.safe_load(grid.read_text())
    spec["variants"]["LC-SAC"]["lr"] = 1e-3
    grid.write_text(yaml.safe_dump(spec))
    assert main(["run", str(grid), "--out", str(out), "--workers", "2"]) == 1
    captured = capsys.readouterr()
    counts = json.loads(captured.out.strip().splitlines()[-1])
    assert (counts["skipped"], counts["failed"]) == (2, 2)
    assert "lr: run 0.0003, grid 0.001" in captured.err and "move the run directory away" in captured.err
    assert [row["state"] for row in grid_state.grid_status(out)].count("complete") == 4  # nothing was touched
    assert set(plotting.collect(out)["lcsac_PointGoal-v0"]) == {"SAC"}  # summaries leave them out
    spec["variants"]["LC-SAC"].pop("lr")  # the grid as it was: the runs are its own again
    grid.write_text(yaml.safe_dump(spec))
    assert main(["run", str(grid), "--out", str(out), "--workers", "2"]) == 0
    assert set(plotting.collect(out)["lcsac_PointGoal-v0"]) == {"SAC", "LC-SAC"}


@pytest.mark.slow
def test_a_grid_whose_steps_grow_extends_its_complete_runs_to_what_a_longer_run_gives(tmp_path, capsys):
    grid, out, longer = tiny_grid(tmp_path), tmp_path / "results", tmp_path / "longer"
    spec = yaml.safe_load(grid.read_text())
    spec["seeds"], spec["variants"] = [0], {"LC-SAC": {"algo": "lcsac"}}
    grid.write_text(yaml.safe_dump(spec))
    assert main(["run", str(grid), "--out", str(out), "--workers", "1"]) == 0
    spec["steps"] = 450
    grid.write_text(yaml.safe_dump(spec))
    assert main(["run", str(grid), "--out", str(longer), "--workers", "1"]) == 0  # 450 steps at once
    assert main(["run", str(grid), "--out", str(out), "--workers", "1"]) == 0  # the 300-step run, extended
    counts = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert (counts["resumed"], counts["trained"], counts["skipped"]) == (1, 0, 0)
    run = experiments.expand(experiments.load(grid))[0].path
    rows = [list(csv.DictReader((d / run / "eval.csv").open())) for d in (out, longer)]
    assert [int(r["step"]) for r in rows[0]] == [0, 150, 300, 450]
    assert [r["return_mean"] for r in rows[0]] == [r["return_mean"] for r in rows[1]]
    saved = [checkpoint.load(d / run / "checkpoint", with_arrays=False)[0]["agent"]["sac"] for d in (out, longer)]
    assert all(torch.equal(v, saved[1][k]) for k, v in saved[0].items())
    assert main(["run", str(grid), "--out", str(out), "--workers", "1"]) == 0  # complete at 450: skipped
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["skipped"] == 1


def synthetic(results: Path) -> None:
    """Two variants x 3 seeds with known returns: A = step/100 + seed, B = -seed."""
    for variant, value in (("A", lambda s, k: s / 100 + k), ("B", lambda s, k: -float(k))):
        for seed in range(3):
            d = results / "lcsac_PointGoal-v0" / variant / f"seed{seed}"
            d.mkdir(parents=True)
            with (d / "eval.csv").open("w") as f:
                f.write("step,return_mean,return_std,success_mean,wall_s\n")
                for step in (0, 100, 200) if seed else (0, 100, 200, 300):  # seed 0 ran further
                    f.write(f"{step},{value(step, seed)},0,,1\n")


def test_plot_draws_the_mean_and_half_std_band_and_the_table_is_right(tmp_path):
    synthetic(tmp_path)
    curves = plotting.collect(tmp_path)
    a = curves["lcsac_PointGoal-v0"]["A"]
    assert a.steps.tolist() == [0, 100, 200]  # the steps every seed reached
    np.testing.assert_allclose(a.mean, [1, 2, 3])
    np.testing.assert_allclose(a.std, np.std([0, 1, 2]))
    fig = plotting.plot(curves)
    ax = fig.axes[0]
    line = next(ln for ln in ax.lines if ln.get_label().startswith("A"))
    np.testing.assert_allclose(line.get_ydata(), [1, 2, 3])
    band = ax.collections[0].get_paths()[0].vertices
    assert np.isclose(band[:, 1].max(), 3 + 0.5 * np.std([0, 1, 2]))
    assert np.isclose(band[:, 1].min(), 1 - 0.5 * np.std([0, 1, 2]))
    rows = {r["variant"]: r for r in plotting.summary_rows(curves, threshold=2.5)}
    assert rows["A"]["final_mean"] == 3 and rows["A"]["auc"] == pytest.approx(2.0)
    # second half (steps >= 100): seed k's mean of k + 1 and k + 2 is k + 1.5, 2.5 over seeds; B's is -k
    assert rows["A"]["late_mean"] == pytest.approx(2.5) and rows["A"]["late_std"] == pytest.approx(np.std([0, 1, 2]))
    assert rows["B"]["late_mean"] == pytest.approx(-1.0) and rows["B"]["late_std"] == pytest.approx(np.std([0, 1, 2]))
    assert rows["A"]["steps_to_threshold"] == 200 and rows["B"]["steps_to_threshold"] is None
    assert rows["B"]["final_mean"] == pytest.approx(-1.0) and rows["B"]["seeds"] == 3


def test_plot_labels_each_panel_by_its_own_metric(tmp_path):
    synthetic(tmp_path)
    curves = plotting.collect(tmp_path)["lcsac_PointGoal-v0"]
    fig = plotting.plot({"goal": curves, "reach": curves}, {"reach": "success"})
    assert [ax.get_ylabel() for ax in fig.axes[:2]] == ["return", "success rate"]
    assert [ax.get_ylabel() for ax in plotting.plot({"goal": curves}, "success").axes] == ["success rate"]


def test_plot_and_summarize_commands_write_their_files(tmp_path, capsys):
    synthetic(tmp_path)
    assert main(["plot", str(tmp_path), "--out", str(tmp_path / "fig.png")]) == 0
    assert (tmp_path / "fig.png").stat().st_size > 0 and (tmp_path / "fig.svg").exists()
    assert "| lcsac_PointGoal-v0 | A | 3 | 200 | 3.000 ± 0.816 | 2.500 ± 0.816 | 2.000 | - |" in capsys.readouterr().out
    assert main(["summarize", str(tmp_path), "--threshold", "2.5"]) == 0
    assert "| A | 3 | 200 | 3.000 ± 0.816 | 2.500 ± 0.816 | 2.000 | 200 |" in (tmp_path / "summary.md").read_text()
    rows = list(csv.DictReader((tmp_path / "summary.csv").open()))
    assert {r["variant"] for r in rows} == {"A", "B"} and (tmp_path / "summary.png").exists()
    assert main(["plot", str(tmp_path / "empty")]) == 2


def test_save_writes_each_format_and_closes_the_figure(tmp_path):
    plt = figures.pyplot()
    fig, _ = plt.subplots()
    assert figures.save(fig, tmp_path / "f.png") == tmp_path / "f.png"
    assert (tmp_path / "f.png").stat().st_size > 0 and (tmp_path / "f.svg").exists()
    assert fig.number not in plt.get_fignums()  # a loop of commands in one process holds no figures
    fig, _ = plt.subplots(figsize=(2, 1))
    figures.save(fig, tmp_path / "g.png", formats=(".png",), dpi=50)  # a caller's dpi wins over the default
    assert plt.imread(tmp_path / "g.png").shape[:2] == (50, 100)


@pytest.mark.parametrize("algo", ["sb3-td3", "sb3-ppo"])
def test_an_sb3_baseline_writes_the_cores_eval_csv(algo, tmp_path):
    out = tmp_path / algo
    assert main(["train", "--algo", algo, "--steps", "300", "--out", str(out), "--set", "eval_every=150",
                 "--set", "eval_episodes=2", "--set", "threads=1"]) == 0
    rows = list(csv.DictReader((out / "eval.csv").open()))
    header = "step,return_mean,return_std,success_mean,probe_r2,wall_s"
    assert (out / "eval.csv").read_text().splitlines()[0] == header
    # PPO finishes its 2048-step rollout before it is evaluated, so it may stop past the budget
    assert int(rows[0]["step"]) == 0 and int(rows[-1]["step"]) >= 300 and len(rows) >= 2
    assert all(-100 < float(r["return_mean"]) < 0 for r in rows)
    assert grid_state.status(out) == "complete"
    state, meta, _ = checkpoint.load(out / "checkpoint")  # tensors only, read with weights_only=True
    assert state["policy"] and meta["baseline"] == algo


def eval_rows(path: Path) -> list[dict]:
    return [{k: v for k, v in row.items() if k != "wall_s"} for row in csv.DictReader(path.open())]


@pytest.mark.slow
def test_the_ray_backend_writes_the_same_run_directories(tmp_path, capsys):
    pytest.importorskip("ray")
    grid = tiny_grid(tmp_path)
    local, remote = tmp_path / "local", tmp_path / "ray"
    assert main(["run", str(grid), "--out", str(local), "--workers", "2"]) == 0
    assert main(["run", str(grid), "--out", str(remote), "--workers", "2", "--backend", "ray"]) == 0
    counts = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert counts["trained"] == 4
    layout = sorted(p.relative_to(local) for p in local.glob("*/*/seed*/eval.csv"))
    assert layout == sorted(p.relative_to(remote) for p in remote.glob("*/*/seed*/eval.csv")) and len(layout) == 4
    for rel in layout:  # same seeds, same threads: the same numbers
        assert eval_rows(local / rel) == eval_rows(remote / rel)


def test_a_variant_preset_comes_first_and_env_options_add_to_each_env():
    spec = {"steps": 1000, "eval_every": 100, "seeds": 1, "base": {"eval_episodes": 7},
            "envs": ["lcsac/PointGoal-v0", "lcsac/PointGoal-v0?n_goals=4"],
            "variants": {"paper": {"preset": "paper", "window": 9, "seeds": [4]},
                         "oracle": {"algo": "sac", "env_options": "reveal=true"}}}
    runs = {(r.env, r.variant): r.config for r in experiments.expand(spec)}
    assert [r.seed for r in experiments.expand(spec) if r.variant == "paper"] == [4, 4]  # its own seeds
    paper = runs[("lcsac/PointGoal-v0", "paper")]
    assert paper.preset == "paper" and paper.context_squash == "none" and paper.window == 9
    assert (paper.steps, paper.eval_every, paper.eval_episodes) == (1000, 100, 7)  # the grid's, not the preset's
    assert runs[("lcsac/PointGoal-v0", "oracle")].env == "lcsac/PointGoal-v0?reveal=true"
    assert runs[("lcsac/PointGoal-v0?n_goals=4", "oracle")].env == "lcsac/PointGoal-v0?n_goals=4&reveal=true"
