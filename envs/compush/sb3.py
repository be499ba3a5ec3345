"""The public name of the SB3 adapter (``compush.sb3``); it lives in :mod:`compush.integrations.sb3`.

Importing it imports stable-baselines3."""

from __future__ import annotations

from compush.integrations.sb3 import ComPushVecEnv

__all__ = ["ComPushVecEnv"]
