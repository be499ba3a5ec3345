"""Payload families: which scenario of a split a reset runs, the split's models, and what ``info`` says of the draw.

A scenario whose ``task.payload_family`` names a shipped family and a split (``{"name":
"unseen-v1", "split": "train"}``; the families are ``compush._core.FAMILIES``, their files in
``crates/compush-core/families/``) runs another payload every episode: each reset picks one of
the split's scenarios (the core's ``PayloadFamily``: the scenario with its payload and floor
drawn) and resets the episode onto it. :func:`payload_draws` gives the split of a model, or
``None`` for a scenario that names no family; the environments call it once and then
:meth:`PayloadDraws.index`, :meth:`PayloadDraws.model` and :meth:`PayloadDraws.info` at each
reset.

Which scenario a reset runs (:meth:`PayloadDraws.index`): on the test split a seeded reset
``reset(seed=k)`` runs scenario ``k mod n_test``, so that the episodes of seeds ``s, s + 1, ...,
s + n_test - 1`` run every test scenario once; otherwise (the train split, or a reset without a
seed) the index is drawn uniformly from the reset's generator (the env's ``np_random``, seeded
by the reset), before the core's seed is drawn from it. Either way a seed fixes the scenario and
the episode.

The models of a split are built once per process, on first use, and shared by every
environment of the same scenario (building one takes a few milliseconds).
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from compush import _core

__all__ = ["SPLITS", "PayloadDraws", "payload_draws"]

#: The splits of a family.
SPLITS = ("train", "test")

#: The families in use in this process, by the JSON text of the scenario that names them.
_FAMILIES: dict[str, _core.PayloadFamily] = {}


class PayloadDraws:
    """One split of a payload family over one base scenario; see the module docs.

    Pickles and deep-copies as the scenario's text: the copy shares this process's models.
    """

    def __init__(self, family: _core.PayloadFamily, split: str, key: str) -> None:
        if split not in SPLITS:
            raise ValueError(f"split must be one of {SPLITS}, got {split!r}")
        #: The core's family (both splits).
        self.family = family
        #: ``"train"`` or ``"test"``.
        self.split = split
        #: Number of scenarios in the split.
        self.n = family.split_len(split)
        self._key = key
        self._descriptions: dict[int, dict[str, Any]] = {}

    def index(self, seed: int | None, rng: np.random.Generator) -> int:
        """The scenario a reset runs: ``seed mod n`` on the test split when the reset is seeded,
        else a uniform draw from ``rng`` (the env's generator, already seeded by the reset)."""
        if self.split == "test" and seed is not None:
            return seed % self.n
        return int(rng.integers(self.n))

    def model(self, index: int) -> _core.Model:
        """The model of scenario ``index`` (built on first use, then shared)."""
        return self.family.model(self.split, index)

    def info(self, index: int) -> dict[str, Any]:
        """What an episode's ``info`` says of scenario ``index`` (a fresh dict each call):
        ``scenario_index``, ``split``, and ``payload``: ``shape`` (``disk``, ``rectangle`` or
        ``polygon``), ``diameter_m`` [m] (the unit of the episode's error), ``mass_kg``,
        ``mu`` (the floor's), ``mu_field`` (its kind) and ``support`` (its kind)."""
        description = self._descriptions.get(index)
        if description is None:
            model = self.model(index)
            scenario = json.loads(model.scenario_json)
            description = {
                "shape": str(scenario["payload"]["shape"]["kind"]),
                "diameter_m": float(model.diameter),
                "mass_kg": float(scenario["payload"]["mass"]),
                "mu": float(scenario["floor"]["mu"]),
                "mu_field": str(scenario["floor"]["mu_field"]["kind"]),
                "support": str(scenario["floor"]["support"]["kind"]),
            }
            self._descriptions[index] = description
        return {"scenario_index": index, "split": self.split, "payload": dict(description)}

    def __reduce__(self) -> tuple[Any, tuple[str]]:
        return _draws_of_text, (self._key,)

    def __repr__(self) -> str:
        return f"PayloadDraws({self.family.name!r}, split={self.split!r}, n={self.n})"


def payload_draws(model: _core.Model) -> PayloadDraws | None:
    """The split ``model``'s scenario names in ``task.payload_family``, or ``None``; the family
    is made once per process for each scenario text, so its models are shared."""
    return _draws_of_text(model.scenario_json, model)


def _draws_of_text(text: str, model: _core.Model | None = None) -> PayloadDraws | None:
    reference = json.loads(text)["task"].get("payload_family")
    if reference is None:
        return None
    family = _FAMILIES.get(text)
    if family is None:
        base = model if model is not None else _core.Model(text)
        family = _core.PayloadFamily(_core.family_json(str(reference["name"])), base)
        _FAMILIES[text] = family
    return PayloadDraws(family, str(reference["split"]), text)
