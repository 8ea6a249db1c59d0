import dataclasses
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lcsac.config import Config, ConfigError, check_annotations
from lcsac.config.help import SECTIONS, describe_fields, sections


def test_sac_defaults_are_the_papers_and_the_preset_gives_the_rest():
    c = Config()
    assert (c.lr, c.gamma, c.tau, c.alpha, c.batch_size, c.buffer_size) == (3e-4, 0.99, 0.005, 0.2, 128, 10**6)
    assert (c.update_start, c.rl_update_every, c.context_update_every) == (2000, 50, 5000)
    assert (c.context_dim, c.window, c.hidden_sizes) == (5, 20, [256, 256])
    assert c.context_type == "deterministic"
    assert (c.beta_critic, c.beta_kl, c.eval_every, c.eval_episodes) == (0, 0, 10_000, 10)
    p = Config.from_dict({"preset": "paper"})
    assert (p.encoder_hidden, p.encoder_objective, p.encoder_lr, p.context_updates_per_step) == (
        128, "infonce", 3e-4, 1.0)


def test_values_are_coerced_as_users_expect():
    c = Config.from_dict({"buffer_size": 1e5, "lr": "1e-3", "hidden_sizes": 64})
    assert c.buffer_size == 100_000 and isinstance(c.buffer_size, int)
    assert c.lr == 1e-3 and c.hidden_sizes == [64]
    assert Config.parse_assignment("hidden_sizes=[64, 32]") == ("hidden_sizes", [64, 32])


def test_critic_layer_norm_auto_is_on_only_where_a_context_is_learned():
    # rsac learns its context too (its LSTM's output) and has LC-SAC's critic, LayerNorm and all
    assert [Config.from_dict({"algo": a, "critic_layer_norm": "auto"}).critic_norm
            for a in ("lcsac", "sac", "rsac")] == ["first", "none", "first"]
    assert [Config.from_dict({"algo": "sac", "critic_layer_norm": v}).critic_norm
            for v in ("first", "none")] == ["first", "none"]
    assert [Config.from_dict({"algo": a}).squash for a in ("lcsac", "sac", "rsac")] == ["tanh", "tanh", "none"]
    saved = Config.from_dict({"algo": "lcsac"}).saved_dict()  # a run saves auto as it resolved
    assert (saved["critic_layer_norm"], saved["context_squash"]) == ("first", "tanh")
    with pytest.raises(ConfigError, match="critic_layer_norm"):
        Config.from_dict({"critic_layer_norm": "yes"})


@pytest.mark.parametrize("values, key", [
    ({"batch_size": True}, "batch_size"), ({"tau": 0}, "tau"), ({"gamma": 0}, "gamma"),
    ({"batch_size": 1}, "batch_size"), ({"buffer_size": 10}, "buffer_size"), ({"algo": "ppo"}, "algo"),
    ({"history_length": 2, "algo": "lcsac"}, "history_length"),
    ({"hidden_sizes": [0]}, "hidden_sizes"), ({"device": "gpu"}, "device"), ({"lr": math.nan}, "lr"),
    ({"beta_kl": 0.2}, "beta_kl"),  # needs a probabilistic context
    ({"autotune_alpha": True, "alpha": 0}, "alpha"),
])
def test_invalid_values_name_the_field(values, key):
    with pytest.raises(ConfigError, match=key):
        Config.from_dict(values)


def test_all_errors_are_reported_together():
    with pytest.raises(ConfigError) as e:
        Config.from_dict({"lr": 0, "window": 0})
    assert "lr=" in str(e.value) and "window=" in str(e.value)


valid_configs = st.fixed_dictionaries({"encoder_objective": st.just("infonce")}, optional={
    "lr": st.floats(1e-6, 1.0), "gamma": st.floats(0.01, 1.0), "tau": st.floats(1e-4, 1.0),
    "window": st.integers(1, 200), "context_dim": st.integers(1, 32),
    "context_type": st.sampled_from(["deterministic", "probabilistic"]),
    "algo": st.sampled_from(["lcsac", "sac", "rsac"]), "refresh_contexts": st.booleans(),
    "hidden_sizes": st.lists(st.integers(1, 512), min_size=1, max_size=4),
    "context_updates_per_step": st.floats(0.01, 4.0), "context_warmup_updates": st.integers(0, 5000),
})


@settings(max_examples=60, deadline=None)
@given(valid_configs)
def test_valid_configs_round_trip_through_yaml(tmp_path_factory, values):
    config = Config.from_dict(values)
    path = tmp_path_factory.mktemp("cfg") / "config.yaml"
    config.to_yaml(path)
    # a run's config.yaml holds auto resolved; read back as saved it is the same run
    saved = config.saved_dict()
    assert Config.from_yaml(path) == config.replace(critic_layer_norm=saved["critic_layer_norm"],
                                                                 context_squash=saved["context_squash"])


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["lr", "gamma", "tau", "window", "batch_size", "eval_every"]),
       st.one_of(st.floats(-10, 0), st.just("x"), st.none(), st.just([1])))
def test_invalid_values_are_rejected_with_the_field_name(key, value):
    with pytest.raises(ConfigError, match=key):
        Config.from_dict({key: value})


def test_a_field_annotation_without_a_validator_fails_at_definition():
    @dataclasses.dataclass
    class Extended:
        steps: int = 1
        weights: dict = dataclasses.field(default_factory=dict)

    with pytest.raises(TypeError, match="weights: dict"):
        check_annotations(Extended)
    check_annotations(Config)  # every field of Config has one


def test_help_groups_every_field_once_under_its_section():
    grouped = sections()
    assert list(grouped) == [title for title, _ in SECTIONS]
    names = [f.name for group in grouped.values() for f in group]
    assert names == [f.name for f in dataclasses.fields(Config)]  # each field once, in order
    assert {f.name for f in grouped["schedule (Algorithm 1)"]} == {
        "update_start", "rl_update_every", "context_warmup_updates",
        "context_update_every", "context_updates_per_step"}
    text = describe_fields()
    positions = [text.index(f"\n {title}:") for title, _ in SECTIONS]
    assert positions == sorted(positions)
    assert positions[1] < text.index("  batch_size = ") < positions[2]


def test_the_config_has_at_most_40_fields():
    assert len(dataclasses.fields(Config)) <= 40
