"""A scripted searcher that uses the turning rate the binary search throws away: secant steps on the measured rate.

The binary search (:class:`compush.agents.binary_search.BinarySearchAgent`) learns one bit per
bound update: on which side of the line of action the heading lies. But the payload's turning
rate ω(φ) at a push heading φ is a smooth function that crosses zero at the line of action φ*,
and it is measured continuously. This agent measures it, steps towards its zero and holds
there; everything it knows comes from the observation (entries 0 rotation since the phase
began, 5 phase, 6 tracked) and the scenario's public task and timing values (``dt_control``,
the stop rule's ``heading_tol``, ``theta_min`` and ``t_check``).

1. **Measure.** After a heading change, the rotation (tracked samples only) is fitted by least
   squares against time, a line and, from ``min_samples`` samples, a parabola whose curvature
   is kept when significant: the rate *and its growth*. The window grows until the rate is
   resolved: its sign significant, or its standard error below ``rate_resolution_deg``, or
   ``max_window_s`` gone by. With exact sensing four samples do; with motion-capture noise the
   window grows as the noise requires, so the agent adapts to a track without being told its
   noise. Once a long window's scatter shows the sensing noisy, significance is Student's t
   for the window's degrees of freedom (with exact sensing the scatter is misfit, not noise).
2. **Transients.** A rate whose magnitude is shrinking fast enough to change sign within
   ``flip_horizon`` half-windows is the last heading change's transient (the payload's and the
   pusher's inertia): the window restarts. A rate that is *growing* at a fixed heading is the
   payload getting up to speed, not steady: its growth is kept, and when two headings are
   compared the earlier one's rate is carried forward to now along its own growth. From rest
   the payload accelerates for most of a second, so without this the rates at successive
   headings grow with the speed instead of falling towards the zero and the slope between them
   has the wrong sign. With noisy sensing transients hide in the noise, so after a heading jump
   larger than the hold band the first ``settle_s`` are not measured.
3. **Step.** The slope dω/dφ comes from the secant through the last two measurements when it
   has the physical sign and is resolved (and, with noisy sensing, the headings are at least
   the hold band apart, since slip, the attitude lag and the floor's friction map make rates
   vary by more than their errors say), changed by at most ``slope_trust`` times per update. The
   step is ω / slope (``first_step_deg`` towards the zero before there is a slope, at most
   ``max_step_deg``), kept inside the bracket that significant signs give (ω > 0: φ* above φ)
   by bisecting towards a bound it would cross. A bound that a new sign contradicts is dropped
   (a transient, slip, a zero that moved as the payload slid over the floor), and so is one
   right next to φ when the rate is below the stop rule's or the bracket has collapsed.
4. **Payloads that stick.** Where the floor's friction is high the pusher's force cannot slide
   the payload: over a band of headings it does not move at all, and only headings beyond the
   band's edges pivot it. A heading that leaves the payload at rest where nothing predicted it
   (before any slope is known, or after a step that should have turned it) starts a search for
   that band: steps of ``first_step_deg`` outwards until a heading turns the payload on either
   side, then bisection of the gaps to the edges down to ``band_edge_tol`` × the heading
   tolerance, then the band's middle, where the stop rule's window fills. A turn inside the band
   counts only when a second window confirms it (a heading change can jolt a stuck payload);
   then the payload has broken loose and the secant search resumes. At the very start of a
   phase the payload may still be breaking away, so rest there counts only after
   ``max_window_s``.
5. **Hold.** Once a step is smaller than half the hold band (``hold_band`` × the stop rule's
   heading tolerance), the heading is held: later steps stay within the band around where the
   hold began, so the environment's stop rule (the heading held within its tolerance for
   ``t_check`` with little rotation) keeps counting while the agent refines; a step that would
   leave the band releases the hold.

Every constant is one value for all tracks; the reasons are in :class:`SecantSearchAgent`. The
agent's memory travels in SB3's ``state`` (one row per environment), as for the binary search;
the noise estimate is kept across the phases of an episode.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from compush import _core
from compush.agents.base import RowStateAgent

__all__ = ["SecantSearchAgent"]

FloatArray = npt.NDArray[np.float64]

_ROTATION = _core.OBS_NAMES.index("rotation_since_phase_start")
_PHASE = _core.OBS_NAMES.index("phase_fraction")
_VALID = _core.OBS_NAMES.index("valid")
#: Heading [rad] of the action +1 (the core's limit of the push heading).
_HEADING_SCALE = _core.HEADING_LIMIT

# Columns of the state row. The phase seen; the bracket; the heading in force; where the hold
# began (NaN: no hold); steps since the heading was set and since the phase began; the window's
# least-squares sums (time in steps since the heading was set, rotation relative to the first
# sample `Y0`); the last measurement (heading, reference time, rate, growth, standard error,
# whether there is one); the slope dω/dφ (negated) and whether there is one; the band of
# headings that left the payload at rest (NaN: none); the noise estimate (NaN: unknown); the
# rate predicted at the heading in force (NaN: none); the sign of a turn inside the band awaiting
# confirmation; the window's first sample time; the last fit's scatter; whether the heading in
# force came by a jump larger than the hold band.
(
    _PHASE_SEEN,
    _LO,
    _HI,
    _HEADING,
    _HOLD,
    _COUNT,
    _TIME,
    _N,
    _S1,
    _S2,
    _S3,
    _S4,
    _Y0,
    _SY0,
    _SY1,
    _SY2,
    _SYY,
    _P_PHI,
    _P_T,
    _P_W,
    _P_G,
    _P_SE,
    _HAS_P,
    _K,
    _HAS_K,
    _Z_LO,
    _Z_HI,
    _NOISY,
    _PRED,
    _CONFIRM,
    _W0,
    _SIGMA,
    _JUMP,
) = range(33)
_STATE_WIDTH = 33

#: The sensing column once a window has shown noise (NaN until then).
_NOISY_SENSING = 1.0
#: Scatter, in noise floors, above which a long window shows noisy sensing.
_NOISY_SCATTER = 2.0
_SUMS = slice(_N, _SYY + 1)


class SecantSearchAgent(RowStateAgent):
    """Newton-secant search on the measured turning rate; see the module docstring.

    Args:
        dt_control: the scenario's control period [s] (``timing.dt_control``).
        heading_tol_deg: the stop rule's heading tolerance [deg] (``task.heading_tol_deg``).
        theta_min_deg: the stop rule's rotation threshold [deg] (``task.theta_min_deg``).
        t_check: the stop rule's window [s] (``task.t_check``); θ_min / t_check is the largest
            mean rate the rule accepts, the scale of "fast" and of "noisy" below.
        z: significance of a rate's sign or growth, in standard errors (3: one false sign in
            about 370 windows).
        rate_resolution_deg: standard error [deg/s] below which a rate counts as resolved: a
            twentieth of the rate the stop rule accepts (1 °/s for the study's values).
        min_samples: samples before a window may end: four, the fewest that fit a parabola with
            a degree of freedom left to test its curvature.
        max_window_s: longest window [s]: two thirds of ``t_check``, so that a heading found to
            leave the payload at rest is left before the stop rule accepts it.
        settle_s: with noisy sensing, time not measured after a jump [s]: a sixth of
            ``t_check``, so that settling and the longest window still end before the stop rule
            could accept a heading that leaves the payload at rest, and long enough for most of
            the turning that a jump leaves behind (momentum, a robot heading lagging the
            payload's) to die down.
        flip_horizon: a shrinking rate that would change sign within this many half-windows is
            a transient (1: within the window's own length).
        first_step_deg: the first step [deg], before two measurements give a slope: half the
            heading of a line through a point R/3 from a disk's centre, asin(1/3) = 19.5°, so
            that the second measurement brackets most lines or lands close to them.
        max_step_deg: the largest step [deg]: twice the first, so that one step sized by a
            poor slope cannot carry the heading across the whole range of such lines.
        slope_trust: the most the slope may change per update (a factor): a secant from a
            transient or from noise can then at worst quadruple or quarter the next step, while
            a real change of slope (the rate is not linear far from the zero) is followed
            within two updates.
        hold_band: half-width of the hold band, as a fraction of ``heading_tol_deg``: the
            refinements of a hold stay a fifth inside the tolerance the stop rule allows.
        band_edge_tol: the edges of a band of headings that leave the payload at rest are
            located to within this many heading tolerances (4: a 2° gap each, 1° on the
            middle, well inside the several degrees by which the band's middle misses the CoM).
    """

    def __init__(
        self,
        dt_control: float = 0.02,
        heading_tol_deg: float = 0.5,
        theta_min_deg: float = 3.0,
        t_check: float = 3.0,
        z: float = 3.0,
        rate_resolution_deg: float = 0.05,
        min_samples: int = 4,
        max_window_s: float = 2.0,
        settle_s: float = 0.5,
        flip_horizon: float = 1.0,
        first_step_deg: float = 10.0,
        max_step_deg: float = 20.0,
        slope_trust: float = 4.0,
        hold_band: float = 0.8,
        band_edge_tol: float = 4.0,
    ) -> None:
        for name, value in (
            ("dt_control", dt_control),
            ("heading_tol_deg", heading_tol_deg),
            ("theta_min_deg", theta_min_deg),
            ("t_check", t_check),
            ("z", z),
            ("rate_resolution_deg", rate_resolution_deg),
            ("max_window_s", max_window_s),
            ("first_step_deg", first_step_deg),
            ("max_step_deg", max_step_deg),
            ("band_edge_tol", band_edge_tol),
        ):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        for name, value in (("settle_s", settle_s), ("flip_horizon", flip_horizon)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if not (isinstance(min_samples, int) and min_samples >= 4):
            raise ValueError(f"min_samples must be an integer >= 4, got {min_samples!r}")
        if not (math.isfinite(slope_trust) and slope_trust > 1):
            raise ValueError(f"slope_trust must be a finite number > 1, got {slope_trust!r}")
        if not (math.isfinite(hold_band) and 0 < hold_band < 1):
            raise ValueError(f"hold_band must be in (0, 1), got {hold_band!r}")
        super().__init__()
        # Rates are kept in rad per control step, times in control steps.
        #: The stop rule's largest accepted mean rate, θ_min over t_check.
        self.accept_rate = math.radians(theta_min_deg) / t_check * dt_control
        self.z = z
        self.rate_resolution = math.radians(rate_resolution_deg) * dt_control
        self.min_samples = min_samples
        self.max_samples = max(min_samples, round(max_window_s / dt_control))
        self.settle_steps = round(settle_s / dt_control)
        self.flip_horizon = flip_horizon
        self.first_step = math.radians(first_step_deg)
        self.max_step = math.radians(max_step_deg)
        self.slope_trust = slope_trust
        self.band = hold_band * math.radians(heading_tol_deg)
        self.edge_gap = band_edge_tol * math.radians(heading_tol_deg)
        #: Standard error of the shortest window's rate [rad/step] that would hide the rate the
        #: stop rule accepts: the scale on which the sensing counts as noisy.
        self.noise_floor = self.accept_rate / z

    state_width = _STATE_WIDTH
    heading_column = _HEADING

    def initial_state(self, n: int) -> FloatArray:
        """Fresh memory for ``n`` environments."""
        state = np.zeros((n, _STATE_WIDTH))
        state[:, _PHASE_SEEN] = np.nan
        state[:, _HOLD] = np.nan
        state[:, _Z_LO] = state[:, _Z_HI] = state[:, _PRED] = state[:, _NOISY] = np.nan
        state[:, _LO], state[:, _HI] = -_HEADING_SCALE, _HEADING_SCALE
        return state

    def _act(self, i: int, obs: FloatArray, row: FloatArray) -> None:
        if row[_PHASE_SEEN] != obs[_PHASE]:
            noisy = row[_NOISY]
            row[:] = self.initial_state(1)[0]
            row[_NOISY] = noisy
            row[_PHASE_SEEN] = obs[_PHASE]
            return
        row[_COUNT] += 1
        row[_TIME] += 1
        settle = self.settle_steps if row[_NOISY] == _NOISY_SENSING and row[_JUMP] else 0
        if row[_COUNT] <= settle or obs[_VALID] < 0.5:
            return
        _add_sample(row, row[_COUNT], float(obs[_ROTATION]))
        fit = self._fit(row)
        if fit is None:
            return
        w, se, g, t_ref = fit
        timed_out = row[_COUNT] - row[_W0] >= self.max_samples
        span = row[_COUNT] - (row[_S1] / row[_N] if row[_N] else 0.0)
        if g * w < 0 and abs(w) < abs(g) * self.flip_horizon * max(span, 1.0) and not timed_out:
            # The rate's magnitude is shrinking: a transient of the last heading change (inertia,
            # the pusher's response) that may still flip its sign. Measure afresh from here.
            y = float(obs[_ROTATION])
            row[_SUMS] = 0.0
            _add_sample(row, row[_COUNT], y)
            return
        if row[_N] < self.min_samples:
            return
        significant = abs(w) > self._critical(row, row[_N] - (3 if g else 2)) * se
        if not (significant or se < self.rate_resolution or timed_out):
            return
        if not significant and not timed_out and not row[_HAS_K] and math.isnan(row[_Z_LO]):
            # No slope known yet, and at a phase's start the payload may still be breaking away:
            # a heading that leaves it at rest counts only once it has done so for the longest
            # window.
            return
        if significant and not math.isnan(row[_Z_LO]) and row[_CONFIRM] != math.copysign(1.0, w):
            # While mapping a band of headings that leave the payload at rest, a turn may be a
            # jolt of the heading change: it counts once a second window agrees.
            row[_CONFIRM] = math.copysign(1.0, w)
            row[_SUMS] = 0.0
            return
        row[_CONFIRM] = 0.0
        self._step(row, w, se, g, row[_TIME] - row[_COUNT] + t_ref, significant)

    def _critical(self, row: FloatArray, dof: float) -> float:
        """The significance threshold in standard errors: Student's t for ``dof`` once the
        sensing has shown itself noisy (a short window's error is then itself uncertain), plain
        ``z`` until then (with exact sensing the scatter is the fit's misfit, not noise)."""
        if row[_NOISY] == _NOISY_SENSING:
            return _t_critical(self.z, dof)
        return self.z

    def _fit(self, row: FloatArray) -> tuple[float, float, float, float] | None:
        """The window's rate [rad/step], its standard error, its growth [rad/step²] and the time
        [steps since the heading was set] the rate refers to; ``None`` below three samples."""
        n = row[_N]
        if n < 3:
            return None
        s1, s2 = row[_S1], row[_S2]
        sxx = s2 - s1 * s1 / n
        if sxx <= 0:
            return None
        sxy = row[_SY1] - s1 * row[_SY0] / n
        syy = row[_SYY] - row[_SY0] ** 2 / n
        slope = sxy / sxx
        ssr = max(syy - slope * sxy, 0.0)
        se = math.sqrt(ssr / (n - 2) / sxx)
        row[_SIGMA] = math.sqrt(ssr / (n - 2))
        t_mid = s1 / n
        if n < 4:
            return slope, se, 0.0, t_mid
        # Quadratic: y = c0 + c1 (t - t_mid) + c2 (t - t_mid)^2, from the raw sums.
        m = t_mid
        # central moments of t
        m2 = s2 / n - m * m
        m3 = row[_S3] / n - 3 * m * s2 / n + 2 * m**3
        m4 = row[_S4] / n - 4 * m * row[_S3] / n + 6 * m * m * s2 / n - 3 * m**4
        ybar = row[_SY0] / n
        # E[y u], E[y u^2] with u = t - m
        yu = row[_SY1] / n - m * ybar
        yu2 = row[_SY2] / n - 2 * m * row[_SY1] / n + m * m * ybar
        a = np.array([[1.0, 0.0, m2], [0.0, m2, m3], [m2, m3, m4]])
        b = np.array([ybar, yu, yu2])
        try:
            c = np.linalg.solve(a, b)
            inv = np.linalg.inv(a)
        except np.linalg.LinAlgError:
            return slope, se, 0.0, t_mid
        ey2 = row[_SYY] / n
        ssr2 = max(n * (ey2 - float(c @ b)), 0.0)
        s2res = ssr2 / (n - 3)
        se_c1 = math.sqrt(max(s2res * inv[1, 1] / n, 0.0))
        se_c2 = math.sqrt(max(s2res * inv[2, 2] / n, 0.0))
        if abs(c[2]) <= self._critical(row, n - 3) * se_c2:
            return slope, se, 0.0, t_mid
        row[_SIGMA] = math.sqrt(s2res)
        return float(c[1]), se_c1, 2.0 * float(c[2]), t_mid

    def _step(self, row: FloatArray, w: float, se: float, g: float, t: float, significant: bool) -> None:
        phi = row[_HEADING]
        if significant:
            # The zero lies above φ (ω > 0) or below it; a bound that the new sign contradicts is
            # stale (a transient, slip, a zero that moved) and is dropped.
            if w > 0:
                if phi >= row[_HI]:
                    row[_HI] = _HEADING_SCALE
                row[_LO] = max(row[_LO], phi)
            else:
                if phi <= row[_LO]:
                    row[_LO] = -_HEADING_SCALE
                row[_HI] = min(row[_HI], phi)
        now = row[_TIME]
        w_now = w + g * (now - t)
        if row[_HAS_P] and row[_P_PHI] != phi and math.isnan(row[_Z_LO]):
            wp = row[_P_W] + row[_P_G] * (now - row[_P_T])
            dw, dphi = w_now - wp, phi - row[_P_PHI]
            se_d = math.hypot(se, row[_P_SE])
            # A pair tells the slope only if the heading difference alone, at the slope known so
            # far, makes a rate difference above the noise (else it tells the noise, or drift).
            expected = row[_K] * abs(dphi) if row[_HAS_K] else abs(dw)
            # With noisy sensing the rates also vary by more than their errors say (slip, the
            # attitude lag, friction that varies over the floor): only headings at least the hold
            # band apart then tell the slope.
            min_sep = self.band if row[_NOISY] == _NOISY_SENSING else 0.0
            if dw * dphi < 0 and min(abs(dw), expected) > self.z * se_d and abs(dphi) >= min_sep:
                k = -dw / dphi
                if row[_HAS_K]:
                    k = min(max(k, row[_K] / self.slope_trust), row[_K] * self.slope_trust)
                row[_K], row[_HAS_K] = k, 1.0
        zero = not significant and (se < self.rate_resolution or row[_COUNT] - row[_W0] >= self.max_samples)
        if significant and not math.isnan(row[_Z_LO]):
            if (w > 0 and phi >= row[_Z_LO]) or (w < 0 and phi <= row[_Z_HI]):
                # The payload turns where it rested: it has broken loose, and the slopes seen
                # across the band's edges say nothing of how it turns now.
                row[_Z_LO] = row[_Z_HI] = math.nan
                row[_HAS_K] = 0.0
        unexpected = not abs(row[_PRED]) <= self.accept_rate  # NaN: nothing was expected
        if zero and (unexpected or not math.isnan(row[_Z_LO])):
            # A heading that does not turn the payload although nothing says the rate responds
            # to the heading here: the payload may be stuck over a band of headings.
            row[_Z_LO] = phi if math.isnan(row[_Z_LO]) else min(row[_Z_LO], phi)
            row[_Z_HI] = phi if math.isnan(row[_Z_HI]) else max(row[_Z_HI], phi)
        new = math.nan
        if not math.isnan(row[_Z_LO]):
            new = self._band(row)
            if significant and abs(new - phi) < 0.5 * self.band:
                # The band's middle turns the payload: the rest it showed was not a band's.
                row[_Z_LO] = row[_Z_HI] = math.nan
                new = math.nan
        if math.isnan(new):
            if row[_HAS_K]:
                step = w_now / row[_K]
            else:
                step = math.copysign(self.first_step, w) if significant else 0.0
            step = max(-self.max_step, min(self.max_step, step))
            new = phi + step
            # A bound the step would cross, right next to φ, is stale when the rate here is below
            # what the stop rule accepts (a transient set it) or the bracket has collapsed (the
            # bisection cannot move any more): drop it. Otherwise bisect towards it.
            # (Collapsed: narrower than an eighth of the hold band, well below any step a hold
            # needs.)
            stale = abs(w_now) < self.accept_rate or row[_HI] - row[_LO] < self.band / 8
            if new >= row[_HI]:
                if stale and row[_HI] - phi <= self.band:
                    row[_HI] = _HEADING_SCALE
                else:
                    new = 0.5 * (phi + row[_HI]) if phi < row[_HI] else phi
            elif new <= row[_LO]:
                if stale and phi - row[_LO] <= self.band:
                    row[_LO] = -_HEADING_SCALE
                else:
                    new = 0.5 * (phi + row[_LO]) if phi > row[_LO] else phi
        row[_P_PHI], row[_P_T], row[_P_W], row[_P_G], row[_P_SE], row[_HAS_P] = phi, t, w, g, se, 1.0
        hold = row[_HOLD]
        if math.isnan(hold):
            if abs(new - phi) < 0.5 * self.band:
                row[_HOLD] = phi
        elif abs(new - hold) > self.band:
            row[_HOLD] = math.nan
        else:
            new = min(max(new, hold - self.band), hold + self.band)
        # The rate the last measurement and the slope predict at the new heading (NaN: unknown).
        row[_PRED] = w_now - row[_K] * (new - phi) if row[_HAS_K] and math.isnan(row[_Z_LO]) else math.nan
        row[_JUMP] = float(abs(new - phi) > self.band)
        row[_HEADING] = new
        # The sensing is noisy, for good, once a window that had to grow long to resolve the
        # rate scatters about its fit by twice the noise floor (as the standard error it would
        # give the shortest window's rate). A short window's scatter may be a transient's
        # misfit, and exact sensing resolves rates in short windows.
        m = self.min_samples
        scatter = row[_SIGMA] * math.sqrt(12 / (m * (m * m - 1)))
        if scatter > _NOISY_SCATTER * self.noise_floor and row[_N] > 2 * m:
            row[_NOISY] = _NOISY_SENSING
        row[_COUNT] = 0
        row[_SUMS] = 0.0

    def _band(self, row: FloatArray) -> float:
        """The next heading while some headings leave the payload at rest: find the edges of the
        band of such headings (the bracket's bounds are headings that turn it), then its middle."""
        lo, hi, zlo, zhi = (float(row[c]) for c in (_LO, _HI, _Z_LO, _Z_HI))
        cap = _HEADING_SCALE - self.first_step
        if hi >= _HEADING_SCALE and zhi < cap:
            return min(zhi + self.first_step, cap)
        if lo <= -_HEADING_SCALE and zlo > -cap:
            return max(zlo - self.first_step, -cap)
        gap_lo, gap_hi = zlo - lo, hi - zhi
        if max(gap_lo, gap_hi) > self.edge_gap:
            return 0.5 * (lo + zlo) if gap_lo >= gap_hi else 0.5 * (zhi + hi)
        return 0.25 * (lo + zlo + zhi + hi)


def _t_critical(z: float, dof: float) -> float:
    """Student's t quantile with the two-sided tail probability of ``z`` standard normal units,
    for a standard error estimated with ``dof`` degrees of freedom (Cornish-Fisher expansion, a
    at most 8 % low for dof ≥ 3, under 1 % from 10; exact for 1 and 2)."""
    if dof < 1:
        return math.inf
    if dof < 3:
        tail = math.erfc(z / math.sqrt(2))  # two-sided
        if dof < 2:
            return math.tan(0.5 * math.pi * (1 - tail))
        a = 1 - tail
        return a * math.sqrt(2 / (1 - a * a))
    z2 = z * z
    return z * (
        1
        + (z2 + 1) / (4 * dof)
        + (5 * z2 * z2 + 16 * z2 + 3) / (96 * dof * dof)
        + (3 * z2**3 + 19 * z2 * z2 + 17 * z2 - 15) / (384 * dof**3)
    )


def _add_sample(row: FloatArray, t: float, y: float) -> None:
    if row[_N] == 0:
        row[_Y0] = y
        row[_W0] = t
    y -= row[_Y0]
    row[_N] += 1
    row[_S1] += t
    row[_S2] += t * t
    row[_S3] += t**3
    row[_S4] += t**4
    row[_SY0] += y
    row[_SY1] += t * y
    row[_SY2] += t * t * y
    row[_SYY] += y * y
