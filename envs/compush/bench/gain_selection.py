"""Choosing the rate-feedback agent's gain on the training ids only: the sweep and its selection rule.

A gain is *stable* when every training id ends at least :data:`STABLE` of its phases; the
choice is the largest stable gain one grid step below the smallest unstable one (a margin,
since the loop's stability depends on the payload and the noise), or the largest gain when
none is unstable. ``baselines/select_gain.py`` runs it and writes the table.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from compush.agents.rate_feedback import RateFeedbackAgent
from compush.bench.suite import run_suite, summarize
from compush.sim.scenario import ENV_IDS

__all__ = ["STABLE", "SUMMARY_KEYS", "TRAIN_IDS", "choose", "sweep"]

#: The v2 ids an agent may tune on: the sim and lab ids (the boards score them on seeds from
#: 10000) and the unseen families' train splits.
TRAIN_IDS = ("ComPush-v2", "ComPushLab-v2", "ComPushUnseen-v2", "ComPushLabUnseen-v2")
#: Fewest fraction of phases ended at a stable gain.
STABLE = 0.95
#: The summary entries kept per id and gain.
SUMMARY_KEYS = ("iqm_error_pct", "mean_error_pct", "success_rate", "phases_converged_rate", "mean_time_s")


def choose(gains: Sequence[float], phases: Mapping[float, Sequence[float]]) -> float:
    """The rule of the module docstring: ``phases[g]`` holds each id's fraction of phases ended
    at gain ``g``, ``gains`` ascending."""
    unstable = [g for g in gains if min(phases[g]) < STABLE]
    if not unstable:
        return gains[-1]
    below = [g for g in gains if g < unstable[0]]
    if len(below) >= 2:
        return below[-2]
    return below[0] if below else gains[0]


def sweep(
    ids: Sequence[str], gains: Sequence[float], *, episodes: int, seed: int
) -> dict[str, dict[str, dict[str, float]]]:
    """Each id's summary (:data:`SUMMARY_KEYS`) at each gain, keyed by id then ``str(gain)``,
    on ``episodes`` episodes from ``seed``.

    Raises:
        ValueError: an id is not registered, or the seeds reach the boards' (10000 on).
    """
    for env_id in ids:
        if env_id not in ENV_IDS:
            raise ValueError(f"{env_id!r}: not an env id; the registered ids are {', '.join(ENV_IDS)}")
    if seed + episodes > 10_000:
        raise ValueError(f"seeds {seed}..{seed + episodes - 1} reach the boards' seeds (10000 on)")
    results: dict[str, dict[str, dict[str, float]]] = {}
    for env_id in ids:
        for g in gains:
            records = run_suite(RateFeedbackAgent(gain=g), dict(ENV_IDS[env_id]), episodes=episodes, seed=seed)
            summary = summarize(records, seed=0).as_dict()
            results.setdefault(env_id, {})[str(g)] = {key: summary[key] for key in SUMMARY_KEYS}
    return results
