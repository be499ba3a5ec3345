"""Scenarios: every parameter of a ComPush run as one JSON-compatible dict.

A scenario is given as one of

- a preset name (see :data:`PRESETS`): ``"paper-sim"``, ``"paper-lab"``, ``"paper-sim-3pt"``;
- a mapping, deep-merged over a preset: the one named by its ``"preset"`` key, ``"paper-sim"``
  when it has none. Only the fields that differ need to be written, e.g.
  ``{"floor": {"mu": 0.2}}`` or ``{"preset": "paper-lab", "slip": {"rate": 0.0}}``. The key may
  name a registered env id instead (:data:`ENV_IDS`), whose scenario is then the base:
  ``{"preset": "ComPush-v1", "floor": {"tier": "fast"}}`` is what
  ``gymnasium.make("ComPush-v1", floor={"tier": "fast"})`` runs;
- a path (``str`` ending in ``.json``, or any :class:`os.PathLike`) to a JSON file holding such a
  mapping (or a complete scenario);
- ``None``: ``"paper-sim"``.

Deep merging replaces lists and scalars, merges nested mappings key by key, and replaces a
tagged mapping whose ``"kind"`` changes (``{"kind": "rectangle", ...}`` over a disk starts a new
shape). The result is validated by the Rust core, which fills in every default; an invalid value
raises :class:`compush.ConfigError` naming the field by its dotted path (``floor.mu``).
Units are SI; fields ending in ``_deg`` are degrees.

Scenario text (a file, or inline JSON on a command line) is bounded before it is parsed: at most
:data:`MAX_SCENARIO_BYTES` of UTF-8, nested at most :data:`MAX_SCENARIO_DEPTH` deep, no integer
literal longer than :data:`MAX_INT_DIGITS` digits, every number finite. Input beyond those is a
:class:`ConfigError` naming the file (or the text) and what is wrong, never a parse that takes
minutes, a ``RecursionError`` or a ``UnicodeDecodeError``.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from compush import _core
from compush._core import ConfigError

__all__ = [
    "MAX_INT_DIGITS",
    "MAX_SCENARIO_BYTES",
    "MAX_SCENARIO_DEPTH",
    "PRESETS",
    "config_error",
    "load_model",
    "load_scenario",
    "load_scenario_spec",
    "parse_json_object",
    "read_json_object",
    "scenario_json",
]

#: Names of the shipped presets.
PRESETS: tuple[str, ...] = tuple(_core.PRESETS)

#: The key of a scenario mapping that names the preset it is merged over (not a scenario field).
PRESET_KEY = "preset"

ScenarioLike = str | os.PathLike[str] | Mapping[str, Any] | None

#: Largest scenario file, or inline scenario JSON, read [bytes of UTF-8]. A complete scenario is
#: a few KiB; a 100 MB file took a minute and 2.4 GB to parse before being refused field by field.
#: A file's size is checked with ``stat`` before it is opened.
MAX_SCENARIO_BYTES = 1 << 20

#: Deepest nesting of objects and arrays accepted in scenario JSON (the top-level object is 1).
#: A real scenario is less than 6 deep; the limit keeps a hostile file from exhausting the stack.
MAX_SCENARIO_DEPTH = 64

#: Most digits in an integer literal. A double ends near 1.8e308, so no field can take a longer
#: one, and Python's own int-string limit (4300 digits) would raise a bare ``ValueError``.
MAX_INT_DIGITS = 400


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
    text = spec.strip()
    if text.startswith("{"):
        return load_scenario(parse_json_object(text, f"scenario {quote(spec)}"))
    if text in ENV_IDS:
        return load_scenario(ENV_IDS[text])
    if _ENV_ID.fullmatch(text) and text not in PRESETS and not Path(text).exists():
        raise config_error(
            f"scenario {quote(spec)}: no such env id; the registered ids are {', '.join(ENV_IDS)} "
            f"and the presets {', '.join(PRESETS)}",
            PRESET_KEY,
        )
    return load_scenario(text)


def load_model(scenario: ScenarioLike = None, **overrides: Any) -> _core.Model:
    """As :func:`load_scenario`, but returns the validated scenario as a core
    :class:`compush._core.Model`: validated once, here, and shared by whatever is built from it
    (episodes, batches, simulators, limit surfaces), none of which validates it again."""
    merged = _resolve(scenario)
    if overrides:
        _check_values(overrides, "scenario overrides")  # before merging: the merge recurses
        merged = _merge(merged, overrides, "")
    _check_values(merged, "scenario")
    _check_family_fields(merged)
    return _core.Model(json.dumps(merged))


#: The fields a payload family draws for every reset (``runners/family.rs``): a scenario that names a
#: family and sets one of them would have it silently replaced.
FAMILY_DRAWN = ("payload", "floor.mu", "floor.mu_field", "floor.support", "task.com_sampling")


def _check_family_fields(merged: Mapping[str, Any]) -> None:
    """A ConfigError naming the first field a payload family would overwrite that the scenario
    sets to something other than its preset's value (the preset's own values pass, so a
    scenario read back from an env of the family loads again)."""
    family = (merged.get("task") or {}).get("payload_family")
    name = merged.get("name")
    if family is None or name not in PRESETS:
        return
    preset = _preset(str(name))

    def at(doc: Mapping[str, Any], path: str) -> Any:
        value: Any = doc
        for key in path.split("."):
            value = value.get(key) if isinstance(value, Mapping) else None
        return value

    for path in FAMILY_DRAWN:
        if at(merged, path) != at(preset, path):
            fields = at(merged, path)
            where = path
            if path == "payload" and isinstance(fields, Mapping):
                changed = [k for k, v in fields.items() if v != preset["payload"].get(k)]
                where = f"payload.{changed[0]}" if changed else path
            raise config_error(
                f"scenario field `{where}`: the payload family `{family.get('name')}` draws it at every reset, "
                "so a value set here would be ignored; leave it out, or drop `task.payload_family`",
                where,
            )


def scenario_json(scenario: ScenarioLike = None, **overrides: Any) -> str:
    """As :func:`load_scenario`, but returns the validated scenario as JSON text."""
    return load_model(scenario, **overrides).scenario_json


def _resolve(scenario: ScenarioLike) -> dict[str, Any]:
    """The scenario as a complete (unvalidated) mapping."""
    if scenario is None:
        return _preset(PRESETS[0])
    if isinstance(scenario, Mapping):
        _check_values(scenario, "scenario")  # before merging: the merge recurses
        return _over_preset(scenario, "scenario")
    if isinstance(scenario, str) and scenario in PRESETS:
        return _preset(scenario)
    if isinstance(scenario, os.PathLike) or (isinstance(scenario, str) and _looks_like_path(scenario)):
        return _over_preset(_read(Path(scenario)), str(scenario))
    if isinstance(scenario, str):
        _preset(scenario)  # raises the core's message, which lists the known presets
    raise config_error(
        f"scenario must be a preset name, a mapping or a path to a JSON file, got {type(scenario).__name__}"
    )


def _looks_like_path(text: str) -> bool:
    return text.endswith(".json") or os.sep in text or (os.altsep is not None and os.altsep in text)


def _read(path: Path) -> Mapping[str, Any]:
    return read_json_object(path, f"scenario file {str(path)!r}")


def read_json_object(path: Path, what: str, *, max_bytes: int = MAX_SCENARIO_BYTES) -> dict[str, Any]:
    """The JSON object in the UTF-8 file ``path``, at most ``max_bytes`` long (checked before it
    is read), parsed as :func:`parse_json_object` does; else a :class:`ConfigError` on ``what``."""
    try:
        size = path.stat().st_size
        if size > max_bytes:
            raise config_error(f"{what} is {size} bytes, more than the limit of {max_bytes}")
        with path.open("rb") as f:
            # One byte past the limit: a file that grew since the stat, or a pipe (size 0).
            data = f.read(max_bytes + 1)
    except OSError as e:
        raise config_error(f"{what} cannot be read: {e.strerror or e}") from e
    if len(data) > max_bytes:
        raise config_error(f"{what} is more than the limit of {max_bytes} bytes")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise config_error(f"{what} is not UTF-8 text: byte {data[e.start]:#04x} at offset {e.start}") from e
    return parse_json_object(text, what, max_bytes=max_bytes)


def parse_json_object(text: str, what: str, *, max_bytes: int = MAX_SCENARIO_BYTES) -> dict[str, Any]:
    """``text`` parsed as a JSON object; else a :class:`ConfigError` saying what ``what`` is not.

    The text is bounded as the module docs say (``max_bytes`` of UTF-8, nesting, integer length,
    finite numbers), so no input can make the parse slow or raise anything but ConfigError."""
    # Characters never outnumber UTF-8 bytes: a longer text is refused before it is encoded.
    if len(text) > max_bytes:
        raise config_error(f"{what} is more than the limit of {max_bytes} bytes")
    try:
        size = len(text.encode("utf-8"))
    except UnicodeEncodeError as e:
        # A lone surrogate: a command-line argument that was not UTF-8 (Python's surrogateescape).
        raise config_error(f"{what} is not UTF-8 text: undecodable character at offset {e.start}") from e
    if size > max_bytes:
        raise config_error(f"{what} is {size} bytes, more than the limit of {max_bytes}")
    try:
        data = json.loads(text, parse_int=_parse_int)
    except json.JSONDecodeError as e:
        raise config_error(f"{what} is not valid JSON: {e}") from e
    except _IntTooLong as e:
        raise config_error(f"{what}: an integer of {e.digits} digits, more than the limit of {MAX_INT_DIGITS}") from e
    except RecursionError as e:
        raise config_error(f"{what} is nested more than {MAX_SCENARIO_DEPTH} levels deep") from e
    if not isinstance(data, dict):
        raise config_error(f"{what} must hold a JSON object, got {type(data).__name__}")
    _check_values(data, what)
    return data


class _IntTooLong(Exception):
    def __init__(self, digits: int) -> None:
        super().__init__(digits)
        self.digits = digits


def _parse_int(literal: str) -> int:
    """``int(literal)``, refused past :data:`MAX_INT_DIGITS` (int() is quadratic in the digits)."""
    digits = len(literal) - literal.startswith("-")
    if digits > MAX_INT_DIGITS:
        raise _IntTooLong(digits)
    return int(literal)


def quote(text: str, limit: int = 60) -> str:
    """``repr(text)``, cut to about ``limit`` characters: an error message must stay one line
    even when the text it names is a megabyte of inline JSON."""
    if len(text) <= limit:
        return repr(text)
    return repr(text[:limit]) + f"... ({len(text)} characters)"


def _preset(name: str) -> dict[str, Any]:
    return json.loads(_core.preset_json(name))  # type: ignore[no-any-return]


def _over_preset(mapping: Mapping[str, Any], what: str) -> dict[str, Any]:
    body = dict(mapping)
    base = body.pop(PRESET_KEY, PRESETS[0])
    if not isinstance(base, str):
        raise config_error(f"{what}: `{PRESET_KEY}` must be a preset name or a registered env id, got {base!r}")
    if base in ENV_IDS:
        # A registered id's scenario is itself a mapping over a preset: merging over it makes
        # {"preset": "ComPush-v1", "floor": {"tier": "fast"}} the id's scenario with its tier
        # swapped, as gymnasium.make("ComPush-v1", floor={"tier": "fast"}) is, for the command
        # lines and the Simulator too.
        return _merge(_over_preset(ENV_IDS[base], base), body, "")
    if base not in PRESETS:
        raise config_error(
            f"{what}: unknown scenario preset {json.dumps(base)}; known presets: {', '.join(PRESETS)}; "
            f"or a registered env id: {', '.join(ENV_IDS)}",
            PRESET_KEY,
        )
    return _merge(_preset(base), body, "")


def config_error(message: str, field: str = "scenario") -> ConfigError:
    """A :class:`ConfigError` raised on the Python side, with ``.field`` set like the core's
    (a dotted path, or ``scenario`` for the document as a whole)."""
    error = ConfigError(message)
    error.field = field
    return error


def _merge(base: dict[str, Any], override: Mapping[str, Any], prefix: str) -> dict[str, Any]:
    """`override` deep-merged over `base` (neither is modified). A key `base` does not have is
    an unknown field: `base` is a complete scenario serialised by the core, so it has them all."""
    out = dict(base)
    for key, value in override.items():
        path = f"{prefix}{key}"
        if key not in base:
            known = ", ".join(sorted(base))
            raise config_error(f"scenario field `{path}`: unknown field; known fields here: {known}", path)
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


def _check_values(value: Any, what: str, path: str = "", depth: int = 1) -> None:
    """Every number finite and within a double's range, nesting at most MAX_SCENARIO_DEPTH deep:
    JSON has no NaN or infinity, so name the field rather than fail to serialise or parse."""
    if isinstance(value, float) and not math.isfinite(value):
        raise config_error(f"{what} field `{path}` = {value}: must be a finite number", path)
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > sys.float_info.max:
        # Not formatted: str() of a long enough int raises (Python's int-string limit).
        raise config_error(
            f"{what} field `{path}`: an integer of {value.bit_length()} bits, past any number a field takes", path
        )
    if isinstance(value, Mapping | list | tuple) and depth > MAX_SCENARIO_DEPTH:
        raise config_error(f"{what} is nested more than {MAX_SCENARIO_DEPTH} levels deep")
    if isinstance(value, Mapping):
        for k, v in value.items():
            _check_values(v, what, f"{path}.{k}" if path else str(k), depth + 1)
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            _check_values(v, what, f"{path}[{i}]", depth + 1)


def _study_com_sampling() -> dict[str, Any]:
    """The registered ids' CoM draw: uniform in the disk of a third of the study's payload radius
    (read from the ``paper-sim`` preset, so that the preset stays the one place it is given)."""
    radius = float(_preset("paper-sim")["payload"]["shape"]["radius"])
    return {"com_sampling": {"radius": radius / 3}}


def _unseen(split: str, preset: str = "paper-sim") -> dict[str, Any]:
    """The unseen-payloads ids' scenario: ``preset``'s robot, timing, task and sensing (the
    study's simulation, ``paper-sim``, by default) with the payload and floor (μ, μ field,
    support) of the ``unseen-v1`` family's ``split`` each reset (:mod:`compush.sim.family`)."""
    return {"preset": preset, "task": {"payload_family": {"name": "unseen-v1", "split": split}}}


#: The registered env ids (:mod:`compush.env.registry` registers them with Gymnasium) and the
#: scenario each runs: a mapping merged over its preset.
ENV_IDS: dict[str, dict[str, Any]] = {
    "ComPush-v1": {"preset": "paper-sim", "task": _study_com_sampling()},
    "ComPushLab-v1": {"preset": "paper-lab", "task": _study_com_sampling()},
    "ComPush-v0": {"preset": "fast-push", "task": _study_com_sampling()},
    "ComPushLab-v0": {"preset": "fast-push-lab", "task": _study_com_sampling()},
    "ComPushUnseen-v1": _unseen("train"),
    "ComPushUnseenTest-v1": _unseen("test"),
    "ComPush-v2": {"preset": "paper-sim-v2", "task": _study_com_sampling()},
    "ComPushLab-v2": {"preset": "paper-lab-v2", "task": _study_com_sampling()},
    "ComPushUnseen-v2": _unseen("train", "paper-sim-v2"),
    "ComPushUnseenTest-v2": _unseen("test", "paper-sim-v2"),
    "ComPushLabUnseen-v2": _unseen("train", "paper-lab-v2"),
    "ComPushLabUnseenTest-v2": _unseen("test", "paper-lab-v2"),
}

#: What a scenario spec that means an env id looks like (`Name-v3`).
_ENV_ID = re.compile(r"[A-Za-z][\w:]*-v\d+")
