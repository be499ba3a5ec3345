"""Ablating a track: each imperfection of the robot and the sensing turned off in turn, and a true-line reference.

The error an agent could remove is its error above :class:`TrueLinePusher`'s, which pushes
through the hidden true CoM from the start; what that reference scores, no agent removes.
``baselines/ablate.py`` writes the tables (its docstring says what each row and column is).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from compush import _core
from compush.bench.agent_specs import load_agent
from compush.bench.suite import EpisodeRecord, run_suite, summarize
from compush.sim.family import payload_draws
from compush.sim.scenario import ENV_IDS, load_scenario

#: The imperfections of the lab presets, each as the override that turns it off.
IDEAL_SENSING = {"sensing": {"yaw_noise_deg": 0.0, "position_noise": 0.0, "latency_steps": 0, "occlusion": None}}
NO_SLIP = {"slip": {"rate": 0.0}}
NO_ATTITUDE = {"attitude": {"enabled": False}}
NO_MU_JITTER = {"floor": {"mu_jitter": 0.0}}
IMPERFECTIONS: dict[str, dict[str, Any]] = {
    "motion capture (noise, latency, occlusion)": IDEAL_SENSING,
    "wheel slip": NO_SLIP,
    "attitude correction": NO_ATTITUDE,
    "μ jitter (per episode)": NO_MU_JITTER,
}


class TrueLinePusher:
    """Pushes along the line from the attachment point through the true CoM (hidden state, read
    from the env's scene after every step): the reference for a perfect choice of heading."""

    def __init__(self) -> None:
        self.env: Any = None

    def bind(self, env: Any) -> None:
        """Called by ``run_suite`` after each reset."""
        self.env = env

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> Any:
        # The env's scene is what its renderer draws: the true CoM and the attachment point in
        # the payload frame. No scored agent reads it.
        scene = self.env._episode.scene()
        point = np.asarray(scene.attachment_point)
        normal = np.asarray(scene.attachment_normal)
        to_com = np.asarray(scene.com_true) - point
        heading = math.atan2(normal[0] * to_com[1] - normal[1] * to_com[0], float(normal @ to_com))
        return np.array([heading / (math.pi / 2)], dtype=np.float32), state


def variants(track: str) -> list[tuple[str, dict[str, Any]]]:
    """(label, overrides) of a track: as registered, each imperfection its preset has turned off
    in turn, and all of them off."""
    base = load_scenario(ENV_IDS[track])
    present = {
        name: patch
        for name, patch in IMPERFECTIONS.items()
        if load_scenario(ENV_IDS[track], **patch) != base  # turning it off changes something
    }
    out: list[tuple[str, dict[str, Any]]] = [("as registered", {})]
    out += [(f"without {name}", patch) for name, patch in present.items()]
    if len(present) > 1:
        merged: dict[str, Any] = {}
        for patch in present.values():
            for section, fields in patch.items():
                merged.setdefault(section, {}).update(fields)
        out.append(("ideal robot and sensing", merged))
    return out


def field_kinds(track: str) -> list[str] | None:
    """The μ-field kind of each scenario of a payload-family track (by scenario index), else None:
    on a non-uniform field the centre of friction is off the CoM, and the line the stop rule
    accepts through it misses the CoM by a physical offset no agent controls."""
    scenario = load_scenario(ENV_IDS[track])
    draws = payload_draws(_core.Model(json.dumps(scenario)))
    if draws is None:
        return None
    return [str(draws.info(i)["payload"]["mu_field"]) for i in range(draws.n)]


def score(
    agent_name: str, track: str, overrides: Mapping[str, Any], *, episodes: int, seed: int
) -> list[EpisodeRecord]:
    """One pusher's records on ``track`` with ``overrides``."""
    scenario = load_scenario(ENV_IDS[track], **overrides)
    if agent_name == "true-line":
        pusher = TrueLinePusher()
        return run_suite(pusher, scenario, episodes=episodes, seed=seed, on_reset=pusher.bind)
    agent = load_agent(agent_name, scenario, seed)
    return run_suite(agent, scenario, episodes=episodes, seed=seed)


def row(records: Sequence[EpisodeRecord]) -> dict[str, Any]:
    """The figures of one table cell: IQM and mean error (a failed episode counts as 100 % D),
    phases ended, mean time."""
    s = summarize(records, n_boot=500)
    return {
        "iqm_error_pct": s.iqm_error_pct,
        "iqm_error_pct_ci": s.iqm_error_pct_ci,
        "mean_error_pct": s.mean_error_pct,
        "phases_converged_rate": s.phases_converged_rate,
        "mean_time_s": s.mean_time_s,
        "episodes": s.episodes,
    }
