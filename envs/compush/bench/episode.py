"""One episode of an agent on a scenario, step by step, for pictures and videos.

:func:`run_suite <compush.bench.suite.run_suite>` scores many episodes and keeps one record
each; :func:`run_episode` plays one and keeps what a picture of it needs: the frames
(``render_mode="rgb_array"``) every ``frame_step`` control steps, the heading bounds the agent
searched between in each phase, the payload's outline and the final ``info``. Episode k of a
suite and ``run_episode(..., seed=seed + k)`` at the same CoM are the same episode: same reset
seed, same CoM, same actions (``deterministic=True``), so the same trajectory.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from compush import _core
from compush.agents import Agent
from compush.bench.suite import scenario_for_com
from compush.env.single import ComPushEnv
from compush.sim.scenario import ScenarioLike, load_scenario

__all__ = ["EpisodeTrace", "reset_for_com", "run_episode"]


@dataclass
class EpisodeTrace:
    """What :func:`run_episode` keeps of an episode."""

    #: The final step's ``info`` (``com_true``, ``com_estimate``, ``error_mm``, ``lines``, ...).
    info: dict[str, Any]
    #: The validated scenario the episode ran on (every default filled in).
    scenario: dict[str, Any]
    #: The payload's outline [m, payload frame, from the centroid], a closed polygon (a disk as
    #: a 256-gon), as the core draws it.
    outline: npt.NDArray[np.float64]
    #: The payload's diameter [m] (the error's unit).
    diameter: float
    #: Per phase, the distinct ``agent.bounds`` ``(low, high)`` [rad from the inward normal]
    #: in the order the agent held them (empty for an agent without bounds).
    bounds: list[list[tuple[float, float]]] = field(default_factory=list)
    #: Every ``frame_step``-th frame (none when ``frame_step`` is 0), then the last one.
    frames: list[npt.NDArray[np.uint8]] = field(default_factory=list)
    #: Control steps the episode took.
    steps: int = 0
    #: The environment's frame rate, one frame per control step [1/s] (``1 / dt_control``).
    fps: float = 0.0


def reset_for_com(scenario: Mapping[str, Any], com: tuple[float, float] | None) -> tuple[dict[str, Any], Any]:
    """The scenario and ``reset(options=...)`` that make the payload's *true* CoM ``com`` [m]:
    :func:`compush.bench.suite.scenario_for_com` (the core's inversion of the study's Eq. 1 where
    the payload carries point masses), with its reset CoM as the reset's ``com`` option."""
    spec, reset_com = scenario_for_com(scenario, com)
    return spec, None if reset_com is None else {"com": reset_com}


def run_episode(
    agent: Agent,
    scenario: ScenarioLike,
    *,
    com: tuple[float, float] | None = None,
    seed: int = 0,
    frame_step: int = 0,
    deterministic: bool = True,
) -> EpisodeTrace:
    """Plays one episode of ``agent`` on ``scenario``, reset with ``seed``.

    Args:
        agent: anything with SB3's ``predict``; its ``bounds`` attribute, when it has one, is
            drawn in the frames and kept per phase.
        scenario: a preset name, mapping or path (:func:`compush.sim.scenario.load_scenario`).
        com: the true CoM [m, payload frame, from the centroid]; ``None`` draws it from the
            scenario's ``task.com_sampling`` (or takes ``payload.com``).
        seed: the reset seed (it fixes the whole episode).
        frame_step: keep every ``frame_step``-th frame, then the last one; 0 keeps only the last.
        deterministic: passed to ``predict``.
    """
    spec, options = reset_for_com(load_scenario(scenario), com)
    env = ComPushEnv(scenario=spec, render_mode="rgb_array")
    try:
        obs, _ = env.reset(seed=seed, options=options)
        frames: list[npt.NDArray[np.uint8]] = []
        bounds: list[list[tuple[float, float]]] = [[]]
        phase = 0
        steps = 0
        state: Any = None
        start = np.ones((1,), dtype=bool)
        while True:
            action, state = agent.predict(obs, state=state, episode_start=start, deterministic=deterministic)
            start = np.zeros((1,), dtype=bool)
            env.agent_bounds = getattr(agent, "bounds", None)
            obs, _, terminated, truncated, info = env.step(action)
            if env.agent_bounds is not None and (not bounds[-1] or bounds[-1][-1] != env.agent_bounds):
                bounds[-1].append(env.agent_bounds)
            if info["phase"] != phase and not terminated:
                phase = info["phase"]
                bounds.append([])
            steps += 1
            if frame_step and steps % frame_step == 0:
                frames.append(_frame(env))
            if terminated or truncated:
                break
        frames.append(_frame(env))
        fps = float(env.metadata["render_fps"])
        # The payload the episode ran: on a payload-family id the one drawn at the reset, not
        # the base scenario's (whose disk may be another shape and size than the draw).
        outline, diameter = env.payload_outline()
        scenario_done = env.scenario
        if env.payload_draws is not None and env.scenario_index is not None:
            scenario_done = json.loads(env.payload_draws.model(env.scenario_index).scenario_json)
    finally:
        env.close()
    return EpisodeTrace(
        info=info,
        scenario=scenario_done,
        outline=outline,
        diameter=diameter,
        bounds=bounds,
        frames=frames,
        steps=steps,
        fps=fps,
    )


def _frame(env: ComPushEnv) -> npt.NDArray[np.uint8]:
    frame = env.render()
    assert frame is not None  # render_mode="rgb_array"
    return frame


def payload_outline(scenario: Mapping[str, Any]) -> tuple[npt.NDArray[np.float64], float]:
    """The payload's outline [m, payload frame, from the centroid] and diameter [m] as the core
    has them (its scene at rest), for any shape."""
    scene = _core.Episode(json.dumps(dict(scenario)), 0).scene()
    return np.asarray(scene.outline, dtype=np.float64), float(scene.diameter)
