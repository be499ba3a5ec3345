"""Scenarios: every parameter of a ComPush run as one JSON-compatible dict.

A scenario is given as one of

- a preset name (see :data:`PRESETS`): ``"paper-sim"``, ``"paper-lab"``, ``"paper-sim-3pt"``;
- a mapping, deep-merged over a preset: the one named by its ``"preset"`` key, ``"paper-sim"``
  when it has none. Only the fields that differ need to be written, e.g.
  ``{"floor": {"mu": 0.2}}`` or ``{"preset": "paper-lab", "slip": {"rate": 0.0}}``;
- a path (``str`` ending in ``.json``, or any :class:`os.PathLike`) to a JSON file holding such a
  mapping (or a complete scenario);
- ``None``: ``"paper-sim"``.

Deep merging replaces lists and scalars, merges nested mappings key by key, and replaces a
tagged mapping whose ``"kind"`` changes (``{"kind": "rectangle", ...}`` over a disk starts a new
shape). The result is validated by the Rust core, which fills in every default; an invalid value
raises :class:`compush.ConfigError` naming the field by its dotted path (``floor.mu``).
Units are SI; fields ending in ``_deg`` are degrees.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from compush import _core
from compush._core import ConfigError

__all__ = ["PRESETS", "load_scenario", "load_scenario_spec", "scenario_json"]

#: Names of the shipped presets.
PRESETS: tuple[str, ...] = tuple(_core.PRESETS)

#: The key of a scenario mapping that names the preset it is merged over (not a scenario field).
PRESET_KEY = "preset"

ScenarioLike = str | os.PathLike[str] | Mapping[str, Any] | None


def load_scenario(scenario: ScenarioLike = None, **overrides: Any) -> dict[str, Any]:
    """Resolves and validates a scenario; returns it complete, every default filled in.

    Args:
        scenario: a preset name, a mapping merged over a preset, a path to a JSON file, or
            ``None`` for ``"paper-sim"`` (see the module docs).
        **overrides: top-level sections deep-merged last, e.g. ``task={"phase_time_limit": 10}``.

    Raises:
        ConfigError: an unknown preset, an unreadable or malformed file, an unknown field, or a
            value the simulator cannot accept; the message names the field.
    """
    return json.loads(scenario_json(scenario, **overrides))  # type: ignore[no-any-return]


def load_scenario_spec(spec: str) -> dict[str, Any]:
    """A scenario named on a command line: a registered env id, a preset name, a JSON path, or
    inline JSON, validated and complete.

    An env id gives the id's scenario (for the registered ids, the CoM drawn per episode); inline
    JSON (text starting with ``{``) is a mapping merged over a preset, as a scenario file holds:
    ``'{"preset": "paper-sim", "floor": {"mu": 0.2}}'``; a preset or a file is exactly what it says.
    """
    from compush import ENV_IDS  # the ids are registered by the package, which imports this module

    text = spec.strip()
    if text.startswith("{"):
        return load_scenario(parse_json_object(text, f"scenario {spec!r}"))
    if text in ENV_IDS:
        return load_scenario(ENV_IDS[text])
    return load_scenario(text)


def scenario_json(scenario: ScenarioLike = None, **overrides: Any) -> str:
    """As :func:`load_scenario`, but returns the validated scenario as JSON text (what the core
    takes)."""
    merged = _resolve(scenario)
    if overrides:
        merged = _merge(merged, overrides, "")
    _check_finite(merged, "")
    return _core.validate_scenario(json.dumps(merged))


def _resolve(scenario: ScenarioLike) -> dict[str, Any]:
    """The scenario as a complete (unvalidated) mapping."""
    if scenario is None:
        return _preset(PRESETS[0])
    if isinstance(scenario, Mapping):
        return _over_preset(scenario, "scenario")
    if isinstance(scenario, str) and scenario in PRESETS:
        return _preset(scenario)
    if isinstance(scenario, os.PathLike) or (isinstance(scenario, str) and _looks_like_path(scenario)):
        return _over_preset(_read(Path(scenario)), str(scenario))
    if isinstance(scenario, str):
        _preset(scenario)  # raises the core's message, which lists the known presets
    raise ConfigError(
        f"scenario must be a preset name, a mapping or a path to a JSON file, got {type(scenario).__name__}"
    )


def _looks_like_path(text: str) -> bool:
    return text.endswith(".json") or os.sep in text or (os.altsep is not None and os.altsep in text)


def _read(path: Path) -> Mapping[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise ConfigError(f"scenario file {str(path)!r} cannot be read: {e.strerror or e}") from e
    return parse_json_object(text, f"scenario file {str(path)!r}")


def parse_json_object(text: str, what: str) -> dict[str, Any]:
    """``text`` parsed as a JSON object; else a :class:`ConfigError` saying what ``what`` is not."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ConfigError(f"{what} is not valid JSON: {e}") from e
    if not isinstance(data, dict):
        raise ConfigError(f"{what} must hold a JSON object, got {type(data).__name__}")
    return data


def _preset(name: str) -> dict[str, Any]:
    return json.loads(_core.preset_json(name))  # type: ignore[no-any-return]


def _over_preset(mapping: Mapping[str, Any], what: str) -> dict[str, Any]:
    body = dict(mapping)
    base = body.pop(PRESET_KEY, PRESETS[0])
    if not isinstance(base, str):
        raise ConfigError(f"{what}: `{PRESET_KEY}` must be a preset name, got {base!r}")
    return _merge(_preset(base), body, "")


def _merge(base: dict[str, Any], override: Mapping[str, Any], prefix: str) -> dict[str, Any]:
    """`override` deep-merged over `base` (neither is modified). A key `base` does not have is
    an unknown field: `base` is a complete scenario serialised by the core, so it has them all."""
    out = dict(base)
    for key, value in override.items():
        path = f"{prefix}{key}"
        if key not in base:
            known = ", ".join(sorted(base))
            raise ConfigError(f"scenario field `{path}`: unknown field; known fields here: {known}")
        old = base[key]
        if (
            isinstance(value, Mapping)
            and isinstance(old, dict)
            and value.get("kind", old.get("kind")) == old.get("kind")
        ):
            out[key] = _merge(old, value, f"{path}.")
        else:
            # A scalar, a list, null, or a tagged mapping of another kind: the core checks its fields.
            out[key] = _plain(value)
    return out


def _plain(value: Any) -> Any:
    """Mappings, tuples, arrays and numpy scalars as the dicts, lists and numbers `json.dumps` writes."""
    if isinstance(value, np.ndarray | np.generic):
        value = value.tolist()
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _check_finite(value: Any, path: str) -> None:
    """JSON has no NaN or infinity: name the field rather than fail to parse."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"scenario field `{path}` = {value}: must be a finite number")
    if isinstance(value, dict):
        for k, v in value.items():
            _check_finite(v, f"{path}.{k}" if path else str(k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _check_finite(v, f"{path}[{i}]")
