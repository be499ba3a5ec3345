"""ComPush's friction model against Zhou et al.'s measured pushes: the median angle errors and the
replay's end-pose errors must not get worse than docs/validation.md publishes.

Needs the data at ../shared/data/zhou-pushing (or $COMPUSH_ZHOU_DATA); skips without them, so a
physics change that makes the model fit the real pushes worse fails wherever the data are present.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from compush.bench import validation

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "baselines" / "validate_real.py"
PUBLISHED = ROOT / "docs" / "results" / "validation" / "validation.json"

#: Slack on a published median: the JSON holds full precision, so only rounding differences
#: across platforms' libm need room.
SLACK = 1e-6


#: Where baselines/validate_real.py looks for the data by default.
DEFAULT_DATA = ROOT.parent / "shared" / "data" / "zhou-pushing"
DATA = Path(os.environ.get("COMPUSH_ZHOU_DATA", DEFAULT_DATA))
needs_data = pytest.mark.skipif(not (DATA / "zhou_pushes.csv").is_file(), reason=f"no pushing data at {DATA}")


@pytest.fixture(scope="module")
def published() -> dict:
    return json.loads(PUBLISHED.read_text())


@pytest.fixture(scope="module")
def dataset():  # type: ignore[no-untyped-def]
    return validation.load_dataset(DATA)


@needs_data
@pytest.mark.parametrize("tier", validation.TIERS)
def test_limit_surface_angles_do_not_get_worse(tier: str, published: dict, dataset) -> None:  # type: ignore[no-untyped-def]
    errors = validation.limit_surface_errors(dataset, dataset.pushes, tier)
    for name, members in validation.groups(dataset.pushes)[:2]:  # icra_eval and clean
        for key, column in (("twist", "twist_deg"), ("load", "load_deg")):
            median = validation.stats(errors[p.uid][column] for p in members)["median"]
            bound = published["limit_surface"][key][tier][name]["median"]
            assert median <= bound + SLACK, f"{tier} {name} {key}: median {median:.3f}° > published {bound:.3f}°"


@needs_data
def test_replay_end_poses_do_not_get_worse(published: dict, dataset) -> None:  # type: ignore[no-untyped-def]
    tier = "cubature"
    pushes = [p for p in dataset.pushes if p.subset == "icra_eval"]
    errors = validation.replay_errors(dataset, pushes, tier, published["replay"]["contact_mu"])
    for key in ("position_mm", "yaw_deg"):
        median = validation.stats(e[key] for e in errors.values())["median"]
        bound = published["replay"][key][tier]["icra_eval"]["median"]
        assert median <= bound + SLACK, f"replay {key}: median {median:.3f} > published {bound:.3f}"


@needs_data
def test_the_script_writes_its_report_and_the_doc_block(tmp_path: Path) -> None:
    doc = tmp_path / "doc.md"
    doc.write_text(f"# prose\n\n{validation.DOC_BEGIN}\nold\n{validation.DOC_END}\n\nmore prose\n")
    done = _script("--data", str(DATA), "--out", str(tmp_path), "--limit", "30", "--no-sensitivity", "--doc", str(doc))
    assert done.returncode == 0, done.stderr
    report = json.loads((tmp_path / "validation.json").read_text())
    assert report["pushes"] == 30
    text = doc.read_text()
    assert "old" not in text and "more prose" in text and "#### Twist predicted" in text


@needs_data
def test_the_fast_tier_is_validated_on_request_and_answers_as_cubature(tmp_path: Path) -> None:
    """`--tiers ... fast`: the fast tier steps cubature's supports with another solver, and these
    questions are quasi-static, so on the real pushes its medians are cubature's."""
    done = _script(
        "--data", str(DATA), "--out", str(tmp_path), "--limit", "30", "--no-sensitivity", "--tiers", "cubature", "fast"
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    report = json.loads((tmp_path / "validation.json").read_text())
    assert report["tiers"] == ["cubature", "fast"]
    for key in ("twist", "load"):
        for group, stats in report["limit_surface"][key]["cubature"].items():
            fast = report["limit_surface"][key]["fast"][group]["median"]
            assert fast == pytest.approx(stats["median"], abs=1e-6), (key, group)
    for key in ("position_mm", "yaw_deg"):
        for group, stats in report["replay"][key]["cubature"].items():
            assert report["replay"][key]["fast"][group]["median"] == pytest.approx(stats["median"], abs=1e-3)


@needs_data
def test_the_reweighted_tier_answers_within_a_degree_of_the_grid(tmp_path: Path) -> None:
    """`--tiers grid reweighted`: the reweighted tier's supports are a rule fixed per shape, not
    cubature's, so its medians are its own; the fast-tier target holds them within 1 degree of the
    exact patch's on every group of pushes."""
    done = _script(
        "--data", str(DATA), "--out", str(tmp_path), "--limit", "30", "--no-sensitivity",
        "--tiers", "grid", "reweighted",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    report = json.loads((tmp_path / "validation.json").read_text())
    for key in ("twist", "load"):
        for group, stats in report["limit_surface"][key]["grid"].items():
            other = report["limit_surface"][key]["reweighted"][group]["median"]
            assert abs(other - stats["median"]) < 1.0, (key, group, other, stats["median"])
    for group, stats in report["replay"]["yaw_deg"]["grid"].items():
        assert abs(report["replay"]["yaw_deg"]["reweighted"][group]["median"] - stats["median"]) < 1.0, group


def test_missing_data_is_a_clear_error(tmp_path: Path) -> None:
    done = _script("--data", str(tmp_path / "nowhere"), "--out", str(tmp_path))
    assert done.returncode == 2
    assert done.stderr.startswith("Zhou et al.'s pushing data not found (") and "; pass --data DIR" in done.stderr
    with pytest.raises(validation.MissingData, match=r"zhou_pushes\.csv"):
        validation.load_dataset(tmp_path / "nowhere")


def test_a_doc_without_the_generated_block_is_refused(tmp_path: Path) -> None:
    doc = tmp_path / "doc.md"
    doc.write_text("# prose only\n")
    with pytest.raises(ValueError, match="has no generated block"):
        validation.update_doc(doc, "tables")
    assert doc.read_text() == "# prose only\n"


def _script(*argv: str) -> subprocess.CompletedProcess[str]:
    """``python baselines/validation.py ARGV``, as its command line runs it."""
    return subprocess.run([sys.executable, str(SCRIPT), *argv], capture_output=True, text=True, timeout=600, cwd=ROOT)
