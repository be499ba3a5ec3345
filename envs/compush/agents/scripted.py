"""Scripted agents: the study's binary search (the baseline learned policies are scored against) and its variants.

Every agent acts on observations only, like any RL agent, and implements stable-baselines3's
``predict(observation, state=None, episode_start=None, deterministic=True) -> (action, state)``
for one observation ``(8,)`` or a batch ``(n, 8)``, so SB3's ``evaluate_policy`` and
:mod:`compush.bench.suite` score them exactly like a trained model. Their memory travels in
``state`` (one row per environment, as SB3's recurrent policies do); an agent called without a
state keeps it itself, so plain loops work too.

Observation entries used (see the env card; found by name in ``compush._core.OBS_NAMES``):
``rotation_since_phase_start`` [rad], and ``phase_fraction``, the phase's place in the episode
(a change means a new attachment point).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from compush._core import HEADING_LIMIT, OBS_NAMES

__all__ = [
    "AGENTS",
    "Agent",
    "AgentEntry",
    "AgentFactory",
    "AgentSettings",
    "BinarySearchAgent",
    "RandomAgent",
    "RestingBinarySearchAgent",
    "RowStateAgent",
    "make_agent",
]

FloatArray = npt.NDArray[np.float64]

#: Observation indices, by the core's names for the entries.
_ROTATION = OBS_NAMES.index("rotation_since_phase_start")
_PHASE = OBS_NAMES.index("phase_fraction")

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


# Columns of the binary search's state row.
_LOWER, _UPPER, _HEADING, _ROT_REF, _PHASE_SEEN, _SETTLE = range(6)
_STATE_WIDTH = 6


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


class RandomAgent:
    """The floor of the leaderboard: a uniformly random heading every step.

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


@dataclass(frozen=True)
class AgentSettings:
    """What a built-in agent may know of its scenario: the public parameters of the study's
    search and of the environment's stop rule (never the CoM, μ, the noise levels or the
    robot's gains), and its seed."""

    #: Rotation that triggers the binary search's bound update [deg] (``task.theta_max_deg``).
    theta_max_deg: float = 10.0
    #: The control period [s] (``timing.dt_control``).
    dt_control: float = 0.02
    #: The stop rule's heading tolerance [deg] (``task.heading_tol_deg``).
    heading_tol_deg: float = 0.5
    #: Seed of the agent's own randomness.
    seed: int = 0
    #: The stop rule's rotation threshold [deg] (``task.theta_min_deg``): with ``t_check`` it
    #: gives the largest mean rate the rule accepts, θ_min / t_check.
    theta_min_deg: float = 3.0
    #: The stop rule's window [s] (``task.t_check``).
    t_check: float = 3.0


#: A built-in agent's factory.
AgentFactory = Callable[[AgentSettings], Agent]


@dataclass(frozen=True)
class AgentEntry:
    """A built-in agent: what it is, how to make it, and the scenario it runs on unless told
    otherwise; ``str()`` is its description."""

    #: One line for help texts and the docs.
    description: str
    #: Makes the agent.
    factory: AgentFactory
    #: The preset it runs on when a command is given no scenario.
    preset: str = "paper-sim"

    def __str__(self) -> str:
        return self.description


def _secant(settings: AgentSettings) -> Agent:
    from compush.agents.secant import SecantSearchAgent

    return SecantSearchAgent(
        dt_control=settings.dt_control,
        heading_tol_deg=settings.heading_tol_deg,
        theta_min_deg=settings.theta_min_deg,
        t_check=settings.t_check,
    )


#: The built-in agents by CLI name (:func:`make_agent` calls their factories).
AGENTS: dict[str, AgentEntry] = {
    "binary-search": AgentEntry(
        "the study's binary search (Algorithms 1 and 2)",
        lambda s: BinarySearchAgent(s.theta_max_deg),
    ),
    "rest": AgentEntry(
        "binary search that holds each new heading 1 s before measuring",
        lambda s: RestingBinarySearchAgent(s.theta_max_deg, dt_control=s.dt_control),
    ),
    "multipoint": AgentEntry(
        "binary search over three attachment points (paper-sim-3pt), least squares",
        lambda s: BinarySearchAgent(s.theta_max_deg),
        preset="paper-sim-3pt",
    ),
    "secant": AgentEntry("secant steps on the measured turning rate, held within the heading tolerance", _secant),
    "random": AgentEntry("a random heading every step (the floor)", lambda s: RandomAgent(s.seed)),
}


def make_agent(
    name: str,
    *,
    theta_max_deg: float = 10.0,
    dt_control: float = 0.02,
    heading_tol_deg: float = 0.5,
    seed: int = 0,
    theta_min_deg: float = 3.0,
    t_check: float = 3.0,
) -> Agent:
    """A built-in agent by name (see :data:`AGENTS`)."""
    entry = AGENTS.get(name)
    if entry is None:
        raise ValueError(f"unknown agent {name!r}; built-in agents: {', '.join(AGENTS)}")
    return entry.factory(AgentSettings(theta_max_deg, dt_control, heading_tol_deg, seed, theta_min_deg, t_check))
