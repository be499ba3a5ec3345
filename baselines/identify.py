"""Identify the parameters the study did not give: push speed (per friction tier), lag, lab perturbations.

    python baselines/identify.py                 # the full run, into docs/results/identify
    python baselines/identify.py --quick         # a smoke test: fewer points, one trial per position

The study reports averages only. Its binary search stops when a heading turns the payload slower
than theta_min / t_check, i.e. when the push line's moment arm about the CoM is inside
|m| < c²·(theta_min/t_check)/v, so the push speed v (``pusher.speed``), which the study never
gave, sets the error. This script identifies, it does not tune:

- simulation (``paper-sim``): ONE free parameter, v, fitted to the study's mean error (8.51 mm
  over the four off-centre positions) per friction tier: a log-grid sweep, log-log interpolation
  of the curve, then a bisection with fresh runs to ``--refine-tol``. The time per line and the
  total time at that v are predictions, compared with the study's 13.8 s and 27.6 s;
- experiment (``paper-lab``): v_lab fitted to the study's time per line (9.6 s); the error at
  v_lab is a prediction, compared with 9.40 mm, and one-at-a-time sweeps of the lab's perturbations
  around the preset say which of them move it towards the target, and by how much;
- a response lag and the pusher modes at the fitted points, where the installed core has them.

Nothing is set per position or per seed. Fields the installed core rejects (probed with
``compush.load_scenario``) are skipped with a message. Writes ``identify.json`` (every run),
``identify.md`` (the tables) and PNG figures into ``--out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import shlex
import sys
import time
import typing
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import compush
from compush.agents import BinarySearchAgent
from compush.bench.suite import PAPER_POSITIONS_MM, EpisodeRecord, run_suite

#: The payload's diameter [mm] (the study's 172 mm disk).
DIAMETER_MM = 172.0

#: The (field path, values) sweeps run around the lab preset at v_lab. ``pusher.response.lag``
#: is the first-order lag's time constant [s] (0 = no lag). The friction map's amplitude is not
#: here: the lab error fit (``--lab-error-field``) sweeps it.
DEFAULT_SENSITIVITY = (
    "slip.rate=0,0.1,0.4,0.8",
    "attitude.gain_a=0.75,3.0",
    # Not 1.0: above about 0.5° the measured yaw's range over the window exceeds θ_min, no phase
    # converges, every phase runs its 120 s, and the sweep costs more than the rest together.
    "sensing.yaw_noise_deg=0,0.3",
    "sensing.latency_steps=0,2,4",
    "sensing.occlusion.mean_time_between=2,4,16",
    "pusher.response.lag=0.1,0.2,0.4",
)


def arg(default: Any, help: str) -> Any:
    """A dataclass field with its documentation (the ``--help`` text)."""
    return field(default=default, metadata={"help": help})


@dataclass
class Args:
    """The identification's settings (every one is a command-line option)."""

    out: str = arg("docs/results/identify", "output directory (identify.json, identify.md, *.png)")
    seed: int = arg(0, "first seed of each suite (episode k is reset with seed + k)")
    quick: bool = arg(False, "smoke test: 5 speeds, 1 trial per position, 2 lags, 2 values per sensitivity sweep")
    sim_preset: str = arg("paper-sim", "base preset of the simulation")
    sim_overrides: tuple[str, ...] = arg((), "JSON override dicts deep-merged, in order, over --sim-preset")
    lab_preset: str = arg("paper-lab", "base preset of the experiment; '' skips the experiment")
    lab_overrides: tuple[str, ...] = arg((), "JSON override dicts deep-merged, in order, over --lab-preset")
    seeds: int = arg(5, "trials per position on stochastic scenarios (the study's experiment: 5)")
    speed_min_mm_s: float = arg(1.5, "lowest push speed of the sweeps [mm/s]")
    speed_max_mm_s: float = arg(40.0, "highest push speed of the sweeps [mm/s]")
    speed_points: int = arg(14, "push speeds of the sweeps, log-spaced")
    tiers: tuple[str, ...] = arg(
        ("cubature", "grid", "decoupled", "ellipsoid"), "friction tiers (floor.tier) to try; rejected ones are skipped"
    )
    lags_s: tuple[float, ...] = arg((0.0, 0.1, 0.2, 0.4, 0.8), "pusher.response lag time constants [s] (0 = none)")
    modes: tuple[str, ...] = arg(("regulated", "kinematic", "proportional"), "pusher.mode values to try at the fits")
    sensitivity: tuple[str, ...] = arg(DEFAULT_SENSITIVITY, "lab sweeps around v_lab, each 'field.path=v1,v2,...'")
    target_error_mm: float = arg(8.51, "the study's simulated mean error over positions 1-4 [mm] (fitted)")
    target_line_s: float = arg(13.8, "the study's simulated mean time per line [s] (predicted)")
    target_total_s: float = arg(27.6, "the study's simulated mean total time [s] (predicted)")
    lab_target_error_mm: float = arg(9.40, "the study's experimental mean error [mm] (predicted)")
    lab_target_line_s: float = arg(9.6, "the study's experimental mean time per line [s] (fitted)")
    lab_target_total_s: float = arg(19.2, "the study's experimental mean total time [s] (predicted)")
    lab_error_field: str = arg(
        "floor.mu_map.amplitude", "the lab field fitted to the experimental error at v_lab ('' skips that fit)"
    )
    lab_error_values: tuple[float, ...] = arg(
        (0.0, 0.2, 0.3, 0.4, 0.5), "values of --lab-error-field swept for that fit"
    )
    refine_tol: float = arg(0.01, "bisection stops when the fitted metric is within this fraction of its target")
    refine_max_iter: int = arg(12, "most fresh runs of the bisection")


def parse_args(argv: Sequence[str] | None = None) -> Args:
    """``Args`` from the command line; the options are generated from the dataclass's fields."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    hints = typing.get_type_hints(Args)
    for f in dataclasses.fields(Args):
        flag = "--" + f.name.replace("_", "-")
        kind = hints[f.name]
        default = f.default
        help_text = f"{f.metadata['help']} (default: {default})"
        if kind is bool:
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, default=default, help=help_text)
        elif typing.get_origin(kind) is tuple:
            item = typing.get_args(kind)[0]
            parser.add_argument(flag, nargs="*", type=item, default=default, help=help_text)
        else:
            parser.add_argument(flag, type=kind, default=default, help=help_text)
    values: dict[str, Any] = {
        k: tuple(v) if isinstance(v, list) else v for k, v in vars(parser.parse_args(argv)).items()
    }
    return Args(**values)


# -- scenarios -----------------------------------------------------------------------------------


def deep_merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """``override`` merged into ``base`` key by key (a tagged mapping whose ``kind`` changes is
    replaced, as :func:`compush.load_scenario` does)."""
    out = dict(base)
    for key, value in override.items():
        old = out.get(key)
        if isinstance(value, dict) and isinstance(old, dict) and value.get("kind", old.get("kind")) == old.get("kind"):
            out[key] = deep_merge(old, value)
        else:
            out[key] = value
    return out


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
    return {"pusher": {"speed": v_mm_s / 1e3}}


def accepts(base: str, overrides: Sequence[dict[str, Any]]) -> str | None:
    """``None`` when the installed core accepts the scenario, else the ConfigError's message."""
    try:
        resolve(base, overrides)
    except compush.ConfigError as e:
        return str(e)
    return None


def resolve(base: str, overrides: Sequence[dict[str, Any]]) -> dict[str, Any]:
    merged: dict[str, Any] = {"preset": base}
    for o in overrides:
        merged = deep_merge(merged, o)
    return compush.load_scenario(merged)


# -- one suite -----------------------------------------------------------------------------------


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


class Runner:
    """Runs suites, logs every one (for identify.json) and prints one line per run."""

    def __init__(self, args: Args) -> None:
        self.args = args
        self.runs: list[dict[str, Any]] = []

    def run(self, label: str, base: str, overrides: Sequence[dict[str, Any]], trials: int) -> dict[str, Any]:
        start = time.perf_counter()
        spec = resolve(base, overrides)
        positions = [(x / 1e3, y / 1e3) for x, y in PAPER_POSITIONS_MM]
        agent = BinarySearchAgent(float(spec["task"]["theta_max_deg"]))
        records = run_suite(agent, spec, positions=positions, episodes=len(positions) * trials, seed=self.args.seed)
        agg, per = aggregate(records)
        wall = time.perf_counter() - start
        entry = {
            "label": label,
            "base": base,
            "overrides": [dict(o) for o in overrides],
            "speed_mm_s": float(spec["pusher"]["speed"]) * 1e3,
            "tier": spec["floor"]["tier"],
            "trials_per_position": trials,
            "seed": self.args.seed,
            "aggregate": agg,
            "positions": per,
            "wall_s": wall,
        }
        self.runs.append(entry)
        print(
            f"[{label}] v={entry['speed_mm_s']:6.2f} mm/s  error {agg['error_mm']:6.2f} mm "
            f"({agg['error_pct']:5.2f} %D)  line {agg['line_s']:6.2f} s  total {agg['total_s']:6.2f} s  "
            f"LoAs {agg['phases_converged']}/{agg['phases']}"
            + (f"  at centroid {agg['at_centroid']}" if agg["at_centroid"] else "")
            + f"  ({wall:.1f} s)",
            flush=True,
        )
        return entry


# -- fitting -------------------------------------------------------------------------------------


def crossings(speeds: Sequence[float], values: Sequence[float], target: float) -> list[tuple[int, float]]:
    """Every bracket ``(i, v)`` where the sweep curve crosses ``target`` between speeds[i] and
    speeds[i + 1], with ``v`` interpolated in log-log, fastest first (the branch the acceptance
    band's 1/v law describes; the slowest speeds are where the known no-breakaway bug sits)."""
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


def fit_speed(
    runner: Runner,
    label: str,
    base: str,
    overrides: Sequence[dict[str, Any]],
    trials: int,
    sweep: Sequence[dict[str, Any]],
    metric: str,
    target: float,
) -> dict[str, Any]:
    """Fits the push speed so that ``metric`` meets ``target``: log-log interpolation of the
    sweep at its fastest crossing, then a bisection (geometric midpoints) with fresh runs until
    the metric is within the tolerance of the target or the bracket is narrower than it (a jump)."""
    args = runner.args
    speeds = [r["speed_mm_s"] for r in sweep]
    values = [r["aggregate"][metric] for r in sweep]
    # For the time fit, the working branch starts at the slowest speed at which no trial ended at
    # the centroid: slower, the first heading is accepted (the acceptance band is wider than the
    # CoM's offset), the search never searches, and short lines say nothing about the study.
    first = 0
    if metric == "line_s":
        first = next((k for k in range(len(speeds)) if not sweep[k]["aggregate"]["at_centroid"]), 0)
    found = crossings(speeds[first:], values[first:], target)
    found = [(i + first, v) for i, v in found]
    if not found and metric == "line_s" and len(speeds) - first >= 1:
        # The target is not reached on the working branch: the closest speed there, refined
        # between its neighbours (the time curve has a minimum on that branch).
        k = min(range(first, len(speeds)), key=lambda j: abs(values[j] - target))
        candidates = [sweep[k]]
        for j in (k - 1, k + 1):
            if first <= j < len(speeds):
                v = math.sqrt(speeds[j] * speeds[k])
                candidates.append(runner.run(f"{label} refine", base, [*overrides, speed_override(v)], trials))
        closest = min(candidates, key=lambda r: abs(r["aggregate"][metric] - target))
        residual = (closest["aggregate"][metric] - target) / target
        print(
            f"[{label}] {metric} never reaches {target} on the working branch (>= {speeds[first]:.2f} mm/s); "
            f"closest {closest['aggregate'][metric]:.2f} at {closest['speed_mm_s']:.2f} mm/s",
            flush=True,
        )
        return {
            "fitted": True,
            "metric": metric,
            "target": target,
            "crossings_mm_s": [],
            "closest_only": True,
            "speed_mm_s": closest["speed_mm_s"],
            "residual": residual,
            "within_tol": abs(residual) <= args.refine_tol,
            "jump": False,
            "refine_runs": len(candidates) - 1,
            "bracket": {"speed_mm_s": [speeds[first], speeds[-1]], metric: [values[first], values[-1]]},
            "run": closest,
        }
    if not found:
        print(f"[{label}] {metric} never crosses {target} on the sweep: no fit", flush=True)
        return {"fitted": False, "metric": metric, "target": target, "crossings_mm_s": []}
    if len(found) > 1:
        others = ", ".join(f"{v:.2f}" for _, v in found[1:])
        print(
            f"[{label}] {metric} crosses {target} {len(found)} times; refining the fastest (others near {others} mm/s)"
        )
    i, guess = found[0]
    # Bracket ends: (speed, metric, run), lo being the end whose metric lies on the sweep's slow side.
    lo = (speeds[i], values[i], sweep[i])
    hi = (speeds[i + 1], values[i + 1], sweep[i + 1])
    v = guess
    final: dict[str, Any] | None = None
    iterations = 0
    for _ in range(args.refine_max_iter):
        iterations += 1
        run = runner.run(f"{label} refine", base, [*overrides, speed_override(v)], trials)
        value = run["aggregate"][metric]
        if math.isnan(value) or abs(value - target) <= args.refine_tol * target:
            final = run
            break
        if (value - target) * (lo[1] - target) > 0:
            lo = (v, value, run)
        else:
            hi = (v, value, run)
        if max(lo[0], hi[0]) / min(lo[0], hi[0]) < 1 + args.refine_tol:
            break  # the bracket is narrower than the tolerance: the curve jumps across the target
        v = math.sqrt(lo[0] * hi[0])
    jump = final is None and max(lo[0], hi[0]) / min(lo[0], hi[0]) < 1 + args.refine_tol
    if final is None:
        # The bracket end nearer the target (both ends are runs made at that speed).
        final = min(lo[2], hi[2], key=lambda r: abs(r["aggregate"][metric] - target))
    residual = (final["aggregate"][metric] - target) / target
    within = abs(residual) <= args.refine_tol
    if jump:
        print(
            f"[{label}] {metric} jumps across {target} between {lo[0]:.3f} mm/s ({lo[1]:.2f}) and "
            f"{hi[0]:.3f} mm/s ({hi[1]:.2f}): no speed meets the target to {args.refine_tol:.0%}",
            flush=True,
        )
    elif not within:
        print(f"[{label}] not within {args.refine_tol:.0%} after {iterations} runs; raise --refine-max-iter")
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
    runner: Runner,
    base: str,
    overrides: Sequence[dict[str, Any]],
    trials: int,
    path: str,
    values: Sequence[float],
    metric: str,
    target: float,
) -> dict[str, Any]:
    """Fits one scenario field so that ``metric`` meets ``target``: a sweep over ``values``,
    linear interpolation at the first crossing, and one fresh run at the interpolated value."""
    err = accepts(base, [*overrides, nested(path, values[-1])])
    if err is not None:
        print(f"[lab fit {path}] skipped: the core rejects it ({err})", flush=True)
        return {"fitted": False, "field": path, "reason": err}
    sweep = [runner.run(f"lab fit {path}={v:g}", base, [*overrides, nested(path, v)], trials) for v in values]
    got = [r["aggregate"][metric] for r in sweep]
    for i in range(len(values) - 1):
        a, b = got[i], got[i + 1]
        if (a - target) * (b - target) <= 0 and a != b:
            value = values[i] + (target - a) / (b - a) * (values[i + 1] - values[i])
            value = round(value, 3)
            run = runner.run(f"lab fit {path}={value:g}", base, [*overrides, nested(path, value)], trials)
            return {
                "fitted": True,
                "field": path,
                "metric": metric,
                "target": target,
                "value": value,
                "sweep": [{"value": v, "run": r} for v, r in zip(values, sweep, strict=True)],
                "run": run,
            }
    print(f"[lab fit {path}] {metric} never crosses {target} over {list(values)}: no fit", flush=True)
    return {
        "fitted": False,
        "field": path,
        "sweep": [{"value": v, "run": r} for v, r in zip(values, sweep, strict=True)],
    }


# -- the study -----------------------------------------------------------------------------------


def speed_grid(args: Args) -> list[float]:
    return [float(v) for v in np.geomspace(args.speed_min_mm_s, args.speed_max_mm_s, args.speed_points)]


def parse_sweep(spec: str) -> tuple[str, list[int | float]]:
    """``"a.b=1,2.5"`` as ``("a.b", [1, 2.5])``; integer literals stay integers (``latency_steps``)."""
    path, _, values = spec.partition("=")
    items = [x.strip() for x in values.split(",") if x.strip()]
    return path.strip(), [int(x) if x.lstrip("-").isdigit() else float(x) for x in items]


def apply_quick(args: Args) -> Args:
    if not args.quick:
        return args
    sens = []
    for s in args.sensitivity:
        path, values = parse_sweep(s)
        keep = values if len(values) <= 2 else [values[0], values[-1]]
        sens.append(f"{path}={','.join(str(v) for v in keep)}")
    lags = args.lags_s if len(args.lags_s) <= 2 else (args.lags_s[0], args.lags_s[-1])
    return dataclasses.replace(
        args, speed_points=min(args.speed_points, 5), seeds=1, lags_s=lags, sensitivity=tuple(sens), quick=True
    )


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Runs the identification; returns the document written to identify.json."""
    args = apply_quick(parse_args(argv))
    command = ("python baselines/identify.py " + shlex.join(sys.argv[1:] if argv is None else list(argv))).strip()
    print(command, flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runner = Runner(args)
    sim_o = [json.loads(o) for o in args.sim_overrides]
    lab_o = [json.loads(o) for o in args.lab_overrides]
    notes: list[str] = []

    def note(text: str) -> None:
        print(f"note: {text}", flush=True)
        notes.append(text)

    tiers = []
    for t in args.tiers:
        err = accepts(args.sim_preset, [*sim_o, {"floor": {"tier": t}}])
        if err is None:
            tiers.append(t)
        else:
            note(f"friction tier {t!r} skipped: the installed core rejects it ({err})")
    lag_ok = accepts(args.sim_preset, [*sim_o, {"pusher": {"response": lag_response(0.1)}}])
    if lag_ok is not None:
        note(f"response-lag sweep skipped: the core rejects pusher.response ({lag_ok})")
    modes = []
    for m in args.modes:
        err = accepts(args.sim_preset, [*sim_o, {"pusher": {"mode": m}}])
        if err is None:
            modes.append(m)
        else:
            note(f"pusher.mode {m!r} skipped ({err})")
    speeds = speed_grid(args)

    sim: dict[str, Any] = {"tiers": {}}
    for t in tiers:
        tier_o = [*sim_o, {"floor": {"tier": t}}]
        label = f"sim {t}"
        sweep = [runner.run(f"{label} speed", args.sim_preset, [*tier_o, speed_override(v)], 1) for v in speeds]
        fit = fit_speed(runner, label, args.sim_preset, tier_o, 1, sweep, "error_mm", args.target_error_mm)
        entry: dict[str, Any] = {"sweep": sweep, "fit": fit, "lag": [], "modes": []}
        if fit["fitted"]:
            at_v = [*tier_o, speed_override(fit["speed_mm_s"])]
            if lag_ok is None:
                entry["lag"] = [
                    runner.run(
                        f"{label} lag {tau:g} s",
                        args.sim_preset,
                        [*at_v, {"pusher": {"response": lag_response(tau)}}],
                        1,
                    )
                    for tau in args.lags_s
                ]
            entry["modes"] = [
                dict(runner.run(f"{label} mode {m}", args.sim_preset, [*at_v, {"pusher": {"mode": m}}], 1), mode=m)
                for m in modes
            ]
        sim["tiers"][t] = entry

    lab: dict[str, Any] = {}
    if args.lab_preset:
        label = "lab"
        sweep = [runner.run(f"{label} speed", args.lab_preset, [*lab_o, speed_override(v)], args.seeds) for v in speeds]
        fit = fit_speed(runner, label, args.lab_preset, lab_o, args.seeds, sweep, "line_s", args.lab_target_line_s)
        lab = {"sweep": sweep, "fit": fit, "sensitivity": [], "modes": []}
        if fit["fitted"]:
            at_v = [*lab_o, speed_override(fit["speed_mm_s"])]
            baseline = fit["run"]["aggregate"]["error_mm"]
            for s in args.sensitivity:
                path, values = parse_sweep(s)
                probe = nested(path, values[-1])
                err = accepts(args.lab_preset, [*at_v, probe])
                if err is not None:
                    note(f"lab sensitivity {path} skipped: the core rejects it ({err})")
                    continue
                for value in values:
                    run = runner.run(f"lab {path}={value:g}", args.lab_preset, [*at_v, nested(path, value)], args.seeds)
                    e = run["aggregate"]["error_mm"]
                    lab["sensitivity"].append(
                        {
                            "field": path,
                            "value": value,
                            "run": run,
                            "delta_error_mm": e - baseline,
                            "toward_target_mm": abs(baseline - args.lab_target_error_mm)
                            - abs(e - args.lab_target_error_mm),
                        }
                    )
            lab["modes"] = [
                dict(runner.run(f"lab mode {m}", args.lab_preset, [*at_v, {"pusher": {"mode": m}}], args.seeds), mode=m)
                for m in modes
            ]
            if args.lab_error_field:
                lab["error_fit"] = fit_field(
                    runner,
                    args.lab_preset,
                    at_v,
                    args.seeds,
                    args.lab_error_field,
                    args.lab_error_values,
                    "error_mm",
                    args.lab_target_error_mm,
                )

    doc = {
        "command": command,
        "compush_version": getattr(compush, "__version__", "unknown"),
        "args": dataclasses.asdict(args),
        "targets": {
            "sim": {"error_mm": args.target_error_mm, "line_s": args.target_line_s, "total_s": args.target_total_s},
            "lab": {
                "error_mm": args.lab_target_error_mm,
                "line_s": args.lab_target_line_s,
                "total_s": args.lab_target_total_s,
            },
        },
        "tiers_used": tiers,
        "modes_used": modes,
        "lag_supported": lag_ok is None,
        "notes": notes,
        "sim": sim,
        "lab": lab,
        "runs": runner.runs,
    }
    (out / "identify.json").write_text(json.dumps(_json_safe(doc), indent=1) + "\n", encoding="utf-8")
    figures = write_figures(doc, out)
    summary = summary_lines(doc)
    (out / "identify.md").write_text(markdown(doc, figures, summary), encoding="utf-8")
    print("\n".join(summary), flush=True)
    return doc


def _json_safe(v: Any) -> Any:
    if isinstance(v, float):
        return None if math.isnan(v) else v
    if isinstance(v, dict):
        return {k: _json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_safe(x) for x in v]
    return v


# -- report --------------------------------------------------------------------------------------


def _f(v: Any, digits: int = 2) -> str:
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def fit_caveats(fit: dict[str, Any], aggregate: dict[str, Any]) -> list[str]:
    """The indented lines that qualify a fit: not within tolerance, other crossings, trials that
    ended at the centroid."""
    lines = []
    if not fit["within_tol"]:
        lines.append("    " + jump_text(fit))
    if crossings_text(fit):
        lines.append("    " + crossings_text(fit))
    if aggregate["at_centroid"]:
        lines.append(f"    {aggregate['at_centroid']} off-centre trial(s) at the centroid (first heading accepted)")
    return lines


def summary_lines(doc: dict[str, Any]) -> list[str]:
    t = doc["targets"]
    lines = ["summary (fitted = matched to the study's number; predicted = what the fit gives):"]
    for tier, entry in doc["sim"]["tiers"].items():
        fit = entry["fit"]
        if not fit["fitted"]:
            lines.append(f"  sim {tier}: error never crosses {t['sim']['error_mm']} mm on the sweep; no fit")
            continue
        a = fit["run"]["aggregate"]
        lines.append(
            f"  sim {tier}: v = {fit['speed_mm_s']:.2f} mm/s fitted (error {a['error_mm']:.2f} mm = "
            f"{a['error_pct']:.2f} %D, target {t['sim']['error_mm']}); predicted line {a['line_s']:.1f} s "
            f"(study {t['sim']['line_s']}, x{a['line_s'] / t['sim']['line_s']:.2f}), total {a['total_s']:.1f} s "
            f"(study {t['sim']['total_s']}, x{a['total_s'] / t['sim']['total_s']:.2f}), LoAs "
            f"{a['phases_converged']}/{a['phases']}"
        )
        lines += fit_caveats(fit, a)
    lab = doc["lab"]
    if lab:
        fit = lab["fit"]
        if not fit["fitted"]:
            lines.append(f"  lab: time per line never crosses {t['lab']['line_s']} s on the sweep; no fit")
        else:
            a = fit["run"]["aggregate"]
            lines.append(
                f"  lab: v_lab = {fit['speed_mm_s']:.2f} mm/s fitted (line {a['line_s']:.2f} s, target "
                f"{t['lab']['line_s']}); predicted error {a['error_mm']:.2f} mm = {a['error_pct']:.2f} %D "
                f"(study {t['lab']['error_mm']}, x{a['error_mm'] / t['lab']['error_mm']:.2f}), total "
                f"{a['total_s']:.1f} s (study {t['lab']['total_s']}), LoAs {a['phases_converged']}/{a['phases']}"
            )
            lines += fit_caveats(fit, a)
            best: dict[str, dict[str, Any]] = {}
            for s in lab["sensitivity"]:
                if s["field"] not in best or s["toward_target_mm"] > best[s["field"]]["toward_target_mm"]:
                    best[s["field"]] = s
            efit = lab.get("error_fit")
            if efit and efit.get("fitted"):
                e = efit["run"]["aggregate"]
                lines.append(
                    f"  lab: {efit['field']} = {efit['value']:g} fitted at v_lab (error {e['error_mm']:.2f} mm, target "
                    f"{t['lab']['error_mm']}); predicted line {e['line_s']:.1f} s (study {t['lab']['line_s']}, "
                    f"x{e['line_s'] / t['lab']['line_s']:.2f}), total {e['total_s']:.1f} s "
                    f"(study {t['lab']['total_s']}), "
                    f"LoAs {e['phases_converged']}/{e['phases']}"
                )
            elif efit:
                lines.append(
                    f"  lab: {efit['field']} not fitted ({efit.get('reason', 'the error never crosses the target')})"
                )
            lines.append("  lab sensitivity, each field's value that moves the error most toward the study's:")
            for s in sorted(best.values(), key=lambda s: -s["toward_target_mm"]):
                lines.append(
                    f"    {s['field']} = {s['value']:g}: error {s['run']['aggregate']['error_mm']:.2f} mm "
                    f"({s['delta_error_mm']:+.2f} mm; {s['toward_target_mm']:+.2f} mm toward the target)"
                )
    lines += [f"  note: {n}" for n in doc["notes"]]
    return lines


def jump_text(fit: dict[str, Any]) -> str:
    """Why the fit is not within tolerance (a jump across the target, or too few runs)."""
    b = fit["bracket"]
    lo, hi = b["speed_mm_s"]
    vlo, vhi = b[fit["metric"]]
    if fit.get("closest_only"):
        return (
            f"the target is not reached on the working branch ({lo:.2f}-{hi:.2f} mm/s): the closest "
            f"{fit['metric']} there, residual {fit['residual'] * 100:+.1f} %"
        )
    if not fit["jump"]:
        return (
            f"not met to tolerance after {fit['refine_runs']} runs (bracket {lo:.3f}-{hi:.3f} mm/s, "
            f"{fit['metric']} {vlo:.2f}-{vhi:.2f}; residual {fit['residual'] * 100:+.1f} %)"
        )
    return (
        f"not met to tolerance: {fit['metric']} jumps from {vlo:.2f} to {vhi:.2f} between {lo:.3f} and "
        f"{hi:.3f} mm/s, across the target {fit['target']} (residual at the fit {fit['residual'] * 100:+.1f} %)"
    )


def crossings_text(fit: dict[str, Any]) -> str:
    """Names the other crossings of the sweep curve (the fit is then not unique)."""
    others = fit["crossings_mm_s"][1:]
    if not others:
        return ""
    return (
        f"the sweep also crosses the target near {', '.join(f'{v:.2f}' for v in others)} mm/s: "
        "the fit is not unique (the fastest crossing is the one refined)"
    )


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    return [
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        *("| " + " | ".join(r) + " |" for r in rows),
        "",
    ]


def _run_row(run: dict[str, Any], first: str) -> list[str]:
    a = run["aggregate"]
    return [
        first,
        _f(a["error_mm"]),
        _f(a["error_pct"]),
        _f(a["line_s"], 1),
        _f(a["total_s"], 1),
        f"{a['phases_converged']}/{a['phases']}",
        " ".join(_f(p["error_mm"], 1) for p in run["positions"]),
    ]


RUN_HEADER = ["", "error (mm)", "error (%D)", "line (s)", "total (s)", "LoAs", "error per position 0-4 (mm)"]


def markdown(doc: dict[str, Any], figures: list[str], summary: list[str]) -> str:
    t = doc["targets"]
    md = [
        "# Identifying the parameters the study did not give",
        "",
        "```sh",
        doc["command"],
        "```",
        "",
        f"compush {doc['compush_version']}; every number below is from this command (identify.json has every run).",
        "Error: mean over the four off-centre positions (1-4); times: mean over all five (0-4). A line's time "
        "is its phase's duration; the total is the episode's elapsed time (phases, settling and moves).",
        "",
        "```text",
        *summary,
        "```",
        "",
        "## Fits: what was fitted, what is predicted",
        "",
    ]
    rows = []
    for tier, entry in doc["sim"]["tiers"].items():
        fit = entry["fit"]
        if fit["fitted"]:
            a = fit["run"]["aggregate"]
            rows.append(
                [
                    f"sim, {tier}",
                    f"pusher.speed = {fit['speed_mm_s']:.2f} mm/s",
                    f"error {a['error_mm']:.2f} mm vs {t['sim']['error_mm']} ({fit['residual'] * 100:+.1f} %)"
                    + ("" if fit["within_tol"] else "; " + jump_text(fit))
                    + ("; " + crossings_text(fit) if crossings_text(fit) else ""),
                    f"line {a['line_s']:.1f} s vs {t['sim']['line_s']} (x{a['line_s'] / t['sim']['line_s']:.2f}); "
                    f"total {a['total_s']:.1f} s vs {t['sim']['total_s']} (x{a['total_s'] / t['sim']['total_s']:.2f})",
                ]
            )
    lab = doc["lab"]
    if lab and lab["fit"]["fitted"]:
        fit = lab["fit"]
        a = fit["run"]["aggregate"]
        rows.append(
            [
                "lab",
                f"pusher.speed = {fit['speed_mm_s']:.2f} mm/s",
                f"line {a['line_s']:.2f} s vs {t['lab']['line_s']} ({fit['residual'] * 100:+.1f} %)"
                + ("" if fit["within_tol"] else "; " + jump_text(fit))
                + ("; " + crossings_text(fit) if crossings_text(fit) else ""),
                f"error {a['error_mm']:.2f} mm ({a['error_pct']:.2f} %D) vs {t['lab']['error_mm']} "
                f"(x{a['error_mm'] / t['lab']['error_mm']:.2f}); total {a['total_s']:.1f} s vs {t['lab']['total_s']}",
            ]
        )
    md += _table(["scenario", "free parameter (fitted)", "fitted to", "predictions"], rows)
    for tier, entry in doc["sim"]["tiers"].items():
        md += [f"## Simulation, tier `{tier}`: push-speed sweep", ""]
        md += _table(["speed (mm/s)", *RUN_HEADER[1:]], [_run_row(r, _f(r["speed_mm_s"])) for r in entry["sweep"]])
        if entry["lag"]:
            md += [f"Response lag at the fitted speed ({entry['fit']['speed_mm_s']:.2f} mm/s):", ""]
            md += _table(
                ["lag (s)", *RUN_HEADER[1:]],
                [_run_row(r, f"{lag:g}") for lag, r in zip(doc["args"]["lags_s"], entry["lag"], strict=True)],
            )
        if entry["modes"]:
            md += ["Pusher modes at the fitted speed:", ""]
            md += _table(["mode", *RUN_HEADER[1:]], [_run_row(r, r["mode"]) for r in entry["modes"]])
    if lab:
        md += [f"## Experiment: push-speed sweep ({doc['args']['seeds']} trials per position)", ""]
        md += _table(["speed (mm/s)", *RUN_HEADER[1:]], [_run_row(r, _f(r["speed_mm_s"])) for r in lab["sweep"]])
        if lab["sensitivity"]:
            base = lab["fit"]["run"]["aggregate"]
            md += [
                f"## Experiment: one-at-a-time sensitivity at v_lab = {lab['fit']['speed_mm_s']:.2f} mm/s",
                "",
                f"Baseline (the lab preset at v_lab): error {base['error_mm']:.2f} mm, line {base['line_s']:.1f} s; "
                f"the study: {t['lab']['error_mm']} mm, {t['lab']['line_s']} s. 'Toward target' is how much closer "
                "(+) or farther (-) the error is from the study's.",
                "",
            ]
            md += _table(
                ["field = value", *RUN_HEADER[1:3], "Δ error (mm)", "toward target (mm)", *RUN_HEADER[3:]],
                [
                    [
                        *_run_row(s["run"], f"{s['field']} = {s['value']:g}")[:3],
                        f"{s['delta_error_mm']:+.2f}",
                        f"{s['toward_target_mm']:+.2f}",
                        *_run_row(s["run"], "")[3:],
                    ]
                    for s in lab["sensitivity"]
                ],
            )
        if lab["modes"]:
            md += ["Pusher modes at v_lab:", ""]
            md += _table(["mode", *RUN_HEADER[1:]], [_run_row(r, r["mode"]) for r in lab["modes"]])
        efit = lab.get("error_fit")
        if efit and efit.get("sweep"):
            md += [f"## Experiment: `{efit['field']}` fitted to the error at v_lab", ""]
            rows = [_run_row(e["run"], f"{e['value']:g}") for e in efit["sweep"]]
            if efit.get("fitted"):
                rows.append(_run_row(efit["run"], f"**{efit['value']:g}** (fit)"))
            md += _table([efit["field"], *RUN_HEADER[1:]], rows)
    if figures:
        md += ["## Figures", "", *(f"![{name}]({name})" for name in figures), ""]
    if doc["notes"]:
        md += ["## Skipped", "", *(f"- {n}" for n in doc["notes"]), ""]
    return "\n".join(md)


def write_figures(doc: dict[str, Any], out: Path) -> list[str]:
    """speed.png, lag.png (where the lag was swept) and lab-sensitivity.png; [] without matplotlib."""
    try:
        import matplotlib
        import matplotlib.ticker

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("note: matplotlib is absent; no figures", flush=True)
        return []
    t = doc["targets"]
    names = []
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    curves: list[tuple[str, list[dict[str, Any]], dict[str, Any], str]] = [
        (f"sim {tier}", e["sweep"], e["fit"], "-") for tier, e in doc["sim"]["tiers"].items()
    ]
    if doc["lab"]:
        curves.append(("lab", doc["lab"]["sweep"], doc["lab"]["fit"], "--"))
    all_speeds = [r["speed_mm_s"] for _, sweep, _, _ in curves for r in sweep]
    x_lo, x_hi = min(all_speeds, default=1.0), max(all_speeds, default=100.0)
    for ax, metric, ylabel in (
        (axes[0], "error_mm", "mean error, positions 1-4 (mm)"),
        (axes[1], "line_s", "mean time per line (s)"),
    ):
        for name, sweep, fit, style in curves:
            x = [r["speed_mm_s"] for r in sweep]
            y = [r["aggregate"][metric] for r in sweep]
            (line,) = ax.plot(x, y, style, marker="o", ms=3, label=name)
            if fit["fitted"]:
                ax.plot([fit["speed_mm_s"]], [fit["run"]["aggregate"][metric]], "*", ms=12, color=line.get_color())
        ax.axhline(t["sim"][metric], color="k", lw=0.8, label="study, simulation")
        if doc["lab"]:
            ax.axhline(t["lab"][metric], color="k", lw=0.8, ls=":", label="study, experiment")
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xticks([t for t in (1, 2, 5, 10, 20, 50, 100) if x_lo <= t <= x_hi])
        ax.set_xlabel("push speed (mm/s)")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("binary search against push speed (stars: fitted points)")
    fig.tight_layout()
    fig.savefig(out / "speed.png", dpi=110)
    plt.close(fig)
    names.append("speed.png")

    lagged = {tier: e for tier, e in doc["sim"]["tiers"].items() if e["lag"]}
    if lagged:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        for tier, e in lagged.items():
            lags = doc["args"]["lags_s"]
            axes[0].plot(lags, [r["aggregate"]["error_mm"] for r in e["lag"]], marker="o", label=f"sim {tier}")
            axes[1].plot(lags, [r["aggregate"]["line_s"] for r in e["lag"]], marker="o", label=f"sim {tier}")
        axes[0].axhline(t["sim"]["error_mm"], color="k", lw=0.8)
        axes[1].axhline(t["sim"]["line_s"], color="k", lw=0.8)
        axes[0].set_ylabel("mean error, positions 1-4 (mm)")
        axes[1].set_ylabel("mean time per line (s)")
        for ax in axes:
            ax.set_xlabel("response lag time constant (s)")
            ax.grid(True, alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "lag.png", dpi=110)
        plt.close(fig)
        names.append("lag.png")

    sens = doc["lab"].get("sensitivity", []) if doc["lab"] else []
    if sens:
        base = doc["lab"]["fit"]["run"]["aggregate"]["error_mm"]
        fig, ax = plt.subplots(figsize=(8, 0.3 * len(sens) + 1.5))
        labels = [f"{s['field']} = {s['value']:g}" for s in sens]
        errors = [s["run"]["aggregate"]["error_mm"] for s in sens]
        ax.barh(range(len(sens)), [e - base for e in errors], left=base, color="tab:blue")
        ax.axvline(base, color="tab:gray", lw=1, label=f"lab preset at v_lab ({base:.2f} mm)")
        ax.axvline(t["lab"]["error_mm"], color="k", lw=1, ls=":", label=f"study ({t['lab']['error_mm']} mm)")
        ax.set_yticks(range(len(sens)), labels, fontsize=8)
        ax.invert_yaxis()
        ax.set_xlabel("mean error, positions 1-4 (mm)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "lab-sensitivity.png", dpi=110)
        plt.close(fig)
        names.append("lab-sensitivity.png")
    return names


if __name__ == "__main__":
    main()
