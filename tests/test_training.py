import csv

import numpy as np
import torch

from lcsac import Trainer


def eval_rows(path):
    with open(path) as f:
        return [{k: v for k, v in row.items() if k != "wall_s"} for row in csv.DictReader(f)]


def test_same_seed_gives_the_same_run_and_another_seed_does_not(tiny, tmp_path):
    cfg = tiny(steps=700, eval_every=350)
    for name, seed in (("a", 0), ("b", 0), ("c", 1)):
        Trainer(cfg.replace(seed=seed)).learn(out=tmp_path / name)
    a, b, c = (eval_rows(tmp_path / n / "eval.csv") for n in "abc")
    assert len(a) == 3 and a == b
    assert a != c
    pa = torch.load(tmp_path / "a" / "checkpoint" / "agent.pt", weights_only=True)
    pb = torch.load(tmp_path / "b" / "checkpoint" / "agent.pt", weights_only=True)
    assert {"sac", "encoder"} <= set(pa["agent"])
    for key in (k for k in pa["agent"] if "optimizer" not in k):
        for name, value in pa["agent"][key].items():
            assert torch.equal(value, pb["agent"][key][name]), (key, name)


def test_evaluating_more_often_leaves_training_untouched(tiny):
    """Evaluation plays on its own env and streams: LC-SAC evaluated every 100 steps ends with the same
    networks as one evaluated at the end only (a stray draw from training's generators would part them)."""
    def trained(every: int) -> list[torch.Tensor]:
        model = Trainer(tiny(algo="lcsac", steps=600, eval_every=every, eval_episodes=2))
        model.learn(progress=False)
        return [p.detach().clone() for p in model.algorithm.state_dict()["sac"].values()] + \
            [p.detach().clone() for p in model.algorithm.state_dict()["encoder"].values()]

    often, once = trained(100), trained(600)
    assert len(often) == len(once) and all(torch.equal(a, b) for a, b in zip(often, once, strict=True))


def test_a_short_run_improves_on_the_untrained_policy(tiny):
    model = Trainer(tiny(steps=3000, update_start=500, context_update_every=500, context_updates_per_step=0.2,
                       eval_every=3000, eval_episodes=20, hidden_sizes=[64, 64], lr=1e-3))
    rows = model.learn()
    first, last = rows[0]["return_mean"], rows[-1]["return_mean"]
    assert [r["step"] for r in rows] == [0, 3000]
    # untrained: about -49 here; staying at the origin scores -50, the best memoryless policy about -39
    assert last > first + 3.0 and last > -45.0, (first, last)


def test_run_directory_contents(tiny, tmp_path):
    Trainer(tiny(steps=400, eval_every=100, context_type="probabilistic", beta_kl=0.1,
                 encoder_objective="infonce")).learn(
        out=tmp_path / "run")
    run = tmp_path / "run"
    assert (run / "config.yaml").exists() and (run / "checkpoint" / "agent.pt").exists()
    assert any((run / "tb").iterdir())
    with open(run / "eval.csv") as f:
        header = f.readline().strip()
    assert header == "step,return_mean,return_std,success_mean,probe_r2,wall_s"
    with open(run / "train.csv") as f:
        rows = list(csv.DictReader(f))
    for column in ("loss_q", "loss_pi", "alpha", "loss_infonce", "infonce_acc", "loss_kl"):
        assert column in rows[0]
    assert [int(r["step"]) for r in rows] == [100, 200, 300, 400]
    assert rows[-1]["loss_infonce"] != "" and np.isfinite(float(rows[-1]["loss_q"]))
    eval_ = eval_rows(run / "eval.csv")
    assert [int(r["step"]) for r in eval_] == [0, 100, 200, 300, 400] and eval_[0]["success_mean"] == ""


def test_a_dead_context_shows_in_train_csv_and_is_warned_about_once(tiny, tmp_path, capsys):
    model = Trainer(tiny(steps=600))
    with torch.no_grad():
        model.algorithm.encoder.mu.bias += 50.0  # tanh at +1 everywhere: no gradient brings it back
    model.learn(out=tmp_path / "run")
    err = capsys.readouterr().err
    assert err.count("the context looks dead") == 1
    with (tmp_path / "run" / "train.csv").open() as f:
        rows = [r for r in csv.DictReader(f) if r["saturated"]]
    assert rows and all(float(r["saturated"]) > 0.99 and float(r["context_std"]) < 1e-3 for r in rows)

    healthy = Trainer(tiny(steps=600, seed=1))
    healthy.learn(out=tmp_path / "healthy")
    assert "the context looks dead" not in capsys.readouterr().err
    with (tmp_path / "healthy" / "train.csv").open() as f:
        rows = [r for r in csv.DictReader(f) if r["context_std"]]
    assert rows and float(rows[-1]["context_std"]) > 2e-3  # small at this size, but alive
