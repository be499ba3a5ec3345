"""baselines/identify.py in quick mode on a tiny grid: the outputs exist, the JSON has the study's
aggregates, and the fitted speed lies inside the sweep and meets the error target (or the error
provably jumps across it inside a bracket narrower than the tolerance)."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "baselines" / "identify.py"


def _load() -> ModuleType:
    spec = importlib.util.spec_from_file_location("identify", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["identify"] = module  # dataclasses resolves the annotations through sys.modules
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_identify_quick(tmp_path: Path) -> None:
    identify = _load()
    # paper-sim's cubature tier meets the error target near 3.3 mm/s (docs/fidelity.md).
    low, high, tol = 2.5, 6.0, 0.01
    doc = identify.main(
        ["--quick", "--out", str(tmp_path), "--tiers", "cubature", "--speed-min-mm-s", str(low),
         "--speed-max-mm-s", str(high), "--speed-points", "4", "--refine-tol", str(tol), "--refine-max-iter", "10",
         "--lags-s", "0", "0.2", "--sensitivity", "slip.rate=0", "--lab-error-values", "0.3", "0.4"]
    )  # fmt: skip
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
    fit = doc["sim"]["tiers"]["cubature"]["fit"]
    assert fit["fitted"]
    assert low <= fit["speed_mm_s"] <= high
    target = doc["targets"]["sim"]["error_mm"]
    if abs(fit["residual"]) > 0.05:
        # Only acceptable when the curve jumps across the target inside a bracket below the tolerance.
        (v_lo, v_hi), (e_lo, e_hi) = fit["bracket"]["speed_mm_s"], fit["bracket"]["error_mm"]
        assert max(v_lo, v_hi) / min(v_lo, v_hi) < 1 + tol
        assert min(e_lo, e_hi) <= target <= max(e_lo, e_hi)
    error = fit["run"]["aggregate"]["error_mm"]
    assert error == pytest.approx(target * (1 + fit["residual"]))
