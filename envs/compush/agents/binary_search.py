"""The study's binary search for a line of action (what learned policies are scored against) and its resting variant.

Observation entries used (see the env card; found by name in ``compush._core.OBS_NAMES``):
``rotation_since_phase_start`` [rad], and ``phase_fraction``, the phase's place in the episode
(a change means a new attachment point).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from compush._core import HEADING_LIMIT, OBS_NAMES
from compush.agents.base import RowStateAgent

__all__ = ["BinarySearchAgent", "RestingBinarySearchAgent"]

FloatArray = npt.NDArray[np.float64]

#: Observation indices, by the core's names for the entries.
_ROTATION = OBS_NAMES.index("rotation_since_phase_start")
_PHASE = OBS_NAMES.index("phase_fraction")

#: Heading [rad] of the action +1: the core's largest heading (``compush.env.single.HEADING_SCALE``).
_HEADING_SCALE: float = HEADING_LIMIT

# Columns of the binary search's state row.
_LOWER, _UPPER, _HEADING, _ROT_REF, _PHASE_SEEN, _SETTLE = range(6)
_STATE_WIDTH = 6


class BinarySearchAgent(RowStateAgent):
    """The study's search for one line of action (docs/method.md, Algorithms 1 and 2), exactly.

    At each attachment point: bounds at ±90° from the inward normal; the first heading is the
    tie-break along −r (towards the centroid; ``initial_heading``, 0 on a disk, where −r is the
    inward normal), since the bisector of bounds 180° apart is singular. On other shapes
    (rectangles, polygons: the unseen ids) the default first heading is still 0, the inward
    normal of the edge, which is the bisector of the bounds; the agent reads no radius and
    assumes no disk, and the bounds hold any CoM the robot can push through. Every step, θ is the
    measured rotation since the heading was last set. When |θ| exceeds ``theta_max``: if θ > 0
    the lower bound becomes the heading, else the upper one does (a positive heading turns the
    payload clockwise when the CoM lies on the far side of the line); the new heading is the unit
    bisector of the bounds (their mean angle, both lying within ±90° of the normal), and θ is
    taken from there. The stop rule is the environment's (it accepts what the study's own
    ``t_check`` check accepts for a steadily turning heading), so the agent needs no clock.

    Args:
        theta_max_deg: rotation that triggers a bound update [deg]; the study's 10.
        initial_heading: the tie-break heading [rad from the inward normal]; 0 on a disk.
    """

    def __init__(self, theta_max_deg: float = 10.0, initial_heading: float = 0.0) -> None:
        if not (math.isfinite(theta_max_deg) and theta_max_deg > 0):
            raise ValueError(f"theta_max_deg must be a finite number > 0, got {theta_max_deg!r}")
        if not (math.isfinite(initial_heading) and abs(initial_heading) < _HEADING_SCALE):
            raise ValueError(f"initial_heading must be finite and within ±π/2 rad, got {initial_heading!r}")
        super().__init__()
        self.theta_max = math.radians(theta_max_deg)
        self.initial_heading = initial_heading
        #: Bound updates made so far, per environment row (for tests and plots).
        self.updates: list[list[tuple[float, float, float]]] = []

    # -- state ---------------------------------------------------------------------------
    def initial_state(self, n: int) -> FloatArray:
        """Fresh memory for ``n`` environments."""
        state = np.zeros((n, _STATE_WIDTH))
        state[:, _LOWER] = -_HEADING_SCALE
        state[:, _UPPER] = _HEADING_SCALE
        state[:, _HEADING] = self.initial_heading
        state[:, _PHASE_SEEN] = np.nan
        return state

    @property
    def bounds(self) -> tuple[float, float] | None:
        """The current bounds of the first environment [rad from the inward normal], for rendering."""
        if self._state is None:
            return None
        return float(self._state[0, _LOWER]), float(self._state[0, _UPPER])

    # -- policy --------------------------------------------------------------------------
    state_width = _STATE_WIDTH
    heading_column = _HEADING

    def _begin(self, n: int) -> None:
        if len(self.updates) != n:
            self.updates = [[] for _ in range(n)]

    def _new_phase(self, row: FloatArray, obs: FloatArray) -> None:
        row[_LOWER], row[_UPPER], row[_HEADING] = -_HEADING_SCALE, _HEADING_SCALE, self.initial_heading
        row[_ROT_REF] = obs[_ROTATION]
        row[_PHASE_SEEN] = obs[_PHASE]
        row[_SETTLE] = 0.0

    def _act(self, i: int, obs: FloatArray, row: FloatArray) -> None:
        if row[_PHASE_SEEN] != obs[_PHASE]:
            self._new_phase(row, obs)
            return
        theta = obs[_ROTATION] - row[_ROT_REF]
        if abs(theta) > self.theta_max:
            if theta > 0:
                row[_LOWER] = row[_HEADING]
            else:
                row[_UPPER] = row[_HEADING]
            row[_HEADING] = 0.5 * (row[_LOWER] + row[_UPPER])
            row[_ROT_REF] = obs[_ROTATION]
            self.updates[i].append((float(theta), float(row[_LOWER]), float(row[_UPPER])))
            self._after_update(row)
        else:
            self._hold(row, obs)

    # Hooks for variants.
    def _after_update(self, row: FloatArray) -> None:
        pass

    def _hold(self, row: FloatArray, obs: FloatArray) -> None:
        pass


class RestingBinarySearchAgent(BinarySearchAgent):
    """The study's proposed fix: let the system come to rest after every bound update.

    After a bound update the payload still turns with the momentum the old heading gave it
    (the study saw the search react late when the CoM is far from r and the payload turns fast).
    The robot cannot let go of the payload in ComPush, so "rest" means: hold the new heading for
    ``settle_s`` seconds before counting θ, so that the old heading's transient is not counted
    against the new one. The bounds, the sign rule and the bisection are the study's.

    Args:
        settle_s: how long to hold a new heading before measuring [s].
        dt_control: the environment's control period [s] (``timing.dt_control``).
    """

    def __init__(
        self, theta_max_deg: float = 10.0, initial_heading: float = 0.0, settle_s: float = 1.0, dt_control: float = 0.02
    ) -> None:
        super().__init__(theta_max_deg, initial_heading)
        if not (math.isfinite(settle_s) and settle_s >= 0 and math.isfinite(dt_control) and dt_control > 0):
            raise ValueError(f"settle_s must be >= 0 and dt_control > 0, got {settle_s!r}, {dt_control!r}")
        self.settle_steps = round(settle_s / dt_control)

    def _act(self, i: int, obs: FloatArray, row: FloatArray) -> None:
        if row[_PHASE_SEEN] == obs[_PHASE] and row[_SETTLE] > 0:
            # Settling: the rotation reference follows the payload until the transient is over.
            row[_SETTLE] -= 1
            row[_ROT_REF] = obs[_ROTATION]
            return
        super()._act(i, obs, row)

    def _after_update(self, row: FloatArray) -> None:
        row[_SETTLE] = self.settle_steps
