import os

import pytest
import torch

from lcsac import Config

# Two threads on the 2-core CI machine; LCSAC_TEST_THREADS=1 when other trainings share the cores.
THREADS = int(os.environ.get("LCSAC_TEST_THREADS", "2"))
torch.set_num_threads(THREADS)

TINY = dict(hidden_sizes=[32, 32], encoder_hidden=16, batch_size=32, context_batch_size=16,
            buffer_size=5000, update_start=200, rl_update_every=50, context_update_every=200,
            eval_every=500, eval_episodes=3, log_every=100, threads=THREADS, context_warmup_updates=20)


@pytest.fixture
def tiny():
    """A Config small enough for the test suite, with any field overridden."""
    return lambda **fields: Config(**{**TINY, **fields})
