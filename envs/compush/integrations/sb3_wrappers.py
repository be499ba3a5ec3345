"""Training-only stable-baselines3 ``VecEnv`` wrappers: the rotation penalty, the line bonus and heading increments.

Both are classes at module level, so that RL Zoo's hyperparameter files can name them
(``vec_env_wrapper: compush.integrations.sb3_wrappers.RotationPenalty``) and a checkpoint can
store their state (:mod:`compush.bench.checkpoints`). They wrap :class:`~compush.integrations.sb3.ComPushVecEnv`
or any SB3 ``VecEnv`` over ComPush envs (RL Zoo's ``DummyVecEnv``), and read the scenario's
public timing and stop rule only. Needs ``pip install compush[sb3]``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

try:
    from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
except ImportError as e:  # the one optional dependency of this module
    raise ImportError(
        f"compush's SB3 wrappers need stable-baselines3: pip install 'compush[sb3]' ({e})", name=e.name
    ) from e

from compush._core import OBS_NAMES
from compush.env.single import HEADING_SCALE, heading_change_action, heading_deadband

__all__ = [
    "HEADING",
    "RATE",
    "WINDOW",
    "HeadingIncrements",
    "LineBonus",
    "RotationPenalty",
    "incremented_heading",
    "line_bonus",
]

#: Index of the heading in force [rad] in the observation.
HEADING = OBS_NAMES.index("heading")
#: Index of the rotation rate [rad/s] in the observation (the core names the entries).
RATE = OBS_NAMES.index("rotation_rate")
#: Index of the measured rotation over the stop rule's window [rad].
WINDOW = OBS_NAMES.index("rotation_over_window")
#: Index of the phase index over the number of phases (it grows when a phase ends).
PHASE = OBS_NAMES.index("phase_fraction")
#: What :class:`RotationPenalty` may charge.
ROTATION_SIGNALS = ("step", "window")


def _scenario(venv: VecEnv) -> dict[str, Any]:
    """The first sub-env's validated scenario: ComPushVecEnv names it ``scenarios``, a
    ``DummyVecEnv`` of ComPush envs (RL Zoo's) reaches each env's ``scenario``."""
    try:
        return dict(venv.get_attr("scenarios", [0])[0])
    except AttributeError:
        return dict(venv.get_attr("scenario", [0])[0])


class RotationPenalty(VecEnvWrapper):
    """Takes two training-only terms off every step's reward: ``weight * |rotation rate| *
    dt_control``, the rate being the step's own (``signal`` "step": observation entry 2) or the
    window's mean (``"window"``: entry 1 over ``task.t_check``), and ``heading_change *
    |heading - previous heading|`` [rad] (the clipped actions, 0 on an episode's first step).
    The env's own reward is kept in ``info["env_reward"]``. Must wrap the raw observations."""

    def __init__(self, venv: VecEnv, weight: float = 0.1, heading_change: float = 0.0, signal: str = "step") -> None:
        if signal not in ROTATION_SIGNALS:
            raise ValueError(f"rotation signal {signal!r}: 'step' or 'window'")
        for name, value in (("weight", weight), ("heading_change", heading_change)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} {value!r}: a finite penalty weight >= 0")
        super().__init__(venv)
        scenario = _scenario(venv)
        self.weight = float(weight)
        self.heading_change = float(heading_change)
        self.dt = float(scenario["timing"]["dt_control"])
        self.entry, self.scale = (RATE, 1.0) if signal == "step" else (WINDOW, 1.0 / float(scenario["task"]["t_check"]))
        self.previous: npt.NDArray[np.float64] = np.full(self.num_envs, np.nan)
        self.heading: npt.NDArray[np.float64] = np.zeros(self.num_envs)

    def reset(self) -> Any:
        self.previous = np.full(self.num_envs, np.nan)
        return self.venv.reset()

    def step_async(self, actions: np.ndarray) -> None:
        self.heading = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.num_envs), -1.0, 1.0)
        self.venv.step_async(actions)

    def step_wait(self) -> Any:
        # Any: SB3 types the observation as a dict-or-array union; this env's is one array.
        result: Any = self.venv.step_wait()
        obs, rewards, dones, infos = result
        rate = self.scale * np.array([info["terminal_observation"][self.entry] if done else o[self.entry]
                                      for o, done, info in zip(obs, dones, infos, strict=True)])  # fmt: skip
        turn = np.nan_to_num(np.abs(self.heading - self.previous)) * HEADING_SCALE
        self.previous = np.where(dones, np.nan, self.heading)
        for i, info in enumerate(infos):
            info.setdefault("env_reward", float(rewards[i]))  # a LineBonus inside it set it first
        penalty = self.weight * self.dt * np.abs(rate) + self.heading_change * turn
        return obs, (rewards - penalty).astype(np.float32), dones, infos


def line_bonus(point: Any, direction: Any, com: Any, diameter: float, weight: float, tolerance: float) -> float:
    """``weight * max(0, 1 - offset / (tolerance * diameter))``: the bonus :class:`LineBonus`
    credits for an accepted line through ``point`` along the unit ``direction`` (payload frame),
    ``offset`` being the true CoM's distance from it (the line of action passes through the CoM
    when the payload stops turning: the study's Eq. 1)."""
    p, d, c = (np.asarray(v, dtype=np.float64) for v in (point, direction, com))
    offset = abs(float(d[0] * (c[1] - p[1]) - d[1] * (c[0] - p[0])))
    return weight * max(0.0, 1.0 - offset / (tolerance * diameter))


class LineBonus(VecEnvWrapper):
    """Adds a training-only reward on the step a phase ends: :func:`line_bonus` of the phase's
    line when the stop rule accepted it (0 for a phase that ran out of time), from the episode's
    true CoM. Privileged, as a reward may be (the policy still sees the public observation only):
    the env's own reward judges the lines once, at the episode's end ~1000 decisions later, which
    a discount of 0.995 does not see; this one judges each line where it is drawn. The env's own
    reward is kept in ``info["env_reward"]``. Must wrap the raw observations."""

    def __init__(self, venv: VecEnv, weight: float = 1.0, tolerance: float = 0.1) -> None:
        for name, value in (("weight", weight), ("tolerance", tolerance)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} {value!r}: a finite value > 0")
        super().__init__(venv)
        self.weight = float(weight)
        self.tolerance = float(tolerance)
        self.last: npt.NDArray[np.float32] = np.zeros((self.num_envs, len(OBS_NAMES)), dtype=np.float32)
        # Lines credited so far in each env's episode, and its payload's diameter [m].
        self.credited = np.zeros(self.num_envs, dtype=np.int64)
        self.diameter = np.full(self.num_envs, np.nan)

    def reset(self) -> Any:
        self.last = np.asarray(self.venv.reset())
        self.credited[:] = 0
        self.diameter[:] = np.nan
        return self.last

    def _credit(self, i: int, lines: list[Any], com: Any) -> float:
        """The bonus of env i's lines not yet credited."""
        bonus = 0.0
        for line in lines[self.credited[i] :]:
            # A line of the final info is a dict, one of a scene a LineOfAction: read either.
            get = line.get if isinstance(line, dict) else lambda name, line=line: getattr(line, name)
            if get("converged") and np.isfinite(self.diameter[i]):
                diameter = float(self.diameter[i])
                bonus += line_bonus(get("point"), get("direction"), com, diameter, self.weight, self.tolerance)
        self.credited[i] = len(lines)
        return bonus

    def step_wait(self) -> Any:
        result: Any = self.venv.step_wait()
        obs, rewards, dones, infos = result
        obs = np.asarray(obs)
        bonus = np.zeros(self.num_envs)
        for i, (done, info) in enumerate(zip(dones, infos, strict=True)):
            if "env_reward" not in info:
                info["env_reward"] = float(rewards[i])
            if done:
                if "lines" in info:
                    bonus[i] = self._credit(i, info["lines"], info["com_true"])
                self.credited[i] = 0
                self.diameter[i] = np.nan
            elif obs[i, PHASE] > self.last[i, PHASE]:
                # A phase ended (not the last): its line is the scene's newest. The episode's first
                # phase end always comes before its last, so the diameter is known by then.
                scene = self.venv.env_method("scene", indices=[i])[0]
                self.diameter[i] = scene.diameter
                bonus[i] = self._credit(i, scene.lines, scene.com_true)
        self.last = obs
        return obs, (rewards + bonus).astype(np.float32), dones, infos


def line_heading(scene: Any) -> float:
    """The heading [rad from the inward normal, counter-clockwise] whose line of action from the
    scene's attachment point passes through its true CoM: where the payload stops turning (Eq. 1
    of the study), the heading a perfect search ends the phase on."""
    a, n, c = (
        np.asarray(v, dtype=np.float64) for v in (scene.attachment_point, scene.attachment_normal, scene.com_true)
    )
    v = c - a
    return math.atan2(float(n[0] * v[1] - n[1] * v[0]), float(n @ v))


class HeadingProgress(VecEnvWrapper):
    """Adds a training-only reward for each decision's progress of the heading in force towards
    :func:`line_heading`, ``weight * (|h - h*| - |h' - h*|)`` [rad] (h, h' the heading before and
    after, from the observations; 0 on the step a phase ends), so that a phase pays
    ``weight * (|h*| - |h_end - h*|)`` in all: the most for ending on the line through the CoM,
    never more for ending more phases than the episode has. Privileged (the true CoM), as a reward
    may be; the policy sees the public observation. Unlike the env's reward, which judges the
    lines ~1000 decisions later, and the rotation penalty, whose signal the lab's rate noise
    (~7 deg/s) swamps, this one says at once whether a heading change helped. Not potential-based
    on purpose: a potential's payback at each phase's end would pay the policy to delay ending
    phases. The env's own reward is kept in ``info["env_reward"]``. Must wrap the raw observations."""

    def __init__(self, venv: VecEnv, weight: float = 1.0) -> None:
        if not (math.isfinite(weight) and weight > 0.0):
            raise ValueError(f"weight {weight!r}: a finite value > 0")
        super().__init__(venv)
        self.weight = float(weight)
        self.last: npt.NDArray[np.float32] = np.zeros((self.num_envs, len(OBS_NAMES)), dtype=np.float32)
        self.target = np.zeros(self.num_envs)

    def _aim(self, i: int) -> None:
        self.target[i] = line_heading(self.venv.env_method("scene", indices=[i])[0])

    def reset(self) -> Any:
        self.last = np.asarray(self.venv.reset())
        for i in range(self.num_envs):
            self._aim(i)
        return self.last

    def step_wait(self) -> Any:
        result: Any = self.venv.step_wait()
        obs, rewards, dones, infos = result
        obs = np.asarray(obs)
        before = np.abs(self.last[:, HEADING].astype(np.float64) - self.target)
        after = np.abs(obs[:, HEADING].astype(np.float64) - self.target)
        ended = dones | (obs[:, PHASE] > self.last[:, PHASE])
        progress = np.where(ended, 0.0, self.weight * (before - after))
        for i, info in enumerate(infos):
            info.setdefault("env_reward", float(rewards[i]))
        for k in np.flatnonzero(ended):
            self._aim(int(k))  # the next phase's, or the next episode's first (autoreset)
        self.last = obs
        return obs, (rewards + progress).astype(np.float32), dones, infos


def incremented_heading(
    observation: npt.ArrayLike, action: npt.ArrayLike, increment: float, deadband: float = 0.0
) -> npt.NDArray[np.float32]:
    """The env's action (the heading over HEADING_SCALE) when ``action`` in [-1, 1] is a heading
    increment: ``clip(heading / HEADING_SCALE + increment * e(a), -1, 1)``, the heading being the
    ``heading`` entry of ``observation`` (rows of raw observations) and ``e`` the action outside a
    dead band of half-width ``deadband`` around 0, rescaled to [-1, 1]:
    ``e(a) = sign(a) max(|a| - deadband, 0) / (1 - deadband)``. The dead band lets a Gaussian policy
    hold a heading exactly (as the stop rule needs, 0.5 deg over 3 s, i.e. a mean increment of
    ~1/300 of 0.5 deg) by keeping its mean inside a band, as a motor driver ignores a command below
    its threshold. The training wrapper and the evaluation agent both act through this."""
    obs = np.asarray(observation, dtype=np.float32)
    a = np.clip(np.asarray(action, dtype=np.float64).reshape(*obs.shape[:-1], -1), -1.0, 1.0)
    if deadband:
        a = np.sign(a) * np.maximum(np.abs(a) - deadband, 0.0) / (1.0 - deadband)
    heading = obs[..., HEADING : HEADING + 1].astype(np.float64) / HEADING_SCALE
    return np.clip(heading + increment * a, -1.0, 1.0).astype(np.float32)


class HeadingIncrements(VecEnvWrapper):
    """Acts in heading increments: each action ``a`` in [-1, 1] becomes the env's action
    :func:`incremented_heading` of the last observation (the heading is 0 at a phase's start),
    with the increment ``increment_deg`` in action units and the dead band ``deadband`` (a
    fraction of the action range; 0, none, by default). Must wrap the raw observations."""

    def __init__(self, venv: VecEnv, increment_deg: float = 0.5, deadband: float = 0.0) -> None:
        try:
            self.increment = heading_change_action(increment_deg)
        except ValueError as e:
            raise ValueError(f"increment_deg: {e}") from None
        try:
            self.deadband = heading_deadband(deadband)
        except ValueError as e:
            raise ValueError(f"deadband: {e}") from None
        super().__init__(venv)
        self.last: npt.NDArray[np.float32] = np.zeros((self.num_envs, len(OBS_NAMES)), dtype=np.float32)

    def reset(self) -> Any:
        self.last = np.asarray(self.venv.reset())
        return self.last

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions).reshape(self.num_envs, -1)
        self.venv.step_async(incremented_heading(self.last, actions, self.increment, self.deadband))

    def step_wait(self) -> Any:
        result: Any = self.venv.step_wait()
        self.last = np.asarray(result[0])
        return result
