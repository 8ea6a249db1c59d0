"""RunState is the one list of the loop's counters a checkpoint holds: every saved field round-trips,
transient ones are rebuilt, and the algorithm's own counters (`extra_state`) come back with it."""

import dataclasses

import torch

from lcsac import Trainer
from lcsac.training import checkpoint
from lcsac.training.run_state import RunState, restore_run, save_run

META_KEYS = {"format_version", "lcsac_version", "step", "config", "complete", "mid_episode", "seeded",
                 "next_checkpoint", "episode_returns", "eval_history", "log_rows", "wall_s", "rng",
             "algorithm"}


def test_every_saved_field_round_trips_and_transient_ones_are_rebuilt(tiny, tmp_path):
    model = Trainer(tiny(steps=100))
    run = RunState(step=73, seeded=True, next_checkpoint=500, episode_returns=[-3.5, -1.25],
                   eval_history=[{"step": 0, "return_mean": -40.0}], log_rows=[1, 0], wall_s=12.5,
                   stats={"loss_q": [torch.tensor([1.0, 2.0]), torch.tensor([3.0])]},
                   needs_reset=False, episode_return=-7.0)
    model.algorithm.refreshed, model.algorithm.skipped_bursts = 1234, 2
    save_run(tmp_path / "ck", run, model.algorithm, model.config, model._generators(), lambda: None)
    state, meta, arrays = checkpoint.load(tmp_path / "ck")
    assert set(meta) == META_KEYS
    fresh = Trainer(tiny(steps=100))
    back = restore_run(state, meta, arrays, fresh.algorithm, fresh._generators())
    assert (fresh.algorithm.refreshed, fresh.algorithm.skipped_bursts) == (1234, 2)
    for f in dataclasses.fields(RunState):
        if f.name == "stats":
            assert torch.equal(torch.cat(back.stats["loss_q"]), torch.tensor([1.0, 2.0, 3.0]))
        elif f.metadata.get("saved", True):
            assert getattr(back, f.name) == getattr(run, f.name), f.name
        else:  # a resumed run starts a new episode
            assert getattr(back, f.name) == f.default, f.name
    assert meta["mid_episode"] is True and meta["complete"] is False


def test_a_resumed_model_continues_from_the_saved_counters(tiny, tmp_path):
    model = Trainer(tiny(steps=300, checkpoint_every=100))
    model.learn(out=tmp_path / "run", progress=False)
    resumed = Trainer.load(tmp_path / "run", resume=True, steps=400)
    assert resumed.step == 300 and resumed.run.seeded and resumed.run.needs_reset
    assert resumed.eval_history == model.eval_history
    assert resumed.run.next_checkpoint == model.run.next_checkpoint
