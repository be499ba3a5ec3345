"""The identification: its fits driven by known curves (no env runs), its report from a document,
and baselines/identify.py in quick mode on a tiny grid (the outputs exist, the JSON has the
study's aggregates, and the fitted speed lies inside the sweep and meets the error target, or the
error provably jumps across it inside a bracket narrower than the tolerance)."""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from compush.bench import identification_report
from compush.bench.identification import (
    crossings,
    fit_field,
    fit_speed,
    nested,
    parse_sweep,
    speed_grid,
    speed_override,
)

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "baselines" / "identify.py"


class Curve:
    """A fake measure: a known function of the parameter as the run's metric, every call logged."""

    def __init__(self, metric: str, f: Callable[[float], float], at_centroid: Callable[[float], int] = lambda v: 0):
        self.metric, self.f, self.at_centroid = metric, f, at_centroid
        self.calls: list[float] = []

    def __call__(self, v: float) -> dict[str, Any]:
        self.calls.append(v)
        return {"speed_mm_s": v, "aggregate": {self.metric: self.f(v), "at_centroid": self.at_centroid(v)}}


def _quiet(text: str) -> None:
    pass


def test_the_speed_fit_finds_the_root_of_a_monotone_curve() -> None:
    # error = 30 / v: 8.51 mm at v = 30 / 8.51 = 3.525 mm/s.
    curve = Curve("error_mm", lambda v: 30.0 / v)
    sweep = [curve(v) for v in speed_grid(1.5, 40.0, 6)]
    curve.calls.clear()
    fit = fit_speed(curve, sweep, "error_mm", 8.51, tol=0.01, max_iter=12, log=_quiet)
    assert fit["fitted"] and fit["within_tol"] and not fit["jump"]
    # Log-log interpolation of a power law is exact: the first fresh run meets the target.
    assert fit["interpolated_mm_s"] == pytest.approx(30.0 / 8.51)
    assert curve.calls == [pytest.approx(30.0 / 8.51)] and fit["refine_runs"] == 1
    assert fit["speed_mm_s"] == pytest.approx(30.0 / 8.51)
    assert abs(fit["residual"]) <= 0.01
    assert fit["crossings_mm_s"] == [pytest.approx(30.0 / 8.51)]


def test_the_speed_fit_bisects_where_interpolation_misses() -> None:
    # Not a power law: the interpolated guess misses, and geometric bisection closes in.
    f = lambda v: 20.0 - 4.0 * math.log(v) ** 2  # noqa: E731
    root = math.exp(math.sqrt((20.0 - 8.51) / 4.0))
    curve = Curve("error_mm", f)
    sweep = [curve(v) for v in speed_grid(1.5, 40.0, 8)]
    fit = fit_speed(curve, sweep, "error_mm", 8.51, tol=0.001, max_iter=30, log=_quiet)
    assert fit["fitted"] and fit["within_tol"] and fit["refine_runs"] > 1
    assert fit["speed_mm_s"] == pytest.approx(root, rel=0.01)
    lo, hi = fit["bracket"]["speed_mm_s"]
    assert min(lo, hi) <= root <= max(lo, hi)


def test_a_curve_that_jumps_across_the_target_is_reported_as_a_jump() -> None:
    # A step from 4 to 12 mm at 5 mm/s: no speed meets 8.51; the bracket shrinks to the step.
    curve = Curve("error_mm", lambda v: 12.0 if v < 5.0 else 4.0)
    sweep = [curve(v) for v in speed_grid(2.0, 20.0, 5)]
    messages: list[str] = []
    fit = fit_speed(curve, sweep, "error_mm", 8.51, tol=0.01, max_iter=40, label="sim", log=messages.append)
    assert fit["fitted"] and fit["jump"] and not fit["within_tol"]
    lo, hi = fit["bracket"]["speed_mm_s"]
    assert max(lo, hi) / min(lo, hi) < 1.01 and min(lo, hi) <= 5.0 <= max(lo, hi)
    assert fit["run"]["aggregate"]["error_mm"] in (4.0, 12.0)
    assert any(m.startswith("[sim] error_mm jumps across 8.51") for m in messages)


def test_a_sweep_that_never_crosses_is_no_fit_and_runs_nothing() -> None:
    curve = Curve("error_mm", lambda v: 1.0 + v)
    sweep = [curve(v) for v in speed_grid(1.5, 40.0, 4)]
    curve.calls.clear()
    fit = fit_speed(curve, sweep, "error_mm", 100.0, tol=0.01, max_iter=5, log=_quiet)
    assert fit == {"fitted": False, "metric": "error_mm", "target": 100.0, "crossings_mm_s": []}
    assert curve.calls == []


def test_the_time_fit_skips_the_slow_speeds_that_end_at_the_centroid() -> None:
    # line = 2 v, but below 4 mm/s every trial ends at the centroid: the crossing of 6 s at 3 mm/s
    # lies off the working branch, so the fit is the closest speed on it, refined once each side.
    curve = Curve("line_s", lambda v: 2.0 * v, at_centroid=lambda v: int(v < 4.0))
    sweep = [curve(v) for v in (2.0, 3.0, 4.5, 6.0, 9.0)]
    curve.calls.clear()
    fit = fit_speed(curve, sweep, "line_s", 6.0, tol=0.01, max_iter=5, log=_quiet)
    assert fit["fitted"] and fit["closest_only"] and fit["crossings_mm_s"] == []
    assert curve.calls == [pytest.approx(math.sqrt(4.5 * 6.0))], "only the neighbour on the branch is run"
    assert fit["speed_mm_s"] == 4.5 and fit["residual"] == pytest.approx(0.5)
    assert fit["bracket"]["speed_mm_s"] == [4.5, 9.0]


def test_crossings_lists_every_bracket_fastest_first() -> None:
    speeds = [1.0, 2.0, 4.0, 8.0]
    values = [10.0, 2.0, 10.0, 2.0]  # crosses 5 three times
    found = crossings(speeds, values, 5.0)
    assert [i for i, _ in found] == [2, 1, 0]
    for i, v in found:
        assert speeds[i] < v < speeds[i + 1]
    assert crossings(speeds, [math.nan, 2.0, 10.0, -1.0], 5.0) == [(1, pytest.approx(2.0 * 2 ** math.log(2.5, 5)))]


@pytest.mark.parametrize(
    ("speeds", "values", "target", "says"),
    [
        ([1.0, 2.0], [1.0], 5.0, "has 1 values"),
        ([2.0, 1.0], [1.0, 9.0], 5.0, "increasing"),
        ([0.0, 1.0], [1.0, 9.0], 5.0, "positive"),
        ([1.0, 2.0], [1.0, 9.0], -5.0, "target"),
        ([1.0, 2.0], [1.0, 9.0], math.nan, "target"),
    ],
)
def test_the_fit_refuses_a_sweep_it_cannot_interpolate(
    speeds: list[float], values: list[float], target: float, says: str
) -> None:
    with pytest.raises(ValueError, match=says):
        crossings(speeds, values, target)
    if len(speeds) == len(values):
        sweep = [
            {"speed_mm_s": s, "aggregate": {"error_mm": e, "at_centroid": 0}}
            for s, e in zip(speeds, values, strict=True)
        ]
        with pytest.raises(ValueError, match=says):
            fit_speed(Curve("error_mm", lambda v: v), sweep, "error_mm", target, tol=0.01, max_iter=3)


def test_the_fit_refuses_an_empty_sweep_a_bad_tolerance_and_no_iterations() -> None:
    curve = Curve("error_mm", lambda v: 30.0 / v)
    sweep = [curve(v) for v in (1.0, 10.0)]
    with pytest.raises(ValueError, match="empty sweep"):
        fit_speed(curve, [], "error_mm", 8.51, tol=0.01, max_iter=3)
    with pytest.raises(ValueError, match="tolerance"):
        fit_speed(curve, sweep, "error_mm", 8.51, tol=0.0, max_iter=3)
    with pytest.raises(ValueError, match="max_iter"):
        fit_speed(curve, sweep, "error_mm", 8.51, tol=0.01, max_iter=0)
    with pytest.raises(ValueError, match="no values"):
        fit_field(curve, [], "error_mm", 8.51, field="slip.rate")


def test_the_field_fit_interpolates_the_sweep_and_runs_the_value_once() -> None:
    # error = 2 + 20 x: 9.4 mm at x = 0.37.
    curve = Curve("error_mm", lambda x: 2.0 + 20.0 * x)
    fit = fit_field(curve, [0.0, 0.2, 0.4, 0.6], "error_mm", 9.4, field="floor.mu_map.amplitude", log=_quiet)
    assert fit["fitted"] and fit["field"] == "floor.mu_map.amplitude" and fit["value"] == 0.37
    assert curve.calls == [0.0, 0.2, 0.4, 0.6, 0.37]
    assert [s["value"] for s in fit["sweep"]] == [0.0, 0.2, 0.4, 0.6]
    assert fit["run"]["aggregate"]["error_mm"] == pytest.approx(9.4)
    missed = fit_field(Curve("error_mm", lambda x: 1.0), [0.0, 1.0], "error_mm", 9.4, field="f", log=_quiet)
    assert missed["fitted"] is False and len(missed["sweep"]) == 2


def test_the_sensitivity_table_says_how_far_each_value_moves_the_error_toward_the_target() -> None:
    # A document as identify.py writes it, from fake runs: the report ranks each field's value
    # that moves the error most toward the study's.
    def run(error: float, line: float = 9.6, speed: float = 5.0) -> dict[str, Any]:
        aggregate = {"error_mm": error, "error_pct": error / 1.72, "line_s": line, "total_s": 2 * line,
                     "phases_converged": 10, "phases": 10, "at_centroid": 0}  # fmt: skip
        positions = [{"error_mm": error} for _ in range(5)]
        return {"speed_mm_s": speed, "aggregate": aggregate, "positions": positions}

    base = run(5.0)
    fit = {"fitted": True, "metric": "line_s", "target": 9.6, "crossings_mm_s": [5.0], "speed_mm_s": 5.0,
           "residual": 0.0, "within_tol": True, "jump": False, "run": base}  # fmt: skip
    sensitivity = []
    for field, value, error in (("slip.rate", 0.0, 4.0), ("slip.rate", 0.4, 8.0), ("sensing.latency_steps", 2, 6.0)):
        sensitivity.append({"field": field, "value": value, "run": run(error), "delta_error_mm": error - 5.0,
                            "toward_target_mm": abs(5.0 - 9.4) - abs(error - 9.4)})  # fmt: skip
    doc = {
        "command": "python baselines/identify.py --quick",
        "compush_version": "0",
        "args": {"seeds": 5, "lags_s": []},
        "targets": {
            "sim": {"error_mm": 8.51, "line_s": 13.8, "total_s": 27.6},
            "lab": {"error_mm": 9.4, "line_s": 9.6, "total_s": 19.2},
        },
        "notes": [],
        "sim": {"tiers": {}},
        "lab": {"sweep": [base], "fit": fit, "sensitivity": sensitivity, "modes": []},
    }
    summary = identification_report.summary_lines(doc)
    ranked = summary[
        summary.index("  lab sensitivity, each field's value that moves the error most toward the study's:") + 1 :
    ]
    assert ranked == [
        "    slip.rate = 0.4: error 8.00 mm (+3.00 mm; +3.00 mm toward the target)",
        "    sensing.latency_steps = 2: error 6.00 mm (+1.00 mm; +1.00 mm toward the target)",
    ]
    md = identification_report.markdown(doc, [], summary)
    assert "| slip.rate = 0 | 4.00 | 2.33 | -1.00 | -1.00 | 9.6 | 19.2 | 10/10 | 4.0 4.0 4.0 4.0 4.0 |" in md
    assert md.startswith("# Identifying the parameters the study did not give\n\n```sh\npython baselines/identify.py")


def test_the_report_writes_nan_as_null() -> None:
    doc = {"a": [1.0, math.nan, (2.0, math.nan)], "b": {"c": math.nan}}
    assert identification_report.json_safe(doc) == {"a": [1.0, None, [2.0, None]], "b": {"c": None}}


def test_the_overrides_and_sweeps_read_as_the_scenario_fields() -> None:
    assert nested("slip.rate", 0.4) == {"slip": {"rate": 0.4}}
    assert nested("pusher.response.lag", 0.2) == {"pusher": {"response": {"kind": "lag", "time_constant": 0.2}}}
    assert nested("pusher.response.lag", 0) == {"pusher": {"response": {"kind": "none"}}}
    assert speed_override(3.5) == {"pusher": {"speed": 0.0035}}
    assert parse_sweep("sensing.latency_steps=0, 2,4") == ("sensing.latency_steps", [0, 2, 4])
    assert parse_sweep("slip.rate=0,0.1") == ("slip.rate", [0, 0.1])
    for bad in ("slip.rate=", "=1,2", "slip.rate"):
        with pytest.raises(ValueError, match=r"field\.path=v1,v2"):
            parse_sweep(bad)
    grid = speed_grid(1.5, 40.0, 14)
    assert len(grid) == 14 and grid[0] == pytest.approx(1.5) and grid[-1] == pytest.approx(40.0)


@pytest.mark.slow
def test_identify_quick(tmp_path: Path) -> None:
    # paper-sim's cubature tier meets the error target near 3.3 mm/s (docs/fidelity.md).
    low, high, tol = 2.5, 6.0, 0.01
    argv = ["--quick", "--out", str(tmp_path), "--tiers", "cubature", "--speed-min-mm-s", str(low),
            "--speed-max-mm-s", str(high), "--speed-points", "4", "--refine-tol", str(tol), "--refine-max-iter", "10",
            "--lags-s", "0", "0.2", "--sensitivity", "slip.rate=0", "--lab-error-values", "0.3", "0.4"]  # fmt: skip
    done = subprocess.run([sys.executable, str(SCRIPT), *argv], capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    # The figures need matplotlib (the plot extra); the light CI venvs run without it.
    figures = ("speed.png",) if importlib.util.find_spec("matplotlib") else ()
    for name in ("identify.json", "identify.md", *figures):
        assert (tmp_path / name).is_file(), name
    saved = json.loads((tmp_path / "identify.json").read_text())
    assert saved["command"].startswith("python baselines/identify.py --quick")
    assert saved["command"] in (tmp_path / "identify.md").read_text()
    for run in saved["runs"]:
        assert set(run["aggregate"]) >= {"error_mm", "error_pct", "line_s", "total_s", "phases_converged"}
        assert len(run["positions"]) == 5
        assert run["overrides"], "every run records its override dicts"
    fit = saved["sim"]["tiers"]["cubature"]["fit"]
    assert fit["fitted"]
    assert low <= fit["speed_mm_s"] <= high
    target = saved["targets"]["sim"]["error_mm"]
    if abs(fit["residual"]) > 0.05:
        # Only acceptable when the curve jumps across the target inside a bracket below the tolerance.
        (v_lo, v_hi), (e_lo, e_hi) = fit["bracket"]["speed_mm_s"], fit["bracket"]["error_mm"]
        assert max(v_lo, v_hi) / min(v_lo, v_hi) < 1 + tol
        assert min(e_lo, e_hi) <= target <= max(e_lo, e_hi)
    error = fit["run"]["aggregate"]["error_mm"]
    assert error == pytest.approx(target * (1 + fit["residual"]))
    assert "summary (fitted = matched to the study's number" in done.stdout
