"""The algorithms, each one class behind `base.Algorithm`, found by name (`Config.algo`) in one registry."""

from lcsac.algorithms import lcsac, rsac, sac  # noqa: F401  (each registers itself)
from lcsac.algorithms.base import Algorithm, build, register

__all__ = ["Algorithm", "build", "register"]
