"""The public classes, named after what the user picks: the one `Trainer` with its algorithm."""

from lcsac.training.trainer import Trainer


class SAC(Trainer):
    """Soft Actor-Critic: `SAC(env="HalfCheetah-v5", steps=200_000).learn(out="runs/hc")`."""

    algo = "sac"


class LCSAC(Trainer):
    """Latent-Context SAC: `LCSAC(env="lcsac/PointGoal-v0", steps=50_000).learn(out="runs/pg")`."""

    algo = "lcsac"


class RSAC(Trainer):
    """Recurrent SAC (Ni et al., 2022): `RSAC(env="lcsac/PointGoal-v0").learn()`."""

    algo = "rsac"
