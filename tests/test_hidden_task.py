"""Seeing the hidden task: info["hidden_task"], the reveal=true oracle, the raw-history baseline, the probe,
the reward-decoding objective and refreshed contexts."""

import numpy as np
import pytest
import torch

from lcsac import envs
from lcsac.config import PAPER, Config
from lcsac.config.help import DEPARTURES, paper_differences
from lcsac.context.history import RawHistory
from lcsac.context.probe import probe_r2, quadratic_features
from lcsac.context.reward_decoder import RewardDecoder


def test_probe_is_near_one_for_a_linear_code_of_the_task_and_near_zero_for_noise():
    rng = np.random.default_rng(0)
    episodes = np.repeat(np.arange(20), 30)
    tasks = rng.uniform(-1, 1, size=(20, 2))[episodes]
    mix = rng.normal(size=(2, 5))
    coded = tasks @ mix + 0.01 * rng.normal(size=(len(tasks), 5))
    assert probe_r2(coded, tasks, episodes) > 0.98
    assert probe_r2(rng.normal(size=(len(tasks), 5)), tasks, episodes) <= 0.1
    # a task encoded nonlinearly (squared) still counts, through the second-order terms
    latent = rng.uniform(-1, 1, size=(20, 2))[episodes]
    assert probe_r2(latent @ mix, latent**2, episodes) > 0.9  # task = a quadratic function of the context
    assert probe_r2(coded[:, :0], tasks, episodes) is None  # no context
    assert probe_r2(coded[:30], tasks[:30], episodes[:30]) is None  # one episode


def test_quadratic_features_by_hand():
    assert quadratic_features(np.array([[2.0, 3.0]])).tolist() == [[2.0, 3.0, 4.0, 6.0, 9.0]]


def test_probe_ridge_is_the_ridge_with_an_unshrunk_intercept_whether_features_or_samples_are_more():
    """`ridge` on centred data, its mean as intercept, equals the textbook fit on [a, 1] with the intercept
    unpenalised; and a hand case: one feature, a = [-1, 1], y = [-2, 2], λ = RIDGE·2: w = 4 / (2 + λ)."""
    from lcsac.context.probe import RIDGE, ridge

    rng = np.random.default_rng(1)
    for n, p in [(40, 6), (12, 50)]:  # the primal and the dual branch
        a, y = rng.normal(size=(n, p)), rng.normal(size=(n, 2))
        a -= a.mean(0)
        full = np.concatenate([a, np.ones((n, 1))], axis=1)
        penalty = RIDGE * n * np.eye(p + 1)
        penalty[-1, -1] = 0.0
        textbook = np.linalg.solve(full.T @ full + penalty, full.T @ y)
        w = ridge(a, y - y.mean(0))
        np.testing.assert_allclose(w, textbook[:-1], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(y.mean(0), textbook[-1], rtol=1e-9, atol=1e-12)
    w = ridge(np.array([[-1.0], [1.0]]), np.array([[-2.0], [2.0]]))
    assert w[0, 0] == pytest.approx(4.0 / (2.0 + RIDGE * 2))
    w = ridge(np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]), np.array([[-2.0], [2.0]]))  # p > n: the dual
    assert w[:, 0] == pytest.approx([4.0 / (2.0 + RIDGE * 2), 0.0, 0.0])


def hidden_task_cases():
    yield "lcsac/PointGoal-v0", 2
    yield "lcsac/PointDynamics-v0?every=5", 3
    yield "nonstationary/Hopper-v5?params=mass,gravity&every=5", 2
    yield "metarl/cheetah-vel-v5", 1
    yield "metarl/cheetah-dir-v5", 1


@pytest.mark.parametrize("env_id, dim", list(hidden_task_cases()))
def test_reveal_appends_the_hidden_task_to_the_plain_observation(env_id, dim):
    plain, revealed = envs.make(env_id), envs.make(env_id + ("&" if "?" in env_id else "?") + "reveal=true")
    assert revealed.observation_space.shape[0] == plain.observation_space.shape[0] + dim
    obs_p, info_p = plain.reset(seed=3)
    obs_r, info_r = revealed.reset(seed=3)
    assert np.allclose(obs_r, np.concatenate([obs_p, info_p["hidden_task"]]))
    rng = np.random.default_rng(0)
    for _ in range(12):  # through a mid-episode redraw for every=5
        act = rng.uniform(-1, 1, size=plain.action_space.shape).astype(np.float32)
        obs_p, _, _, _, info_p = plain.step(act)
        obs_r, _, _, _, info_r = revealed.step(act)
        assert len(info_p["hidden_task"]) == dim
        assert np.allclose(obs_r, np.concatenate([obs_p, info_p["hidden_task"]]), atol=1e-5)


def test_hidden_task_is_what_the_env_hides():
    env = envs.make("lcsac/PointGoal-v0")
    _, info = env.reset(seed=0)
    assert np.allclose(info["hidden_task"], env.unwrapped.goals[info["goal"]])
    ns = envs.make("nonstationary/Hopper-v5?params=mass")
    _, info = ns.reset(seed=0)
    assert np.isclose(info["hidden_task"][0], np.log(info["dynamics"]["mass"]))


def test_metaworld_reveal_fills_the_goal_slots():
    plain, revealed = envs.make("metaworld/reach-v3-3"), envs.make("metaworld/reach-v3-3?reveal=true")
    obs_p, info_p = plain.reset(seed=1)
    obs_r, info_r = revealed.reset(seed=1)
    assert not obs_p[-3:].any() and np.allclose(obs_r[-3:], info_r["hidden_task"])
    assert np.allclose(info_p["hidden_task"], info_r["hidden_task"]) and np.allclose(obs_p[:-3], obs_r[:-3])


def test_reveal_is_refused_where_nothing_is_hidden():
    with pytest.raises(envs.EnvError, match="reveal"):
        envs.make("mujoco/Hopper-v5?reveal=true")


def test_raw_history_holds_exactly_the_k_transitions_before_t():
    env, history = envs.make("lcsac/PointGoal-v0"), RawHistory(2, 2, 3)
    obs, _ = env.reset(seed=0)
    context = history.reset()
    assert context.shape == (3 * 5,) and not context.any()  # zeros before the start
    seen = []
    for t in range(6):
        a = np.array([0.5, -0.2 * t], np.float32)
        next_obs, r, *_ = env.step(a)
        seen.append(np.concatenate([obs, a, [r]]))
        context, obs = history.push(obs, a, r), next_obs
        expected = ([np.zeros(5)] * 3 + seen)[-3:]  # oldest first
        assert np.allclose(context, np.concatenate(expected), atol=1e-6), t
    assert not history.reset().any()  # a new episode starts empty


def test_history_length_reaches_the_agent(tiny):
    from lcsac.training.trainer import Trainer

    model = Trainer(tiny(algo="sac", history_length=2, steps=10))
    assert model.algorithm.obs_dim == 2 and model.algorithm.context_dim == 2 * 5
    assert model.algorithm.actor.trunk[0].in_features == 2 + 2 * 5


def test_reward_decoder_loss_by_hand():
    decoder = RewardDecoder(context_dim=1, obs_dim=1, act_dim=1, hidden=2)
    with torch.no_grad():  # D(c, s, a) = relu(c + s + a) - relu(-(c + s + a)) = c + s + a
        decoder.net[0].weight.copy_(torch.tensor([[1.0, 1.0, 1.0], [-1.0, -1.0, -1.0]]))
        decoder.net[0].bias.zero_()
        decoder.net[2].weight.copy_(torch.eye(2))
        decoder.net[2].bias.zero_()
        decoder.net[4].weight.copy_(torch.tensor([[1.0, -1.0]]))
        decoder.net[4].bias.zero_()
    context = torch.tensor([[1.0], [0.0]], requires_grad=True)
    # (s, a, r): predictions 1+1+0=2 vs r=1 (err 1), 1+0+2=3 vs r=0 (err 3, masked), 0+1+1=2 vs r=-1 (err 3)
    seq = torch.tensor([[[1.0, 0.0, 1.0], [0.0, 2.0, 0.0]], [[1.0, 1.0, -1.0], [0.0, 0.0, 0.0]]])
    valid = torch.tensor([[True, False], [True, False]])
    loss, mae = decoder(context, seq, valid)
    assert loss.item() == pytest.approx((1 + 9) / 2) and mae.item() == pytest.approx(2.0)
    loss.backward()
    assert context.grad.abs().sum() > 0


def test_reward_objective_trains_the_encoder_and_its_gradient_reaches_it():
    from tests.test_encoder_learning import predictable_agent

    agent = predictable_agent(encoder_objective="reward")
    before = {k: v.clone() for k, v in agent.encoder.state_dict().items()}
    losses = [agent.update_encoder()["loss_reward"].item() for _ in range(60)]
    for name, value in agent.encoder.state_dict().items():
        assert not torch.equal(value, before[name]), f"encoder weight {name} did not move"
    assert np.mean(losses[-5:]) < 0.5 * np.mean(losses[:5])


def test_refreshed_contexts_are_those_of_the_current_encoder(tiny):
    from lcsac.context.refresh import refresh_contexts, window_contexts
    from lcsac.training.trainer import Trainer

    model = Trainer(tiny(steps=700, buffer_size=500, context_update_every=100, refresh_contexts=True))
    model.learn()  # the ring has wrapped: some steps' predecessors have left the FIFO
    agent = model.algorithm
    with torch.no_grad():
        for p in agent.encoder.parameters():
            p.add_(0.1 * torch.randn_like(p))
    refresh_contexts(agent.encoder, agent.rl_buffer, agent.context_buffer, agent.config.window, agent.device,
                     chunk=64)
    slots = np.arange(len(agent.rl_buffer))
    c, c_next = window_contexts(agent.encoder, agent.context_buffer, slots, agent.config.window, agent.device)
    assert np.allclose(c.numpy(), agent.rl_buffer.context[slots], atol=1e-6)
    assert np.allclose(c_next.numpy(), agent.rl_buffer.next_context[slots], atol=1e-6)


def test_preset_paper_is_spec_section_1():
    c = Config.from_dict({"preset": "paper"})
    spec = dict(context_dim=5, window=20, encoder_hidden=128, hidden_sizes=[256, 256], lr=3e-4, encoder_lr=3e-4,
                gamma=0.99, tau=0.005, alpha=0.2, autotune_alpha=False, batch_size=128,
                buffer_size=10**6, update_start=2000, rl_update_every=50,
                context_update_every=5000, context_updates_per_step=1.0, context_type="deterministic",
                context_squash="none", encoder_objective="infonce", beta_critic=0.0, beta_kl=0.0,
                refresh_contexts=False, history_length=0, eval_every=10_000,
                context_warmup_updates=0, critic_layer_norm="none", bootstrap_context="next",
                eval_episodes=10)
    assert {k: getattr(c, k) for k in spec} == spec
    assert Config.from_dict({"preset": "paper", "window": 7}).window == 7  # explicit fields still win
    back = Config.from_dict({"preset": "lcsac"}, base=c)
    assert {k: getattr(back, k) for k in PAPER} == {k: getattr(Config(), k) for k in PAPER}


def test_defaults_differ_from_the_paper_only_where_a_reason_is_recorded():
    assert set(paper_differences()) == set(DEPARTURES)


def test_warmup_burst_runs_once_at_update_start_before_any_sac_update(tiny):
    from lcsac.training.trainer import Trainer

    model = Trainer(tiny(steps=450, update_start=200, context_warmup_updates=7, context_update_every=10**6,
                       refresh_contexts=True))
    agent, calls = model.algorithm, []
    update_encoder, batches = agent.update_encoder, agent.batches
    agent.update_encoder = lambda: calls.append(("encoder", model.step)) or update_encoder()
    agent.batches = lambda n: calls.append(("sac", model.step)) or batches(n)
    model.learn()
    assert calls[:7] == [("encoder", 200)] * 7 and calls[7] == ("sac", 200)
    assert [c for c in calls if c[0] == "encoder"] == [("encoder", 200)] * 7  # and never again


@pytest.mark.slow
def test_a_short_run_with_the_defaults_carries_the_goal_far_better_than_a_frozen_encoder():
    """10,000 steps of the defaults, networks included, against the same with the encoder never trained
    (PointGoal): the trained context carries the goal far better, and the return follows. (At 5000 steps the
    two probes can still be level: a random LSTM's features say something about the goal.)"""
    from lcsac.training.trainer import Trainer
    from tests.conftest import THREADS

    cfg = Config(steps=10_000, eval_every=10_000, eval_episodes=60, threads=THREADS)
    trained = Trainer(cfg).learn()[-1]
    frozen_model = Trainer(cfg)
    frozen_model.algorithm.update_encoder = lambda: {}  # the encoder never trained: its random weights act
    frozen_model.algorithm.encoder_burst = lambda n: []
    frozen = frozen_model.learn()[-1]
    assert trained["probe_r2"] > frozen["probe_r2"] + 0.25, (trained, frozen)
    assert trained["return_mean"] > frozen["return_mean"] + 5.0, (trained, frozen)


def test_context_spread_tells_a_dead_encoder_from_a_live_one():
    from lcsac.context.probe import context_spread

    dead = np.tile([1.0, -1.0, 0.5], (6, 1))  # every context the same, two entries saturated
    assert context_spread(dead) == {"context_std": 0.0, "saturated": round(2 / 3, 4)}
    live = np.array([[0.3, 0.1], [-0.3, -0.1], [0.3, 0.995]])  # stds 0.2828 and 0.4761
    assert context_spread(live) == {"context_std": 0.3795, "saturated": round(1 / 6, 4)}
    assert context_spread(live, squashed=False) == {"context_std": 0.3795}


def test_probe_split_puts_each_repeated_task_in_both_halves():
    from lcsac.context.probe import _fitting_episodes

    # episodes 0..5 with tasks A A B B C C: alternating by order would fit 0, 2, 4 and score 1, 3, 5 (fine),
    # but tasks A B B A C C would fit A, B, C and score B, A, C only by luck; stratified it always does
    tasks = np.array([[0.0], [1.0], [1.0], [0.0], [2.0], [2.0], [3.0], [4.0]])
    episodes = np.arange(8)
    fit = _fitting_episodes(episodes, tasks)
    assert sorted(fit) == [0, 1, 4, 6]  # one of each repeated task, then every other task seen once
