"""The command line's figures (matplotlib, ``compush[plot]``), in the study's units: mm in the
payload frame, from the centroid.

The payload is drawn from the outline the core itself uses (:func:`compush.bench.episode.payload_outline`)
and each line's inward normal from the line itself (its direction turned back by its heading),
so every shape is drawn as it is simulated.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from compush.bench.episode import EpisodeTrace
from compush.bench.leaderboard import pyplot
from compush.bench.suite import EpisodeRecord

__all__ = ["inward_normal", "plot_baseline", "plot_search", "plot_trials", "write_frame"]

#: One colour per phase's line of action.
_LINE_COLORS = ("tab:blue", "tab:orange", "tab:purple", "tab:brown")


def write_frame(path: Path, rgb: npt.NDArray[np.uint8]) -> None:
    """An ``(H, W, 3)`` uint8 frame as an image file (its suffix names the format)."""
    pyplot().imsave(path, rgb)


def inward_normal(line: dict[str, Any]) -> npt.NDArray[np.float64]:
    """The inward normal at a line's attachment point: its ``direction`` turned back by its
    ``heading`` (the push direction is the normal turned by the heading, counter-clockwise)."""
    d = np.asarray(line["direction"], dtype=float)
    h = -float(line["heading"])
    n = np.array([math.cos(h) * d[0] - math.sin(h) * d[1], math.sin(h) * d[0] + math.cos(h) * d[1]])
    unit: npt.NDArray[np.float64] = n / max(float(np.linalg.norm(n)), 1e-12)
    return unit


def _axes(outline: npt.NDArray[np.float64]) -> tuple[Any, Any]:
    """A figure with the payload's outline [m] drawn in mm and the view around it."""
    import matplotlib.patches as mpatches

    fig, ax = pyplot().subplots(figsize=(5, 5))
    v = np.asarray(outline, dtype=float) * 1e3
    ax.add_patch(mpatches.Polygon(v, closed=True, fill=False, color="k"))
    lim = float(np.abs(v).max()) * 1.15
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    return fig, ax


def _save(fig: Any, ax: Any, title: str, out: Path, *, legend: str = "lower left") -> None:
    """Axes in mm, the legend, and the figure written to ``out`` (its suffix names the format)."""
    ax.set(xlabel="x (mm)", ylabel="y (mm)", aspect="equal", title=title)
    ax.legend(loc=legend, fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    pyplot().close(fig)


def plot_baseline(records: Sequence[EpisodeRecord], outline: npt.NDArray[np.float64], name: str, out: Path) -> None:
    """True CoM and estimate per episode on the payload, joined by the error."""
    fig, ax = _axes(outline)
    for r in records:
        ax.plot(*r.com_true_mm, "o", color="tab:green", ms=6)
        ax.plot(*r.com_estimate_mm, "x", color="tab:red", ms=7)
        ax.plot([r.com_true_mm[0], r.com_estimate_mm[0]], [r.com_true_mm[1], r.com_estimate_mm[1]], "-", color="0.5")
    ax.plot([], [], "o", color="tab:green", label="true CoM")
    ax.plot([], [], "x", color="tab:red", label="estimate")
    ax.plot([], [], "-", color="0.5", label="error")
    _save(fig, ax, f"{name}: CoM estimates", out, legend="upper right")


def _plot_line(ax: Any, line: dict[str, Any], length: float, **style: Any) -> None:
    """A line of action from its attachment point, ``length`` mm long (plot units: mm)."""
    p = np.asarray(line["point"]) * 1e3
    d = np.asarray(line["direction"])
    ax.plot([p[0], p[0] + length * d[0]], [p[1], p[1] + length * d[1]], "-", **style)


def plot_search(trace: EpisodeTrace, out: Path) -> None:
    """The study's figure of one episode: the payload, the heading bounds after each update
    (faint to strong), the lines of action, the true CoM and the estimate."""
    info = trace.info
    fig, ax = _axes(trace.outline)
    length = 1.1 * trace.diameter * 1e3
    for k, line in enumerate(info["lines"]):
        p = np.asarray(line["point"]) * 1e3
        n = inward_normal(line)
        c = _LINE_COLORS[k % len(_LINE_COLORS)]
        bounds = trace.bounds[k] if k < len(trace.bounds) else []
        for j, (lo, hi) in enumerate(bounds):
            alpha = 0.15 + 0.6 * (j + 1) / max(1, len(bounds))
            for h in (lo, hi):
                rot = np.array([[math.cos(h), -math.sin(h)], [math.sin(h), math.cos(h)]]) @ n
                ax.plot(
                    [p[0], p[0] + 0.5 * length * rot[0]],
                    [p[1], p[1] + 0.5 * length * rot[1]],
                    "-",
                    color=c,
                    alpha=alpha,
                    lw=0.8,
                )
        label = f"LoA {k + 1} ({'converged' if line['converged'] else 'time limit'})"
        _plot_line(ax, line, length, color=c, lw=2, label=label)
        ax.plot(*p, "s", color=c)
    if any(trace.bounds):
        ax.plot([], [], "-", color="0.4", alpha=0.5, lw=0.8, label="heading bounds (faint: early)")
    ax.plot(*(np.asarray(info["com_true"]) * 1e3), "o", color="tab:green", ms=8, label="true CoM")
    if not math.isnan(info["error_mm"]):
        ax.plot(*(np.asarray(info["com_estimate"]) * 1e3), "x", color="tab:red", ms=9, mew=2, label="estimate")
    pct = info["error_pct"]
    _save(fig, ax, f"error {info['error_mm']:.2f} mm ({pct:.2f} % D), {info['elapsed_s']:.1f} s", out)


def plot_trials(traces: Sequence[EpisodeTrace], com: tuple[float, float], name: str, out: Path) -> float:
    """Several trials of one CoM position: each trial's lines of action and estimate, like the
    study's experimental figure. Returns the mean error [mm] of the trials with an estimate."""
    fig, ax = _axes(traces[0].outline)
    length = 1.1 * traces[0].diameter * 1e3
    errors = []
    phases = 0
    for trace in traces:
        info = trace.info
        for k, line in enumerate(info["lines"]):
            _plot_line(ax, line, length, lw=0.8, alpha=0.6, color=_LINE_COLORS[k % len(_LINE_COLORS)])
        phases = max(phases, len(info["lines"]))
        if not math.isnan(info["error_mm"]):
            ax.plot(*(np.asarray(info["com_estimate"]) * 1e3), "x", color="tab:red", ms=5)
            errors.append(info["error_mm"])
    for k in range(phases):
        ax.plot([], [], "-", lw=0.8, color=_LINE_COLORS[k % len(_LINE_COLORS)], label=f"LoA {k + 1} of each trial")
    ax.plot(com[0] * 1e3, com[1] * 1e3, "o", color="tab:green", ms=8, label="true CoM")
    ax.plot([], [], "x", color="tab:red", ms=5, label=f"estimates ({len(errors)} of {len(traces)} trials)")
    mean = float(np.mean(errors)) if errors else math.nan
    _save(fig, ax, f"{name}: {len(traces)} trials, mean error {mean:.2f} mm", out)
    return mean
