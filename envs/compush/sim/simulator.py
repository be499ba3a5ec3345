"""The push physics without the task, for research and system identification.

:class:`Simulator` is a payload on the floor with a robot attached at one edge point by a rotary
joint: set velocities, push with a force along a heading, let it slide, read the state. It runs
the same physics step as the environments (``compush-core``'s implicit friction step with exact
stick), so what is identified here holds there.

This module is where the simulator's API is documented; ``compush._core.Simulator`` (its stub)
and ``compush_core::Simulator`` (the Rust docs) describe the same calls briefly.
"""

from __future__ import annotations

import copy
import json
import threading
import warnings
from typing import Any

from compush import _core
from compush.sim.args import com_option, integer, real
from compush.sim.scenario import ScenarioLike, load_model

__all__ = ["Simulator"]


class Simulator:
    """A payload on the floor, pushed at one edge point. World frame; the state is the CoM's.

    Args:
        scenario: a preset name, a mapping deep-merged over a preset, or a path to a JSON file
            (see :mod:`compush.sim.scenario`); ``None`` is ``"paper-sim"``.
        seed: deprecated, and ignored: the low-level physics draws no random numbers (no sensing
            noise, no slip, no per-episode friction jitter: those belong to the task). Passing
            one warns (``DeprecationWarning``); it is still checked to be an integer and kept as
            :attr:`seed` for callers that read it back.
        **overrides: top-level scenario sections deep-merged last, e.g. ``floor={"mu": 0.2}``.

    The payload starts at rest with its centroid at the world origin, attached at the scenario's
    first attachment point (``attachments_deg[0]``), with the body CoM ``payload.com``.

    Every number argument is a real number (int or float, NumPy's too; not a bool or a string:
    ``TypeError`` naming it). Threads may share a simulator: its calls are serialised. It
    pickles and deep-copies; the copy continues bit for bit.

    Raises:
        ConfigError: the scenario is invalid; the message names the field.
        TypeError: ``seed`` is not an integer.
    """

    def __init__(self, scenario: ScenarioLike = None, seed: int | None = None, **overrides: Any) -> None:
        #: The deprecated ``seed`` argument as given (None when not given); it changes nothing.
        self.seed: int | None = None
        if seed is not None:
            self.seed = integer(seed, "seed")
            warnings.warn(
                "Simulator(seed=...) is deprecated and ignored: the physics draws no random numbers",
                DeprecationWarning,
                stacklevel=2,
            )
        self._sim = _core.Simulator(load_model(scenario, **overrides))
        # One call at a time, so that a PyO3 "Already borrowed" (a call while another holds
        # the core simulator) cannot reach the caller should a core call ever release the GIL,
        # and so that a pickle sees one whole state. Calls are serialised, not refused.
        self._lock = threading.Lock()

    @property
    def scenario(self) -> dict[str, Any]:
        """The validated scenario, every default filled in (a fresh dict each time)."""
        with self._lock:
            text = self._sim.scenario_json
        return json.loads(text)  # type: ignore[no-any-return]

    def reset(self, com: tuple[float, float] | None = None) -> None:
        """Puts the payload at rest at the origin with the body CoM ``com`` [m, payload frame,
        from the centroid] (``payload.com`` when ``None``); the time restarts at 0.

        Raises:
            ConfigError: ``com`` is not strictly inside the shape, or not finite.
            TypeError: ``com`` is not a pair of real numbers (a set, a dict, a string).
        """
        xy = com_option(com, "com")
        with self._lock:
            self._sim.reset(xy)

    def set_velocity(self, vx: float, vy: float, omega: float) -> None:
        """Sets the CoM velocity [m/s, m/s] and the angular velocity [rad/s], world frame.

        Raises:
            ValueError: a value is NaN or infinite.
        """
        v = real(vx, "vx"), real(vy, "vy"), real(omega, "omega")
        with self._lock:
            self._sim.set_velocity(*v)

    def push(self, heading: float, force: float, duration: float) -> None:
        """Pushes with a constant ``force`` [N] (negative pulls) at the attachment point along
        ``heading`` [rad] from its inward normal (counter-clockwise), advancing the physics by
        ``duration`` [s], 0 to 3600, rounded to whole physics steps; and at most 1e7 physics
        steps a call (3600 s takes 360 000 at the presets' ``timing.dt_physics`` of 0.01 s; a
        ``dt_physics`` below 0.36 ms lowers the longest duration, and a longer one is refused
        naming the limit).

        Raises:
            ValueError: a value is NaN or infinite, or ``duration`` is out of range.
        """
        args = real(heading, "heading"), real(force, "force"), real(duration, "duration")
        with self._lock:
            self._sim.push(*args)

    def free(self, duration: float) -> None:
        """Lets the payload slide freely for ``duration`` [s] (friction alone brings it to rest).

        Raises:
            ValueError: ``duration`` is NaN, infinite or out of range.
        """
        d = real(duration, "duration")
        with self._lock:
            self._sim.free(d)

    def attach(self, angle_deg: float) -> None:
        """Moves the robot to the boundary point at polar angle ``angle_deg`` [deg] seen from the
        centroid, counter-clockwise from the payload's +x axis.

        Raises:
            ValueError: ``angle_deg`` is not finite, or the shape has no boundary point there.
        """
        a = real(angle_deg, "angle_deg")
        with self._lock:
            self._sim.attach(a)

    def state(self) -> dict[str, float]:
        """``x``, ``y`` [m], ``theta`` [rad], ``vx``, ``vy`` [m/s], ``omega`` [rad/s] of the CoM,
        world frame, and ``t``, the simulated time since reset [s]."""
        with self._lock:
            return self._sim.state()

    def __getstate__(self) -> dict[str, Any]:
        # The core simulator travels as its snapshot (scenario, body CoM, attachment, payload
        # and pusher state), the rest (the seed, attributes a caller added) as a copy; the lock
        # does not travel.
        with self._lock:
            state = copy.deepcopy({k: v for k, v in self.__dict__.items() if k not in ("_sim", "_lock")})
            state["_sim"] = self._sim.snapshot()
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = dict(state)
        state["_sim"] = _core.Simulator.restore(state["_sim"])
        state["_lock"] = threading.Lock()
        self.__dict__.update(state)

    def __repr__(self) -> str:
        return f"Simulator(scenario={self.scenario['name']!r})"
