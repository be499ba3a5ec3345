"""The evaluator: scores any agent on a fixed suite of seeds and CoM positions, in the study's units.

Every agent (a built-in one from :mod:`compush.agents` or a trained SB3 model) is run on the
same episodes: episode k of a suite is reset with ``seed + k`` and, when the suite has fixed
positions, the CoM of position ``k mod len(positions)``. Positions are the *true* CoM
[m, payload frame, from the centroid]: on a scenario with a point mass (``paper-lab``) the
weight is placed so that the composite's CoM is there (Eq. 1 solved for the weight's position),
as the study's experiment did (the core computes where).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from compush import _core
from compush._core import REGION_CHI2_95
from compush.agents import Agent
from compush.env.single import ComPushEnv
from compush.sim.scenario import ScenarioLike, load_scenario

__all__ = [
    "PAPER_POSITIONS_MM",
    "EpisodeRecord",
    "Summary",
    "bootstrap_ci",
    "interquartile_mean",
    "random_positions",
    "run_suite",
    "scenario_for_com",
    "summarize",
]

#: The study's five CoM test positions [mm, from the centroid].
PAPER_POSITIONS_MM: tuple[tuple[float, float], ...] = (
    (0.0, 0.0),
    (22.68, -15.12),
    (18.90, 18.90),
    (-15.12, 7.56),
    (-11.34, -17.01),
)


@dataclass
class EpisodeRecord:
    """One scored episode, in the study's units."""

    #: Index of the CoM position in the suite (or of the episode when positions are drawn).
    position: int
    #: Seed the episode was reset with.
    seed: int
    #: True CoM [mm, payload frame, from the centroid].
    com_true_mm: tuple[float, float]
    #: Estimate [mm]; NaN when the lines were parallel.
    com_estimate_mm: tuple[float, float]
    #: |estimate − true| [mm]; NaN when degenerate.
    error_mm: float
    #: Error as % of the payload's diameter; NaN when degenerate.
    error_pct: float
    #: Simulated time to converge, all phases and settling [s].
    time_s: float
    #: Phases whose line the stop rule accepted.
    phases_converged: int
    #: Number of phases.
    phases: int
    #: Error below the success threshold.
    success: bool
    #: Sum of the rewards.
    episode_return: float
    #: Per-phase time [s].
    phase_times_s: list[float] = field(default_factory=list)
    #: Whether the true CoM lies in the estimate's 95 % region; None without a region.
    covered: bool | None = None
    #: Semi-major axis of that region [mm]; NaN without a region.
    region_major_mm: float = math.nan
    #: On a payload-family id, the drawn scenario's index in its split; None elsewhere.
    scenario_index: int | None = None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready (NaN becomes None)."""
        return {k: _json_safe(v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> EpisodeRecord:
        """The record back from :meth:`as_dict`'s form: every None that was a NaN float is NaN
        again (``covered`` and ``scenario_index`` keep their None)."""

        def num(v: Any) -> float:
            return math.nan if v is None else float(v)

        fields = dict(data)
        for key in _FLOAT_FIELDS:
            if key in fields:
                fields[key] = num(fields[key])
        for key in ("com_true_mm", "com_estimate_mm"):
            fields[key] = (num(fields[key][0]), num(fields[key][1]))
        fields["phase_times_s"] = [num(v) for v in fields.get("phase_times_s", [])]
        return cls(**fields)


#: The EpisodeRecord fields that are floats, NaN where undefined (None in JSON).
_FLOAT_FIELDS = ("error_mm", "error_pct", "time_s", "episode_return", "region_major_mm")


def _json_safe(v: Any) -> Any:
    if isinstance(v, float):
        return None if math.isnan(v) else v
    if isinstance(v, (list, tuple)):
        return [_json_safe(x) for x in v]
    return v


def random_positions(n: int, radius: float, seed: int) -> list[tuple[float, float]]:
    """``n`` CoM positions uniform on the disk of ``radius`` [m] around the centroid."""
    rng = np.random.default_rng(seed)
    r = radius * np.sqrt(rng.uniform(size=n))
    a = rng.uniform(0.0, 2 * math.pi, size=n)
    return [(float(x), float(y)) for x, y in zip(r * np.cos(a), r * np.sin(a), strict=True)]


def scenario_for_com(
    base: Mapping[str, Any], com: tuple[float, float] | None
) -> tuple[dict[str, Any], tuple[float, float] | None]:
    """The scenario and reset ``com`` option that realise the true CoM ``com`` [m, payload
    frame, from the centroid] on the complete scenario ``base``.

    Without point masses: ``base`` and ``com`` as the reset option. With them: the first point
    mass moved to where the study's Eq. 1 puts the composite CoM at ``com`` (the core's
    ``scenario_for_com``), per-episode CoM sampling off, and no reset option. ``com=None``
    gives ``base`` and ``None``.
    """
    if com is None:
        return dict(base), None
    text, reset_com = _core.scenario_for_com(json.dumps(base), (float(com[0]), float(com[1])))
    return json.loads(text), reset_com


def run_suite(
    agent: Agent,
    scenario: ScenarioLike = "paper-sim",
    *,
    positions: Sequence[tuple[float, float]] | None = None,
    episodes: int | None = None,
    seed: int = 0,
    deterministic: bool = True,
    progress: Callable[[int, int], None] | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    on_reset: Callable[[ComPushEnv], None] | None = None,
) -> list[EpisodeRecord]:
    """Runs ``agent`` on the suite and returns one record per episode.

    Args:
        agent: anything with SB3's ``predict``.
        scenario: the scenario (preset name, mapping, path).
        positions: true CoM positions [m]; ``None`` draws them from the scenario's sampling.
        episodes: number of episodes; default ``len(positions)`` (or 10 without positions).
        seed: episode k is reset with ``seed + k``.
        deterministic: passed to ``predict``.
        progress: called with (done, total) after each episode.
        env_kwargs: extra keyword arguments of :class:`~compush.env.single.ComPushEnv`.
        on_reset: called with the env after each reset, before the first step: a reference
            that reads hidden state (the ablations' true-line pusher) binds to it there. No agent
            scored on a board gets one.
    """
    base = load_scenario(scenario)
    total = episodes if episodes is not None else (len(positions) if positions else 10)
    records: list[EpisodeRecord] = []
    # One environment per position (the scenario differs when a weight realises the CoM).
    envs: dict[int, tuple[ComPushEnv, tuple[float, float] | None]] = {}
    for k in range(total):
        index = k % len(positions) if positions else k
        key = index if positions else -1
        if key not in envs:
            com = (float(positions[index][0]), float(positions[index][1])) if positions else None
            spec, reset_com = scenario_for_com(base, com)
            envs[key] = (ComPushEnv(scenario=spec, **(env_kwargs or {})), reset_com)
        env, reset_com = envs[key]
        options = {"com": reset_com} if reset_com is not None else None
        obs, info = env.reset(seed=seed + k, options=options)
        if on_reset is not None:
            on_reset(env)
        state: Any = None
        start = np.ones((1,), dtype=bool)
        ret = 0.0
        while True:
            action, state = agent.predict(obs, state=state, episode_start=start, deterministic=deterministic)
            start = np.zeros((1,), dtype=bool)
            env.agent_bounds = getattr(agent, "bounds", None)
            obs, reward, terminated, truncated, info = env.step(action)
            ret += float(reward)
            if terminated or truncated:
                break
        records.append(_record(index, seed + k, info, ret))
        if progress is not None:
            progress(k + 1, total)
    for e, _ in envs.values():
        e.close()
    return records


def _record(index: int, seed: int, info: Mapping[str, Any], ret: float) -> EpisodeRecord:
    true = np.asarray(info["com_true"], dtype=float) * 1e3
    est = np.asarray(info["com_estimate"], dtype=float) * 1e3
    lines = list(info["lines"])
    return EpisodeRecord(
        position=index,
        seed=seed,
        com_true_mm=(float(true[0]), float(true[1])),
        com_estimate_mm=(float(est[0]), float(est[1])),
        error_mm=float(info["error_mm"]),
        error_pct=float(info["error_pct"]),
        time_s=float(info["elapsed_s"]),
        phases_converged=sum(bool(line["converged"]) for line in lines),
        phases=len(lines),
        success=bool(info["is_success"]),
        episode_return=ret,
        phase_times_s=[float(line["duration"]) for line in lines],
        covered=info.get("com_in_region"),
        region_major_mm=_region_major_mm(info.get("com_covariance")),
        scenario_index=None if info.get("scenario_index") is None else int(info["scenario_index"]),
    )


def _region_major_mm(covariance: Any) -> float:
    """Semi-major axis of the 95 % region of a covariance [m²], in mm (NaN without one)."""
    if covariance is None:
        return math.nan
    c = np.asarray(covariance, dtype=float)
    if c.shape != (2, 2) or not np.all(np.isfinite(c)):
        return math.nan
    return float(1e3 * math.sqrt(REGION_CHI2_95 * max(float(np.linalg.eigvalsh(c)[-1]), 0.0)))


def scored_error(error_pct: float | None) -> float:
    """An episode's error as the protocol scores it: a degenerate episode (no estimate: NaN, or
    None in JSON) counts as 100 % of the diameter."""
    return 100.0 if error_pct is None or math.isnan(error_pct) else float(error_pct)


def interquartile_mean(values: Iterable[float]) -> float:
    """Mean of the middle 50 % (the 25 % trimmed mean; Agarwal et al. 2021, "Deep RL at the edge
    of the statistical precipice"), with fractional weights at the cut points."""
    x = np.sort(np.asarray(list(values), dtype=float))
    n = x.size
    if n == 0:
        return math.nan
    lo, hi = 0.25 * n, 0.75 * n
    # Weight of each sorted sample inside [lo, hi) on the unit-width grid of ranks.
    ranks = np.arange(n)
    w = np.clip(np.minimum(ranks + 1, hi) - np.maximum(ranks, lo), 0.0, 1.0)
    return float(np.sum(w * x) / np.sum(w))


def bootstrap_ci(
    values: Sequence[float] | np.ndarray, statistic: Callable[[np.ndarray], float], *, n_boot: int = 2000, seed: int = 0
) -> tuple[float, float]:
    """Percentile bootstrap 95 % confidence interval of ``statistic`` (seeded, reproducible)."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, x.size, size=(n_boot, x.size))
    stats = np.array([statistic(x[i]) for i in idx])
    return float(np.percentile(stats, 2.5)), float(np.percentile(stats, 97.5))


@dataclass
class Summary:
    """Aggregate scores of a suite, each with a bootstrap 95 % CI."""

    episodes: int
    mean_error_pct: float
    mean_error_pct_ci: tuple[float, float]
    iqm_error_pct: float
    iqm_error_pct_ci: tuple[float, float]
    success_rate: float
    success_rate_ci: tuple[float, float]
    mean_time_s: float
    mean_time_s_ci: tuple[float, float]
    mean_return: float
    degenerate: int
    phases_converged_rate: float
    #: Fraction of the episodes with a 95 % region whose region holds the true CoM (NaN when
    #: none has one), with its CI; and how many had one.
    coverage: float = math.nan
    coverage_ci: tuple[float, float] = (math.nan, math.nan)
    regions: int = 0
    #: Median semi-major axis of the 95 % regions [mm] (NaN when none).
    median_region_major_mm: float = math.nan

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {k: _json_safe(v) for k, v in asdict(self).items()}


def summarize(records: Sequence[EpisodeRecord], *, n_boot: int = 2000, seed: int = 0) -> Summary:
    """Mean and IQM of the error (a degenerate episode counts as 100 % of the diameter), success
    rate, mean time, and the coverage of the 95 % CoM regions (over the episodes that have one),
    each with a percentile-bootstrap 95 % CI."""
    err = np.array([scored_error(r.error_pct) for r in records])
    ok = np.array([1.0 if r.success else 0.0 for r in records])
    t = np.array([r.time_s for r in records])
    covered = np.array([1.0 if r.covered else 0.0 for r in records if r.covered is not None])
    majors = np.array([r.region_major_mm for r in records if not math.isnan(r.region_major_mm)])

    def mean(a: np.ndarray) -> float:
        return float(np.mean(a)) if a.size else math.nan

    return Summary(
        episodes=len(records),
        mean_error_pct=mean(err),
        mean_error_pct_ci=bootstrap_ci(err, mean, n_boot=n_boot, seed=seed),
        iqm_error_pct=interquartile_mean(err),
        iqm_error_pct_ci=bootstrap_ci(err, interquartile_mean, n_boot=n_boot, seed=seed),
        success_rate=mean(ok),
        success_rate_ci=bootstrap_ci(ok, mean, n_boot=n_boot, seed=seed),
        mean_time_s=mean(t),
        mean_time_s_ci=bootstrap_ci(t, mean, n_boot=n_boot, seed=seed),
        mean_return=mean(np.array([r.episode_return for r in records])),
        degenerate=sum(math.isnan(r.error_pct) for r in records),
        phases_converged_rate=(sum(r.phases_converged for r in records) / max(1, sum(r.phases for r in records))),
        coverage=mean(covered),
        coverage_ci=bootstrap_ci(covered, mean, n_boot=n_boot, seed=seed),
        regions=int(covered.size),
        median_region_major_mm=float(np.median(majors)) if majors.size else math.nan,
    )
