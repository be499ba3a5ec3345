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

from typing import Any, final

import numpy as np
import numpy.typing as npt
from typing_extensions import Self

__all__ = [
    "OBS_HIGH",
    "OBS_LOW",
    "OBS_NAMES",
    "PRESETS",
    "Batch",
    "ConfigError",
    "Episode",
    "LimitSurface",
    "PointPusher",
    "SimulationError",
    "Simulator",
    "preset_json",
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

OBS_NAMES: list[str]
"""Names of the 8 observation entries, in order."""

OBS_LOW: npt.NDArray[np.float32]
"""Lower bounds of the observation entries, float32 ``(8,)``; observations are clipped to them.

Entry 0 (rotation since the phase began) is unbounded (``-inf``) unless a scenario's
``task.rotation_observation_limit`` bounds it: :meth:`Episode.observation_bounds` gives a
scenario's bounds."""

OBS_HIGH: npt.NDArray[np.float32]
"""Upper bounds of the observation entries, float32 ``(8,)`` (entry 0: see :data:`OBS_LOW`)."""

def preset_json(name: str) -> str:
    """The JSON text of the shipped preset ``name``, every default filled in.

    Raises :class:`ConfigError` for an unknown name (the message lists the known ones).
    """

def validate_scenario(scenario_json: str) -> str:
    """Validates a scenario as the simulator does and returns it re-serialised with every
    default filled in. Raises :class:`ConfigError` naming the first bad field."""

@final
class Episode:
    """One CoM-search episode: the phases, stop rule and LoA intersection of the core's task.

    Deterministic: the same scenario, seed and headings give the same trajectory bit for bit.
    """

    def __new__(cls, scenario_json: str, seed: int) -> Self:
        """Validates ``scenario_json`` and starts an episode seeded with ``seed`` (0 ≤ seed < 2**64),
        already reset and ready to step."""

    def reset(self, seed: int | None = None, com: tuple[float, float] | None = None) -> npt.NDArray[np.float32]:
        """Starts a new episode and returns its first observation, float32 ``(8,)``.

        ``seed`` re-seeds every random stream (``None`` continues them). ``com`` fixes the body's
        CoM for this episode [m, payload frame, from the centroid], overriding
        ``task.com_sampling`` and ``payload.com``; a CoM outside the shape raises
        :class:`ConfigError`.
        """

    def step(self, heading: float) -> tuple[npt.NDArray[np.float32], float, float, bool, bool]:
        """One control step pushing along ``heading`` [rad] from the inward normal at the current
        attachment point, counter-clockwise, clipped to ±π/2.

        Returns ``(observation, reward_error, reward_time, terminated, phase_ended)``. A NaN or
        infinite heading raises ``ValueError`` naming the value; stepping an ended episode raises
        :class:`SimulationError`.
        """

    def result(self) -> dict[str, Any] | None:
        """The episode's result once it has ended, else ``None``.

        Keys: ``com_true`` (x, y) [m], ``com_estimate`` (x, y) [m] or ``None`` when the lines are
        (nearly) parallel, ``error_m`` [m] or ``None``, ``error_pct`` [% of the diameter] or
        ``None``, ``elapsed_s`` [s], ``phases_converged`` (int), ``success`` (bool), ``lines``
        (one dict per phase: ``point`` (x, y) [m], ``direction`` (unit x, y), ``heading`` [rad],
        ``converged`` (bool), ``duration`` [s]). Positions are in the payload frame.
        """

    def snapshot(self) -> str:
        """The full state, scenario and random streams included, as JSON text."""

    @staticmethod
    def restore(snapshot: str) -> Episode:
        """An episode that continues a :meth:`snapshot` bit for bit. Raises
        :class:`SimulationError` when the text does not decode."""

    def scene(self) -> dict[str, Any]:
        """What a renderer draws.

        Keys: ``centroid`` (x, y) [m, world], ``yaw`` [rad], ``outline`` (list of (x, y) [m,
        payload frame]; a disk as a 256-gon, with ``radius`` [m] too), ``com_true`` (x, y) [m,
        payload frame], ``attachment_point`` and ``attachment_normal`` (payload frame; the unit
        inward normal), ``heading`` [rad], ``lines`` (as in :meth:`result`), ``phase``,
        ``n_phases``, ``time`` [s], ``measured_valid`` (bool, False while occluded),
        ``diameter`` [m].
        """

    @property
    def phase(self) -> int:
        """Index of the current phase (the last one once the episode has ended)."""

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

    Episodes with identical scenario texts share one model. Results do not depend on the
    parallel threshold or the thread count.
    """

    def __new__(cls, scenario_jsons: list[str], seeds: list[int]) -> Self:
        """Episode i runs ``scenario_jsons[i]`` seeded with ``seeds[i]``; the lists must have
        the same length."""

    @staticmethod
    def restore(snapshots: list[str]) -> Batch:
        """A batch continuing the episodes of ``snapshots`` (each from :meth:`snapshot`), in
        order, bit for bit. Raises :class:`SimulationError` for one that does not decode."""

    def __len__(self) -> int:
        """Number of episodes."""

    def reset(
        self,
        index: int,
        seed: int | None,
        com: tuple[float, float] | None,
        observations: npt.NDArray[np.float32],
    ) -> None:
        """Resets episode ``index`` (as :meth:`Episode.reset`) and writes its observation into
        row ``index`` of ``observations``, a C-contiguous float32 ``(N, 8)`` array."""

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
    ) -> None:
        """Steps every episode (or those where ``active``, bool ``(N,)``, holds) with its heading
        [rad] in one call with the GIL released.

        ``headings`` is float64 ``(N,)``; the outputs are written in place: ``observations``
        float32 ``(N, 8)``, ``rewards``, ``reward_error``, ``reward_time`` float64 ``(N,)``,
        ``terminated``, ``phase_ended`` bool ``(N,)``, all C-contiguous and writeable. An
        inactive episode is not stepped, may have ended, and its heading and output rows are
        ignored and left as they are. A wrong dtype, shape or layout raises ``ValueError``
        naming the argument; a non-finite heading of an active episode raises ``ValueError``
        and an ended active episode :class:`SimulationError`, both before any episode is stepped.
        """

    def result(self, index: int) -> dict[str, Any] | None:
        """Episode ``index``'s result (as :meth:`Episode.result`)."""

    def scene(self, index: int) -> dict[str, Any]:
        """Episode ``index``'s scene (as :meth:`Episode.scene`)."""

    def snapshot(self, index: int) -> str:
        """Episode ``index``'s snapshot; :meth:`Episode.restore` continues it."""

    def set_parallel_threshold(self, n: int) -> None:
        """Batches of at least ``n`` episodes are stepped on the thread pool (default 64)."""

@final
class Simulator:
    """The push physics without the task: a payload on the floor and a robot attached at one
    edge point. World frame, CoM state. Starts at rest, centroid at the origin, attached at
    the scenario's first attachment point."""

    def __new__(cls, scenario_json: str) -> Self:
        """Validates ``scenario_json`` (raises :class:`ConfigError` naming the field)."""

    def reset(self, com: tuple[float, float] | None = None) -> None:
        """Puts the payload at rest at the origin with the body CoM ``com`` [m, payload frame,
        from the centroid], or ``payload.com`` when ``None``; time restarts at 0."""

    def set_velocity(self, vx: float, vy: float, omega: float) -> None:
        """Sets the CoM velocity [m/s, m/s, rad/s], world frame."""

    def push(self, heading: float, force: float, duration: float) -> None:
        """Pushes with a constant ``force`` [N] (negative pulls) at the attachment point along
        ``heading`` [rad] from its inward normal, for ``duration`` [s] (0 to 3600, rounded to
        whole physics steps)."""

    def free(self, duration: float) -> None:
        """Lets the payload slide freely for ``duration`` [s]."""

    def attach(self, angle_deg: float) -> None:
        """Moves the robot to the boundary point at polar angle ``angle_deg`` [deg] from the
        centroid, counter-clockwise from the payload's +x axis."""

    def state(self) -> dict[str, float]:
        """``x``, ``y`` [m], ``theta`` [rad], ``vx``, ``vy`` [m/s], ``omega`` [rad/s] of the CoM,
        world frame, and ``t`` [s] since reset."""

    def snapshot(self) -> str:
        """The simulator as JSON text (scenario, body CoM, attachment, payload and pusher
        state); :meth:`restore` continues it bit for bit."""

    @staticmethod
    def restore(snapshot: str) -> Simulator:
        """Continues a :meth:`snapshot`; raises :class:`SimulationError` when the text does not
        decode or holds an inconsistent state."""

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

    def __new__(cls, scenario_json: str, com: tuple[float, float] | None = None) -> Self:
        """Validates ``scenario_json``; ``com`` is the body CoM [m, payload frame, from the
        centroid], ``payload.com`` when ``None``. Raises :class:`ConfigError`."""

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

    def __new__(cls, scenario_json: str) -> Self:
        """Validates ``scenario_json``; raises :class:`ConfigError`."""

    def replay(
        self, start: tuple[float, float, float], path: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.uint8]]:
        """Moves the pusher along ``path`` (world positions [m], float64 ``(n, 2)``) from the
        payload's CoM pose ``start`` ``(x, y, yaw)`` [m, m, rad]: the pose after each path point,
        float64 ``(n, 3)``, and the contact mode of the segment ending there (0 free, 1 sticking,
        2 sliding)."""
