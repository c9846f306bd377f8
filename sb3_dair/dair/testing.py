"""Where :class:`FakeEntityGoalEnv` used to live; every algorithm shares it now (:mod:`sb3_dair.common.testing`)."""

from sb3_dair.common.testing import FakeEntityGoalEnv

__all__ = ["FakeEntityGoalEnv"]
