"""The Gymnasium environments: the single env, the native vector env, their rendering and registration."""

from __future__ import annotations

from compush.env.single import ComPushEnv, ResetNeeded
from compush.env.vector import ComPushVectorEnv

__all__ = ["ComPushEnv", "ComPushVectorEnv", "ResetNeeded"]
