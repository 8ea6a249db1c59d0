"""Results as data: the README's results table is what the tidy tables give, `lcsac report --check` says so,
and it fails as soon as one number in the table differs from the data."""

import shutil
from pathlib import Path

from lcsac.cli import main
from lcsac.experiments.report import Row, read_table, results_table, tidy_rows, write_table

ROOT = Path(__file__).resolve().parents[1]


def test_report_check_passes_on_the_repo_and_fails_when_one_number_changes(tmp_path, capsys):
    assert main(["report", "--check", "--root", str(ROOT)]) == 0
    copy = tmp_path / "repo"
    (copy / "docs").mkdir(parents=True)
    shutil.copytree(ROOT / "docs" / "results", copy / "docs" / "results",
                    ignore=shutil.ignore_patterns("*.png", "*.svg", "runs", "screens"))
    readme = (ROOT / "README.md").read_text()
    assert "**−7.91 ± 0.29 (5)**" in readme  # PointGoal's LC-SAC cell
    (copy / "README.md").write_text(readme.replace("**−7.91 ± 0.29 (5)**", "**−7.81 ± 0.29 (5)**"))
    capsys.readouterr()
    assert main(["report", "--check", "--root", str(copy)]) == 1
    assert "README.md: suite differs from its data" in capsys.readouterr().out


def test_a_cell_is_the_seeds_mean_and_std_at_the_last_step_all_reached(tmp_path):
    rows = [{"env": "e", "algorithm": a, "seed": s, "step": t, "metric": "return", "value": v}
            for a, s, t, v in [("A", 0, 10, -1.0), ("A", 0, 20, -2.0), ("A", 1, 10, -3.0), ("A", 1, 20, -4.0),
                               ("B", 0, 10, 5.0), ("B", 0, 20, 6.0), ("B", 1, 10, 7.0)]]
    write_table(tmp_path / "t.csv", rows)
    assert read_table(tmp_path / "t.csv") == sorted(rows, key=lambda r: (r["algorithm"], r["seed"], r["step"]))
    table = results_table(rows, [Row("e (20)", "e", digits=1)], ("A", "B", "C"))
    # A at 20: -2, -4 -> mean -3, std 1; B's seed 1 stopped at 10: both seeds there (5, 7), said so; no C.
    # In bold the best mean at the row's last step: A's (B's is higher, but short of the last step)
    assert table.splitlines()[-1] == "| e (20) | **−3.0 ± 1.0 (2)** | 6.0 ± 1.0 at 10 (2) | - |"
    rows.append({"env": "e", "algorithm": "B", "seed": 1, "step": 20, "metric": "return", "value": 8.0})
    table = results_table(rows, [Row("e (20)", "e", digits=1)], ("A", "B", "C"), reference=("B",))
    assert table.splitlines()[-1] == "| e (20) | **−3.0 ± 1.0 (2)** | 7.0 ± 1.0 (2) | - |"  # B: the reference
    table = results_table(rows, [Row("e (20)", "e", digits=1)], ("A", "B", "C"))
    assert table.splitlines()[-1] == "| e (20) | −3.0 ± 1.0 (2) | **7.0 ± 1.0 (2)** | - |"


def test_tidy_rows_read_the_run_directories_of_a_results_directory(tmp_path):
    run = tmp_path / "lcsac_PointGoal-v0" / "bootstrap-start" / "seed3"
    run.mkdir(parents=True)
    (run / "eval.csv").write_text("step,return_mean,return_std,success_mean,probe_r2,wall_s\n0,-50,1,,,1\n"
                                  "100,-20,1,,,2\n")
    rows = tidy_rows(tmp_path, {"bootstrap-start": "LC-SAC"}, {"lcsac_PointGoal-v0": "PointGoal"})
    assert [(r["env"], r["algorithm"], r["seed"], r["step"], r["value"]) for r in rows] == [
        ("PointGoal", "LC-SAC", 3, 0, -50.0), ("PointGoal", "LC-SAC", 3, 100, -20.0)]
    assert {r["metric"] for r in rows} == {"return"}  # no success column values: no success rows


def test_the_held_out_block_puts_each_runs_held_out_success_beside_its_training_success(tmp_path):
    from lcsac.experiments.report import held_out_block

    rows = [{"env": "push", "algorithm": a, "seed": s, "step": t, "metric": m, "value": v}
            for a, s, t, m, v in [("A", 0, 50000, "success", 0.5), ("A", 0, 100000, "success", 0.8),
                                  ("A", 1, 100000, "success", 0.6), ("A", 0, 100000, "held_out_success", 0.6),
                                  ("A", 1, 100000, "held_out_success", 0.5), ("A", 0, 100000, "return", 9.0),
                                  ("B", 0, 100000, "success", 0.0), ("B", 0, 100000, "held_out_success", 0.0),
                                  ("C", 0, 100000, "success", 0.9)]]  # C: no held-out evaluation, no line
    (tmp_path / "tables").mkdir()
    write_table(tmp_path / "tables" / "push-1m.csv", rows)
    lines = held_out_block(tmp_path).splitlines()
    # A at 100k: training (0.8, 0.6) -> 0.70 ± 0.10, held-out (0.6, 0.5) -> 0.55 ± 0.05, ratio 0.55 / 0.7
    assert lines[2:] == ["| push-1m | push (100k) | A | 0.70 ± 0.10 (2) | 0.55 ± 0.05 (2) | 0.79 |",
                         "| push-1m | push (100k) | B | 0.00 (1) | 0.00 (1) | - |"]


def test_a_metaworld_figure_is_drawn_from_its_table_once_there_is_one(tmp_path):
    from lcsac.experiments.report import META_WORLD, metaworld_figure

    (tmp_path / "tables").mkdir()
    assert metaworld_figure(tmp_path, "push-1m") is None and not (tmp_path / "metaworld").exists()
    env, _ = META_WORLD["push-1m"]
    write_table(tmp_path / "tables" / "push-1m.csv",
                [{"env": env, "algorithm": "LC-SAC", "seed": 0, "step": t, "metric": m, "value": v}
                 for t in (0, 50000) for m, v in [("success", t / 1e5), ("held_out_success", 0.0), ("return", 9.0)]])
    path = metaworld_figure(tmp_path, "push-1m")
    assert path == tmp_path / "metaworld" / "push-1m.png" and path.read_bytes()[:4] == b"\x89PNG"
