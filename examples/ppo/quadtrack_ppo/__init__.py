"""quadtrack's learned baseline: a PPO policy, flown with numpy (``controller.kind: ppo``)."""

from .controller import PPOController, PPOParams
from .policy import Policy, features

__all__ = ["PPOController", "PPOParams", "Policy", "features"]
