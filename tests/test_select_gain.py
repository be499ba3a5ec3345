"""The rate-feedback gain's selection: one grid step below the first gain that stops ending phases, training seeds."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from compush.bench.gain_selection import choose, sweep

ROOT = Path(__file__).resolve().parents[1]


def test_the_choice_keeps_one_grid_step_of_margin_below_the_first_unstable_gain() -> None:
    gains = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
    stable = {g: [1.0, 1.0] for g in gains}
    assert choose(gains, stable) == 3.0  # none unstable: the largest
    assert choose(gains, stable | {2.5: [1.0, 0.44], 3.0: [1.0, 0.0]}) == 1.5
    assert choose(gains, stable | {1.0: [0.5, 1.0]}) == 0.5  # no room for a margin: the smallest
    assert choose(gains, stable | {0.5: [0.9, 1.0]}) == 0.5


def test_the_sweep_refuses_the_boards_seeds_and_unknown_ids() -> None:
    with pytest.raises(ValueError, match="boards' seeds"):
        sweep(["ComPush-v2"], [1.0], episodes=32, seed=9990)
    with pytest.raises(ValueError, match="ComPush-v9"):
        sweep(["ComPush-v9"], [1.0], episodes=1, seed=0)


def test_the_script_writes_the_table_and_the_choice(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, str(ROOT / "baselines" / "select_gain.py"), "--train-id", "ComPush-v2", "--gains", "1", "3",
         "--episodes", "1", "--out", str(tmp_path)],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    text = (tmp_path / "gain.md").read_text()
    assert "| 1 | " in text and "| 3 | " in text and "Chosen: **3**" in text
    bad = subprocess.run(
        [sys.executable, str(ROOT / "baselines" / "select_gain.py"), "--seed", "9999", "--out", str(tmp_path)],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert bad.returncode == 2 and "boards' seeds" in bad.stderr
