"""Identifying a parameter a study did not report from its averages: its metrics, and fits that call a measure.

Nothing here runs an env. A fit takes ``measure``, a function from a parameter value to a *run*:
a mapping with ``"speed_mm_s"`` (the push speed it ran at [mm/s]) and ``"aggregate"``, the
study's averages (:func:`aggregate`: ``error_mm``, ``line_s``, ..., and ``at_centroid``, the
off-centre trials whose estimate ended at the centroid). ``baselines/identify.py`` measures by
running the binary search on the study's five CoM positions; a test can measure a known curve.

- :func:`fit_speed`: the push speed at which a metric meets its target: log-log interpolation of
  a log-spaced sweep at its fastest crossing, then a bisection at geometric midpoints with fresh
  runs until the metric is within ``tol`` of the target or the bracket is narrower than ``tol``
  (the curve jumps across the target).
- :func:`fit_field`: any scenario field: a sweep over given values, linear interpolation at the
  first crossing, one fresh run there.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from compush.bench.suite import PAPER_POSITIONS_MM, EpisodeRecord

#: A parameter value's measured run (see the module docs).
Run = Mapping[str, Any]
#: The function a fit measures with: parameter value -> run.
Measure = Callable[[float], dict[str, Any]]


def _say(text: str) -> None:
    print(text, flush=True)


# -- the study's metrics -------------------------------------------------------------------------


def _mean(values: Sequence[float]) -> float:
    finite = [v for v in values if not math.isnan(v)]
    return float(np.mean(finite)) if finite else math.nan


def aggregate(records: Sequence[EpisodeRecord]) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The study's metrics: mean error over positions 1-4, times over positions 0-4 (each
    position's trials averaged first), and the per-position values."""
    per: list[dict[str, Any]] = []
    for p in range(len(PAPER_POSITIONS_MM)):
        rs = [r for r in records if r.position == p]
        per.append(
            {
                "position": p,
                "com_mm": list(PAPER_POSITIONS_MM[p]),
                "trials": len(rs),
                "error_mm": _mean([r.error_mm for r in rs]),
                "error_pct": _mean([r.error_pct for r in rs]),
                "line_s": _mean([t for r in rs for t in r.phase_times_s]),
                "total_s": _mean([r.time_s for r in rs]),
                "degenerate": sum(math.isnan(r.error_mm) for r in rs),
                "at_centroid": sum(p > 0 and _at_centroid(r) for r in rs),
                "phases_converged": sum(r.phases_converged for r in rs),
                "phases": sum(r.phases for r in rs),
            }
        )
    off = per[1:]
    agg = {
        "error_mm": _mean([q["error_mm"] for q in off]),
        "error_pct": _mean([q["error_pct"] for q in off]),
        "line_s": _mean([q["line_s"] for q in per]),
        "total_s": _mean([q["total_s"] for q in per]),
        "phases_converged": sum(q["phases_converged"] for q in per),
        "phases": sum(q["phases"] for q in per),
        "degenerate": sum(q["degenerate"] for q in per),
        "at_centroid": sum(q["at_centroid"] for q in per),
    }
    return agg, per


def _at_centroid(r: EpisodeRecord) -> bool:
    """The estimate within 1 mm of the centroid: the symptom of a push that never broke the payload
    away (every line then passes through the attachment's inward normal), reported, not corrected."""
    return bool(math.hypot(*r.com_estimate_mm) < 1.0)


# -- the parameters as scenario overrides --------------------------------------------------------


def nested(path: str, value: Any) -> dict[str, Any]:
    """``{"a": {"b": value}}`` for the path ``"a.b"``; ``pusher.response.lag`` is the lag's
    time constant (0 = no lag)."""
    if path == "pusher.response.lag":
        return {"pusher": {"response": lag_response(float(value))}}
    out: dict[str, Any] = {}
    node = out
    *head, last = path.split(".")
    for key in head:
        node[key] = {}
        node = node[key]
    node[last] = value
    return out


def lag_response(tau: float) -> dict[str, Any]:
    """The ``pusher.response`` of a first-order lag of time constant ``tau`` [s] (0 = none)."""
    return {"kind": "none"} if tau == 0 else {"kind": "lag", "time_constant": tau}


def speed_override(v_mm_s: float) -> dict[str, Any]:
    """The override that sets the push speed to ``v_mm_s`` [mm/s]."""
    return {"pusher": {"speed": v_mm_s / 1e3}}


def speed_grid(low_mm_s: float, high_mm_s: float, points: int) -> list[float]:
    """``points`` push speeds [mm/s] log-spaced from ``low_mm_s`` to ``high_mm_s``."""
    return [float(v) for v in np.geomspace(low_mm_s, high_mm_s, points)]


def parse_sweep(spec: str) -> tuple[str, list[int | float]]:
    """``"a.b=1,2.5"`` as ``("a.b", [1, 2.5])``; integer literals stay integers (``latency_steps``).

    Raises:
        ValueError: no field path, or no value after ``=``.
    """
    path, _, values = spec.partition("=")
    items = [x.strip() for x in values.split(",") if x.strip()]
    if not path.strip() or not items:
        raise ValueError(f"sweep {spec!r}: expected 'field.path=v1,v2,...' with at least one value")
    return path.strip(), [int(x) if x.lstrip("-").isdigit() else float(x) for x in items]


# -- fits ----------------------------------------------------------------------------------------


def crossings(speeds: Sequence[float], values: Sequence[float], target: float) -> list[tuple[int, float]]:
    """Every bracket ``(i, v)`` where the sweep curve crosses ``target`` between speeds[i] and
    speeds[i + 1], with ``v`` interpolated in log-log, fastest first (the branch the acceptance
    band's 1/v law describes; the slowest speeds are where the search never breaks the payload
    away). Points with a NaN or non-positive value bound no bracket.

    Raises:
        ValueError: ``speeds`` and ``values`` differ in length, the speeds are not positive and
            increasing, or ``target`` is not positive (a log-log fit needs all three).
    """
    _check_sweep(speeds, values, target)
    found = []
    for i in range(len(speeds) - 2, -1, -1):
        a, b = values[i], values[i + 1]
        if math.isnan(a) or math.isnan(b) or a <= 0 or b <= 0:
            continue
        if (a - target) * (b - target) <= 0 and a != b:
            la, lb, lt = math.log(a), math.log(b), math.log(target)
            frac = (lt - la) / (lb - la)
            found.append((i, math.exp(math.log(speeds[i]) + frac * (math.log(speeds[i + 1]) - math.log(speeds[i])))))
    return found


def _check_sweep(speeds: Sequence[float], values: Sequence[float], target: float) -> None:
    if len(speeds) != len(values):
        raise ValueError(f"a sweep of {len(speeds)} speeds has {len(values)} values")
    if any(not (v > 0 and math.isfinite(v)) for v in speeds) or any(b <= a for a, b in itertools.pairwise(speeds)):
        raise ValueError(f"the sweep's speeds must be positive, finite and increasing, got {list(speeds)}")
    if not (target > 0 and math.isfinite(target)):
        raise ValueError(f"the target must be a positive finite number, got {target}")


def fit_speed(
    measure: Measure,
    sweep: Sequence[Run],
    metric: str,
    target: float,
    *,
    tol: float,
    max_iter: int,
    label: str = "fit",
    log: Callable[[str], None] = _say,
) -> dict[str, Any]:
    """Fits the push speed so that ``metric`` meets ``target`` (see the module docs), starting from
    ``sweep``, the runs of a sweep in increasing speed; ``measure`` makes every further run.

    For the time fit (``metric == "line_s"``) the working branch starts at the slowest speed at
    which no trial ended at the centroid: slower, the first heading is accepted (the acceptance
    band is wider than the CoM's offset), the search never searches, and short lines say nothing
    about the study. Where the target is not reached on that branch, the fit is the run closest
    to it, refined once between each neighbour (the time curve has a minimum there).

    Returns the fit: ``fitted`` (False: the sweep never crosses the target), ``speed_mm_s``,
    ``residual`` (relative), ``within_tol``, ``jump`` (the curve jumps across the target inside a
    bracket narrower than ``tol``), ``crossings_mm_s``, ``bracket`` and ``run``, the fitted run.

    Raises:
        ValueError: an empty sweep, speeds that are not positive and increasing, a target or a
            tolerance that is not positive, or ``max_iter`` below 1.
    """
    if not sweep:
        raise ValueError("an empty sweep: nothing to fit")
    if not (tol > 0 and math.isfinite(tol)):
        raise ValueError(f"the tolerance must be a positive finite fraction, got {tol}")
    if max_iter < 1:
        raise ValueError(f"max_iter must be at least 1, got {max_iter}")
    speeds = [r["speed_mm_s"] for r in sweep]
    values = [r["aggregate"][metric] for r in sweep]
    _check_sweep(speeds, values, target)
    first = 0
    if metric == "line_s":
        first = next((k for k in range(len(speeds)) if not sweep[k]["aggregate"]["at_centroid"]), 0)
    found = crossings(speeds[first:], values[first:], target)
    found = [(i + first, v) for i, v in found]
    if not found and metric == "line_s" and len(speeds) - first >= 1:
        k = min(range(first, len(speeds)), key=lambda j: abs(values[j] - target))
        candidates = [sweep[k]]
        for j in (k - 1, k + 1):
            if first <= j < len(speeds):
                candidates.append(measure(math.sqrt(speeds[j] * speeds[k])))
        closest = min(candidates, key=lambda r: abs(r["aggregate"][metric] - target))
        residual = (closest["aggregate"][metric] - target) / target
        log(
            f"[{label}] {metric} never reaches {target} on the working branch (>= {speeds[first]:.2f} mm/s); "
            f"closest {closest['aggregate'][metric]:.2f} at {closest['speed_mm_s']:.2f} mm/s"
        )
        return {
            "fitted": True,
            "metric": metric,
            "target": target,
            "crossings_mm_s": [],
            "closest_only": True,
            "speed_mm_s": closest["speed_mm_s"],
            "residual": residual,
            "within_tol": abs(residual) <= tol,
            "jump": False,
            "refine_runs": len(candidates) - 1,
            "bracket": {"speed_mm_s": [speeds[first], speeds[-1]], metric: [values[first], values[-1]]},
            "run": closest,
        }
    if not found:
        log(f"[{label}] {metric} never crosses {target} on the sweep: no fit")
        return {"fitted": False, "metric": metric, "target": target, "crossings_mm_s": []}
    if len(found) > 1:
        others = ", ".join(f"{v:.2f}" for _, v in found[1:])
        log(f"[{label}] {metric} crosses {target} {len(found)} times; refining the fastest (others near {others} mm/s)")
    i, guess = found[0]
    # Bracket ends: (speed, metric, run), lo being the end whose metric lies on the sweep's slow side.
    lo = (speeds[i], values[i], sweep[i])
    hi = (speeds[i + 1], values[i + 1], sweep[i + 1])
    v = guess
    final: Run | None = None
    iterations = 0
    for _ in range(max_iter):
        iterations += 1
        run = measure(v)
        value = run["aggregate"][metric]
        if math.isnan(value) or abs(value - target) <= tol * target:
            final = run
            break
        if (value - target) * (lo[1] - target) > 0:
            lo = (v, value, run)
        else:
            hi = (v, value, run)
        if max(lo[0], hi[0]) / min(lo[0], hi[0]) < 1 + tol:
            break  # the bracket is narrower than the tolerance: the curve jumps across the target
        v = math.sqrt(lo[0] * hi[0])
    jump = final is None and max(lo[0], hi[0]) / min(lo[0], hi[0]) < 1 + tol
    if final is None:
        # The bracket end nearer the target (both ends are runs made at that speed).
        final = min(lo[2], hi[2], key=lambda r: abs(r["aggregate"][metric] - target))
    residual = (final["aggregate"][metric] - target) / target
    within = abs(residual) <= tol
    if jump:
        log(
            f"[{label}] {metric} jumps across {target} between {lo[0]:.3f} mm/s ({lo[1]:.2f}) and "
            f"{hi[0]:.3f} mm/s ({hi[1]:.2f}): no speed meets the target to {tol:.0%}"
        )
    elif not within:
        log(f"[{label}] not within {tol:.0%} after {iterations} runs; raise --refine-max-iter")
    return {
        "fitted": True,
        "metric": metric,
        "target": target,
        "crossings_mm_s": [c for _, c in found],
        "interpolated_mm_s": guess,
        "speed_mm_s": final["speed_mm_s"],
        "residual": residual,
        "within_tol": within,
        "jump": jump,
        "refine_runs": iterations,
        "bracket": {"speed_mm_s": [lo[0], hi[0]], metric: [lo[1], hi[1]]},
        "run": final,
    }


def fit_field(
    measure: Measure,
    values: Sequence[float],
    metric: str,
    target: float,
    *,
    field: str,
    label: str = "fit",
    log: Callable[[str], None] = _say,
) -> dict[str, Any]:
    """Fits one scenario field (named ``field`` in the result) so that ``metric`` meets
    ``target``: a run at each of ``values``, linear interpolation at the first crossing (rounded
    to 3 decimals), and one fresh run at the interpolated value.

    Raises:
        ValueError: no values to sweep.
    """
    if not values:
        raise ValueError(f"{field}: no values to sweep")
    sweep = [measure(v) for v in values]
    got = [r["aggregate"][metric] for r in sweep]
    for i in range(len(values) - 1):
        a, b = got[i], got[i + 1]
        if (a - target) * (b - target) <= 0 and a != b:
            value = values[i] + (target - a) / (b - a) * (values[i + 1] - values[i])
            value = round(value, 3)
            run = measure(value)
            return {
                "fitted": True,
                "field": field,
                "metric": metric,
                "target": target,
                "value": value,
                "sweep": [{"value": v, "run": r} for v, r in zip(values, sweep, strict=True)],
                "run": run,
            }
    log(f"[{label}] {metric} never crosses {target} over {list(values)}: no fit")
    return {
        "fitted": False,
        "field": field,
        "sweep": [{"value": v, "run": r} for v, r in zip(values, sweep, strict=True)],
    }
