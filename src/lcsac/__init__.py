"""lcsac: Latent-Context Soft Actor-Critic (LC-SAC) and SAC on one code path.

    from lcsac import LCSAC, Config
    model = LCSAC(Config(algo="lcsac", env="lcsac/PointGoal-v0", steps=20_000))
    model.learn(out="runs/pointgoal")
    print(model.evaluate())
"""

from lcsac import envs  # registers lcsac/PointGoal-v0 with Gymnasium
from lcsac.config import Config, ConfigError
from lcsac.training.trainer import LCSAC

__version__ = "0.1.0"
__all__ = ["LCSAC", "Config", "ConfigError", "envs", "__version__"]
