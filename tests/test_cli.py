import json
import subprocess
import sys

import pytest

from lcsac.cli import main
from lcsac.config import Config

TINY_SET = ["--set", "hidden_sizes=[16, 16]", "--set", "encoder_hidden=8", "--set", "update_start=100",
            "--set", "context_update_every=100", "--set", "eval_episodes=2", "--set", "batch_size=16",
            "--set", "buffer_size=1000",
            "--set", "context_warmup_updates=10"]


@pytest.mark.parametrize("args, names", [
    (["--set", "lrr=0.1"], "lrr"),
    (["--set", "lr=-1"], "lr"),
    (["--set", "gamma=1.5"], "gamma"),
    (["--set", "window=abc"], "window"),
    (["--set", "context_type=fuzzy"], "context_type"),
    (["--set", "freeze_encoder=maybe"], "freeze_encoder"),
    (["--algo", "ppo"], "algo"),
    (["--steps", "0"], "steps"),
    (["--set", "novalue"], "key=value"),
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(args, names, tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["train", "--out", str(out), *args])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and names in err and "error" in err
    assert not out.exists()


def test_unknown_key_suggests_close_names(capsys):
    assert main(["train", "--set", "windw=5"]) == 2
    assert "did you mean window" in capsys.readouterr().err


def test_unknown_argument_is_one_line(capsys):
    with pytest.raises(SystemExit) as e:
        main(["train", "--bogus"])
    assert e.value.code == 2 and capsys.readouterr().err.count("\n") == 1


def test_help_lists_every_config_field_with_its_default(capsys):
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    text = capsys.readouterr().out
    for name, value in Config().to_dict().items():
        assert f"{name}" in text and repr(value) in text, name


def test_existing_run_is_refused_without_force(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "config.yaml").write_text("algo: sac\n")
    assert main(["train", "--out", str(out), "--steps", "10"]) == 2
    assert "--force" in capsys.readouterr().err
    assert (out / "config.yaml").read_text() == "algo: sac\n"


def test_train_then_eval_through_the_console_script(tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "lcsac.cli"]
    train = subprocess.run([*cmd, "train", "--algo", "lcsac", "--steps", "300", "--seed", "3", "--out", str(out),
                            *TINY_SET], capture_output=True, text=True, check=True)
    final = json.loads(train.stdout.strip().splitlines()[-1])
    assert final["step"] == 300 and final["algo"] == "lcsac"
    assert train.stderr == ""  # no progress bar when not on a terminal
    result = subprocess.run([*cmd, "eval", str(out), "--episodes", "3"], capture_output=True, text=True,
                            check=True)
    row = json.loads(result.stdout)
    assert set(row) == {"return_mean", "return_std", "success_mean", "probe_r2"} and row["success_mean"] is None
    assert row["probe_r2"] is not None and row["probe_r2"] <= 1.0  # PointGoal reports its goal: a probe
    assert -100 < row["return_mean"] < 0
    # config.yaml is enough to rerun: the same config reproduces the same final evaluation
    again = subprocess.run([*cmd, "train", "--config", str(out / "config.yaml"), "--out", str(tmp_path / "b")],
                           capture_output=True, text=True, check=True)
    assert json.loads(again.stdout.strip().splitlines()[-1])["return_mean"] == final["return_mean"]


def test_preset_paper_comes_before_the_config_file_and_set(tmp_path):
    from lcsac.cli import build_parser, config_from_args

    (tmp_path / "c.yaml").write_text("window: 7\n")
    args = build_parser().parse_args(["train", "--preset", "paper", "--config", str(tmp_path / "c.yaml"),
                                     "--set", "encoder_lr=3e-3"])
    config = config_from_args(args)
    assert (config.preset, config.context_squash, config.window, config.encoder_lr) == ("paper", "none", 7, 3e-3)
    assert main(["train", "--preset", "fancy"]) == 2


def test_probe_prints_the_probe_and_the_spread_and_draws_the_contexts(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["train", "--steps", "300", "--out", str(run), "--quiet", *TINY_SET]) == 0
    capsys.readouterr()
    assert main(["probe", str(run), "--episodes", "4", "--out", str(tmp_path / "c.png")]) == 0
    row = json.loads(capsys.readouterr().out)
    assert row["step"] == 300 and row["episodes"] == 4 and -1.0 <= row["probe_r2"] <= 1.0
    assert row["context_std"] > 0 and 0.0 <= row["saturated"] <= 1.0  # a live, tanh-squashed context
    assert (tmp_path / "c.png").stat().st_size > 1000 and (tmp_path / "c.svg").exists()
    assert main(["probe", str(run), "--episodes", "1"]) == 2  # it fits on half and scores on half
    sac = tmp_path / "sac"
    assert main(["train", "--algo", "sac", "--steps", "150", "--out", str(sac), "--quiet", *TINY_SET]) == 0
    assert main(["probe", str(sac)]) == 2 and "no context" in capsys.readouterr().err


def test_probe_floor_is_a_frozen_random_encoder_on_the_same_episodes(tmp_path, capsys):
    run, sac = tmp_path / "run", tmp_path / "sac"
    assert main(["train", "--steps", "300", "--out", str(run), "--quiet", *TINY_SET]) == 0
    assert main(["train", "--algo", "sac", "--steps", "150", "--out", str(sac), "--quiet", *TINY_SET]) == 0
    capsys.readouterr()
    rows = []
    for target in (run, run, sac):
        assert main(["probe", str(target), "--episodes", "6", "--floor"]) == 0
        rows.append(json.loads(capsys.readouterr().out))
    assert -1.0 <= rows[0]["probe_floor"] <= 1.0 and rows[0]["probe_floor"] != rows[0]["probe_r2"]
    assert rows[1] == rows[0]  # the floor encoder is fixed by the run's seed
    assert json.loads((run / "probe.json").read_text()) == rows[1]  # kept for the suite's targets
    assert json.loads((sac / "probe.json").read_text()) == rows[2]
    assert rows[2]["probe_r2"] is None and -1.0 <= rows[2]["probe_floor"] <= 1.0  # SAC: the floor alone
    without = main(["probe", str(run), "--episodes", "6", "--out", str(tmp_path / "d.png")])
    assert without == 0 and "probe_floor" not in json.loads(capsys.readouterr().out)
    assert json.loads((run / "probe.json").read_text()) == rows[1]  # elsewhere: the run is left as it was
    assert "probe_floor" not in json.loads((tmp_path / "d.json").read_text())


def test_eval_on_another_env_id_with_the_same_spaces(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["train", "--algo", "sac", "--steps", "150", "--out", str(run), "--quiet", *TINY_SET]) == 0
    capsys.readouterr()
    rows = []
    for extra in ([], ["--env", "lcsac/PointGoal-v0"], ["--env", "lcsac/PointGoal-v0?n_goals=1"]):
        assert main(["eval", str(run), "--episodes", "3", *extra]) == 0
        rows.append(json.loads(capsys.readouterr().out))
    assert rows[1] == rows[0]  # the run's own id: the very same evaluation stream
    assert rows[2]["return_mean"] != rows[0]["return_mean"]  # one goal instead of ten
    assert main(["eval", str(run), "--episodes", "3", "--env", "lcsac/PointGoal-v0?n_goals=1",
                 "--out", str(run / "heldout.json")]) == 0
    saved = json.loads((run / "heldout.json").read_text())
    assert saved == {"step": 150, "env": "lcsac/PointGoal-v0?n_goals=1", "episodes": 3,
                     **json.loads(capsys.readouterr().out)} and saved["return_mean"] == rows[2]["return_mean"]
    assert main(["eval", str(run), "--env", "lcsac/PointGoal-v0?reveal=true"]) == 2  # 4 observations, not 2
    assert "the run's are (2,)" in capsys.readouterr().err
