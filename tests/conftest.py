import os

import pytest
import torch

from lcsac import Config

# Two threads on the 2-core CI machine; LCSAC_TEST_THREADS=1 when other trainings share the cores.
THREADS = int(os.environ.get("LCSAC_TEST_THREADS", "2"))
torch.set_num_threads(THREADS)

TINY = dict(hidden_sizes=[32, 32], encoder_hidden=16, batch_size=32,
            buffer_size=5000, update_start=200, rl_update_every=50, context_update_every=200,
            eval_every=500, eval_episodes=3, threads=THREADS, context_warmup_updates=20)


@pytest.fixture
def tiny():
    """A Config small enough for the test suite, with any field overridden."""
    return lambda **fields: Config(**{**TINY, **fields})


class RefSAC:
    """SAC's networks, their optimisers and `losses.update` as the unit tests drive them (one object)."""

    def __init__(self, obs_dim, act_dim, context_dim, low, high, *, hidden_sizes, lr, gamma, tau, alpha,
                 autotune_alpha, critic_layer_norm="none"):
        from lcsac.algorithms.losses import Optimizers
        from lcsac.algorithms.networks import SACNetworks

        if isinstance(critic_layer_norm, bool):
            critic_layer_norm = "all" if critic_layer_norm else "none"
        self.nets = SACNetworks(obs_dim, act_dim, context_dim, low, high, hidden_sizes=hidden_sizes, gamma=gamma,
                                tau=tau, alpha=alpha, autotune_alpha=autotune_alpha,
                                critic_layer_norm=critic_layer_norm)
        self.optimizers = Optimizers.adam(self.nets, lr)

    def __getattr__(self, name):
        if name == "nets":  # during deepcopy, before __init__'s attributes exist
            raise AttributeError(name)
        return getattr(self.nets, name)

    q_optimizer = property(lambda self: self.optimizers.q, lambda self, v: setattr(self.optimizers, "q", v))
    pi_optimizer = property(lambda self: self.optimizers.pi, lambda self, v: setattr(self.optimizers, "pi", v))
    alpha_optimizer = property(lambda self: self.optimizers.alpha,
                               lambda self, v: setattr(self.optimizers, "alpha", v))

    def td_target(self, rew, next_obs, next_context, terminated):
        from lcsac.algorithms import losses

        b = losses.Batch(None, next_obs, None, rew, next_context, next_obs, terminated)
        return losses.td_target(self.nets, b, next_context, next_context)

    def update(self, b):
        from lcsac.algorithms import losses

        return losses.update(self.nets, self.optimizers, b, losses.StoredContexts(b),
                             list(self.nets.actor.parameters()))

    def fused(self):
        from lcsac.algorithms.fused import FusedUpdate

        return FusedUpdate(self.nets, self.optimizers)
