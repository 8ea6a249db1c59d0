"""The suite's targets read off hand-made results directories, with values computed by hand."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from lcsac.cli import main
from lcsac.experiments import suite_targets as targets

ROLES = targets.Roles("SAC", "oracle", "rsac", "SAC-ln", "oracle-ln")  # the suite's grids name these


def run(root: Path, env: str, variant: str, seed: int, returns: list[float], saturated: list | None = None,
        every: int = 1000) -> Path:
    d = root / env / variant / f"seed{seed}"
    d.mkdir(parents=True)
    with (d / "eval.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["step", "return_mean"])
        w.writerows([i * every, r] for i, r in enumerate(returns))
    if saturated is not None:
        with (d / "train.csv").open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["step", "saturated"])
            w.writerows([i, s] for i, s in enumerate(saturated))
    return d


@pytest.fixture
def suite(tmp_path: Path) -> Path:
    root = tmp_path / "suite"
    flat = [-45.0] * 10
    for seed, final in enumerate((-40.0, -42.0)):
        run(root, "E", "SAC", seed, flat + [final])
        run(root, "E", "oracle", seed, flat + [final + 35])  # -5, -7: the gap is 35
    run(root, "E", "LC-SAC", 0, flat + [-13.0], saturated=[0.9, "", 0.1])
    run(root, "E", "LC-SAC", 1, flat + [-15.0], saturated=[0.2, 0.7, ""])
    run(root, "E", "LC-SAC", 2, flat[:5])  # still running: left out
    run(root, "E", "rsac", 0, flat + [-20.0])
    run(root, "E", "rsac", 1, [-45.0] * 5 + [-20.0, -30.0, -30.0, -30.0, -30.0, -30.0])  # a late fall of 10
    return root


def test_a_variant_stopped_short_of_sacs_final_step_is_left_out_not_compared_at_its_own(suite: Path, capsys):
    for seed in (0, 1):  # rsac stopped at 6000 (-45 and -30 there): that must not stand as its final
        d = suite / "E" / "rsac" / f"seed{seed}"
        lines = (d / "eval.csv").read_text().splitlines()
        (d / "eval.csv").write_text("\n".join(lines[:8]) + "\n")
    rows = {r["variant"]: r for r in targets.rows([suite], ROLES)}
    assert set(rows) == {"LC-SAC"} and rows["LC-SAC"]["vs_rsac_sd"] is None
    assert "has not reached step 10000" in capsys.readouterr().err


def test_gap_rsac_saturation_and_collapse_by_hand(suite: Path):
    rows = {r["variant"]: r for r in targets.rows([suite], ROLES)}
    assert set(rows) == {"LC-SAC", "rsac"}
    lc, rs = rows["LC-SAC"], rows["rsac"]
    # finals at the last step (10000): -13 and -15; seed 2 has not got there
    assert lc["final_mean"] == pytest.approx(-14.0) and lc["final_std"] == pytest.approx(1.0)
    assert lc["gap_closed"] == pytest.approx((-14 + 41) / 35)
    assert lc["vs_rsac_sd"] == pytest.approx((-14 + 25) / ((1 + 25) / 2) ** 0.5)
    assert lc["max_saturated"] == pytest.approx(0.7)  # seed 1's last logged value, not its first
    assert lc["seeds"] == 2 and lc["missed"] == ["saturated 0.70"]
    assert lc["seed_scores"] == pytest.approx([28 / 35, 26 / 35])  # each seed against the means of SAC, oracle
    assert rs["gap_closed"] == pytest.approx(16 / 35)
    assert rs["collapsed_seeds"] == 1  # the fall of 10 > 35 / 4, after the first fifth
    assert rs["vs_rsac_sd"] is None
    assert rs["missed"] == ["gap 46% < 60%", "collapse in 1/2 seeds"]


def test_an_early_fall_is_no_collapse():
    steps = [0, 1000, 2000, 3000, 4000, 5000, 6000, 7000, 8000, 9000, 10000]
    early = [-45, -20, -40] + [-40] * 8  # falls by 20 at 2000, inside the first fifth
    assert not targets.collapsed(np.array(steps), np.array(early), 35.0)
    late = [-45] * 8 + [-20, -30, -30]
    assert targets.collapsed(np.array(steps), np.array(late), 35.0)
    assert not targets.collapsed(np.array(steps), np.array(late), 41.0)  # 10 <= 41 / 4


def test_the_collapse_rule_is_applied_to_the_references(tmp_path: Path):
    root = tmp_path / "refs"
    run(root, "E", "SAC", 0, [-45.0] * 10 + [-40.0])
    run(root, "E", "oracle", 0, [-45.0] * 5 + [-5.0, -15.0, -5.0, -5.0, -5.0, -5.0])  # a late fall of 10
    run(root, "E", "oracle", 1, [-45.0] * 10 + [-5.0])
    run(root, "E", "LC-SAC", 0, [-45.0] * 10 + [-10.0])
    falls = {r["variant"]: r for r in targets.reference_falls([root], ROLES)}
    # the gap is -5 - (-40) = 35, so the limit is 35 / 4; only the oracle's seed 0 falls by more
    assert falls["oracle"] == {"env": "E", "variant": "oracle", "seeds": 2, "limit": 8.75, "flagged": 1,
                               "worst_fall": 10.0}
    assert falls["SAC"]["flagged"] == 0 and falls["SAC"]["worst_fall"] == 0.0
    targets.write(root, [], roles=ROLES)
    assert "| E | oracle | 2 | 1 | 10 | 8.75 |" in (root / "targets.md").read_text()


def test_without_an_oracle_a_candidate_is_read_against_sac(tmp_path: Path):
    run(tmp_path, "Plain", "SAC", 0, [0.0, 1000.0])
    run(tmp_path, "Plain", "LC-SAC", 0, [0.0, 850.0])
    (row,) = targets.rows([tmp_path], ROLES)
    assert row["gap_closed"] is None and row["of_sac"] == pytest.approx(0.85)
    assert row["missed"] == ["0.85 x SAC < 0.9"]
    assert row["seed_scores"] == pytest.approx([0.85])


def test_reference_supplies_the_roles_and_failed_runs_are_left_out(suite: Path, tmp_path: Path):
    screen = tmp_path / "screen"
    run(screen, "E", "lever", 0, [-45.0] * 10 + [-6.0])
    broken = run(screen, "E", "lever", 1, [-45.0] * 10 + [-45.0])
    (broken / "failed.json").write_text("{}")
    assert targets.rows([screen], ROLES) == []  # no SAC to measure against
    rows = {r["variant"]: r for r in targets.rows([screen, suite], ROLES)}
    assert rows["lever"]["seeds"] == 1 and rows["lever"]["gap_closed"] == pytest.approx(35 / 35)
    assert rows["lever"]["missed"] == []


def test_summarize_targets_writes_the_table(suite: Path, capsys):
    assert main(["summarize", str(suite), "--targets"]) == 2  # the grid has not said which variant is which
    assert "--targets needs the grid's roles" in capsys.readouterr().err
    (suite / "experiment.yaml").write_text("roles: {sac: SAC, oracle: oracle, peer: rsac}\n")
    assert main(["summarize", str(suite), "--targets"]) == 0
    text = (suite / "targets.md").read_text()
    assert "| E | LC-SAC | 2 | -14.00 ± 1.00 | -41.00 | -6.00 | 77% |" in text
    assert "saturated 0.70" in capsys.readouterr().out
    assert "![targets](targets.png)" in text and (suite / "targets.png").stat().st_size > 10_000


def test_probe_and_floor_are_the_seeds_means(suite: Path):
    for seed, (r2, floor) in enumerate(((0.5, 0.1), (0.3, None))):
        report = {"probe_r2": r2} | ({"probe_floor": floor} if floor is not None else {})
        (suite / "E" / "LC-SAC" / f"seed{seed}" / "probe.json").write_text(json.dumps(report))
    rows = {r["variant"]: r for r in targets.rows([suite], ROLES)}
    assert rows["LC-SAC"]["probe_r2"] == pytest.approx(0.4) and rows["LC-SAC"]["probe_floor"] == pytest.approx(0.1)
    assert rows["rsac"]["probe_r2"] is None
    assert "| 0.40 (0.10) |" in targets.format_rows(list(rows.values()))


def test_candidates_are_read_against_sac_with_the_same_critic_too(suite: Path, tmp_path: Path):
    run(suite, "E", "SAC-ln", 0, [-45.0] * 10 + [-20.0])
    run(suite, "E", "SAC-ln", 1, [-45.0] * 10 + [-22.0])  # mean -21: from it to the oracle's -6 is 15
    rows = {r["variant"]: r for r in targets.rows([suite], ROLES)}
    assert rows["LC-SAC"]["over_sac_ln"] == pytest.approx((-14 + 21) / 15)
    assert rows["rsac"]["over_sac_ln"] == pytest.approx((-25 + 21) / 15)  # behind SAC-ln: negative
    assert rows["SAC-ln"]["over_sac_ln"] is None and rows["SAC-ln"]["gap_closed"] == pytest.approx(20 / 35)
    assert rows["LC-SAC"]["missed"] == ["saturated 0.70"]  # information, not a target
    assert "| over SAC-ln |" in targets.format_rows(list(rows.values()))
    assert "47%" in targets.format_rows([rows["LC-SAC"]])
    plain = tmp_path / "plain"  # no oracle: a fraction of SAC-ln's mean
    run(plain, "H", "SAC", 0, [1000.0, 2000.0])
    run(plain, "H", "SAC-ln", 0, [1000.0, 4000.0])
    run(plain, "H", "LC-SAC", 0, [1000.0, 3000.0])
    lc = {r["variant"]: r for r in targets.rows([plain], ROLES)}["LC-SAC"]
    assert lc["of_sac"] == pytest.approx(1.5) and lc["over_sac_ln"] is None
    assert lc["of_sac_ln"] == pytest.approx(0.75) and "| 0.75× |" in targets.format_rows([lc])


def test_sac_ln_is_read_up_to_the_oracle_with_the_same_critic(tmp_path: Path):
    root = tmp_path / "dyn"
    run(root, "H", "SAC", 0, [0.0, 800.0])
    run(root, "H", "oracle", 0, [0.0, 3700.0])  # below SAC-ln: no gap from it
    run(root, "H", "SAC-ln", 0, [0.0, 4200.0])
    run(root, "H", "LC-SAC", 0, [0.0, 4400.0])
    lc = {r["variant"]: r for r in targets.rows([root], ROLES)}["LC-SAC"]
    assert lc["over_sac_ln"] is None and lc["of_sac_ln"] == pytest.approx(4400 / 4200)
    run(root, "H", "oracle-ln", 0, [0.0, 5200.0])
    rows = {r["variant"]: r for r in targets.rows([root], ROLES)}
    assert "oracle-ln" not in rows  # a reference, not a candidate
    assert rows["LC-SAC"]["over_sac_ln"] == pytest.approx(200 / 1000)
    assert rows["LC-SAC"]["gap_closed"] == pytest.approx(3600 / 2900)  # the targets still read SAC, oracle


def test_no_sac_ln_column_without_sac_ln(suite: Path):
    assert "SAC-ln" not in targets.format_rows(targets.rows([suite], ROLES))
