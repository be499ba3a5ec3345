"""What an agent is: the policy protocol the benchmark scores, and the row-state base of the scripted searchers.

Every agent acts on observations only, like any RL agent, and implements stable-baselines3's
``predict(observation, state=None, episode_start=None, deterministic=True) -> (action, state)``
for one observation ``(8,)`` or a batch ``(n, 8)``, so SB3's ``evaluate_policy`` and
:mod:`compush.bench.suite` score them exactly like a trained model. A scripted agent's memory
travels in ``state`` (one row per environment, as SB3's recurrent policies do); an agent called
without a state keeps it itself, so plain loops work too.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from compush._core import HEADING_LIMIT

__all__ = ["Agent", "RowStateAgent"]

FloatArray = npt.NDArray[np.float64]

#: Heading [rad] of the action +1: the core's largest heading (``compush.env.single.HEADING_SCALE``).
_HEADING_SCALE: float = HEADING_LIMIT


class Agent(Protocol):
    """What :mod:`compush.bench.suite` and SB3's ``evaluate_policy`` need of a policy."""

    def predict(
        self,
        observation: npt.NDArray[Any],
        state: Any = None,
        episode_start: npt.NDArray[Any] | None = None,
        deterministic: bool = True,
    ) -> tuple[npt.NDArray[np.float32], Any]: ...


class RowStateAgent:
    """What the scripted searchers share: SB3's ``predict`` over one observation or a batch, with
    the memory of environment ``i`` in row ``i`` of ``state`` (kept by the agent when the caller
    passes none) and the heading in force in column ``heading_column``.

    A subclass sets ``state_width`` and ``heading_column``, and implements :meth:`initial_state`
    and :meth:`_act` (one step of one environment: reads its observation, updates its row).
    """

    state_width: int
    heading_column: int

    def __init__(self) -> None:
        self._state: FloatArray | None = None

    def initial_state(self, n: int) -> FloatArray:
        """Fresh memory for ``n`` environments."""
        raise NotImplementedError

    def _act(self, i: int, obs: FloatArray, row: FloatArray) -> None:
        raise NotImplementedError

    def _begin(self, n: int) -> None:
        """Called before a step of ``n`` environments (for per-row bookkeeping)."""

    def predict(
        self,
        observation: npt.NDArray[Any],
        state: Any = None,
        episode_start: npt.NDArray[Any] | None = None,
        deterministic: bool = True,
    ) -> tuple[npt.NDArray[np.float32], FloatArray]:
        """SB3-style: the action(s) for ``observation`` (``(8,)`` or ``(n, 8)``) and the new memory."""
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        batch = obs.reshape(1, -1) if single else obs
        n = batch.shape[0]
        if state is None:
            state = self._state if self._state is not None and self._state.shape[0] == n else None
        mem = self.initial_state(n) if state is None else np.array(state, dtype=np.float64, copy=True)
        if mem.shape != (n, self.state_width):
            raise ValueError(f"state must have shape ({n}, {self.state_width}), got {mem.shape}")
        self._begin(n)
        if episode_start is not None:
            starts = np.asarray(episode_start, dtype=bool).reshape(-1)
            mem[starts] = self.initial_state(int(starts.sum()))
        for i in range(n):
            self._act(i, batch[i], mem[i])
        self._state = mem
        actions = (mem[:, self.heading_column] / _HEADING_SCALE).astype(np.float32).reshape(n, 1)
        return (actions[0] if single else actions), mem
