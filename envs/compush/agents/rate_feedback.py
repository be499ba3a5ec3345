"""A reactive searcher with no memory: integral feedback of the push heading on the measured turning rate.

The payload's turning rate ω(φ) at a push heading φ is smooth and crosses zero at the line of
action φ*, with a sign that says on which side of the line φ lies (the binary search's one bit,
Algorithm 1, and the secant searcher's slope, :mod:`compush.agents.secant`). Steering the
heading with the rate, ``dφ/dt = gain · ω``, moves it towards φ* whenever ``gain`` has the
sign that makes the loop stable, and holds it there once the payload stops turning; near the
line the loop is linear, ``ω ≈ ω'(φ*)·(φ − φ*)``, so the heading converges with the time
constant ``1 / |gain · ω'(φ*)|``.

This is the simplest policy that the stop rule accepts under noisy sensing: it reads only the
observation (entries ``rotation_rate``, ``heading`` and ``valid``), keeps no memory (the heading
in force is in the observation), and its noise-driven jitter is the measured rate's noise
low-passed by the loop, so it holds a heading within the tolerance where a policy that re-decides
its heading from the noisy rate alone would not. It is a feed-forward function of the
observation, linear in two of its entries: the kind of policy a learned agent can represent
exactly, and a reference for what one should reach.

The one constant, the gain, was chosen on the training seeds of the sim and lab tracks (the
selection and its sensitivity are in docs/leaderboards.md); the step per decision is capped at
``max_step_deg`` so that one bad sample cannot throw the heading, and an occluded sample
(``valid`` 0) moves nothing.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from compush import _core

__all__ = ["RateFeedbackAgent"]

_RATE = _core.OBS_NAMES.index("rotation_rate")
_HEADING = _core.OBS_NAMES.index("heading")
_VALID = _core.OBS_NAMES.index("valid")


class RateFeedbackAgent:
    """Moves the heading by ``gain · ω · dt_control`` each decision (ω the observed rotation rate).

    Args:
        gain: heading rate per turning rate [(rad/s) / (rad/s)]. Positive turns the heading the
            way the payload turns (both counter-clockwise positive, payload frame), the stable
            sign for a push from the edge: a push on one side of the line turns the payload so
            that following it brings the heading back to the line.
        dt_control: the decision period [s] (``timing.dt_control``).
        max_step_deg: the largest heading change per decision [deg].
    """

    def __init__(self, gain: float = 1.5, dt_control: float = 0.02, max_step_deg: float = 2.0) -> None:
        for name, value in (("gain", gain), ("dt_control", dt_control), ("max_step_deg", max_step_deg)):
            if not np.isfinite(value):
                raise ValueError(f"{name} = {value!r}: must be finite")
        if dt_control <= 0.0:
            raise ValueError(f"dt_control = {dt_control!r}: must be > 0")
        if max_step_deg <= 0.0:
            raise ValueError(f"max_step_deg = {max_step_deg!r}: must be > 0")
        self.gain = float(gain)
        self.dt_control = float(dt_control)
        self.max_step = float(np.radians(max_step_deg))

    @property
    def bounds(self) -> tuple[float, float] | None:
        """No bounds to draw: the agent brackets nothing."""
        return None

    def predict(
        self,
        observation: npt.NDArray[Any],
        state: Any = None,
        episode_start: npt.NDArray[Any] | None = None,
        deterministic: bool = True,
    ) -> tuple[npt.NDArray[np.float32], Any]:
        """The action(s) for ``observation`` (``(8,)`` or ``(n, 8)``); ``state`` passes through."""
        obs = np.asarray(observation, dtype=np.float64)
        batch = obs.reshape(1, -1) if obs.ndim == 1 else obs
        step = np.clip(self.gain * batch[:, _RATE] * self.dt_control, -self.max_step, self.max_step)
        step = np.where(batch[:, _VALID] > 0.5, step, 0.0)
        heading = np.clip(batch[:, _HEADING] + step, -_core.HEADING_LIMIT, _core.HEADING_LIMIT)
        actions = (heading / _core.HEADING_LIMIT).astype(np.float32).reshape(-1, 1)
        return (actions[0] if obs.ndim == 1 else actions), state
