"""Smoke runs of the training programs: train_sb3.py (PPO, SAC, RecurrentPPO) and the RL Zoo command.

Tiny budgets on short phases: they prove the programs run end to end, write their run
directory and an evaluation that `compush compare` reads; they say nothing about learning.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHORT = '{"task": {"phase_time_limit": 6.0, "t_check": 1.0}}'

pytestmark = pytest.mark.slow


def _train_module():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("train_sb3", ROOT / "baselines" / "train_sb3.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["train_sb3"] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("algo", ["ppo", "sac", "recurrent-ppo"])
def test_train_sb3_smoke(algo: str, tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    if algo == "recurrent-ppo":
        pytest.importorskip("sb3_contrib")
    train = _train_module()
    run = train.main([
        "--algo", algo, "--total-timesteps", "300", "--num-envs", "2", "--eval-episodes", "2",
        "--run-dir", str(tmp_path), "--env-kwargs", SHORT,
    ])  # fmt: skip
    assert run.name.startswith(f"ComPush-v0__{algo}__0__")
    assert (run / "model.zip").is_file()
    args = json.loads((run / "args.json").read_text())
    assert args["algo"] == algo and args["total_timesteps"] == 300
    evaluation = json.loads((run / "eval.json").read_text())
    assert evaluation["summary"]["episodes"] == 2 and len(evaluation["records"]) == 2
    # The trained model is an agent the CLI can score and compare.
    from compush.cli import main

    assert main(["compare", str(run / "eval.json")]) == 0


def test_rl_zoo_command_trains_on_compush(tmp_path: Path) -> None:
    pytest.importorskip("rl_zoo3")
    cmd = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "ComPush-v0", "--gym-packages", "compush",
        "-conf", str(ROOT / "baselines" / "hyperparams" / "ppo.yml"), "-n", "512", "--log-folder", str(tmp_path),
        "--eval-freq", "-1", "--seed", "0",
    ]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    assert list((tmp_path / "ppo").glob("ComPush-v0_*/ComPush-v0.zip")), done.stdout[-2000:]
