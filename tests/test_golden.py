"""The algorithm seam changed no number: one update of SAC (the readable and the fused path), LC-SAC and the
paper's preset from the golden file's weights and buffers (tests/golden, written by the library before the
seam) gives its statistics and weights to 1e-6, and short whole runs give its evaluation rows. (rsac has
since changed on purpose, to Ni et al.'s sampler, width and critic; tests/test_rsac.py covers it.)"""

import json
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from lcsac import Config, Trainer
from lcsac.algorithms import build, losses
from lcsac.context.refresh import refresh_contexts
from lcsac.envs import make

GOLDEN = Path(__file__).parent / "golden"
SMALL = {"hidden_sizes": [32, 32], "encoder_hidden": 16, "batch_size": 32, "buffer_size": 1000, "window": 5,
         "threads": 1}
CASES = {"sac_autograd": {"algo": "sac"}, "sac_fused": {"algo": "sac"}, "lcsac": {"algo": "lcsac"},
         "paper": {"preset": "paper"}}
RUN = {"steps": 600, "update_start": 100, "rl_update_every": 25, "context_update_every": 200,
       "context_warmup_updates": 20, "eval_every": 300, "eval_episodes": 2, "seed": 4}
# Fields the seam removed, with the one value the library now always has (the golden configs ran with it).
FIXED = {"sac_update": None, "compile": False, "context_mode": "window", "positive": "sar", "anchors": "last",
         "horizon": 1, "decode_horizon": 30, "state_var_floor": 0.01, "state_targets": "standardized",
         "freeze_encoder": False, "recompute_context": False, "refresh_budget": 16.0, "encoder_precision": "float32",
         "encoder_ema": 0.0, "encoder_input_norm": False, "critic_encoder": "shared", "rl_updates_per_step": 1.0,
         "log_every": 1000, "save_buffers": True, "context_batch_size": None, "beta_state": None,
         "beta_presquash": None, "burn_in": None}  # rsac's segments are now fed from the episode start


@pytest.fixture(scope="module")
def golden():
    with np.load(GOLDEN / "updates.npz") as z:
        return {k: z[k] for k in z.files}


def _key(case: str, name: str) -> str:
    return name


def _weights(algorithm) -> dict[str, torch.Tensor]:
    return {f"{name}/{k}": v for name, part in algorithm.modules().items() if isinstance(part, torch.nn.Module)
            for k, v in part.state_dict().items()}


def _fill(algorithm, env_id: str, steps: int, seed: int) -> None:
    env = make(env_id)
    env.action_space.seed(seed)
    history = algorithm.history(training=True)
    obs, _ = env.reset(seed=seed)
    history.reset()
    for _ in range(steps):
        act = env.action_space.sample()
        context = history.context
        next_obs, rew, terminated, truncated, _ = env.step(act)
        next_context = history.push(obs, act, float(rew))
        algorithm.store(obs, act, float(rew), next_obs, terminated, truncated, context, next_context)
        obs = next_obs
        if terminated or truncated:
            obs, _ = env.reset()
            history.reset()


@pytest.mark.parametrize("case", list(CASES))
def test_one_update_equals_the_golden_file(case, golden):
    cfg = Config.from_dict({**CASES[case], **SMALL, "seed": 3})
    env = make(cfg.env)
    algorithm = build(cfg, env.observation_space, env.action_space)
    own = _weights(algorithm)
    init = {_key(case, k[len(f"{case}/init/"):]): v for k, v in golden.items() if k.startswith(f"{case}/init/")}
    assert set(init) == set(own)
    with torch.no_grad():
        for k, v in init.items():
            own[k].copy_(torch.as_tensor(v))
    _fill(algorithm, cfg.env, 260, seed=5)
    torch.manual_seed(12)
    stats = {}
    if hasattr(algorithm, "update_encoder"):  # one encoder update, then D_rl's contexts refreshed
        stats.update({f"encoder/{k}": v for k, v in algorithm.update_encoder().items()})
        refresh_contexts(algorithm.encoder, algorithm.rl_buffer, algorithm.context_buffer, cfg.window,
                         algorithm.device)
    if case == "sac_autograd":  # the readable reference, `losses.update`
        bursts = [losses.update(algorithm.nets, algorithm.optimizers, b, losses.StoredContexts(b),
                                list(algorithm.actor.parameters())) for b in algorithm.batches(2)]
    else:
        bursts = [algorithm.sac_update(b) for b in algorithm.batches(2)]
    stats.update({f"rl{i}/{k}": v for i, s in enumerate(bursts) for k, v in s.items()})
    expected = {k[len(f"{case}/stats/"):]: v for k, v in golden.items() if k.startswith(f"{case}/stats/")}
    assert set(expected) == set(stats)
    for k, v in expected.items():
        np.testing.assert_allclose(stats[k].detach().numpy(), v, rtol=1e-6, atol=1e-6, err_msg=k)
    after = {_key(case, k[len(f"{case}/after/"):]): v for k, v in golden.items() if k.startswith(f"{case}/after/")}
    for k, v in after.items():
        np.testing.assert_allclose(own[k].detach().numpy(), v, rtol=1e-6, atol=1e-6, err_msg=k)
    if f"{case}/rl_context" in golden:
        stored = algorithm.rl_buffer.context[: len(algorithm.rl_buffer)]
        np.testing.assert_allclose(stored, golden[f"{case}/rl_context"], rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("case", list(CASES))
def test_a_short_run_equals_the_golden_runs(case):
    rows = json.loads((GOLDEN / "runs.json").read_text())[case]
    model = Trainer(Config.from_dict({**CASES[case], **SMALL, **RUN}))
    got = [{k: v for k, v in r.items() if k != "wall_s"} for r in model.learn(progress=False)]
    assert [r["step"] for r in got] == [r["step"] for r in rows]
    for mine, theirs in zip(got, rows, strict=True):
        for k, v in theirs.items():
            assert mine[k] == pytest.approx(v, rel=1e-6, abs=1e-6) if v is not None else mine[k] is None, k


def test_the_paper_preset_resolves_as_before():
    before = json.loads((GOLDEN / "paper_preset.json").read_text())
    now = Config.from_dict({"preset": "paper"}).saved_dict()
    renamed = {"critic_layer_norm": {"false": "none"}}
    added = {"rnn_hidden"}  # rsac's alone: it cannot change what the paper's LC-SAC runs
    for key, value in now.items():
        if key in added and key not in before:
            continue
        old = before[key]
        assert (renamed[key].get(old, old) if key in renamed else old) == value, key
    for key in set(before) - set(now):
        assert key in FIXED, f"{key} was dropped without saying what it is fixed to"
        if FIXED[key] is not None:
            assert before[key] == FIXED[key], key
    # the golden configs ran with every dropped field at its fixed value (or, for the paper's, a moot one)
    for case, saved in yaml.safe_load((GOLDEN / "configs.yaml").read_text()).items():
        for key, value in FIXED.items():
            if value is not None and key in saved and key != "sac_update":
                assert saved[key] == value, (case, key)
