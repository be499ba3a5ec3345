"""Every committed learned run re-scores from its model to its published record.

The runs under docs/results (model.zip, vecnormalize.pkl, args.json beside eval.json) are what
the boards' learned rows were made from. ``compush eval --agent RUN/model.zip`` must act as the
run was trained (its frame stack, heading increments and observation statistics, read from
args.json), or anyone re-scoring a row gets another number.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RUNS = sorted(p.parent for p in (ROOT / "docs" / "results").glob("**/model.zip") if (p.parent / "eval.json").is_file())
#: Episodes re-scored per run: the first of its suite (the whole suite is what compare reads).
EPISODES = 2


def test_the_results_hold_committed_runs() -> None:
    assert len(RUNS) >= 3, RUNS  # the glob must find what the boards were made from


@pytest.mark.parametrize("run", RUNS, ids=[f"{p.parent.name}/{p.name}" for p in RUNS])
def test_a_committed_run_rescores_to_its_published_record(run: Path, tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    from compush.cli.commands import main

    published = json.loads((run / "eval.json").read_text())
    again = tmp_path / "again.json"
    argv = ["eval", "--agent", str(run / "model.zip"), "--scenario", published["scenario"],
            "--overrides", json.dumps(published["env_kwargs"]), "--episodes", str(EPISODES),
            "--seed", str(published["seed"]), "--json", str(again)]  # fmt: skip
    assert main(argv) == 0
    assert json.loads(again.read_text())["records"] == published["records"][:EPISODES]
