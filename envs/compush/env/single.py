"""The Gymnasium environment ``ComPush-v1`` (and ``ComPushLab-v1``, and the v0 ids): find a payload's CoM by pushing."""

from __future__ import annotations

import copy
import json
import math
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import Any, SupportsFloat, TypedDict

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from compush import _core
from compush._core import SimulationError
from compush.sim.args import com_option, describe, numeric_array, real, seed_value, to_float
from compush.sim.family import PayloadDraws, payload_draws
from compush.sim.scenario import ScenarioLike, load_model

__all__ = [
    "HEADING_SCALE",
    "ComPushEnv",
    "FinalInfo",
    "LineInfo",
    "ResetNeeded",
    "default_time_limit",
    "final_info",
    "heading_change_action",
]

ObsArray = npt.NDArray[np.float32]
ActArray = npt.NDArray[np.float32]

#: Heading [rad] of the action +1: a quarter turn from the inward normal, the core's largest
#: heading (``compush._core.HEADING_LIMIT``; the core clips headings to it).
HEADING_SCALE: float = _core.HEADING_LIMIT


def heading_change_action(degrees: float) -> float:
    """A heading change of ``degrees`` in action units (the action is the heading over
    :data:`HEADING_SCALE`); refuses a negative or non-finite one."""
    if not (isinstance(degrees, int | float) and math.isfinite(degrees) and degrees >= 0.0):
        raise ValueError(f"a heading change of {degrees!r} deg: a finite number of degrees >= 0")
    return math.radians(degrees) / HEADING_SCALE


def heading_deadband(fraction: float) -> float:
    """``fraction`` as the half-width of a dead band around action 0 (a fraction of the action
    range) if it lies in [0, 1); refuses another."""
    if not (isinstance(fraction, int | float) and math.isfinite(fraction) and 0.0 <= fraction < 1.0):
        raise ValueError(f"a dead band of {fraction!r}: a fraction of the action range in [0, 1)")
    return float(fraction)


#: The keys `reset(options=...)` understands.
RESET_OPTIONS = frozenset({"com"})


class ResetNeeded(gym.error.ResetNeeded, SimulationError):
    """``step`` was called before ``reset``, or after the episode ended without a ``reset``.

    Both Gymnasium's error for that order violation (what ``gymnasium.make``'s
    ``OrderEnforcing`` raises) and a :class:`compush.SimulationError` (a ``RuntimeError``), which
    is what the core raises for a step of an ended episode: either ``except`` works.
    """


class LineInfo(TypedDict):
    """One phase's line of action in the final ``info`` (payload frame, from the centroid)."""

    point: npt.NDArray[np.float64]
    direction: npt.NDArray[np.float64]
    heading: float
    converged: bool
    duration: float
    speed: float
    offset_sd: float


class FinalInfo(TypedDict):
    """The end-of-episode entries of ``info`` (see the env card's Episode End)."""

    com_true: npt.NDArray[np.float64]
    com_estimate: npt.NDArray[np.float64]
    error_mm: float
    error_pct: float
    elapsed_s: float
    lines: list[LineInfo]
    is_success: bool
    com_covariance: npt.NDArray[np.float64]
    com_in_region: bool | None


def final_info(result: _core.EpisodeResult | None, scene: Callable[[], _core.Scene], time_s: float) -> FinalInfo:
    """The end-of-episode entries of `info` from the core's result (``None`` when the episode was
    truncated: no estimate, NaN errors; ``scene`` then gives the true CoM and the lines so far)."""
    nan2 = np.full(2, np.nan)
    if result is None:
        current = scene()
        return {
            "com_true": np.array(current.com_true, dtype=np.float64),
            "com_estimate": nan2,
            "error_mm": math.nan,
            "error_pct": math.nan,
            "elapsed_s": float(time_s),
            "lines": _lines(current.lines),
            "is_success": False,
            "com_covariance": np.full((2, 2), np.nan),
            "com_in_region": None,
        }
    estimate, error_m, error_pct = result.com_estimate, result.error_m, result.error_pct
    return {
        "com_true": np.array(result.com_true, dtype=np.float64),
        "com_estimate": nan2 if estimate is None else np.array(estimate, dtype=np.float64),
        "error_mm": math.nan if error_m is None else 1000.0 * error_m,
        "error_pct": math.nan if error_pct is None else error_pct,
        "elapsed_s": result.elapsed_s,
        "lines": _lines(result.lines),
        "is_success": result.success,
        "com_covariance": np.full((2, 2), np.nan)
        if result.com_covariance is None
        else np.array(result.com_covariance, dtype=np.float64),
        "com_in_region": result.com_in_region,
    }


def _action_value(action: Any) -> float:
    """The one value of an action that is not a numeric shape-(1,) array: a real number, a
    one-element sequence or a 0-d array (see :func:`numeric_array` for what is refused)."""
    arr = numeric_array(action, "action")
    if arr.shape not in ((), (1,)):
        raise ValueError(f"action must hold one value, shape (1,), got shape {arr.shape}")
    return to_float(arr.reshape(-1)[0])


def default_time_limit(scenario: Mapping[str, Any], n_phases: int) -> float:
    """The default truncation time [s]: every phase's time limit, the settling between phases,
    and one control step of margin, so that the core's own phase limits always end the episode
    first (a phase ends at its limit; settling lasts at most ``settle_time_limit``)."""
    task = scenario["task"]
    return (
        n_phases * float(task["phase_time_limit"])
        + (n_phases - 1) * float(task["settle_time_limit"])
        + float(scenario["timing"]["dt_control"])
    )


class ComPushEnv(gym.Env[ObsArray, ActArray]):
    """
    ## Description

    A flat payload rests on a floor with Coulomb friction. A small holonomic robot is attached to
    one point of its edge by a rotary joint (force, no torque) and pushes it at a regulated speed
    along a heading the agent chooses. A push whose line of action passes through the centre of
    mass (CoM; with uniform friction it is also the centre of friction) translates the payload
    without turning it; any other heading turns it. The agent watches the *measured* rotation and
    searches, at each attachment point in turn, for the heading that does not turn the payload.

    The environment, not the agent, decides when a phase is over (so every agent is judged by
    the same rule): when, over the trailing ``task.t_check`` seconds (3 s), the measured rotation
    stayed below ``task.theta_min_deg`` (3°) while the heading stayed within
    ``task.heading_tol_deg`` (0.5°) of the one in force, that heading is recorded as the line of
    action (LoA) through the attachment point. The payload is then left to come to rest, the
    robot moves to the next attachment point, and a new phase begins. After the last phase the
    CoM estimate is the least-squares intersection of the LoAs, and the score is its distance to
    the true CoM as a fraction of the payload's diameter. A policy whose heading jitters by more
    than ``task.heading_tol_deg`` from one step to the next (exploration noise of a degree does)
    never ends a phase by the stop rule; for training, use small or state-dependent noise
    (``baselines/train_sb3.py``: gSDE with ``log_std_init = -5``). The method follows a published study
    of CoM estimation by iterative pushing (its Algorithms 1 and 2 are a scripted baseline).

    ``ComPush-v1`` is the study's simulation (``paper-sim``: a 180 g acrylic disk of radius
    86 mm, attachment points at 0° and 90°, ideal sensing, pushed at 3.5 mm/s) with the CoM
    drawn per episode uniformly from the disk of radius R/3 around the centroid.
    ``ComPushLab-v1`` is the study's experiment (``paper-lab``: a 165 g disk carrying a 100 g
    weight, attachment points at 180° and 90°, pushed at 10 mm/s, motion-capture noise, latency
    and occlusion, wheel slip, attitude correction, a floor whose friction varies); there the
    disk's own CoM is drawn from the same R/3 disk and the true CoM is the composite's. The
    parameters the study did not give are identified from its reported averages
    (docs/fidelity.md), so the study's search makes errors of the study's size here (≈ 5 % of
    the diameter). ``ComPush-v0`` and ``ComPushLab-v0`` run v0's presets (``fast-push``,
    ``fast-push-lab``), about ten times easier; see Version History.

    ``ComPushUnseen-v1`` and ``ComPushUnseenTest-v1`` are the unseen-payloads track: the study's
    simulation (``paper-sim``'s robot, timing, task and sensing) on a payload and floor drawn
    from the ``unseen-v1`` family (``crates/compush-core/families/unseen-v1.json``,
    :mod:`compush.sim.family`): disks, axis-aligned rectangles and star-shaped polygons (convex
    or not) 9 to 30 cm across, 0.10 to 0.25 kg, a floor μ of 0.08 to 0.16, a uniform,
    linear or two-halves μ field (at most ±20 %), the whole face or 3 to 5 feet carrying the
    weight, and a CoM inside the shape (within 0.4 of it about the centroid, 1 cm from the edge,
    on a line the robot can push along from every attachment point). The train id runs one of
    the family's 256 train scenarios per episode, the test id one of its 64 held-out test
    scenarios; no scenario is in both: train on the first, score on the second only. What an
    agent may know there: the observation is the same 8 measured values; the payload's outline
    is public (its kind and diameter in ``info["payload"]``, the outline in the rendered
    scene); its CoM, mass, μ, μ field and support are not (``info["payload"]`` names mass, μ,
    μ field and support kinds for analysis, not for a scored policy). Errors are a percentage
    of each payload's own diameter.

    The v2 ids (``ComPush-v2``, ``ComPushLab-v2``, ``ComPushUnseen-v2``,
    ``ComPushUnseenTest-v2``, ``ComPushLabUnseen-v2``, ``ComPushLabUnseenTest-v2``) run the v2
    presets (``paper-sim-v2``, ``paper-lab-v2``): the v2 stop rule (``task.stop_rule =
    "spread"``: the heading the robot delivers must span at most 2 × ``heading_tol`` over the
    window, and the line is the middle of that span), and in the lab a floor without a fitted
    friction map (μ varies per episode by the spread read off real pushes) and a wheel slip
    identified from the experiment's error, pushed at 12.8 mm/s (docs/fidelity.md). The
    lab-unseen ids run the unseen family's payloads under ``paper-lab-v2``'s robot and sensing.

    **Benchmark protocol** (docs/protocol.md). Each v1 id is one leaderboard track, scored as
    registered: the decision period is part of the id (``timing.dt_control`` = 0.02 s on every
    v1 and v2 id), and a run under another period or any other override is on a board of its own. A
    scored agent may use the observation and the public scenario values (the payload's outline,
    the attachment points, ``timing.dt_control`` and the stop rule's ``task`` thresholds); the
    CoM, the masses, the floor's friction, the support, the robot's parameters and the sensing
    and perturbation models are hidden, and an agent that reads one is not on the board. The
    suites: episode k reset with seed 10000 + k, 50 episodes (64 on the unseen test ids, one per
    held-out payload).

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: the push heading, ``heading = action · π/2`` [rad], measured
    counter-clockwise from the inward normal at the current attachment point, in the payload's
    frame (0 pushes towards the centroid of a disk; ±1 pushes along the tangent). Values outside
    [-1, 1] are clipped; NaN or infinite values raise ``ValueError`` naming the value. An action
    is one real number: a float32 ``(1,)`` array as the space samples, or any NumPy int or float
    array of one value, a one-element list or a plain number. What is not a number raises
    ``TypeError`` naming ``action``: strings (``"0.5"``), None, complex numbers, object arrays
    holding anything but numbers, and bools (a heading of ``True`` is a bug, not +1).

    ## Observation Space

    ``Box(OBS_LOW, OBS_HIGH, (8,), float32)``, every entry measured (nothing is true state) and
    clipped to its bounds. While the payload is occluded, the rotations hold their last values.

    | Num | Observation                  | Min   | Max  | Unit  | Meaning                                              |
    |-----|------------------------------|-------|------|-------|------------------------------------------------------|
    | 0   | `rotation_since_phase_start` | -2π   | 2π   | rad   | measured rotation since the current phase began      |
    | 1   | `rotation_over_window`       | -2π   | 2π   | rad   | measured rotation over the trailing `t_check` window |
    | 2   | `rotation_rate`              | -2π   | 2π   | rad/s | measured rotation rate over the last control step    |
    | 3   | `heading`                    | -π/2  | π/2  | rad   | the heading in force (after clipping)                |
    | 4   | `heading_hold_fraction`      | 0     | 1    | 1     | time the heading has been held, over `t_check`       |
    | 5   | `phase_fraction`             | 0     | 1    | 1     | index of the current phase over the number of phases |
    | 6   | `valid`                      | 0     | 1    | 1     | 1 while the payload is tracked, 0 while occluded     |
    | 7   | `phase_time_fraction`        | 0     | 1    | 1     | time in the phase over `task.phase_time_limit`       |

    Entry 1 is what the stop rule looks at (until the window is full, the rotation since the phase
    began). Entry 2 is 0 while occluded. Entry 4 counts the heading as held while it stays within
    `task.heading_tol_deg` of where the hold began, and is capped at 1.
    The names are ``compush._core.OBS_NAMES``; an agent can measure the rotation from any moment
    it remembers as the difference of entry 0.

    ## Rewards

    ``reward = error + time``, both terms in ``info["reward_terms"]``, their weights from the
    scenario's ``reward`` section:

    - ``error``: on the terminating step only, ``-reward.error_weight · min(error / diameter, 1)``
      (``-reward.error_weight`` when the LoAs are parallel and give no estimate); 0 otherwise.
    - ``time``: every step, ``-reward.time_weight`` per simulated second, the settling time
      between phases included (default 0.002 /s: a 60 s episode costs 0.12).

    ## Starting State

    The payload at rest, its centroid at the origin, yaw 0; the robot at the first attachment
    point, heading 0. The body's CoM is drawn per episode from the core's CoM stream (uniform on
    the disk of radius R/3 for the registered ids; ``payload.com`` when the scenario has no
    ``task.com_sampling``). ``reset(options={"com": (x, y)})`` fixes the body's CoM for that
    episode instead [m, payload frame, from the centroid]; it must lie strictly inside the
    shape (else ``ConfigError``). ``com`` is the only option; another key raises ``ValueError``.
    ``reset`` seeds the core with a number drawn from ``self.np_random``, so ``reset(seed=s)``
    fixes the whole episode (CoM, sensing noise, occlusion, slip).

    On the unseen ids (a scenario with ``task.payload_family``) the reset first picks the
    split's scenario and then seeds the core: ``ComPushUnseenTest-v1`` reset with ``seed=k``
    runs test scenario ``k mod 64`` (so the 64 episodes of seeds ``s .. s + 63``, as
    ``compush eval --episodes 64`` plays them, run every test scenario once), and an unseeded
    reset draws it uniformly from ``self.np_random``; ``ComPushUnseen-v1`` always draws it
    uniformly from ``self.np_random``. The CoM is the scenario's own (part of its draw);
    ``options={"com": ...}`` still overrides it and must lie inside the drawn shape.
    ``payload_draws`` is the split (:class:`compush.sim.family.PayloadDraws`) and
    ``scenario_index`` the scenario the episode runs.

    ## Episode End

    - ``terminated``: the last phase ended (its LoA accepted by the stop rule, or its
      ``task.phase_time_limit`` of simulated time, 120 s, spent). The final ``info`` then holds
      ``com_true`` and ``com_estimate`` (float64 arrays [m], payload frame, from the centroid),
      ``error_mm``, ``error_pct`` (of the diameter), ``elapsed_s``, ``lines`` (per phase: ``point``,
      ``direction``, ``heading`` [rad], ``converged``, ``duration`` [s], ``speed`` [m/s], the
      payload's measured mean speed over the final hold, and ``offset_sd`` [m], the standard
      deviation of the line's offset from the CoM, NaN for a line the estimate does not use or
      that has none) and ``is_success`` (error below ``task.success_threshold_pct``, 5 % of the
      diameter by default). **How sure the estimate is:** ``com_covariance`` (float64 ``(2, 2)``
      [m²], payload frame; NaN without an estimate) propagates each line's ``offset_sd`` (the
      stop rule's band of accepted lines at the measured speed, the heading tolerance, the
      floor's μ map; docs/protocol.md), and ``com_in_region`` says whether the true CoM lies in
      the 95 % region ``(x − x̂)ᵀ Σ⁻¹ (x − x̂) ≤ compush._core.REGION_CHI2_95`` (``None``
      without a covariance). The evaluator reports how often it does: the coverage.
      **Unconverged phases do not count:** the estimate is the intersection of the lines the
      stop rule accepted only (a phase that ran out of time ends on whatever heading the agent
      last held, which says nothing about the CoM). With fewer than two accepted lines, or
      accepted lines (nearly) parallel, ``com_estimate``, ``error_mm`` and ``error_pct`` are NaN,
      ``is_success`` is False, the final reward carries the full error penalty
      (``-reward.error_weight``), and the evaluator scores the episode as 100 % of the diameter.
    - ``truncated``: the simulated time exceeds ``time_limit_s`` on a step that did not
      terminate. The final ``info`` then holds the same keys, with NaN estimate and errors and
      ``is_success = False``.

    Every step's ``info`` holds ``phase`` (index of the phase the next step pushes in),
    ``phase_ended`` (a phase ended with this step), ``time_s`` (simulated time [s]) and
    ``reward_terms``.

    On the unseen ids the reset's ``info`` and the final step's also hold the draw:
    ``scenario_index`` (in the split), ``split`` (``"train"`` or ``"test"``) and ``payload``
    (``shape``: ``disk``, ``rectangle`` or ``polygon``; ``diameter_m``; ``mass_kg``; ``mu``;
    ``mu_field`` and ``support``: their kinds).

    ## Arguments

    ```python
    import gymnasium as gym
    import compush  # registers the ids; or use the id "compush:ComPush-v1"

    env = gym.make("ComPush-v1", render_mode="rgb_array")
    env = gym.make("ComPush-v1", task={"phase_time_limit": 30.0})   # merged over the id's scenario
    env = gym.make("ComPush-v1", scenario="paper-sim-3pt")           # another preset
    env = gym.make("ComPush-v1", scenario={"floor": {"mu": 0.2}})    # merged over paper-sim
    env = gym.make("ComPush-v1", scenario="my_scenario.json")
    ```

    - ``scenario``: a preset name (``paper-sim``, ``paper-lab``, ``paper-sim-3pt``), a mapping
      deep-merged over the preset named by its ``"preset"`` key (``paper-sim`` by default), or a
      path to a JSON file holding such a mapping; see :mod:`compush.sim.scenario`. It *replaces* the
      id's scenario, per-episode CoM sampling included.
    - ``render_mode``: ``None``, ``"rgb_array"`` (a deterministic ``(400, 400, 3)`` uint8 frame:
      payload, true CoM, attachment point, pusher and heading, ``agent_bounds``, the LoAs found,
      the estimate) or ``"human"`` (the same frame in a pygame window; needs a display and
      ``pip install compush[render]``).
    - ``time_limit_s``: simulated time [s] after which an episode is truncated. Default
      ``n_phases · task.phase_time_limit + (n_phases − 1) · task.settle_time_limit`` plus one
      control step (245.02 s for two phases): longer than any episode whose phases all end by
      the stop rule or their own time limit, so such an episode always *terminates* and pays
      its error term; the truncation only cuts an episode the core would not end.
    - ``**overrides``: top-level scenario sections (``floor``, ``task``, ``sensing``, ...)
      deep-merged over ``scenario``: ``gym.make("ComPush-v1", floor={"mu": 0.2})`` keeps the
      id's scenario and changes μ only.

    Invalid scenarios raise ``compush.ConfigError`` (a ``ValueError``) naming the field.

    The attribute ``agent_bounds`` (``(low, high)`` headings [rad] or ``None``) may be set by an
    agent that searches between bounds; ``render`` draws them.

    The environment pickles and deep-copies mid-episode; the copy continues identically.

    ``step`` before the first ``reset``, or after the episode terminated or was truncated, raises
    ``compush.env.single.ResetNeeded`` (both a ``gymnasium.error.ResetNeeded`` and a
    ``compush.SimulationError``). Threads may share one environment: its calls are serialised
    (each ``reset``, ``step`` and ``render`` runs whole, one at a time), and each returns fresh
    arrays that no later call overwrites.

    ## Version History

    - v2: tracks that measure the agent. The stop rule judges the delivered heading by its span
      over the window (a policy that jitters about its choice can end a phase; held headings
      are judged as under v1); ``paper-lab-v2`` replaces v1's floor friction map (fitted to the
      study's error, an error no agent could act on) by a per-episode μ factor of the size the
      real pushes show, and identifies the wheel slip's event length from the experiment's error
      and the push speed from its time per line; new lab-unseen ids. The v1 ids are unchanged.
    - v1: the study's regime. The `cubature` friction tier (v0's `ellipsoid` turned 1.78× too
      slowly per millimetre of moment arm near pure translation), a PI speed regulator that
      reaches its target (v0's proportional one fell short by μmg/k and never broke away below
      about 4 mm/s), push speeds identified from the study's averages (3.5 and 10 mm/s; v0
      guessed 30), a floor friction map in the lab, and observation entry 0 no longer clipped at
      ±2π (it is bounded at 2π rad/s over a whole phase). The unseen-payloads ids
      (``ComPushUnseen-v1``, ``ComPushUnseenTest-v1``) joined v1 with ``task.payload_family``;
      the other ids' episodes are unchanged by them.
    - v0: Initial version (presets `fast-push`, `fast-push-lab`; still registered).
    """

    # An instance attribute in gym.Env (not a ClassVar); __init__ sets render_fps per instance.
    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 50}  # noqa: RUF012

    def __init__(
        self,
        scenario: ScenarioLike = None,
        render_mode: str | None = None,
        time_limit_s: float | None = None,
        **overrides: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        if time_limit_s is not None:
            time_limit_s = real(time_limit_s, "time_limit_s")
        # Validated once, here: the episode is built on the model and validates nothing again.
        model = load_model(scenario, **overrides)
        #: The validated scenario, every default filled in.
        self.scenario: dict[str, Any] = json.loads(model.scenario_json)
        #: The payload family split the scenario's ``task.payload_family`` names (the unseen
        #: ids), whose scenarios the resets run; ``None`` for a scenario that names none.
        self.payload_draws: PayloadDraws | None = payload_draws(model)
        #: The index of the split's scenario this episode runs (``None`` without a family or
        #: before the first reset).
        self.scenario_index: int | None = None
        self._episode = _core.Episode(model, 0)
        n_phases = model.n_phases
        if time_limit_s is None:
            time_limit_s = default_time_limit(self.scenario, n_phases)
        limit = float(time_limit_s)
        if not (math.isfinite(limit) and limit > 0):
            raise ValueError(f"time_limit_s must be a finite number of seconds > 0, got {time_limit_s!r}")
        #: Simulated time [s] after which an episode is truncated.
        self.time_limit_s = limit
        self.render_mode = render_mode
        #: The agent's current heading bounds [rad from the inward normal], drawn by `render`.
        self.agent_bounds: tuple[float, float] | None = None
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        low, high = model.observation_bounds()
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        # One frame per control step.
        fps = 1.0 / model.dt_control
        self.metadata = {**self.metadata, "render_fps": round(fps) if abs(fps - round(fps)) < 1e-9 else fps}
        self._window: Any = None
        # Why `step` would refuse to run (None: it may): the raw env enforces the order that
        # gymnasium.make's OrderEnforcing enforces, and also refuses to step past an episode's
        # end (which no Gymnasium wrapper checks, and the core only checks for termination).
        self._needs_reset: str | None = "before reset()"
        # One call at a time: reset, step, render and pickling read and write the episode and
        # the Python-side state (np_random, _needs_reset) together, and a thread interleaving
        # with another would see half of the other's update. Calls are serialised rather than
        # refused, so threads sharing an env just take turns. Re-entrant: step and reset
        # render in human mode.
        self._lock = threading.RLock()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsArray, dict[str, Any]]:
        """Starts a new episode (see Starting State); ``seed`` an integer >= 0 or None,
        ``options`` a dict or None."""
        seed = seed_value(seed)
        # Every argument is checked before anything changes: a refused reset leaves the env as
        # it was.
        com = None
        if options is not None:
            if not isinstance(options, Mapping):
                raise TypeError(f"options must be a dict or None, got {describe(options)}")
            unknown = set(options) - RESET_OPTIONS
            if unknown:
                raise ValueError(f"unknown reset option(s) {sorted(unknown)}; known: {sorted(RESET_OPTIONS)}")
            com = com_option(options.get("com"))
        with self._lock:
            super().reset(seed=seed)
            info: dict[str, Any] = {"phase": 0, "phase_ended": False, "time_s": 0.0}
            draws = self.payload_draws
            if draws is None:
                core_seed = int(self.np_random.integers(2**63))
                obs = self._episode.reset(seed=core_seed, com=com)
            else:
                # The scenario first, then the core's seed, both from the reset's generator.
                index = draws.index(seed, self.np_random)
                core_seed = int(self.np_random.integers(2**63))
                obs = self._episode.reset_on(draws.model(index), core_seed, com)
                self.scenario_index = index
                info.update(draws.info(index))
            self._needs_reset = None
            if self.render_mode == "human":
                self.render()
            return obs, info

    def step(self, action: ActArray) -> tuple[ObsArray, SupportsFloat, bool, bool, dict[str, Any]]:
        """One control step (see Action Space). The observation is a fresh array each call.

        Raises:
            ResetNeeded: before the first ``reset``, or once the episode terminated or was
                truncated.
            TypeError: ``action`` is not a real number or a numeric array (a string, None, a
                bool, an object).
            ValueError: ``action`` is not one value, or not finite.
        """
        with self._lock:
            if self._needs_reset is not None:
                raise ResetNeeded(f"ComPushEnv.step() was called {self._needs_reset}: call reset() before step()")
            # The core checks the action (finite), clips it to [-1, 1], scales it to a heading,
            # steps, applies the time limit and builds the per-step info. It takes what the
            # action space samples and SB3 predicts (a float32/float64 array of shape (1,)) and
            # Python floats; anything else it refuses with a TypeError before doing anything,
            # and is converted here, with this env's messages, then stepped.
            try:
                result = self._episode.env_step(action, self.time_limit_s)
            except TypeError:
                result = None
            if result is None:
                # Outside the except block, so that a refusal here is not chained to the core's.
                result = self._episode.env_step(_action_value(action), self.time_limit_s)
            terminated, truncated = result[2], result[3]
            if terminated or truncated:
                info = result[4]
                info.update(self._final_info())
                if self.payload_draws is not None and self.scenario_index is not None:
                    info.update(self.payload_draws.info(self.scenario_index))
                self._needs_reset = "after the episode " + ("terminated" if terminated else "was truncated")
            if self.render_mode == "human":
                self.render()
            return result

    def _final_info(self) -> FinalInfo:
        """The end-of-episode entries of `info` (see Episode End)."""
        return final_info(self._episode.result(), self._episode.scene, self._episode.time)

    def scene(self) -> _core.Scene:
        """The episode as it stands (what the renderer draws), as the vector env's ``scene(i)``:
        privileged, since it holds the true CoM; for training-only rewards and pictures, never for
        an agent's observation."""
        return self._episode.scene()

    # Some Gymnasium releases (1.2.2, which Ray pins) type render's frame as an unbound TypeVar
    # that no concrete override matches; others (1.4.0) accept this signature.
    def payload_outline(self) -> tuple[npt.NDArray[np.float64], float]:
        """The outline [m, payload frame, from the centroid] and diameter [m] of the payload this
        episode runs: on a payload-family id the one drawn at the last reset (the outline is
        public, as the rendered scene shows; the CoM and masses are not)."""
        scene = self._episode.scene()
        return np.asarray(scene.outline, dtype=np.float64), float(scene.diameter)

    def render(self) -> npt.NDArray[np.uint8] | None:  # type: ignore[override, unused-ignore]
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                "You can specify the render_mode at initialization, "
                'e.g. gym.make("ComPush-v1", render_mode="rgb_array")'
            )
            return None
        # Imported here: rendering is optional and the step loop should not pay for it.
        from compush.env.render import render_scene

        with self._lock:
            scene = self._episode.scene()
        frame = render_scene(scene, bounds=self.agent_bounds)
        if self.render_mode == "rgb_array":
            return frame
        if self._window is None:
            from compush.env.render import HumanWindow

            self._window = HumanWindow(fps=float(self.metadata["render_fps"]))
        self._window.show(frame)
        return None

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None

    def __getstate__(self) -> dict[str, Any]:
        with self._lock:
            # The core episode travels as its snapshot (scenario, state and RNG streams); the
            # rest is copied under the lock, so that a step in another thread cannot change
            # np_random while pickle writes it. Neither the lock nor a window travels.
            rest = {k: v for k, v in self.__dict__.items() if k not in ("_episode", "_lock", "_window")}
            state = copy.deepcopy(rest)
            state["_episode"] = self._episode.snapshot()
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = dict(state)
        state["_episode"] = _core.Episode.restore(state["_episode"])
        state["_window"] = None
        state["_lock"] = threading.RLock()
        # A pickle that holds no order state may step: the env it was taken from kept none.
        state.setdefault("_needs_reset", None)
        self.__dict__.update(state)


def _lines(lines: Sequence[_core.LineOfAction]) -> list[LineInfo]:
    return [
        {
            "point": np.array(line.point, dtype=np.float64),
            "direction": np.array(line.direction, dtype=np.float64),
            "heading": line.heading,
            "converged": line.converged,
            "duration": line.duration,
            "speed": line.speed,
            "offset_sd": math.nan if line.offset_sd is None else line.offset_sd,
        }
        for line in lines
    ]
