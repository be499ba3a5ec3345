"""Tables of results: the study's per-episode table, the summary, and the leaderboard of run files."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from compush.bench.suite import EpisodeRecord, Summary
from compush.sim.args import UsageError
from compush.sim.scenario import quote, read_json_object

__all__ = [
    "MAX_RUN_BYTES",
    "baseline_table",
    "check_run",
    "leaderboard",
    "plot_runs",
    "pyplot",
    "read_run",
    "summary_table",
]

#: Largest `compush eval --json` run file `compush compare` reads [bytes]: ~100 000 episodes'
#: records (a real run has at most a few thousand); a bigger file is refused before it is read.
MAX_RUN_BYTES = 256 << 20


def _fmt_pair(p: Sequence[float]) -> str:
    return "(" + ", ".join("   nan" if math.isnan(v) else f"{v:6.2f}" for v in p) + ")"


def baseline_table(records: Sequence[EpisodeRecord]) -> str:
    """The study's table: one row per episode and the mean row."""
    head = (
        f"{'pos':>3} {'seed':>4}  {'true CoM (mm)':>17}  {'estimate (mm)':>17}  {'error (mm)':>10}  "
        f"{'error (%D)':>10}  {'time (s)':>8}  {'LoAs':>4}"
    )
    lines = [head, "-" * len(head)]
    for r in records:
        lines.append(
            f"{r.position:>3} {r.seed:>4}  {_fmt_pair(r.com_true_mm):>17}  {_fmt_pair(r.com_estimate_mm):>17}  "
            f"{r.error_mm:>10.2f}  {r.error_pct:>10.2f}  {r.time_s:>8.1f}  {r.phases_converged:>2}/{r.phases}"
        )
    lines.append("-" * len(head))
    err = [r.error_mm for r in records]
    pct = [r.error_pct for r in records]
    t = [r.time_s for r in records]
    lines.append(
        f"{'mean':>8}  {'':>17}  {'':>17}  {np.nanmean(err):>10.2f}  {np.nanmean(pct):>10.2f}  {np.mean(t):>8.1f}"
    )
    # The study averages errors over the off-centre positions only (the centred one is its
    # control) and times over all of them.
    off = [r for r in records if any(abs(c) > 1e-9 for c in r.com_true_mm)]
    if off and len(off) < len(records):
        lines.append(
            f"{'off-centre mean (the study reports this)':<44}  "
            f"{np.nanmean([r.error_mm for r in off]):>10.2f}  {np.nanmean([r.error_pct for r in off]):>10.2f}  "
            f"{np.mean(t):>8.1f}"
        )
    return "\n".join(lines)


def summary_table(name: str, s: Summary) -> str:
    """The evaluator's figures with their 95 % CIs."""

    def ci(v: float, c: tuple[float, float], fmt: str = ".2f") -> str:
        return f"{v:{fmt}} [{c[0]:{fmt}}, {c[1]:{fmt}}]"

    return "\n".join(
        [
            f"agent: {name}   episodes: {s.episodes}   (95 % bootstrap CIs)",
            f"  mean error   {ci(s.mean_error_pct, s.mean_error_pct_ci)} % of diameter",
            f"  IQM error    {ci(s.iqm_error_pct, s.iqm_error_pct_ci)} % of diameter",
            f"  success      {ci(s.success_rate, s.success_rate_ci)}",
            f"  mean time    {ci(s.mean_time_s, s.mean_time_s_ci, '.1f')} s",
            f"  mean return  {s.mean_return:.4f}   degenerate: {s.degenerate}   "
            f"LoAs accepted: {s.phases_converged_rate:.0%}",
        ]
    )


def pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise UsageError("plots need matplotlib: pip install 'compush[plot]'") from e
    return plt


def leaderboard(runs: Sequence[dict[str, Any]]) -> str:
    """A markdown table of evaluation runs (``compush eval --json`` outputs)."""
    lines = [
        "| agent | scenario | episodes | mean error (% D) | IQM error (% D) | success | mean time (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for run in sorted(runs, key=lambda r: r["summary"]["iqm_error_pct"]):
        s = run["summary"]

        def ci(key: str, fmt: str = ".2f", s: dict[str, Any] = s) -> str:
            lo, hi = s[f"{key}_ci"]
            return f"{s[key]:{fmt}} [{lo:{fmt}}, {hi:{fmt}}]"

        lines.append(
            f"| {run['agent']} | {run['scenario']} | {s['episodes']} | {ci('mean_error_pct')} | "
            f"{ci('iqm_error_pct')} | {ci('success_rate')} | {ci('mean_time_s', '.1f')} |"
        )
    return "\n".join(lines)


#: The summary figures the leaderboard prints, each with its ``*_ci`` pair.
_BOARD_FIGURES = ("mean_error_pct", "iqm_error_pct", "success_rate", "mean_time_s")


def check_run(run: dict[str, Any], where: str, *, records: bool) -> None:
    """Raises a UsageError naming ``where`` and the key unless ``run`` has what `compush compare`
    reads of a `compush eval --json` output: ``agent`` and ``scenario`` (strings), ``summary``
    with ``episodes`` and the leaderboard's figures and their CIs, and, with ``records`` (the
    statistics and the plot read them), a non-empty ``records`` list of episodes with
    ``time_s``, ``error_pct`` (null when degenerate), ``seed`` (a whole number), ``success``
    (a boolean) and, where present, ``covered`` (a boolean, or null where there was no region)."""

    def fail(key: str, why: str) -> UsageError:
        return UsageError(f"{where}: `{key}` {why}; not a `compush eval --json` output")

    def number(value: Any) -> bool:
        return isinstance(value, int | float) and not isinstance(value, bool)

    def kind(value: Any) -> str:
        return "null" if value is None else type(value).__name__

    for key in ("agent", "scenario", "summary"):
        if key not in run:
            raise fail(key, "is missing")
    for key in ("agent", "scenario"):
        if not isinstance(run[key], str):
            raise fail(key, f"must be a string, got {kind(run[key])}")
    s = run["summary"]
    if not isinstance(s, dict):
        raise fail("summary", f"must be an object, got {kind(s)}")
    wanted = ["episodes", *(k for f in _BOARD_FIGURES for k in (f, f"{f}_ci"))]
    for key in wanted:
        if key not in s:
            raise fail(f"summary.{key}", "is missing")
        v = s[key]
        if key == "episodes":
            if not isinstance(v, int) or isinstance(v, bool) or v < 0:
                raise fail(f"summary.{key}", f"must be a whole number >= 0, got {kind(v)} {v!r}")
        elif key.endswith("_ci"):
            if not (isinstance(v, list) and len(v) == 2 and all(number(x) for x in v)):
                raise fail(f"summary.{key}", f"must be a pair of numbers [lo, hi], got {quote(json.dumps(v))}")
        elif not number(v):
            raise fail(f"summary.{key}", f"must be a number, got {kind(v)}")
    if not records:
        return
    recs = run.get("records")
    if not isinstance(recs, list) or not recs:
        raise fail("records", "must be a non-empty list of episodes (the plot draws them)")
    for i, r in enumerate(recs):
        if not isinstance(r, dict):
            raise fail(f"records[{i}]", f"must be an object, got {kind(r)}")
        for key, nullable in (("time_s", False), ("error_pct", True)):
            if key not in r:
                raise fail(f"records[{i}].{key}", "is missing")
            if not (number(r[key]) or (nullable and r[key] is None)):
                raise fail(
                    f"records[{i}].{key}", f"must be a number{' or null' if nullable else ''}, got {kind(r[key])}"
                )
        for key in ("seed", "success"):
            if key not in r:
                raise fail(f"records[{i}].{key}", "is missing")
        if not isinstance(r["seed"], int) or isinstance(r["seed"], bool):
            raise fail(f"records[{i}].seed", f"must be a whole number, got {kind(r['seed'])}")
        if not isinstance(r["success"], bool):
            raise fail(f"records[{i}].success", f"must be a boolean, got {kind(r['success'])}")
        if "covered" in r and not (r["covered"] is None or isinstance(r["covered"], bool)):
            raise fail(f"records[{i}].covered", f"must be a boolean or null, got {kind(r['covered'])}")


def read_run(path: str, *, records: bool) -> dict[str, Any]:
    """A `compush eval --json` output, read and checked (:func:`check_run`); a UsageError or
    ConfigError naming the file when it is not one."""
    where = f"run file {path!r}"
    run = read_json_object(Path(path), where, max_bytes=MAX_RUN_BYTES)
    check_run(run, where, records=records)
    return run


def plot_runs(runs: Sequence[dict[str, Any]], path: Path) -> None:
    """Error against time budget of each run (checked with ``records``), as a figure at ``path``."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for run in runs:
        recs = run["records"]
        times = np.array([r["time_s"] for r in recs])
        errs = np.array([100.0 if r["error_pct"] is None else r["error_pct"] for r in recs])
        budget = np.linspace(0, max(times.max(), 1.0), 100)
        # Error against time budget: an episode not finished within the budget scores 100 %.
        curve = [np.mean(np.where(times <= b, errs, 100.0)) for b in budget]
        ax.plot(budget, curve, label=run["agent"])
    ax.set(
        xlabel="time budget (s)",
        ylabel="mean error (% of diameter)",
        yscale="log",
        title="error against time budget",
    )
    # Below the axes: a leaderboard has many long labels, which inside would hide the curves.
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2, fontsize=7, frameon=False)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
