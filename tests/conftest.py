import pytest
import torch

from lcsac import Config

torch.set_num_threads(2)

TINY = dict(hidden_sizes=[32, 32], encoder_hidden=16, batch_size=32, context_batch_size=16,
            buffer_size=5000, update_start=200, rl_update_every=50, context_update_every=200,
            eval_every=500, eval_episodes=3, log_every=100, threads=2)


@pytest.fixture
def tiny():
    """A Config small enough for the test suite, with any field overridden."""
    return lambda **fields: Config(**{**TINY, **fields})
