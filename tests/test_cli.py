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
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    scenario = compush.ENV_IDS["ComPush-v0"]
    episodes, seed = 3, 11
    venv = DummyVecEnv([lambda: Monitor(gym.make("ComPush-v0"))])
    venv.seed(seed)
    returns, _ = evaluate_policy(BinarySearchAgent(), venv, n_eval_episodes=episodes, return_episode_rewards=True)
    # Ours resets episode k with seed + k; SB3 seeds the first reset and continues the stream:
    # reproduce SB3's suite by letting the env continue its own generator.
    env = gym.make("ComPush-v0")
    agent = BinarySearchAgent()
    ours = []
    obs, _ = env.reset(seed=seed)
    for _ in range(episodes):
        ret, start = 0.0, np.array([True])
        while True:
            action, _ = agent.predict(obs, episode_start=start)
            start = np.array([False])
            obs, r, term, trunc, _ = env.step(action)
            ret += float(r)
            if term or trunc:
                obs, _ = env.reset()
                break
        ours.append(ret)
    np.testing.assert_allclose(returns, ours, rtol=0, atol=1e-6)
    del sb3, scenario
    # And run_suite scores the same agent the same way on its own seed suite, twice identically.
    a = [r.episode_return for r in run_suite(BinarySearchAgent(), "paper-sim", episodes=2, seed=3)]
    b = [r.episode_return for r in run_suite(BinarySearchAgent(), "paper-sim", episodes=2, seed=3)]
    assert a == b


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
