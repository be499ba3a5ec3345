"""Ray: RLlib PPO (new API stack) on ComPush's native vector env with a remote env runner, the
trained policy scored by the evaluator, and `compush sweep --backend ray` giving the local
backend's table bit for bit. Needs `compush[ray]`; skipped without Ray (the main dev venv)."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

ray = pytest.importorskip("ray")

from compush.bench.suite import run_suite, summarize  # noqa: E402
from compush.bench.sweep import resolve_sweep_scenario  # noqa: E402
from compush.cli.commands import main  # noqa: E402

pytestmark = [pytest.mark.ray, pytest.mark.slow]

#: Short phases (5 s), so that an untrained policy's episode is 500 steps.
SHORT = '{"preset": "paper-sim", "task": {"phase_time_limit": 5}}'


@pytest.fixture(scope="module")
def cluster() -> Iterator[None]:
    # A real local cluster (Ray has no local mode any more): 2 CPUs, one per remote worker.
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def trained(cluster: None, tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Any, Path]]:
    from compush.integrations.rllib import train_ppo

    checkpoint = tmp_path_factory.mktemp("rllib") / "ppo"
    algo = train_ppo(
        "ComPush-v0",
        iterations=2,
        num_env_runners=1,
        num_envs_per_env_runner=4,
        seed=0,
        train_batch_size=256,
        minibatch_size=64,
        num_epochs=1,
        # Episodes of 2 s (100 steps) so several end, and autoreset, within the 512 sampled steps.
        env_config={"time_limit_s": 2.0},
        checkpoint_dir=checkpoint,
    )
    yield algo, checkpoint
    algo.stop()


def test_ppo_trains_on_the_native_vector_env_in_a_remote_env_runner(trained: tuple[Any, Path]) -> None:
    algo, checkpoint = trained
    # The remote runner made its env with gymnasium.make_vec through our vector_entry_point.
    envs = algo.env_runner_group.foreach_env_runner(
        lambda runner: (
            type(runner.env.unwrapped).__name__,
            runner.env.unwrapped.num_envs,
            runner.env.unwrapped.autoreset_mode.name,
        ),
        local_env_runner=False,
    )
    assert envs == [("ComPushVectorEnv", 4, "NEXT_STEP")]
    result = algo.last_result
    assert result["num_env_steps_sampled_lifetime"] >= 512
    runners = result["env_runners"]
    assert runners["num_episodes_lifetime"] >= 4, "episodes ended and were autoreset during sampling"
    assert math.isfinite(runners["episode_return_mean"])
    assert (checkpoint / "learner_group").is_dir()


def test_the_trained_policy_is_scored_like_every_agent(trained: tuple[Any, Path]) -> None:
    from compush.integrations.rllib import RLlibAgent

    algo, checkpoint = trained
    live, loaded = RLlibAgent(algo), RLlibAgent(checkpoint)
    obs = np.random.default_rng(0).uniform(-1, 1, size=(5, 8)).astype(np.float32)
    a, _ = live.predict(obs)
    assert a.shape == (5, 1) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
    assert np.array_equal(a, loaded.predict(obs)[0]), "the checkpoint holds the trained module"
    assert live.predict(obs[0])[0].shape == (1,)
    records = run_suite(loaded, resolve_sweep_scenario(SHORT), episodes=2, seed=0)
    s = summarize(records)
    for v in (s.mean_error_pct, s.iqm_error_pct, s.mean_time_s, s.mean_return):
        assert math.isfinite(v)
    again = run_suite(live, resolve_sweep_scenario(SHORT), episodes=2, seed=0)
    # Compared as JSON rows: phases this short do not converge, so the estimate and error are
    # NaN, and NaN != NaN would fail a direct comparison of equal records.
    assert [r.as_dict() for r in records] == [r.as_dict() for r in again], "deterministic, same as live"


def test_the_ray_sweep_table_equals_the_local_one_bit_for_bit(
    trained: tuple[Any, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, checkpoint = trained
    argv = [
        "sweep",
        "--agents",
        "binary-search",
        "random",
        f"rllib:{checkpoint}",
        "--scenarios",
        "ComPush-v0",
        SHORT,
        "--seeds",
        "2",
        "--episodes",
        "2",
        "--no-plot",
    ]
    # The cluster is already up: the sweep uses it (and leaves it running).
    assert main([*argv, "--backend", "ray", "--out", str(tmp_path / "ray")]) == 0
    assert ray.is_initialized()
    assert main([*argv, "--backend", "local", "--workers", "2", "--out", str(tmp_path / "local")]) == 0
    assert "[12/12" in capsys.readouterr().err
    for name in ("sweep.csv", "sweep.json", "leaderboard.md"):
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "local" / name).read_bytes(), name


def test_ppo_trains_on_the_lab_env_too(cluster: None) -> None:
    """The documented path covers ComPushLab-v0 (noise, occlusion, slip): one short iteration."""
    from compush.integrations.rllib import train_ppo

    algo = train_ppo(
        "ComPushLab-v0",
        iterations=1,
        num_env_runners=1,
        num_envs_per_env_runner=2,
        seed=1,
        train_batch_size=128,
        minibatch_size=64,
        num_epochs=1,
        env_config={"time_limit_s": 1.0},
    )
    try:
        runners = algo.last_result["env_runners"]
        assert runners["num_episodes_lifetime"] >= 2
        assert math.isfinite(runners["episode_return_mean"])
    finally:
        algo.stop()
