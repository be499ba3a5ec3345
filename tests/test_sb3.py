"""The stable-baselines3 adapter: same-step resets, terminal observations, time-limit flags."""

from __future__ import annotations

import subprocess
import sys
from typing import Any

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import VecCheckNan

from compush.env.vector import ComPushVectorEnv
from compush.integrations.sb3 import ComPushVecEnv

SHORT: dict[str, Any] = {"phase_time_limit": 4.0, "t_check": 1.0}


def run_until_done(venv: ComPushVecEnv, steps: int = 2000) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
    actions = np.zeros((venv.num_envs, 1), np.float32)
    for _ in range(steps):
        obs, _, dones, infos = venv.step(actions)
        if dones.any():
            return obs, dones, infos
    pytest.fail("no episode ended")


def test_episode_end_gives_terminal_observation_and_next_first_observation() -> None:
    venv = ComPushVecEnv("ComPush-v0", num_envs=3, task=SHORT, time_limit_s=60.0)
    venv.seed(4)
    obs = venv.reset()
    assert obs.shape == (3, 8) and obs.dtype == np.float32
    obs, dones, infos = run_until_done(venv)
    for i in np.flatnonzero(dones):
        info = infos[i]
        assert info["terminal_observation"].shape == (8,)
        assert info["TimeLimit.truncated"] is False
        assert isinstance(info["is_success"], bool)
        assert np.isfinite(info["error_mm"])
        assert info["phase"] == 1  # the last phase of two
        # Same-step reset: the returned observation starts the next episode.
        assert obs[i, 5] == 0.0 and obs[i, 7] == 0.0
        assert venv.reset_infos[i]["time_s"] == 0.0
    for i in np.flatnonzero(~dones):
        assert infos[i] == {"TimeLimit.truncated": False}


def test_time_limit_sets_timelimit_truncated() -> None:
    venv = ComPushVecEnv("ComPush-v0", num_envs=2, task=SHORT, time_limit_s=0.5)
    venv.reset()
    _, dones, infos = run_until_done(venv)
    assert dones.all()
    assert all(info["TimeLimit.truncated"] for info in infos)
    assert all("terminal_observation" in info for info in infos)


def test_seed_makes_runs_repeat() -> None:
    a = ComPushVecEnv("ComPush-v0", num_envs=2)
    b = ComPushVecEnv("ComPush-v0", num_envs=2)
    assert a.seed(3) == [3, 4]
    b.seed(3)
    np.testing.assert_array_equal(a.reset(), b.reset())
    actions = np.full((2, 1), 0.2, np.float32)
    for _ in range(20):
        np.testing.assert_array_equal(a.step(actions)[0], b.step(actions)[0])


def test_attributes_and_methods() -> None:
    venv = ComPushVecEnv("ComPush-v0", num_envs=2, render_mode="rgb_array")
    venv.reset()
    assert venv.get_attr("render_mode") == ["rgb_array", "rgb_array"]
    assert venv.get_attr("time_limit_s", indices=1) == [pytest.approx(245.02)]
    venv.set_attr("agent_bounds", (-0.5, 0.5), indices=0)
    assert venv.get_attr("agent_bounds") == [(-0.5, 0.5), None]
    scenes = venv.env_method("scene", indices=[1])
    assert scenes[0].phase == 0
    frames = venv.env_method("render")
    assert len(frames) == 2 and frames[0].shape == (400, 400, 3)
    tiled = venv.render()  # SB3 tiles the frames
    assert tiled is not None and tiled.shape[2] == 3 and tiled.size == 2 * 400 * 400 * 3
    assert venv.env_is_wrapped(object) == [False, False]  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="shared"):
        venv.set_attr("render_mode", None, indices=0)


def test_set_options_fix_the_com() -> None:
    venv = ComPushVecEnv("ComPush-v0", num_envs=2)
    venv.set_options([{"com": (0.01, 0.0)}, {}])
    venv.reset()
    assert venv.env_method("scene", indices=0)[0].com_true == pytest.approx((0.01, 0.0))


def test_needs_same_step_autoreset() -> None:
    with pytest.raises(ValueError, match="SAME_STEP"):
        ComPushVecEnv(ComPushVectorEnv(2))


def test_vec_check_nan_passes() -> None:
    venv = VecCheckNan(ComPushVecEnv("ComPush-v0", num_envs=4, task=SHORT), raise_exception=True)
    venv.reset()
    rng = np.random.default_rng(0)
    for _ in range(300):
        venv.step(rng.uniform(-1, 1, (4, 1)).astype(np.float32))


def test_ppo_learns_a_few_steps() -> None:
    from stable_baselines3 import PPO

    venv = ComPushVecEnv("ComPush-v0", num_envs=2, task=SHORT)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(128)
    assert model.num_timesteps >= 128


def test_importing_compush_does_not_import_sb3_or_torch() -> None:
    code = (
        "import sys, gymnasium, compush; gymnasium.make_vec('ComPush-v0', num_envs=2).reset(seed=0); "
        "print([m for m in ('stable_baselines3', 'torch') if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
