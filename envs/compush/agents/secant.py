"""A scripted searcher that uses the turning rate the binary search throws away: secant steps on the measured rate.

The binary search (:class:`compush.agents.scripted.BinarySearchAgent`) learns one bit per
bound update: on which side of the line of action the heading lies. But the payload's steady
turning rate ω(φ) at a push heading φ is a smooth function that crosses zero at the line of
action φ*, and is measured continuously. This agent measures it, steps towards its zero, and
holds:

1. **Measure.** After a heading change, wait ``settle_s`` (the push's transient), then fit the
   rotation since then (observation entry 0, tracked samples only) by least squares against
   time, step by step, until the slope is resolved: its sign is significant (``|ω| > z·SE``),
   or its standard error is below ``rate_resolution_deg`` per second, or ``max_window_s`` has
   passed. With exact sensing (the ideal track) three samples resolve it; with motion-capture
   noise the window grows as the noise requires, so the agent adapts to the track without
   being told its noise.
2. **Step.** A significant rate moves the bracket (ω > 0: φ* lies above φ, as for the binary
   search's bounds). The next heading is the secant root through the last two measurements
   (when their slope has the physical sign, dω/dφ < 0), else a first step of ``first_step_deg``
   towards the zero, and the bracket's midpoint whenever the step would leave the bracket.
   Measurements that contradict the bracket (lag, slip) re-open it around the heading.
3. **Hold.** Once a step is smaller than half the hold band (``hold_band`` × the stop rule's
   heading tolerance), the heading is held: later steps stay within the band around where the
   hold began, so the environment's stop rule (heading held within its tolerance for
   ``t_check`` with little rotation) keeps counting while the agent refines; a step that would
   leave the band releases the hold.

The agent reads only the observation (entries 0 rotation since the phase began, 5 phase, 6
tracked) and the scenario's public timing (``dt_control``, the stop rule's ``heading_tol``).
Its memory travels in SB3's ``state`` (one row per environment), as for the binary search.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from compush import _core
from compush.agents.scripted import RowStateAgent

__all__ = ["SecantSearchAgent"]

FloatArray = npt.NDArray[np.float64]

_ROTATION = _core.OBS_NAMES.index("rotation_since_phase_start")
_PHASE = _core.OBS_NAMES.index("phase_fraction")
_VALID = _core.OBS_NAMES.index("valid")
#: Heading [rad] of the action +1 (the core's limit of the push heading).
_HEADING_SCALE = _core.HEADING_LIMIT

# Columns of the state row: the phase seen, the bracket, the heading in force, the last
# resolved measurement (heading, rate, whether there is one), where the hold began (NaN: no
# hold), steps since the heading was set, and the least-squares sums of the current window
# (rotation relative to its first sample `Y0`, time in steps).
(_PHASE_SEEN, _LO, _HI, _HEADING, _LAST_PHI, _LAST_W, _HAS_LAST, _HOLD, _COUNT, _N, _ST, _SY, _STT, _STY, _SYY, _Y0) = (
    range(16)
)
_STATE_WIDTH = 16


class SecantSearchAgent(RowStateAgent):
    """Secant search on the measured turning rate; see the module docstring.

    Args:
        dt_control: the scenario's control period [s] (``timing.dt_control``).
        heading_tol_deg: the stop rule's heading tolerance [deg] (``task.heading_tol_deg``).
        settle_s: wait after a heading change before measuring [s].
        z: significance of a rate's sign, in standard errors.
        rate_resolution_deg: standard error [deg/s] below which a rate counts as resolved.
        max_window_s: longest measurement window [s].
        first_step_deg: the first step [deg], before two measurements give a slope.
        hold_band: half-width of the hold band, as a fraction of ``heading_tol_deg``.
    """

    def __init__(
        self,
        dt_control: float = 0.02,
        heading_tol_deg: float = 0.5,
        settle_s: float = 0.02,
        z: float = 3.0,
        rate_resolution_deg: float = 0.05,
        max_window_s: float = 2.0,
        first_step_deg: float = 2.0,
        hold_band: float = 0.8,
    ) -> None:
        for name, value in (
            ("dt_control", dt_control),
            ("heading_tol_deg", heading_tol_deg),
            ("z", z),
            ("rate_resolution_deg", rate_resolution_deg),
            ("max_window_s", max_window_s),
            ("first_step_deg", first_step_deg),
        ):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        if not (math.isfinite(settle_s) and settle_s >= 0):
            raise ValueError(f"settle_s must be a finite number >= 0, got {settle_s!r}")
        if not (math.isfinite(hold_band) and 0 < hold_band < 1):
            raise ValueError(f"hold_band must be in (0, 1), got {hold_band!r}")
        super().__init__()
        self.dt = dt_control
        self.settle_steps = round(settle_s / dt_control)
        self.z = z
        self.rate_resolution = math.radians(rate_resolution_deg)
        self.max_samples = max(3, round(max_window_s / dt_control))
        self.first_step = math.radians(first_step_deg)
        self.band = hold_band * math.radians(heading_tol_deg)

    state_width = _STATE_WIDTH
    heading_column = _HEADING

    def initial_state(self, n: int) -> FloatArray:
        """Fresh memory for ``n`` environments."""
        state = np.zeros((n, _STATE_WIDTH))
        state[:, _PHASE_SEEN] = np.nan
        state[:, _HOLD] = np.nan
        state[:, _LO], state[:, _HI] = -_HEADING_SCALE, _HEADING_SCALE
        return state

    def _act(self, i: int, obs: FloatArray, row: FloatArray) -> None:
        if row[_PHASE_SEEN] != obs[_PHASE]:
            row[:] = self.initial_state(1)[0]
            row[_PHASE_SEEN] = obs[_PHASE]
            return
        row[_COUNT] += 1
        if row[_COUNT] <= self.settle_steps or obs[_VALID] < 0.5:
            return
        self._add_sample(row, row[_COUNT], float(obs[_ROTATION]))
        fit = _slope(row)
        if fit is None:
            return
        rate, se = fit[0] / self.dt, fit[1] / self.dt  # [rad/s]
        significant = abs(rate) > self.z * se
        if not (significant or se < self.rate_resolution or row[_N] >= self.max_samples):
            return
        self._step(row, rate, significant)

    @staticmethod
    def _add_sample(row: FloatArray, t: float, y: float) -> None:
        if row[_N] == 0:
            row[_Y0] = y
        y -= row[_Y0]
        row[_N] += 1
        row[_ST] += t
        row[_SY] += y
        row[_STT] += t * t
        row[_STY] += t * y
        row[_SYY] += y * y

    def _step(self, row: FloatArray, rate: float, significant: bool) -> None:
        phi = row[_HEADING]
        if significant:
            if rate > 0:
                row[_LO] = max(row[_LO], phi)
            else:
                row[_HI] = min(row[_HI], phi)
            if row[_LO] >= row[_HI]:
                # The signs contradict each other (a transient, slip): re-open around φ.
                row[_LO] = max(-_HEADING_SCALE, phi - math.radians(10.0))
                row[_HI] = min(_HEADING_SCALE, phi + math.radians(10.0))
        new = math.nan
        if row[_HAS_LAST] and row[_LAST_PHI] != phi and (rate - row[_LAST_W]) * (phi - row[_LAST_PHI]) < 0:
            new = phi - rate * (phi - row[_LAST_PHI]) / (rate - row[_LAST_W])
        if math.isnan(new):
            new = phi + (math.copysign(self.first_step, rate) if significant else 0.0)
        if not (row[_LO] < new < row[_HI]):
            new = 0.5 * (row[_LO] + row[_HI])
        row[_LAST_PHI], row[_LAST_W], row[_HAS_LAST] = phi, rate, 1.0
        hold = row[_HOLD]
        if math.isnan(hold):
            if abs(new - phi) < 0.5 * self.band:
                row[_HOLD] = phi
        elif abs(new - hold) > self.band:
            row[_HOLD] = math.nan
        else:
            new = min(max(new, hold - self.band), hold + self.band)
        row[_HEADING] = new
        row[_COUNT] = 0
        row[_N] = row[_ST] = row[_SY] = row[_STT] = row[_STY] = row[_SYY] = 0.0


def _slope(row: FloatArray) -> tuple[float, float] | None:
    """Least-squares slope [rad per step] of the window's rotation against time and its standard
    error, from the running sums; ``None`` below three samples."""
    n = row[_N]
    if n < 3:
        return None
    sxx = row[_STT] - row[_ST] ** 2 / n
    sxy = row[_STY] - row[_ST] * row[_SY] / n
    syy = row[_SYY] - row[_SY] ** 2 / n
    if sxx <= 0:
        return None
    slope = sxy / sxx
    residual = max(syy - slope * sxy, 0.0)
    return slope, math.sqrt(residual / (n - 2) / sxx)
