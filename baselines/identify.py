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
``identify.md`` (the tables) and PNG figures into ``--out``. The fits are
:mod:`compush.bench.identification`'s (they run nothing themselves: this script's runner measures
for them), the report :mod:`compush.bench.identification_report`'s.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shlex
import sys
import time
import typing
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import compush
from compush.baselines import BinarySearchAgent
from compush.bench.identification import (
    Measure,
    aggregate,
    fit_field,
    fit_speed,
    lag_response,
    nested,
    parse_sweep,
    speed_grid,
    speed_override,
)
from compush.bench.identification_report import write_report
from compush.bench.suite import PAPER_POSITIONS_MM, run_suite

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


def accepts(base: str, overrides: Sequence[dict[str, Any]]) -> str | None:
    """``None`` when the installed core accepts the scenario, else the ConfigError's message."""
    try:
        resolve(base, overrides)
    except compush.ConfigError as e:
        return str(e)
    return None


def resolve(base: str, overrides: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The preset ``base`` with ``overrides`` deep-merged over it in order, validated."""
    scenario = compush.load_scenario(base)
    for o in overrides:
        scenario = compush.load_scenario(scenario, **o)
    return scenario


# -- one suite -----------------------------------------------------------------------------------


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

    def at_speed(self, label: str, base: str, overrides: Sequence[dict[str, Any]], trials: int) -> Measure:
        """The fits' measure: push speed [mm/s] -> the run of ``base`` with ``overrides`` at that speed."""
        return lambda v: self.run(label, base, [*overrides, speed_override(v)], trials)

    def at_field(self, label: str, base: str, overrides: Sequence[dict[str, Any]], trials: int, path: str) -> Measure:
        """The fits' measure: value -> the run with the field ``path`` set to it (labelled ``label=value``)."""
        return lambda v: self.run(f"{label}={v:g}", base, [*overrides, nested(path, v)], trials)


# -- the study -----------------------------------------------------------------------------------


def apply_quick(args: Args) -> Args:
    """``args`` cut down for ``--quick``: at most 5 speeds, 1 trial per position, the first and last
    lag and value of each sensitivity sweep."""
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
    speeds = speed_grid(args.speed_min_mm_s, args.speed_max_mm_s, args.speed_points)

    def sweep_and_fit(
        label: str, preset: str, overrides: list[dict[str, Any]], seeds: int, key: str, target: float
    ) -> tuple[list[dict[str, Any]], dict[str, Any]]:
        """The speed sweep of ``preset`` and the speed at which its ``key`` meets ``target``."""
        sweep = [runner.run(f"{label} speed", preset, [*overrides, speed_override(v)], seeds) for v in speeds]
        fit = fit_speed(
            runner.at_speed(f"{label} refine", preset, overrides, seeds),
            sweep,
            key,
            target,
            tol=args.refine_tol,
            max_iter=args.refine_max_iter,
            label=label,
        )
        return sweep, fit

    sim: dict[str, Any] = {"tiers": {}}
    for t in tiers:
        tier_o = [*sim_o, {"floor": {"tier": t}}]
        label = f"sim {t}"
        sweep, fit = sweep_and_fit(label, args.sim_preset, tier_o, 1, "error_mm", args.target_error_mm)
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
        sweep, fit = sweep_and_fit(label, args.lab_preset, lab_o, args.seeds, "line_s", args.lab_target_line_s)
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
                lab["error_fit"] = fit_lab_error(runner, args, at_v)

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
    summary = write_report(doc, out)
    print("\n".join(summary), flush=True)
    return doc


def fit_lab_error(runner: Runner, args: Args, at_v: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """``--lab-error-field`` fitted to the experimental error at v_lab; not fitted, with the
    reason, where the installed core rejects the field."""
    path = args.lab_error_field
    err = accepts(args.lab_preset, [*at_v, nested(path, args.lab_error_values[-1])])
    if err is not None:
        print(f"[lab fit {path}] skipped: the core rejects it ({err})", flush=True)
        return {"fitted": False, "field": path, "reason": err}
    return fit_field(
        runner.at_field(f"lab fit {path}", args.lab_preset, at_v, args.seeds, path),
        args.lab_error_values,
        "error_mm",
        args.lab_target_error_mm,
        field=path,
        label=f"lab fit {path}",
    )


if __name__ == "__main__":
    main()
