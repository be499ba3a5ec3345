"""What the flags name, resolved: ``--scenario``, ``--positions``, ``--overrides``."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from compush.agents import AGENTS
from compush.bench.episode import payload_outline
from compush.bench.suite import PAPER_POSITIONS_MM, random_positions
from compush.cli.files import CliError
from compush.sim.scenario import ENV_IDS, load_scenario, load_scenario_spec, parse_json_object, quote

__all__ = ["default_preset", "overrides", "positions", "random_com_radius", "resolve_scenario"]


def default_preset(agent: str) -> str:
    """The preset ``agent`` runs on when --scenario is not given: a built-in agent's own
    (:class:`compush.agents.AgentEntry`), else ``paper-sim``."""
    entry = AGENTS.get(agent)
    return "paper-sim" if entry is None else entry.preset


def resolve_scenario(spec: str | None, agent: str, *, sampled: bool) -> dict[str, Any]:
    """``--scenario``: a registered env id (its scenario), a preset name, a JSON path or inline
    JSON (:func:`compush.sim.scenario.load_scenario_spec`).

    Without one, the agent's default preset; ``sampled`` adds the registered ids' per-episode
    CoM draw (uniform in R/3), which ``eval`` wants and ``baseline`` (fixed positions) does not.
    """
    if spec is not None:
        return load_scenario_spec(spec)
    preset = default_preset(agent)
    if sampled:
        return load_scenario({"preset": preset, "task": ENV_IDS["ComPush-v1"]["task"]})
    return load_scenario(preset)


def random_com_radius(scenario: Mapping[str, Any]) -> float:
    """Radius [m] of the disk around the centroid that ``--positions random:N`` draws from:
    the scenario's ``task.com_sampling.radius`` when it has one; otherwise a third of the
    shape's inscribed radius about the centroid (R/3 for a disk of radius R, as the registered
    ids sample; h/6 for a w × h rectangle with h <= w), so every position is well inside."""
    sampling = (scenario.get("task") or {}).get("com_sampling")
    if sampling and sampling.get("radius") is not None:
        return float(sampling["radius"])
    shape = scenario["payload"]["shape"]
    if shape.get("kind") == "disk":
        return float(shape["radius"]) / 3
    outline, _ = payload_outline(load_scenario(scenario))
    # Distance from the centroid (the origin) to the nearest edge of the outline.
    a, b = outline, np.roll(outline, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", -a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0.0, 1.0)
    nearest = a + t[:, None] * ab
    return float(np.min(np.linalg.norm(nearest, axis=1))) / 3


def positions(spec: str, scenario: Mapping[str, Any], seed: int) -> list[tuple[float, float]]:
    """``--positions``: ``paper`` (the study's five) or ``random:N`` (N drawn uniformly on the
    disk of :func:`random_com_radius`, seeded by ``seed``) [m]."""
    if spec == "paper":
        return [(x / 1e3, y / 1e3) for x, y in PAPER_POSITIONS_MM]
    if spec.startswith("random:"):
        try:
            n = int(spec.split(":", 1)[1])
        except ValueError as e:
            raise CliError(f"--positions random:N needs a whole number N, got {spec!r}") from e
        if n <= 0:
            raise CliError(f"--positions random:N needs N > 0, got {n}")
        return random_positions(n, random_com_radius(scenario), seed)
    raise CliError(f"--positions must be 'paper' or 'random:N', got {spec!r}")


def overrides(text: str) -> dict[str, Any]:
    """``--overrides``: scenario sections as a JSON object."""
    return parse_json_object(text, f"--overrides {quote(text)}")


def scenario_label(spec: str | None, scenario: Mapping[str, Any]) -> str:
    """How a table, a JSON file or a figure names the scenario a command ran: the preset's name,
    or for a scenario that draws its payload from a family (the unseen ids) the id or spec asked
    for and the family, since the preset's payload is not what ran."""
    family = (scenario.get("task") or {}).get("payload_family")
    if family is None:
        return str(scenario.get("name", ""))
    asked = spec if spec is not None and spec.strip() in ENV_IDS else str(scenario.get("name", ""))
    return f"{asked} (payloads of {family['name']}, {family['split']} split)"
