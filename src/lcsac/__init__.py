"""lcsac: Latent-Context Soft Actor-Critic (LC-SAC), SAC and recurrent SAC behind one trainer.

    from lcsac import LCSAC
    model = LCSAC(env="lcsac/PointGoal-v0", steps=20_000)
    model.learn(out="runs/pointgoal")
    print(model.evaluate())
"""

from lcsac import algorithms, envs  # noqa: F401  (the algorithms and environments register themselves)
from lcsac.config import Config, ConfigError
from lcsac.training.models import LCSAC, RSAC, SAC
from lcsac.training.trainer import Trainer

__version__ = "0.1.0"
__all__ = ["LCSAC", "RSAC", "SAC", "Trainer", "Config", "ConfigError", "envs", "__version__"]
