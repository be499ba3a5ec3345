"""The limit surface of a payload on its floor, and a point pusher replayed on it.

Quasi-static planar sliding: a payload sliding with body twist ``(vx, vy, omega)`` (CoM
velocity [m/s] and rate [rad/s], payload frame) needs the load ``(fx, fy, mz)`` (force [N] and
moment about the CoM [N·m], payload frame) that maximal dissipation gives; the floor's friction
wrench is its negative. The loads friction can resist fill the limit surface. Every number here
comes from the Rust core (``compush-core``'s ``limit_surface`` and ``point_pusher`` modules);
this module only shapes arrays. The physics and its sources are in docs/physics.md.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from compush import _core
from compush.sim.scenario import ScenarioLike, load_model

__all__ = ["CONTACT_MODES", "LimitSurface", "Motion", "PointPusher", "Replay"]

#: Names of the point pusher's contact modes, by the code :meth:`PointPusher.replay` returns.
CONTACT_MODES: tuple[str, ...] = ("free", "sticking", "sliding")


def _rows(values: npt.ArrayLike, width: int, name: str) -> tuple[npt.NDArray[np.float64], tuple[int, ...]]:
    """``values`` as a C-contiguous float64 ``(n, width)`` array and the leading shape to restore.
    Real numbers only: strings, bools and complex numbers are a TypeError naming ``name``
    (NumPy would have read ``"1"`` as 1.0, ``True`` as 1.0 and dropped an imaginary part)."""
    raw = np.asarray(values)
    if raw.dtype == object:
        raw = np.asarray(raw.tolist())  # a list of arrays, or of Python numbers of mixed types
    if raw.dtype.kind not in "iuf":
        raise TypeError(f"{name} must hold real numbers, got {raw.dtype.name} values")
    array = raw.astype(np.float64)
    if array.ndim == 0 or array.shape[-1] != width:
        raise ValueError(f"{name} must have shape ({width},) or (..., {width}), got {array.shape}")
    lead = array.shape[:-1]
    return np.ascontiguousarray(array.reshape(-1, width)), lead


class Motion(NamedTuple):
    """What :meth:`LimitSurface.twist` returns, one entry per load."""

    #: Body twist ``(vx, vy, omega)`` [m/s, m/s, rad/s] the load slides the payload with, scaled
    #: to unit dissipation (only the direction is physical); zero for a zero load.
    twist: npt.NDArray[np.float64]
    #: The load over the surface along its ray: the load divided by this lies on the surface.
    load_factor: npt.NDArray[np.float64]
    #: Whether friction resists the load (load factor below 1).
    sticks: npt.NDArray[np.bool_]
    #: Whether the payload pivots on a contact point (a foot, a support element).
    pivots: npt.NDArray[np.bool_]


class LimitSurface:
    """The limit surface of a scenario's payload on its floor, for one CoM.

    Args:
        scenario: a preset name, a mapping deep-merged over a preset, or a JSON path (see
            :mod:`compush.sim.scenario`); ``None`` is ``"paper-sim"``. ``floor.tier`` chooses the
            friction model, ``floor.support`` the normal forces, ``floor.mu`` and
            ``floor.mu_field`` the friction.
        com: the body CoM [m, payload frame, from the centroid], any two numbers (a tuple, a list,
            an array); ``payload.com`` when ``None``.
        **overrides: top-level scenario sections deep-merged last, e.g. ``floor={"tier": "grid"}``.

    Every method takes one vector of 3 or an array ``(..., 3)`` of finite real numbers, of any
    magnitude (each row is first scaled by an exact power of two, so a twist's direction, not
    its size, decides the answer, to the bit), and keeps the leading shape. Each row checks for
    a pending signal first: Ctrl-C stops a long call.

    Raises:
        ConfigError: the scenario or the CoM is invalid; the message names the field.
        ValueError: an input holds NaN or an infinity (named), or has the wrong shape.
        TypeError: an input holds strings, bools or complex numbers.
    """

    def __init__(self, scenario: ScenarioLike = None, com: npt.ArrayLike | None = None, **overrides: Any) -> None:
        point = None
        if com is not None:
            values, _ = _rows(com, 2, "com")
            if values.shape != (1, 2):
                raise ValueError(f"com must be two numbers [m], got shape {np.shape(com)}")
            point = (float(values[0, 0]), float(values[0, 1]))
        self._surface = _core.LimitSurface(load_model(scenario, **overrides), point)

    @property
    def max_force(self) -> float:
        """Largest friction force ``Σ μ_i·N_i`` [N]: the surface's extent along a pure force."""
        return self._surface.max_force

    @property
    def max_moment(self) -> float:
        """Largest friction moment about the CoM [N·m]: the load of a pure spin about the CoM."""
        return self._surface.max_moment

    @property
    def length(self) -> float:
        """The friction measure's radius of gyration about the CoM [m] (``m/f`` on the
        ``ellipsoid`` and ``decoupled`` tiers): a length to compare moments with forces."""
        return self._surface.length

    def wrench(self, twist: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The load on the surface that slides the payload with ``twist`` ``(vx, vy, omega)``:
        ``(fx, fy, mz)`` [N, N, N·m about the CoM], payload frame. Independent of the twist's
        magnitude; zero for a zero twist. Where the payload pivots exactly on a contact point
        the loads form a face of the surface, and the one returned gives that point no share."""
        rows, lead = _rows(twist, 3, "twist")
        return self._surface.wrench(rows).reshape(*lead, 3)

    def dissipation(self, twist: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The friction power ``D(twist)`` [W]: the surface's support function."""
        rows, lead = _rows(twist, 3, "twist")
        return self._surface.dissipation(rows).reshape(lead)

    def twist(self, wrench: npt.ArrayLike) -> Motion:
        """The motion a load ``(fx, fy, mz)`` [N, N, N·m about the CoM, payload frame] produces:
        the twist direction (the surface's normal where the load's ray crosses it), its load
        factor, whether it sticks and whether it pivots (see :class:`Motion`)."""
        rows, lead = _rows(wrench, 3, "wrench")
        twist, load_factor, sticks, pivots = self._surface.twist(rows)
        return Motion(twist.reshape(*lead, 3), load_factor.reshape(lead), sticks.reshape(lead), pivots.reshape(lead))


class Replay(NamedTuple):
    """What :meth:`PointPusher.replay` returns, one row per path point."""

    #: The payload's CoM pose ``(x, y, yaw)`` [m, m, rad], world frame, after each path point.
    poses: npt.NDArray[np.float64]
    #: The contact mode of the segment that ended there: an index into :data:`CONTACT_MODES`.
    modes: npt.NDArray[np.uint8]


class PointPusher:
    """A point pusher (a pin) against a scenario's payload, replayed quasi-statically.

    The pin touches the payload's edge, pushes along the edge's normal, may leave it, and slides
    along it when the force it needs would leave the contact's friction cone (Coulomb, with
    ``pusher.contact_mu``). Inertia is neglected: only the path matters, not its timing, and the
    floor's μ cancels. This is a pusher of its own, next to the environments' rotary joint (which
    holds one edge point and never slides).

    Args:
        scenario: as for :class:`LimitSurface`; the payload's nominal CoM is used.
        **overrides: top-level scenario sections deep-merged last, e.g.
            ``pusher={"contact_mu": 0.3}``.
    """

    def __init__(self, scenario: ScenarioLike = None, **overrides: Any) -> None:
        self._pusher = _core.PointPusher(load_model(scenario, **overrides))

    def replay(self, start: tuple[float, float, float], path: npt.ArrayLike) -> Replay:
        """Moves the pin along ``path`` (world positions [m], ``(n, 2)``) from the payload's CoM
        pose ``start`` ``(x, y, yaw)`` [m, m, rad]; returns the pose after each path point (the
        first is ``start``) and each segment's contact mode. Segments longer than 0.1 mm are
        split into quasi-static steps of at most that. The path starts outside the payload at
        ``start`` or on its edge (at most 1 mm inside): a pin inside pushes on no edge.

        Raises:
            ValueError: ``path`` is not ``(n, 2)``, a value is not finite, or ``path[0]`` lies
                more than 1 mm inside the payload.
        """
        rows, _ = _rows(path, 2, "path")
        x, y, yaw = (float(v) for v in start)
        poses, modes = self._pusher.replay((x, y, yaw), rows)
        return Replay(poses, modes)
