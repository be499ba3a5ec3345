"""The floor of the leaderboard: an agent that pushes at a uniformly random heading every step."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["RandomAgent"]


class RandomAgent:
    """A uniformly random heading every step.

    It never holds a heading, so phases run to their time limit and the lines are random.

    Args:
        seed: seed of its own generator (the agent's randomness is separate from the env's).
    """

    def __init__(self, seed: int = 0) -> None:
        self._rng = np.random.default_rng(seed)

    @property
    def bounds(self) -> tuple[float, float] | None:
        """No bounds to draw."""
        return None

    def predict(
        self,
        observation: npt.NDArray[Any],
        state: Any = None,
        episode_start: npt.NDArray[Any] | None = None,
        deterministic: bool = True,
    ) -> tuple[npt.NDArray[np.float32], Any]:
        """A random action per observation row."""
        obs = np.asarray(observation)
        n = 1 if obs.ndim == 1 else obs.shape[0]
        actions = self._rng.uniform(-1.0, 1.0, size=(n, 1)).astype(np.float32)
        return (actions[0] if obs.ndim == 1 else actions), state
