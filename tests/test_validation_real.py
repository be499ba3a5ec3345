"""ComPush's friction model against Zhou et al.'s measured pushes: the median angle errors and the
replay's end-pose errors must not get worse than docs/validation.md publishes.

Needs the data at ../shared/data/zhou-pushing (or $COMPUSH_ZHOU_DATA); skips without them, so a
physics change that makes the model fit the real pushes worse fails wherever the data are present.
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "baselines" / "validate_real.py"
PUBLISHED = ROOT / "docs" / "results" / "validation" / "validation.json"

#: Slack on a published median: the JSON holds full precision, so only rounding differences
#: across platforms' libm need room.
SLACK = 1e-6


def _load() -> ModuleType:
    spec = importlib.util.spec_from_file_location("validate_real", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["validate_real"] = module
    spec.loader.exec_module(module)
    return module


validate_real = _load()
DATA = Path(os.environ.get("COMPUSH_ZHOU_DATA", validate_real.DEFAULT_DATA))
needs_data = pytest.mark.skipif(not (DATA / "zhou_pushes.csv").is_file(), reason=f"no pushing data at {DATA}")


@pytest.fixture(scope="module")
def published() -> dict:
    return json.loads(PUBLISHED.read_text())


@pytest.fixture(scope="module")
def dataset():  # type: ignore[no-untyped-def]
    return validate_real.load_dataset(DATA)


@needs_data
@pytest.mark.parametrize("tier", validate_real.TIERS)
def test_limit_surface_angles_do_not_get_worse(tier: str, published: dict, dataset) -> None:  # type: ignore[no-untyped-def]
    errors = validate_real.limit_surface_errors(dataset, dataset.pushes, tier)
    for name, members in validate_real.groups(dataset.pushes)[:2]:  # icra_eval and clean
        for key, column in (("twist", "twist_deg"), ("load", "load_deg")):
            median = validate_real.stats(errors[p.uid][column] for p in members)["median"]
            bound = published["limit_surface"][key][tier][name]["median"]
            assert median <= bound + SLACK, f"{tier} {name} {key}: median {median:.3f}° > published {bound:.3f}°"


@needs_data
def test_replay_end_poses_do_not_get_worse(published: dict, dataset) -> None:  # type: ignore[no-untyped-def]
    tier = "cubature"
    pushes = [p for p in dataset.pushes if p.subset == "icra_eval"]
    errors = validate_real.replay_errors(dataset, pushes, tier, published["replay"]["contact_mu"])
    for key in ("position_mm", "yaw_deg"):
        median = validate_real.stats(e[key] for e in errors.values())["median"]
        bound = published["replay"][key][tier]["icra_eval"]["median"]
        assert median <= bound + SLACK, f"replay {key}: median {median:.3f} > published {bound:.3f}"


@needs_data
def test_the_script_writes_its_report_and_the_doc_block(tmp_path: Path) -> None:
    doc = tmp_path / "doc.md"
    doc.write_text(f"# prose\n\n{validate_real.DOC_BEGIN}\nold\n{validate_real.DOC_END}\n\nmore prose\n")
    code = validate_real.main(
        ["--data", str(DATA), "--out", str(tmp_path), "--limit", "30", "--no-sensitivity", "--doc", str(doc)]
    )
    assert code == 0
    report = json.loads((tmp_path / "validation.json").read_text())
    assert report["pushes"] == 30
    text = doc.read_text()
    assert "old" not in text and "more prose" in text and "#### Twist predicted" in text


def test_missing_data_is_a_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert validate_real.main(["--data", str(tmp_path / "nowhere"), "--out", str(tmp_path)]) == 2
    assert "--data" in capsys.readouterr().err
