"""The public name of the RLlib adapter (``compush.rllib``); it lives in :mod:`compush.integrations.rllib`.

Nothing here imports Ray until it is called."""

from __future__ import annotations

from compush.integrations.rllib import RLlibAgent, ppo_config, train_ppo

__all__ = ["RLlibAgent", "ppo_config", "train_ppo"]
