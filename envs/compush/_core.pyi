"""The Rust extension module over ``compush-core`` (private: import from ``compush``).

Every call converts its arguments, calls the core once and converts the answer back. Units are
SI throughout: metres, seconds, newtons, radians (angles named ``*_deg`` are degrees). Frames:
"payload frame" is the payload's body frame with its origin at the contact face's centroid;
"world frame" is the floor's.

Errors: :class:`ConfigError` (a ``ValueError``) for a scenario, CoM or preset the simulator
cannot accept, its message naming the field and the value; plain ``ValueError`` for a
non-finite or out-of-range argument or a wrongly typed buffer, naming the argument;
``IndexError`` for a batch index outside the batch; :class:`SimulationError` (a
``RuntimeError``) for a call refused in its context (stepping an ended episode, a snapshot
that does not decode). No Rust panic reaches Python.
"""

from collections.abc import Sequence
from typing import Any, final

import numpy as np
import numpy.typing as npt
from typing_extensions import Self

__all__ = [
    "FAMILIES",
    "HEADING_LIMIT",
    "OBS_HIGH",
    "OBS_LOW",
    "OBS_NAMES",
    "PRESETS",
    "REGION_CHI2_95",
    "Batch",
    "ConfigError",
    "Episode",
    "EpisodeResult",
    "LimitSurface",
    "LineOfAction",
    "Model",
    "PayloadFamily",
    "PointPusher",
    "Scene",
    "SimulationError",
    "Simulator",
    "family_json",
    "intersect_lines",
    "preset_json",
    "scenario_for_com",
    "validate_scenario",
]

class ConfigError(ValueError):
    """A scenario (or a CoM, or a preset name) the simulator cannot accept.

    The message names the offending field by its dotted path (e.g. ``floor.mu``) and its value.
    """

    field: str | None
    """The field's dotted path (``floor.mu``, ``payload.point_masses[0].position``; ``scenario``
    for the document as a whole, ``preset`` for an unknown preset name); ``None`` only on an
    error raised from Python without one."""

class SimulationError(RuntimeError):
    """A simulation call refused in its context: stepping an ended episode, or a snapshot that
    does not decode."""

PRESETS: list[str]
"""Names of the shipped scenario presets: ``paper-sim``, ``paper-lab``, ``paper-sim-3pt``."""

FAMILIES: list[str]
"""Names of the shipped payload families (``crates/compush-core/families/``): ``unseen-v1``."""

OBS_NAMES: list[str]
"""Names of the 8 observation entries, in order."""

OBS_LOW: npt.NDArray[np.float32]
"""Lower bounds of the observation entries, float32 ``(8,)``; observations are clipped to them.

Entry 0 (rotation since the phase began) is unbounded (``-inf``) unless a scenario's
``task.rotation_observation_limit`` bounds it: :meth:`Episode.observation_bounds` gives a
scenario's bounds."""

OBS_HIGH: npt.NDArray[np.float32]
"""Upper bounds of the observation entries, float32 ``(8,)`` (entry 0: see :data:`OBS_LOW`)."""

HEADING_LIMIT: float
"""Largest heading magnitude [rad], π/2: headings are clipped to ±π/2 from the inward normal, and
the environments scale the action ±1 to it (``compush.env.single.HEADING_SCALE``)."""

REGION_CHI2_95: float
"""χ²₂(0.95) = −2 ln 0.05 ≈ 5.991: a point ``x`` is in an estimate's 95 % region when
``(x − x̂)ᵀ Σ⁻¹ (x − x̂)`` is at most this (:attr:`EpisodeResult.com_covariance`)."""

def preset_json(name: str) -> str:
    """The JSON text of the shipped preset ``name``, every default filled in.

    Raises :class:`ConfigError` for an unknown name (the message lists the known ones).
    """

def family_json(name: str) -> str:
    """The JSON text of the shipped payload family ``name``, every default filled in.

    Raises :class:`ConfigError` (``field`` ``family``) for an unknown name; the message lists the
    known ones.
    """

def validate_scenario(scenario_json: str) -> str:
    """Validates a scenario as the simulator does and returns it re-serialised with every
    default filled in. Raises :class:`ConfigError` naming the first bad field."""

def intersect_lines(lines: Sequence[tuple[tuple[float, float], tuple[float, float]]]) -> tuple[float, float] | None:
    """The least-squares intersection of lines ``(point, direction)`` (directions need not be
    unit): the point minimising the summed squared distances to them, as an episode's CoM
    estimate is computed. ``None`` when the lines are (nearly) parallel (the normal matrix's
    smallest eigenvalue below 1e-6 of its trace, about 0.1° apart), or fewer than two.
    Non-finite numbers raise ``ValueError``."""

def scenario_for_com(scenario_json: str, com: tuple[float, float]) -> tuple[str, tuple[float, float] | None]:
    """The scenario (JSON text, not validated) and the reset CoM that realise the true CoM
    ``com`` [m, payload frame, from the centroid], as the study's experiment did: without point
    masses, the scenario itself and ``com`` (give it to ``reset``); with them, the first point
    mass moved to where the study's Eq. 1 puts the composite CoM at ``com`` (the body's own CoM
    at ``payload.com``), ``task.com_sampling`` off, and ``None``. Raises :class:`ConfigError`
    for text that does not parse, ``ValueError`` for a non-finite ``com``."""

@final
class Model:
    """A validated scenario and what is derived from it (shape, grids, attachment points, the
    nominal body). Built once; :class:`Episode`, :class:`Batch`, :class:`Simulator`,
    :class:`LimitSurface` and :class:`PointPusher` take one and share it without validating
    again. Immutable; pickles (as its scenario, validated again on load)."""

    def __new__(cls, scenario_json: str) -> Self:
        """Validates ``scenario_json``; raises :class:`ConfigError` naming the first bad field."""

    @property
    def scenario_json(self) -> str:
        """The validated scenario, every default filled in, as JSON text."""

    @property
    def n_phases(self) -> int:
        """Number of phases: one per attachment point."""

    @property
    def dt_control(self) -> float:
        """The control period: simulated time of one :meth:`Episode.step` [s]."""

    @property
    def diameter(self) -> float:
        """The payload's diameter [m]."""

    def observation_bounds(self) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
        """This scenario's observation bounds ``(low, high)``, float32 ``(8,)`` each:
        :data:`OBS_LOW` and :data:`OBS_HIGH` with entry 0 bounded by
        ``task.rotation_observation_limit`` [rad] where it is set (by default 2π rad/s over a
        whole ``task.phase_time_limit``)."""

@final
class PayloadFamily:
    """A payload family over a base scenario: the scenarios of its train and test splits.

    Scenario ``index`` of a split is the base with the payload (shape, mass, CoM) and the floor's
    μ, μ field and support drawn from the family's seeded generator, the draw seed fixed by the
    family's ``seed``, ``split`` and ``index`` alone (:meth:`split_seed`); no seed is in both
    splits. Each scenario's :class:`Model` is built on first use (about a millisecond) and shared
    from then on, by every thread. Immutable; pickles (as its spec and base)."""

    def __new__(cls, spec_json: str, base: Model | str) -> Self:
        """The family ``spec_json`` (a family file's text, e.g. :func:`family_json`) over ``base``
        (a :class:`Model` or scenario JSON text; its ``task.payload_family`` is dropped). Raises
        :class:`ConfigError` naming the first bad field (``family.mass``, or the base's)."""

    @property
    def spec_json(self) -> str:
        """The family, every default filled in, as JSON text."""

    @property
    def base_json(self) -> str:
        """The base scenario (without ``task.payload_family``) as JSON text."""

    @property
    def name(self) -> str:
        """The family's name (``unseen-v1``)."""

    @property
    def n_train(self) -> int:
        """Scenarios in the train split."""

    @property
    def n_test(self) -> int:
        """Scenarios in the test split."""

    def split_len(self, split: str) -> int:
        """Scenarios in ``split`` (``"train"`` or ``"test"``; another string raises ``ValueError``)."""

    def split_seed(self, split: str, index: int) -> int:
        """The draw seed of scenario ``index`` of ``split``."""

    def model(self, split: str, index: int) -> Model:
        """The model of scenario ``index`` of ``split``, built on the first call and shared after.
        An index outside the split raises ``IndexError``."""

    def draw(self, seed: int) -> Model:
        """The family's scenario for draw seed ``seed`` (0 ≤ seed < 2**64) over the base, built
        afresh (not cached): ``model(split, i)`` is ``draw(split_seed(split, i))``. Raises
        :class:`ConfigError` (``field`` ``family``) when no candidate passes the family's checks."""

@final
class LineOfAction:
    """The line of action one phase ended on, payload frame, from the centroid. Immutable;
    compares by value."""

    @property
    def point(self) -> tuple[float, float]:
        """The attachment point [m]."""

    @property
    def direction(self) -> tuple[float, float]:
        """Unit direction of the heading in force when the phase ended."""

    @property
    def heading(self) -> float:
        """That heading [rad from the inward normal]."""

    @property
    def converged(self) -> bool:
        """Whether the stop rule accepted it (False: the phase hit its time limit)."""

    @property
    def in_estimate(self) -> bool:
        """Whether the CoM estimate uses it: ``converged``, or every line with
        ``task.estimate_lines = "all"``."""

    @property
    def duration(self) -> float:
        """Simulated time the phase took [s]."""

    @property
    def speed(self) -> float:
        """The payload's measured mean speed over the phase's final hold [m/s]; it sets the stop
        rule's band of accepted lines."""

    @property
    def offset_sd(self) -> float | None:
        """Standard deviation of the line's perpendicular offset from the CoM [m] (the stop
        rule's band at ``speed``, the heading tolerance, the floor's μ map; see the core's
        ``estimate`` module), set once the episode has ended for the lines the estimate uses;
        ``None`` for a line the stop rule did not accept or whose payload did not move."""

@final
class EpisodeResult:
    """A finished episode's result; positions in the payload frame, from the centroid.
    Immutable; compares by value."""

    @property
    def com_true(self) -> tuple[float, float]:
        """The true (composite) CoM [m]."""

    @property
    def com_estimate(self) -> tuple[float, float] | None:
        """The least-squares intersection (:func:`intersect_lines`) of the lines ``in_estimate``
        [m]; ``None`` when fewer than two or they are (nearly) parallel."""

    @property
    def error_m(self) -> float | None:
        """``|estimate − true|`` [m]; ``None`` without an estimate."""

    @property
    def error_pct(self) -> float | None:
        """The error as a percentage of the payload's diameter; ``None`` without an estimate."""

    @property
    def elapsed_s(self) -> float:
        """Simulated time of the whole episode, settling included [s]."""

    @property
    def phases_converged(self) -> int:
        """Number of phases the stop rule accepted."""

    @property
    def success(self) -> bool:
        """Whether the error is below ``task.success_threshold_pct``."""

    @property
    def lines(self) -> list[LineOfAction]:
        """One line per phase, in order."""

    @property
    def com_covariance(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """Covariance of ``com_estimate`` [m², payload frame], from each used line's
        ``offset_sd``; ``None`` without an estimate or when a used line has no ``offset_sd``."""

    @property
    def com_in_region(self) -> bool | None:
        """Whether ``com_true`` lies in the estimate's 95 % region
        (:data:`REGION_CHI2_95`); ``None`` without a covariance."""

@final
class Scene:
    """What a renderer draws of an episode at one moment. Immutable; compares by value."""

    @property
    def centroid(self) -> tuple[float, float]:
        """The payload's centroid [m, world frame]."""

    @property
    def yaw(self) -> float:
        """The payload's yaw [rad]."""

    @property
    def outline(self) -> list[tuple[float, float]]:
        """The contact face's outline [m, payload frame] (a disk as a 256-gon)."""

    @property
    def radius(self) -> float | None:
        """A disk's radius [m]; ``None`` for other shapes."""

    @property
    def com_true(self) -> tuple[float, float]:
        """The true CoM [m, payload frame]."""

    @property
    def com_estimate(self) -> tuple[float, float] | None:
        """The result's estimate once the episode has ended (:attr:`EpisodeResult.com_estimate`),
        else ``None``."""

    @property
    def attachment_point(self) -> tuple[float, float]:
        """The current attachment point [m, payload frame]."""

    @property
    def attachment_normal(self) -> tuple[float, float]:
        """The unit inward normal there (payload frame)."""

    @property
    def heading(self) -> float:
        """The heading in force [rad from the inward normal]."""

    @property
    def lines(self) -> list[LineOfAction]:
        """The lines found so far."""

    @property
    def phase(self) -> int:
        """Index of the current phase."""

    @property
    def n_phases(self) -> int:
        """Number of phases."""

    @property
    def time(self) -> float:
        """Simulated time since the episode began [s]."""

    @property
    def done(self) -> bool:
        """Whether the episode has ended."""

    @property
    def measured_valid(self) -> bool:
        """Whether the payload is tracked (False while occluded)."""

    @property
    def diameter(self) -> float:
        """The payload's diameter [m]."""

@final
class Episode:
    """One CoM-search episode: the phases, stop rule and LoA intersection of the core's task.

    Deterministic: the same scenario, seed and headings give the same trajectory bit for bit.
    """

    def __new__(cls, scenario: Model | str, seed: int) -> Self:
        """Starts an episode of ``scenario`` (a :class:`Model`, shared; or JSON text, validated
        now) seeded with ``seed`` (0 ≤ seed < 2**64), already reset and ready to step."""

    def reset(self, seed: int | None = None, com: tuple[float, float] | None = None) -> npt.NDArray[np.float32]:
        """Starts a new episode and returns its first observation, float32 ``(8,)``.

        ``seed`` re-seeds every random stream (``None`` continues them). ``com`` fixes the body's
        CoM for this episode [m, payload frame, from the centroid], overriding
        ``task.com_sampling`` and ``payload.com``; a CoM outside the shape raises
        :class:`ConfigError`.
        """

    def reset_on(self, model: Model, seed: int, com: tuple[float, float] | None = None) -> npt.NDArray[np.float32]:
        """Starts a new episode on ``model`` (another scenario, a payload family's next one, say)
        seeded with ``seed`` and returns its first observation: afterwards the episode is exactly
        ``Episode(model, seed)`` reset with ``seed`` and ``com``, bit for bit, whatever it ran
        before. A refused reset (a ``com`` outside this model's shape: :class:`ConfigError`)
        leaves the episode as it was."""

    def step(self, heading: float) -> tuple[npt.NDArray[np.float32], float, float, bool, bool]:
        """One control step pushing along ``heading`` [rad] from the inward normal at the current
        attachment point, counter-clockwise, clipped to ±π/2.

        Returns ``(observation, reward_error, reward_time, terminated, phase_ended)``. A NaN or
        infinite heading raises ``ValueError`` naming the value; stepping an ended episode raises
        :class:`SimulationError`.
        """

    def env_step(
        self, action: float | npt.NDArray[np.float32] | npt.NDArray[np.float64], time_limit_s: float
    ) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """One Gymnasium step with a normalised ``action`` (a float, or a float array of shape
        (1,)): ±1 is ±``HEADING_LIMIT``, values outside [-1, 1] are clipped.

        Returns ``(observation, reward, terminated, truncated, info)``: ``truncated`` when the
        episode has not terminated and its time exceeds ``time_limit_s``; ``info`` holds
        ``phase``, ``phase_ended``, ``time_s`` and ``reward_terms`` (``error``, ``time``). A
        NaN or infinite action raises ``ValueError`` naming it, another type ``TypeError``;
        stepping an ended episode raises :class:`SimulationError`.
        """

    def result(self) -> EpisodeResult | None:
        """The episode's result once it has ended, else ``None``."""

    def snapshot(self) -> str:
        """The full state, scenario and random streams included, as JSON text."""

    @staticmethod
    def restore(snapshot: str) -> Episode:
        """An episode that continues a :meth:`snapshot` bit for bit. Raises
        :class:`SimulationError` when the text does not decode, :class:`ConfigError` (with its
        ``field``) when the scenario it holds does not validate."""

    def scene(self) -> Scene:
        """What a renderer draws now."""

    @property
    def model(self) -> Model:
        """The model this episode runs (shared, not copied)."""

    @property
    def phase(self) -> int:
        """Index of the current phase (the last one once the episode has ended)."""

    @property
    def steps(self) -> int:
        """Control steps since the episode began."""

    @property
    def n_phases(self) -> int:
        """Number of phases: one per attachment point."""

    @property
    def time(self) -> float:
        """Simulated time since the episode began [s], settling included."""

    @property
    def done(self) -> bool:
        """Whether the episode has ended."""

    @property
    def diameter(self) -> float:
        """The payload's diameter [m]."""

    @property
    def dt_control(self) -> float:
        """The control period: simulated time of one :meth:`step` [s] (settling excluded)."""

    def observation_bounds(self) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
        """This scenario's observation bounds ``(low, high)``, float32 ``(8,)`` each:
        :data:`OBS_LOW` and :data:`OBS_HIGH` with entry 0 bounded by
        ``task.rotation_observation_limit`` [rad] where it is set."""

    @property
    def scenario_json(self) -> str:
        """The validated scenario, every default filled in, as JSON text."""

@final
class Batch:
    """N independent episodes stepped in one call; each may have its own scenario.

    Episodes given one :class:`Model` share it; episodes given identical scenario texts share
    one model too. Results do not depend on the parallel threshold or the thread count.
    """

    def __new__(cls, scenarios: Sequence[Model | str], seeds: Sequence[int]) -> Self:
        """Episode i runs ``scenarios[i]`` (a :class:`Model` or JSON text) seeded with
        ``seeds[i]``; the sequences must have the same length (else ``ValueError`` naming
        ``seeds``)."""

    @staticmethod
    def restore(snapshots: list[str]) -> Batch:
        """A batch continuing the episodes of ``snapshots`` (each from :meth:`snapshot`), in
        order, bit for bit. Raises :class:`SimulationError` for one that does not decode,
        :class:`ConfigError` for one whose scenario does not validate."""

    def __len__(self) -> int:
        """Number of episodes."""

    def reset(
        self,
        index: int,
        seed: int | None,
        com: tuple[float, float] | None,
        observations: npt.NDArray[np.float32],
        *,
        time: npt.NDArray[np.float64] | None = None,
        phase: npt.NDArray[np.int64] | None = None,
        steps: npt.NDArray[np.int64] | None = None,
    ) -> None:
        """Resets episode ``index`` (as :meth:`Episode.reset`) and writes its observation into
        row ``index`` of ``observations``, a C-contiguous float32 ``(N, 8)`` array, and its
        clock into row ``index`` of ``time``, ``phase`` and ``steps`` (as :meth:`step`)."""

    def reset_on(
        self,
        index: int,
        model: Model,
        seed: int,
        com: tuple[float, float] | None,
        observations: npt.NDArray[np.float32],
        *,
        time: npt.NDArray[np.float64] | None = None,
        phase: npt.NDArray[np.int64] | None = None,
        steps: npt.NDArray[np.int64] | None = None,
    ) -> None:
        """Resets episode ``index`` onto ``model`` (as :meth:`Episode.reset_on`: from then on it
        runs ``model``, the other episodes keep theirs) and writes its observation and clock into
        row ``index`` (as :meth:`reset`)."""

    def reset_lanes(
        self,
        lanes: Sequence[int],
        seeds: Sequence[int],
        observations: npt.NDArray[np.float32],
        coms: Sequence[tuple[float, float] | None] | None = None,
        models: Sequence[Model | None] | None = None,
        *,
        time: npt.NDArray[np.float64] | None = None,
        phase: npt.NDArray[np.int64] | None = None,
        steps: npt.NDArray[np.int64] | None = None,
    ) -> None:
        """Resets the episodes ``lanes`` (lane ``k`` with ``seeds[k]``, ``coms[k]`` and onto
        ``models[k]`` when given and not None, else as :meth:`reset`), in parallel with the GIL
        released, and writes their observations and every clock. Each lane ends as a lone
        :meth:`reset` or :meth:`reset_on` leaves it. A lane named twice or outside the batch is
        refused before anything is reset; a lane whose reset fails raises its error (the
        first in lane order) and the other lanes stay reset."""

    def step(
        self,
        headings: npt.NDArray[np.float64],
        observations: npt.NDArray[np.float32],
        rewards: npt.NDArray[np.float64],
        reward_error: npt.NDArray[np.float64],
        reward_time: npt.NDArray[np.float64],
        terminated: npt.NDArray[np.bool_],
        phase_ended: npt.NDArray[np.bool_],
        active: npt.NDArray[np.bool_] | None = None,
        *,
        time: npt.NDArray[np.float64] | None = None,
        phase: npt.NDArray[np.int64] | None = None,
        steps: npt.NDArray[np.int64] | None = None,
    ) -> None:
        """Steps every episode (or those where ``active``, bool ``(N,)``, holds) with its heading
        [rad] in one call with the GIL released.

        ``time`` (float64), ``phase`` and ``steps`` (int64), all ``(N,)`` and given together or
        not at all, receive every episode's clock after the step: simulated time [s] (settling
        included), the current phase's index and the control steps since reset (inactive
        episodes' rows too, which are their unchanged clocks).

        ``headings`` is float64 ``(N,)``; the outputs are written in place: ``observations``
        float32 ``(N, 8)``, ``rewards``, ``reward_error``, ``reward_time`` float64 ``(N,)``,
        ``terminated``, ``phase_ended`` bool ``(N,)``, all C-contiguous and writeable. An
        inactive episode is not stepped, may have ended, and its heading and output rows are
        ignored and left as they are. A wrong dtype, shape or layout raises ``ValueError``
        naming the argument; a non-finite heading of an active episode raises ``ValueError``
        and an ended active episode :class:`SimulationError`, both before any episode is stepped.
        """

    def result(self, index: int) -> EpisodeResult | None:
        """Episode ``index``'s result (as :meth:`Episode.result`)."""

    def scene(self, index: int) -> Scene:
        """Episode ``index``'s scene (as :meth:`Episode.scene`)."""

    def model(self, index: int) -> Model:
        """Episode ``index``'s model (shared, not copied)."""

    def snapshot(self, index: int) -> str:
        """Episode ``index``'s snapshot; :meth:`Episode.restore` continues it."""

    def set_parallel_threshold(self, n: int) -> None:
        """Batches of at least ``n`` episodes are stepped on the thread pool (default 64)."""

@final
class Simulator:
    """The push physics without the task. Documented in ``compush.sim.simulator.Simulator``,
    the facade users import; each method here is that one's, without the argument checks."""

    def __new__(cls, scenario: Model | str) -> Self:
        """A simulator of ``scenario`` (a :class:`Model`, shared; or JSON text, validated now)."""

    def reset(self, com: tuple[float, float] | None = None) -> None:
        """See ``compush.sim.simulator.Simulator.reset``."""

    def set_velocity(self, vx: float, vy: float, omega: float) -> None:
        """See ``compush.sim.simulator.Simulator.set_velocity``."""

    def push(self, heading: float, force: float, duration: float) -> None:
        """See ``compush.sim.simulator.Simulator.push``."""

    def free(self, duration: float) -> None:
        """See ``compush.sim.simulator.Simulator.free``."""

    def attach(self, angle_deg: float) -> None:
        """See ``compush.sim.simulator.Simulator.attach``."""

    def state(self) -> dict[str, float]:
        """See ``compush.sim.simulator.Simulator.state``."""

    def snapshot(self) -> str:
        """The simulator as JSON text; :meth:`restore` continues it bit for bit (the facade
        pickles with it)."""

    @staticmethod
    def restore(snapshot: str) -> Simulator:
        """Continues a :meth:`snapshot`; raises :class:`SimulationError` when the text does not
        decode or holds an inconsistent state, :class:`ConfigError` when its scenario does not
        validate."""

    @property
    def scenario_json(self) -> str:
        """The validated scenario, every default filled in, as JSON text."""

@final
class LimitSurface:
    """The limit surface of a scenario's payload on its floor (one CoM, one μ distribution).

    Twists are body twists ``(vx, vy, omega)`` of the CoM in the payload frame [m/s, m/s,
    rad/s]; loads are the wrenches ``(fx, fy, mz)`` that must be applied to the payload [N, N,
    N·m, moment about the CoM, payload frame]; the floor's friction wrench is the load's
    negative."""

    def __new__(cls, scenario: Model | str, com: tuple[float, float] | None = None) -> Self:
        """The surface of ``scenario`` (a :class:`Model`, or JSON text, validated now); ``com``
        is the body CoM [m, payload frame, from the centroid], ``payload.com`` when ``None``.
        Raises :class:`ConfigError`."""

    def wrench(self, twists: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """The load on the surface for each twist, float64 ``(n, 3)`` to ``(n, 3)``."""

    def dissipation(self, twists: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """The dissipation rate [W] of each twist, float64 ``(n, 3)`` to ``(n,)``."""

    def twist(
        self, wrenches: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
        """For each load, float64 ``(n, 3)``: the twist it slides the payload with (scaled to unit
        dissipation), its load factor (the load over the surface along its ray), whether it
        sticks (load factor below 1), and whether the motion pivots on a contact point."""

    @property
    def max_force(self) -> float:
        """Largest friction force [N]."""

    @property
    def max_moment(self) -> float:
        """Largest friction moment about the CoM [N·m]."""

    @property
    def length(self) -> float:
        """The friction measure's radius of gyration about the CoM [m]."""

@final
class PointPusher:
    """A point pusher against a scenario's payload (nominal CoM), replayed quasi-statically,
    sliding along the edge with Coulomb friction ``pusher.contact_mu``."""

    def __new__(cls, scenario: Model | str) -> Self:
        """A pusher against ``scenario`` (a :class:`Model`, or JSON text, validated now);
        raises :class:`ConfigError`."""

    def replay(
        self, start: tuple[float, float, float], path: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.uint8]]:
        """Moves the pusher along ``path`` (world positions [m], float64 ``(n, 2)``) from the
        payload's CoM pose ``start`` ``(x, y, yaw)`` [m, m, rad]: the pose after each path point,
        float64 ``(n, 3)``, and the contact mode of the segment ending there (0 free, 1 sticking,
        2 sliding). ``ValueError`` when ``path[0]`` lies more than 1 mm inside the payload."""
