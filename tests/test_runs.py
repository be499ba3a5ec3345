"""Which file scores a trained run on a track's suite, and what an unknown track gets (no training here)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from compush.bench.runs import eval_file, evaluate_run, on_suite, run_file
from compush.sim.args import UsageError


def _score(path: Path, *, scenario: str, seed: int = 10_000, episodes: int = 2) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"agent": "ppo (1 steps)", "scenario": scenario, "seed": seed, "episodes": episodes}))
    return path


def test_a_runs_score_on_a_track_is_its_track_file_else_its_training_score_on_that_track(tmp_path: Path) -> None:
    run = tmp_path / "run"
    trained = _score(run / "eval.json", scenario="ComPush-v1")
    assert run_file(run, "ComPush-v1", seed=10_000, episodes=2, evaluate=False) == trained
    lab = _score(eval_file(run, "ComPushLab-v1"), scenario="ComPushLab-v1")
    assert lab == run / "eval-ComPushLab-v1.json"
    assert run_file(run, "ComPushLab-v1", seed=10_000, episodes=2, evaluate=False) == lab
    # The track's own file wins over the training score when both are on the suite.
    both = _score(eval_file(run, "ComPush-v1"), scenario="ComPush-v1")
    assert run_file(run, "ComPush-v1", seed=10_000, episodes=2, evaluate=False) == both


def test_a_run_off_the_suite_is_left_off_with_a_note(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    trained = _score(run / "eval.json", scenario="ComPush-v1", episodes=3)
    assert not on_suite(trained, 10_000, 2) and on_suite(trained, 10_000, 3)
    assert run_file(run, "ComPush-v1", seed=10_000, episodes=2, evaluate=False) is None
    assert f"note: {run} has no score on ComPush-v1 for 2 episodes from seed 10000" in capsys.readouterr().err
    # A training score on another id never stands for this track.
    assert run_file(run, "ComPushLab-v1", seed=10_000, episodes=3, evaluate=False) is None


def test_scoring_on_an_unknown_track_names_the_registered_ids(tmp_path: Path) -> None:
    with pytest.raises(UsageError, match="'NoSuchTrack-v9': not an env id; the registered ids are ComPush-v1, "):
        evaluate_run(tmp_path, "NoSuchTrack-v9", episodes=2, seed=10_000)
