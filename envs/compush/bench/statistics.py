"""The benchmark protocol's statistics (Agarwal et al. 2021) over one agent's score matrix of runs × episodes.

A *score matrix* has one row per *run* (an independent training seed; a scripted agent has one
run) and one column per *task*, here one evaluation episode: every agent on a leaderboard is
scored on the same episode seeds, so column m is the same episode (the same CoM, the same
noise) for all of them. The figures, after Agarwal et al. 2021, "Deep RL at the edge of the
statistical precipice", computed with their library, rliable (``compush[stats]``):

- the interquartile mean (IQM) of the error [% of the diameter] over all runs × episodes
  (rliable's ``aggregate_iqm``, SciPy's 25 % ``trim_mean``: on 50 episodes it drops 12 at each
  end, where the evaluator's :func:`~compush.bench.suite.interquartile_mean` weighs the cut
  episodes fractionally, so the two may differ in the second decimal), the mean error, the
  success rate and the mean time, each with a 95 % stratified-bootstrap percentile CI;
- the probability of improvement over a baseline agent (rliable's
  ``probability_of_improvement``: for each episode, the probability that a run of the agent has
  a smaller error than a run of the baseline, ties counting one half, averaged over episodes);
- the performance profile: the fraction of runs × episodes whose error is below τ, for τ on a
  log-spaced grid of % D, with pointwise CIs.

**Why the bootstrap resamples episodes too** (``task_bootstrap=True``). rliable's default
stratified bootstrap resamples runs within each task and keeps the tasks fixed: right for
Atari's 57 fixed games, where the question is what other training seeds would give. Here a
scripted agent has one run, so that bootstrap would give it a zero-width CI, and a learned
agent's CI would ignore that the 50 episodes are themselves a sample of the CoM draw. Resampling
the episodes as well (and the runs independently within each resampled episode) makes the CI
answer the question the leaderboard asks, what the figure would be on another draw of episodes
*and* of training seeds, and gives every agent, scripted or learned, a CI of the same kind.

**Seeds.** Every bootstrap is seeded with ``seed`` alone, so a figure does not depend on which
other agents are on the board, and the output is the same bit for bit on every run. rliable
1.2's ``StratifiedBootstrap`` draws its indices from NumPy's global ``RandomState``
(``np.random.choice``) whatever ``random_state`` it is given, so each bootstrap here seeds that
global generator (``np.random.seed(seed)``) and restores its state afterwards. The probability
of improvement's bootstrap, which rliable does not offer over tasks, is this module's own and
draws from ``np.random.RandomState(seed)``.

**Resamples.** ``reps`` defaults to 2000. A percentile endpoint is the 2.5 % or 97.5 % quantile of
the resamples; with 2000 of them its Monte-Carlo error is about ``sqrt(0.025 · 0.975 / 2000)`` ≈
0.35 % of probability, so the interval is a 94.3–95.7 % one at worst: less than the difference
between a 95 % and a 94 % interval, and far less than the sampling error the interval measures
(Efron and Tibshirani recommend 1000–2000 resamples for percentile intervals). rliable's own
default for profiles is 2000; 50 000 would take 25 times as long and move the endpoints by
hundredths of a % D.

A degenerate episode (no estimate: ``error_pct`` null) scores :data:`DEGENERATE_ERROR_PCT`.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from compush.bench.leaderboard import pyplot
from compush.sim.args import UsageError

__all__ = [
    "DEFAULT_REPS",
    "DEGENERATE_ERROR_PCT",
    "PROFILE_TAUS",
    "Estimates",
    "Interval",
    "estimates",
    "performance_profile",
    "plot_profiles",
    "probability_of_improvement",
    "require_rliable",
]

#: The error a degenerate episode (no estimate) scores [% of the diameter].
DEGENERATE_ERROR_PCT = 100.0
#: Bootstrap resamples of every CI (see the module docstring for why 2000 suffice).
DEFAULT_REPS = 2000
#: Thresholds τ of the performance profiles [% D]: 81 points, 0.01 % to 100 %, log-spaced.
PROFILE_TAUS = np.logspace(-2.0, 2.0, 81)


def require_rliable() -> tuple[Any, Any]:
    """rliable's ``library`` and ``metrics`` modules; a UsageError naming the extra when rliable
    cannot be imported (missing, or arch failing to import under pandas 3)."""
    try:
        from rliable import library, metrics
    except (ImportError, TypeError) as e:
        why = "is not installed" if isinstance(e, ImportError) else f"failed to import ({type(e).__name__}: {e})"
        raise UsageError(f"the leaderboard's statistics need rliable, which {why}: pip install 'compush[stats]'") from e
    return library, metrics


@contextmanager
def _global_seed(seed: int) -> Iterator[None]:
    """NumPy's global RandomState seeded with ``seed`` inside, restored after (rliable 1.2's
    bootstraps draw from it and ignore their ``random_state``)."""
    # The legacy global generator on purpose: it is the one rliable draws from.
    state = np.random.get_state()  # noqa: NPY002
    np.random.seed(seed)  # noqa: NPY002
    try:
        yield
    finally:
        np.random.set_state(state)  # noqa: NPY002


def _matrix(scores: np.ndarray | Sequence[Sequence[float]], what: str) -> np.ndarray:
    x = np.asarray(scores, dtype=float)
    if x.ndim != 2 or x.shape[0] < 1 or x.shape[1] < 1:
        raise UsageError(f"{what} must be a score matrix of runs x episodes, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise UsageError(f"{what} holds a value that is not finite (a degenerate episode scores 100 % D)")
    return x


@dataclass(frozen=True)
class Interval:
    """A point estimate and its 95 % CI."""

    value: float
    lo: float
    hi: float

    def as_dict(self) -> dict[str, float]:
        """JSON-ready."""
        return {"value": self.value, "lo": self.lo, "hi": self.hi}


@dataclass(frozen=True)
class Estimates:
    """One agent's figures on one board, each with its stratified-bootstrap 95 % CI."""

    runs: int
    episodes: int
    iqm_error_pct: Interval
    mean_error_pct: Interval
    success_rate: Interval
    mean_time_s: Interval


def estimates(
    error_pct: np.ndarray | Sequence[Sequence[float]],
    time_s: np.ndarray | Sequence[Sequence[float]],
    success: np.ndarray | Sequence[Sequence[float]],
    *,
    reps: int = DEFAULT_REPS,
    seed: int = 0,
) -> Estimates:
    """IQM and mean error, success rate and mean time of the runs × episodes matrices (all of one
    shape), each with a 95 % percentile CI from rliable's stratified bootstrap over runs and
    episodes (``task_bootstrap=True``, ``reps`` resamples, seeded with ``seed``).

    The three matrices are resampled as one: stacked along a third axis, so every resample
    draws the same episodes for the error, the time and the success (each figure's CI is the one
    a bootstrap of that matrix alone would give)."""
    rly, metrics = require_rliable()
    err = _matrix(error_pct, "the error matrix")
    t = _matrix(time_s, "the time matrix")
    ok = _matrix(success, "the success matrix")
    if not (err.shape == t.shape == ok.shape):
        raise UsageError(f"error, time and success matrices differ in shape: {err.shape}, {t.shape}, {ok.shape}")
    stacked = np.stack([err, t, ok], axis=2)

    def figures(s: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_iqm(s[..., 0]), np.mean(s[..., 0]), np.mean(s[..., 2]), np.mean(s[..., 1])])

    with _global_seed(seed):
        point, ci = rly.get_interval_estimates({"x": stacked}, figures, task_bootstrap=True, reps=reps)
    p, lo, hi = point["x"], ci["x"][0], ci["x"][1]
    iqm, mean, rate, time = (Interval(float(p[i]), float(lo[i]), float(hi[i])) for i in range(4))
    return Estimates(err.shape[0], err.shape[1], iqm, mean, rate, time)


def iqm(scores: Sequence[float] | np.ndarray) -> float:
    """The interquartile mean of one run's scores, as the boards' IQM takes it (rliable's
    ``aggregate_iqm``)."""
    _, metrics = require_rliable()
    return float(metrics.aggregate_iqm(np.asarray(scores, dtype=float)))


def probability_of_improvement(
    error_x: np.ndarray | Sequence[Sequence[float]],
    error_y: np.ndarray | Sequence[Sequence[float]],
    *,
    reps: int = DEFAULT_REPS,
    seed: int = 0,
) -> Interval:
    """P(X improves on Y): for each episode, the probability that a run of X has a smaller error
    than a run of Y (ties count one half), averaged over the episodes, with its 95 % percentile CI.

    The point estimate is rliable's ``metrics.probability_of_improvement`` on the scores −error
    (higher is better). The CI is a stratified bootstrap over episodes and runs, as
    :func:`estimates`': each resample draws the episodes once for both agents (episode m is the
    same episode for X and Y) and each agent's runs independently within every drawn episode;
    seeded with ``np.random.RandomState(seed)``. (rliable's bootstrap of this figure resamples
    runs only, so a pair of scripted agents would get a zero-width CI; and its Mann-Whitney
    statistic costs a millisecond per episode, 100 s a CI: the resamples use the same
    statistic, Σ [x > y] + ½ Σ [x = y] over pairs of runs, in one array operation.)"""
    _, metrics = require_rliable()
    x = _matrix(error_x, "the agent's error matrix")
    y = _matrix(error_y, "the baseline's error matrix")
    if x.shape[1] != y.shape[1]:
        raise UsageError(f"the agent has {x.shape[1]} episodes and the baseline {y.shape[1]}: they must be the same")
    point = float(metrics.probability_of_improvement(-x, -y))
    rs = np.random.RandomState(seed)
    episodes = x.shape[1]
    tasks = rs.randint(0, episodes, size=(reps, 1, episodes))
    xb = x[rs.randint(0, x.shape[0], size=(reps, x.shape[0], episodes)), tasks]
    yb = y[rs.randint(0, y.shape[0], size=(reps, y.shape[0], episodes)), tasks]
    resampled = _improvement(xb, yb)
    lo, hi = np.percentile(resampled, [2.5, 97.5])
    return Interval(point, float(lo), float(hi))


def _improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """rliable's probability of improvement of errors ``x`` over ``y`` (lower is better), for a
    stack of resamples: arrays (..., runs, episodes) → (...)."""
    better = x[..., :, None, :] < y[..., None, :, :]
    tied = x[..., :, None, :] == y[..., None, :, :]
    per_episode = np.mean(better + 0.5 * tied, axis=(-3, -2))
    return np.asarray(np.mean(per_episode, axis=-1))


def performance_profile(
    error_pct: np.ndarray | Sequence[Sequence[float]],
    taus: np.ndarray | Sequence[float] = PROFILE_TAUS,
    *,
    reps: int = DEFAULT_REPS,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fraction of runs × episodes with an error below each τ [% D], and its pointwise 95 %
    CI (lower, upper), from rliable's ``create_performance_profile`` with the stratified
    bootstrap over runs and episodes, seeded with ``seed``."""
    rly, _ = require_rliable()
    err = _matrix(error_pct, "the error matrix")
    grid = np.asarray(taus, dtype=float)

    def below(scores: np.ndarray, tau_list: Any) -> np.ndarray:
        return np.asarray(np.mean(scores[..., None] < np.asarray(tau_list), axis=(0, 1)))

    with _global_seed(seed):
        profiles, cis = rly.create_performance_profile(
            {"x": err}, grid, custom_profile_func=below, task_bootstrap=True, reps=reps
        )
    return np.asarray(profiles["x"]), np.asarray(cis["x"][0]), np.asarray(cis["x"][1])


def plot_profiles(
    title: str,
    curves: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
    path: Path,
    taus: np.ndarray | Sequence[float] = PROFILE_TAUS,
) -> None:
    """The performance profiles of one board (label → (profile, lower, upper) from
    :func:`performance_profile`), each with its CI band, as a figure at ``path``."""
    plt = pyplot()
    grid = np.asarray(taus, dtype=float)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    # Line styles cycle too: agents that make the same errors (the study's search and its
    # resting variant in ideal simulation) draw the same curve, and dashes show both.
    styles = ("-", "--", ":", "-.")
    for k, (label, (profile, lo, hi)) in enumerate(curves.items()):
        (line,) = ax.step(grid, profile, where="post", label=label, linestyle=styles[k % len(styles)])
        ax.fill_between(grid, lo, hi, step="post", alpha=0.2, color=line.get_color(), linewidth=0)
    ax.set(
        xscale="log",
        xlabel="τ, error (% of the diameter)",
        ylabel="fraction of runs × episodes with error < τ",
        ylim=(-0.02, 1.02),
        title=f"performance profiles on {title}",
    )
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2, fontsize=7, frameon=False)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
