"""bimanual_gym: two-robot goal-conditioned MuJoCo manipulation tasks from the DAIR paper (ICLR 2022)."""

from bimanual_gym.layout import OBSERVATION_KEYS, EntityLayout

__all__ = ["OBSERVATION_KEYS", "EntityLayout"]
