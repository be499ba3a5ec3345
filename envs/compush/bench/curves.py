"""Learning curves: the runs' curve.json points per recipe, beside the scripted searchers, as tables and figures.

A run of ``baselines/train_sb3.py`` appends a point to ``RUN/curve.json`` at its start, at
every checkpoint and at its end: its deterministic policy scored on a fixed curve suite.
:func:`curve_rows` pools the seeds of one recipe (the runs whose ``agent`` label, scenario,
suite and env overrides agree) at each step count they share, as the boards pool them: IQM of
the error over runs × episodes with rliable's stratified-bootstrap 95 % CI.
:func:`reference_lines` scores the binary search and ``secant`` on the same suite, the
horizontal lines of the figure.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from compush.bench.agent_specs import load_agent
from compush.bench.leaderboard import pyplot
from compush.bench.run_files import CURVE
from compush.bench.statistics import Interval, estimates
from compush.bench.suite import run_suite, scored_error
from compush.sim.args import UsageError
from compush.sim.scenario import ENV_IDS, load_scenario

__all__ = [
    "CURVE",
    "REFERENCES",
    "CurveRow",
    "curve_rows",
    "curve_table",
    "plot_curves",
    "read_curves",
    "reference_lines",
]

#: The scripted agents drawn as horizontal lines.
REFERENCES = ("binary-search", "secant")


@dataclass(frozen=True)
class CurveRow:
    """One recipe's curve on one suite: per step count, the IQM error over its runs."""

    agent: str
    runs: int
    steps: list[int]
    iqm_error_pct: list[Interval]
    phases_converged_rate: list[float]


def read_curves(paths: Sequence[Path]) -> list[dict[str, Any]]:
    """The curves of ``paths`` (run directories or their curve.json), each with its ``path`` and,
    beside an ``args.json``, the ``agent`` label of the recipe it records; a UsageError naming a
    path that holds none."""
    curves = []
    for path in paths:
        file = path / CURVE if path.is_dir() else path
        if not file.is_file():
            raise UsageError(f"{path}: no learning curve ({CURVE}; runs before checkpoints had none)")
        curve = json.loads(file.read_text())
        curve["path"] = str(file)
        if (file.parent / "args.json").is_file():
            # The recipe of record is args.json; the label curve.json stored at the run's start
            # names only the fields its code knew then (boards label from args.json the same way).
            from compush.bench.training import read_args, run_label

            curve["agent"] = run_label(read_args(file.parent), curve.get("env_kwargs"))
        curves.append(curve)
    return curves


def suite_key(curve: dict[str, Any]) -> tuple[str, int, int, str]:
    """What must agree for two curves to share a figure: scenario, suite seed and length, env
    overrides."""
    return (
        curve["scenario"],
        int(curve["seed"]),
        int(curve["episodes"]),
        json.dumps(curve.get("env_kwargs", {}), sort_keys=True),
    )


def curve_rows(curves: Sequence[dict[str, Any]], *, reps: int = 2000, seed: int = 0) -> list[CurveRow]:
    """One row per recipe (``agent`` label) of curves that share one suite, at the step counts
    every run of the recipe has; a UsageError when the curves are of several suites."""
    keys = {suite_key(c) for c in curves}
    if len(keys) > 1:
        raise UsageError(f"curves of {len(keys)} suites in one figure: {sorted(keys)}")
    by_agent: dict[str, list[dict[str, Any]]] = {}
    for curve in curves:
        by_agent.setdefault(curve["agent"], []).append(curve)
    rows = []
    for agent, runs in by_agent.items():
        points = [{p["steps"]: p for p in run["points"]} for run in runs]
        shared = sorted(set.intersection(*(set(p) for p in points)))
        iqms, phases = [], []
        for steps in shared:
            at = [p[steps] for p in points]
            errors = [[scored_error(e) for e in pt["errors_pct"]] for pt in at]
            times = [pt.get("times_s", [0.0] * len(pt["errors_pct"])) for pt in at]
            # The env's own success flags where the point has them (else: error below 5 % D).
            success = [[float(x) for x in pt["successes"]] if "successes" in pt else [float(e < 5.0) for e in row]
                       for pt, row in zip(at, errors, strict=True)]  # fmt: skip
            iqms.append(estimates(errors, times, success, reps=reps, seed=seed).iqm_error_pct)
            phases.append(sum(pt["phases_converged_rate"] for pt in at) / len(at))
        rows.append(CurveRow(agent, len(runs), shared, iqms, phases))
    return rows


def reference_lines(curve: dict[str, Any], agents: Sequence[str] = REFERENCES) -> dict[str, Interval]:
    """Each scripted agent's IQM error on ``curve``'s suite (deterministic: one run)."""
    scenario = load_scenario(dict(ENV_IDS[curve["scenario"]]), **curve.get("env_kwargs", {}))
    lines = {}
    for name in agents:
        records = run_suite(
            load_agent(name, scenario, 0), dict(ENV_IDS[curve["scenario"]]), episodes=int(curve["episodes"]),
            seed=int(curve["seed"]), env_kwargs=curve.get("env_kwargs") or None,
        )  # fmt: skip
        errors = [[scored_error(r.error_pct) for r in records]]  # a degenerate episode: 100 % D, as on a curve
        lines[name] = estimates(
            errors, [[r.time_s for r in records]], [[float(r.success) for r in records]]
        ).iqm_error_pct
    return lines


def _fmt(i: Interval) -> str:
    return f"{i.value:.2f} [{i.lo:.2f}, {i.hi:.2f}]"


def curve_table(title: str, rows: Sequence[CurveRow], references: dict[str, Interval]) -> str:
    """Markdown: per recipe, the IQM error (% D) and the phases ended at each step count."""
    lines = [f"### {title}", "", "| agent | runs | steps | IQM error (% D) | phases ended |", "|---|---|---|---|---|"]
    for row in rows:
        for k, steps in enumerate(row.steps):
            label = row.agent if k == 0 else ""
            runs = str(row.runs) if k == 0 else ""
            phases = f"{100 * row.phases_converged_rate[k]:.0f} %"
            lines.append(f"| {label} | {runs} | {steps} | {_fmt(row.iqm_error_pct[k])} | {phases} |")
    for name, line in references.items():
        lines.append(f"| {name} (scripted) | 1 | | {_fmt(line)} | |")
    return "\n".join(lines) + "\n"


def plot_curves(title: str, rows: Sequence[CurveRow], references: dict[str, Interval], path: Path) -> None:
    """IQM error against environment steps, a band for the 95 % CI, the scripted agents as
    horizontal lines, at ``path``."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for row in rows:
        value = [i.value for i in row.iqm_error_pct]
        (drawn,) = ax.plot(row.steps, value, marker="o", ms=3, label=f"{row.agent} ({row.runs} runs)")
        ax.fill_between(row.steps, [i.lo for i in row.iqm_error_pct], [i.hi for i in row.iqm_error_pct],
                        color=drawn.get_color(), alpha=0.2)  # fmt: skip
    for (name, line), style in zip(references.items(), ("--", ":", "-."), strict=False):
        ax.axhline(line.value, color="black", linestyle=style, linewidth=1, label=f"{name} {line.value:.2f}")
    ax.set(xlabel="environment steps", ylabel="IQM error (% of diameter)", yscale="log", title=title)
    ax.set_ylim(top=150)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=1, fontsize=7, frameon=False)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
