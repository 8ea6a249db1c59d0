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
    assert (c.context_type, c.context_mode, c.positive, c.anchors, c.horizon) == (
        "deterministic", "window", "sar", "last", 1)
    assert (c.beta_critic, c.beta_kl, c.freeze_encoder, c.eval_every, c.eval_episodes) == (0, 0, False, 10_000, 10)
    p = Config.from_dict({"preset": "paper"})
    assert (p.encoder_hidden, p.encoder_objective, p.encoder_lr, p.context_updates_per_step) == (
        128, "infonce", 3e-4, 1.0)


def test_values_are_coerced_as_users_expect():
    c = Config.from_dict({"buffer_size": 1e5, "lr": "1e-3", "hidden_sizes": 64})
    assert c.buffer_size == 100_000 and isinstance(c.buffer_size, int)
    assert c.lr == 1e-3 and c.hidden_sizes == [64]
    assert Config.parse_assignment("hidden_sizes=[64, 32]") == ("hidden_sizes", [64, 32])


def test_critic_layer_norm_auto_is_on_only_where_a_context_is_learned():
    assert [Config.from_dict({"algo": a, "critic_layer_norm": "auto"}).critic_norm
            for a in ("lcsac", "sac", "rsac")] == ["first", "none", "none"]
    assert [Config.from_dict({"algo": "sac", "critic_layer_norm": v}).critic_norm
            for v in ("true", "false", "first", "last")] == ["all", "none", "first", "last"]
    # a YAML boolean, from --set or from a config.yaml saved when the field was a bool, means the same
    assert Config.from_dict({"algo": "sac", "critic_layer_norm": True}).critic_layer_norm == "true"
    assert Config.from_dict({"critic_layer_norm": False}, saved=True).critic_norm == "none"
    assert Config.parse_assignment("critic_layer_norm=true") == ("critic_layer_norm", True)
    with pytest.raises(ConfigError, match="critic_layer_norm"):
        Config.from_dict({"critic_layer_norm": "yes"})


def test_a_run_resumes_where_auto_resolves_as_it_ran_and_is_stopped_where_not():
    from lcsac.training.trainer import config_changes

    def changes(algo, saved):
        full = {**Config.from_dict({"algo": algo}).to_dict(), "critic_layer_norm": saved}  # as config.yaml holds it
        return config_changes(Config.from_dict(full, saved=True),
                              Config.from_dict({"algo": algo, "critic_layer_norm": "auto"}))
    assert changes("sac", "false") == {}  # auto is off for SAC: the same run
    assert changes("lcsac", "false") == {"critic_layer_norm": ("false", "auto")}
    assert changes("lcsac", "first") == {}
    assert changes("lcsac", "true") == {"critic_layer_norm": ("true", "auto")}
    # saved unresolved (before runs saved it resolved) auto meant every layer for LC-SAC: not today's auto
    assert changes("lcsac", "auto") == {"critic_layer_norm": ("true", "auto")}
    # a config saved before the field existed ran without it (LEGACY)
    assert Config.from_dict({"algo": "lcsac"}, saved=True).critic_norm == "none"


def test_context_squash_auto_is_tanh_but_none_for_rsac_and_old_rsac_runs_keep_their_tanh():
    from lcsac.training.trainer import config_changes

    assert [Config.from_dict({"algo": a}).squash for a in ("lcsac", "sac", "rsac")] == ["tanh", "tanh", "none"]
    assert Config.from_dict({"algo": "rsac", "context_squash": "tanh"}).squash == "tanh"  # explicit wins
    assert Config.from_dict({"algo": "rsac"}).saved_dict()["context_squash"] == "none"  # saved resolved
    assert Config.from_dict({"preset": "paper"}).squash == "none"
    # an rsac run saved with the tanh head (before auto) resumes only where tanh is asked for
    old_rsac = Config.from_dict({**Config.from_dict({"algo": "rsac"}).saved_dict(), "context_squash": "tanh"},
                                saved=True)
    assert config_changes(old_rsac, Config.from_dict({"algo": "rsac"})) == {"context_squash": ("tanh", "auto")}
    assert config_changes(old_rsac, Config.from_dict({"algo": "rsac", "context_squash": "tanh"})) == {}
    # an LC-SAC or SAC run saved with tanh is today's auto
    for algo in ("lcsac", "sac"):
        saved = Config.from_dict({**Config.from_dict({"algo": algo}).saved_dict(), "context_squash": "tanh"},
                                saved=True)
        assert config_changes(saved, Config.from_dict({"algo": algo})) == {}


def test_the_td_targets_context_is_read_by_lcsac_alone():
    from lcsac.training.trainer import config_changes

    for algo, change in (("lcsac", {"bootstrap_context": ("current", "start")}), ("sac", {}), ("rsac", {})):
        saved = Config.from_dict({**Config.from_dict({"algo": algo}).saved_dict(), "bootstrap_context": "current"},
                                 saved=True)
        assert config_changes(saved, Config.from_dict({"algo": algo})) == change


def test_the_td_target_takes_c_at_an_episodes_first_step_and_old_runs_keep_taking_c_prime():
    assert Config().bootstrap_context == "start" and Config.from_dict({"preset": "paper"}).bootstrap_context == "next"
    before = {k: v for k, v in Config().saved_dict().items() if k != "bootstrap_context"}  # saved before the field
    assert Config.from_dict(before, saved=True).bootstrap_context == "next"


def test_the_hinge_is_on_where_lcsac_has_the_tanh_and_old_runs_keep_running_without_it():
    from lcsac.training.trainer import config_changes

    weight = {a: Config.from_dict({"algo": a}).presquash_weight for a in ("lcsac", "sac", "rsac")}
    assert weight == {"lcsac": 1.0, "sac": 0.0, "rsac": 0.0}  # rsac's auto squash is none: no tanh input
    assert Config.from_dict({"context_squash": "none"}).presquash_weight == 0.0
    assert Config.from_dict({"preset": "paper"}).presquash_weight == 0.0
    assert Config.from_dict({"algo": "rsac", "context_squash": "tanh"}).presquash_weight == 0.0  # LC-SAC's term only
    assert Config.from_dict({"beta_presquash": 0.5}).presquash_weight == 0.5
    assert Config.from_dict({"algo": "rsac"}).saved_dict()["beta_presquash"] == 0.0  # saved as trained
    # a run saved before the field existed ran without the hinge (LEGACY); resuming it with today's default is a change
    old = Config.from_dict({k: v for k, v in Config().saved_dict().items() if k != "beta_presquash"}, saved=True)
    assert old.presquash_weight == 0.0
    assert config_changes(old, Config()) == {"beta_presquash": (0.0, 1.0)}
    # where there is no tanh the weight is nothing either way: not a change
    no_tanh = Config.from_dict({**Config().saved_dict(), "context_squash": "none", "beta_presquash": 0.0}, saved=True)
    assert config_changes(no_tanh, Config.from_dict({"context_squash": "none"})) == {}
    assert config_changes(no_tanh, Config()) == {"context_squash": ("none", "auto"), "beta_presquash": (0.0, 1.0)}


def test_a_run_saves_auto_resolved_and_an_unresolved_saved_auto_keeps_what_it_meant():
    assert Config().critic_layer_norm == "auto" and Config().saved_dict()["critic_layer_norm"] == "first"
    assert Config.from_dict({"critic_layer_norm": "true"}).saved_dict()["critic_layer_norm"] == "true"
    assert Config.from_dict({"algo": "sac"}).saved_dict()["critic_layer_norm"] == "false"
    assert Config.from_dict({"critic_layer_norm": "first"}).saved_dict()["critic_layer_norm"] == "first"
    # before runs saved it resolved, auto meant every layer for LC-SAC and none for the others, whatever it means now
    assert Config.from_dict({"critic_layer_norm": "auto"}, saved=True).critic_norm == "all"
    assert Config.from_dict({"algo": "rsac", "critic_layer_norm": "auto"}, saved=True).critic_norm == "none"
    assert Config.from_dict({"critic_layer_norm": "auto"}).critic_layer_norm == "auto"  # not saved: as given


@pytest.mark.parametrize("values, key", [
    ({"batch_size": True}, "batch_size"), ({"tau": 0}, "tau"), ({"gamma": 0}, "gamma"),
    ({"context_batch_size": 1}, "context_batch_size"), ({"buffer_size": 10}, "buffer_size"),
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
    "window": st.integers(1, 200), "context_dim": st.integers(1, 32), "horizon": st.integers(1, 5),
    "context_type": st.sampled_from(["deterministic", "probabilistic"]),
    "anchors": st.sampled_from(["last", "all"]), "positive": st.sampled_from(["sar", "s"]),
    "hidden_sizes": st.lists(st.integers(1, 512), min_size=1, max_size=4),
    "freeze_encoder": st.booleans(), "rl_updates_per_step": st.floats(0.01, 4.0),
    "decode_horizon": st.integers(0, 50), "context_warmup_updates": st.integers(0, 5000),
})


@settings(max_examples=60, deadline=None)
@given(valid_configs)
def test_valid_configs_round_trip_through_yaml(tmp_path_factory, values):
    config = Config.from_dict(values)
    path = tmp_path_factory.mktemp("cfg") / "config.yaml"
    config.to_yaml(path)
    # a run's config.yaml holds auto resolved; read back as saved it is the same run
    saved = config.saved_dict()
    assert Config.from_yaml(path, saved=True) == config.replace(critic_layer_norm=saved["critic_layer_norm"],
                                                                 context_squash=saved["context_squash"])


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["lr", "gamma", "tau", "window", "batch_size", "horizon", "eval_every"]),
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
        "update_start", "rl_update_every", "rl_updates_per_step", "context_warmup_updates",
        "context_update_every", "context_updates_per_step"}
    text = describe_fields()
    positions = [text.index(f"\n {title}:") for title, _ in SECTIONS]
    assert positions == sorted(positions)
    assert positions[1] < text.index("  batch_size = ") < positions[2]
