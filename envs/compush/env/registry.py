"""The registered environment ids and the scenario each runs; their registration with Gymnasium."""

from __future__ import annotations

import gymnasium

from compush.sim.scenario import ENV_IDS

__all__ = ["ENV_IDS", "register_envs"]


def register_envs() -> None:
    """Registers :data:`ENV_IDS` with Gymnasium (``import compush`` calls it). Guarded: a
    re-import (importlib.reload, a second import path) must not re-register."""
    for env_id, scenario in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point="compush.env.single:ComPushEnv",
                vector_entry_point="compush.env.vector:ComPushVectorEnv",
                kwargs={"scenario": scenario},
            )
