"""The `compush` command: baseline table and JSON, eval/compare, render, agreement with SB3's evaluate_policy."""

from __future__ import annotations

import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import compush
from compush.baselines import BinarySearchAgent
from compush.cli import BASELINE_KEYS, main, write_png
from compush.evaluate import run_suite


def test_baseline_prints_the_study_table_and_writes_documented_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "rows.json"
    assert main(["baseline", "--json", str(out)]) == 0
    table = capsys.readouterr().out
    assert "true CoM (mm)" in table and "error (%D)" in table and "mean" in table
    doc = json.loads(out.read_text())
    assert doc["scenario"] == "paper-sim" and doc["agent"] == "binary-search"
    rows = doc["rows"]
    assert len(rows) == 5
    for row in rows:
        assert set(BASELINE_KEYS) <= set(row), set(BASELINE_KEYS) - set(row)
        assert len(row["com_true_mm"]) == 2 and len(row["com_estimate_mm"]) == 2
        assert isinstance(row["error_mm"], float) and math.isfinite(row["error_mm"])
        assert row["error_pct"] == pytest.approx(100 * row["error_mm"] / 172.0, rel=1e-9)
        assert row["time_s"] > 0
    assert rows[1]["com_true_mm"] == pytest.approx([22.68, -15.12])


def test_bad_flags_are_clear_errors(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["baseline", "--positions", "random:x"]) == 2
    assert "random:N" in capsys.readouterr().err
    assert main(["eval", "--agent", "no-such-agent.zip", "--episodes", "1"]) == 2
    assert "neither a built-in agent" in capsys.readouterr().err
    assert main(["baseline", "--scenario", "paper-sum"]) == 2
    assert "paper-sim" in capsys.readouterr().err


def test_eval_overrides_merge_over_the_scenario_and_bad_ones_are_named(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # The overrides reach the episodes: the suite is the one on the merged scenario.
    out = tmp_path / "e.json"
    slow = '{"timing": {"dt_control": 0.1}}'
    assert main(["eval", "--agent", "binary-search", "--episodes", "2", "--overrides", slow, "--json", str(out)]) == 0
    records = json.loads(out.read_text())["records"]
    scenario = compush.load_scenario(compush.ENV_IDS["ComPush-v1"], timing={"dt_control": 0.1})
    want = run_suite(BinarySearchAgent(), scenario, episodes=2, seed=0)
    assert want != run_suite(BinarySearchAgent(), compush.ENV_IDS["ComPush-v1"], episodes=2, seed=0)
    assert records == [r.as_dict() for r in want]
    capsys.readouterr()
    for bad, named in [
        ("{oops", "--overrides"),
        ("[1]", "JSON object"),
        ('{"timing": {"dt_control": -1}}', "dt_control"),
    ]:
        assert main(["eval", "--agent", "random", "--episodes", "1", "--overrides", bad]) == 2
        assert named in capsys.readouterr().err


def test_eval_and_compare_produce_a_leaderboard(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    runs = []
    for agent in ("binary-search", "random"):
        path = tmp_path / f"{agent}.json"
        assert main(["eval", "--agent", agent, "--episodes", "3", "--seed", "5", "--json", str(path)]) == 0
        runs.append(str(path))
    capsys.readouterr()
    assert main(["compare", *runs, "--markdown", str(tmp_path / "board.md")]) == 0
    board = (tmp_path / "board.md").read_text()
    lines = board.strip().splitlines()
    assert lines[0].startswith("| agent |") and len(lines) == 4
    assert lines[2].startswith("| binary-search"), "the leaderboard must rank the better agent first"


def test_our_evaluator_agrees_with_sb3_evaluate_policy() -> None:
    """Episode k of our suite is reset with seed + k; SB3's evaluate_policy on a venv seeded with
    seed + k plays that same episode, so the returns must agree episode by episode."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    episodes, seed = 3, 11
    ours = run_suite(BinarySearchAgent(), compush.ENV_IDS["ComPush-v0"], episodes=episodes, seed=seed)
    theirs = []
    for k in range(episodes):
        venv = DummyVecEnv([lambda: Monitor(gym.make("ComPush-v0"))])
        venv.seed(seed + k)
        returns, _ = evaluate_policy(BinarySearchAgent(), venv, n_eval_episodes=1, return_episode_rewards=True)
        theirs.append(returns[0])
    np.testing.assert_allclose(theirs, [r.episode_return for r in ours], rtol=0, atol=1e-5)
    assert len({round(r.error_pct, 6) for r in ours}) == episodes, "the suite's episodes should differ"


def test_render_writes_a_png(tmp_path: Path) -> None:
    out = tmp_path / "frame.png"
    assert main(["render", "--style", "frame", "--com", "10", "-5", "--out", str(out)]) == 0
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1000


def test_write_png_round_trips_through_a_decoder(tmp_path: Path) -> None:
    import zlib

    rgb = (np.arange(4 * 5 * 3) % 256).astype(np.uint8).reshape(4, 5, 3)
    path = tmp_path / "x.png"
    write_png(path, rgb)
    data = path.read_bytes()
    idat = data[data.index(b"IDAT") + 4 : data.index(b"IEND") - 8]
    raw = zlib.decompress(idat)
    rows = [raw[i * 16 + 1 : (i + 1) * 16] for i in range(4)]
    assert np.array_equal(np.frombuffer(b"".join(rows), np.uint8).reshape(4, 5, 3), rgb)
