"""The opt-in ``fast`` friction tier from Python: ``gym.make(id, floor={"tier": "fast"})`` runs
the registered id's task on cubature's friction model with the cheaper solve, seeded episodes
repeat bit for bit, it tracks the registered id's trajectory, and a misspelt tier is refused by
name. The ``reweighted`` tier (fixed supports reweighted at reset) likewise repeats a seed,
stays near the registered id's trajectory and runs the lab's floor map and unseen payloads."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import compush  # noqa: F401  (registers the ids)
from compush import ConfigError

ROOT = Path(__file__).resolve().parents[1]


def rollout(**overrides: object) -> np.ndarray:
    """Observations of a seeded ComPush-v1 episode under fixed held actions (resets included)."""
    env = gym.make("ComPush-v1", **overrides)
    obs, _ = env.reset(seed=3)
    out = [obs]
    actions = np.repeat(np.array([0.8, -0.5, 0.3, -0.9], dtype=np.float32), 60)
    for a in actions:
        obs, _, terminated, truncated, _ = env.step(np.array([a], dtype=np.float32))
        out.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
    return np.array(out)


def test_gym_make_takes_the_fast_tier_and_repeats_a_seed_bit_for_bit() -> None:
    env = gym.make("ComPush-v1", floor={"tier": "fast"})
    assert env.unwrapped.scenario["floor"]["tier"] == "fast"
    first, second = rollout(floor={"tier": "fast"}), rollout(floor={"tier": "fast"})
    assert np.array_equal(first, second)


def test_the_fast_tier_follows_the_registered_ids_trajectory() -> None:
    fast, cubature = rollout(floor={"tier": "fast"}), rollout()
    assert not np.array_equal(fast, cubature), "the override did not reach the core"
    np.testing.assert_allclose(fast, cubature, rtol=0, atol=1e-5)


def test_a_misspelt_tier_is_refused_by_name() -> None:
    with pytest.raises(ConfigError, match=r"floor\.tier.*fast"):
        gym.make("ComPush-v1", floor={"tier": "fastest"})


def test_gym_make_takes_the_reweighted_tier_which_repeats_a_seed_and_tracks_the_registered_id() -> None:
    # The reweighted tier fixes its supports per shape and reweights them at reset: a different
    # rule of the same friction model, so the trajectory stays near the registered id's (a
    # few milliradians over these pushes), not within the fast tier's micro-units.
    env = gym.make("ComPush-v1", floor={"tier": "reweighted"})
    assert env.unwrapped.scenario["floor"]["tier"] == "reweighted"
    first, second = rollout(floor={"tier": "reweighted"}), rollout(floor={"tier": "reweighted"})
    assert np.array_equal(first, second)
    cubature, fast = rollout(), rollout(floor={"tier": "fast"})
    assert not np.array_equal(first, fast), "the reweighted tier reproduced the fast tier"
    np.testing.assert_allclose(first, cubature, rtol=0, atol=1e-2)


@pytest.mark.parametrize("env_id", ["ComPushLab-v1", "ComPushLabUnseenTest-v2"])
def test_the_reweighted_tier_runs_the_lab_and_its_unseen_payloads(env_id: str) -> None:
    env = gym.make(env_id, floor={"tier": "reweighted"})
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=11)
        seen = [obs]
        for _ in range(200):
            obs, reward, terminated, truncated, _ = env.step(np.array([0.4], dtype=np.float32))
            assert np.isfinite(reward) and np.all(np.isfinite(obs))
            seen.append(obs)
            if terminated or truncated:
                break
        runs.append(np.array(seen))
    assert np.array_equal(runs[0], runs[1])


def test_tier_swap_scores_both_tiers_on_one_suite_and_judges_the_difference(tmp_path: Path) -> None:
    """baselines/tier_swap.py: both eval files on the same suite, a table row per id and agent,
    and an exit status that says whether every difference is within the bound."""
    spec = importlib.util.spec_from_file_location("tier_swap", ROOT / "baselines" / "tier_swap.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    argv = [
        "--tier",
        "reweighted",
        "--ids",
        "ComPush-v2",
        "--agents",
        "secant",
        "--episodes",
        "2",
        "--out",
        str(tmp_path),
    ]
    assert module.run(argv) == 0
    own = json.loads((tmp_path / "ComPush-v2__secant__registered.json").read_text())
    swapped = json.loads((tmp_path / "ComPush-v2__secant__reweighted.json").read_text())
    assert own["seed"] == swapped["seed"] == 10_000 and own["episodes"] == swapped["episodes"] == 2
    assert own["env_kwargs"] in ({}, None) and swapped["env_kwargs"] == {"floor": {"tier": "reweighted"}}
    table = (tmp_path / "tier-swap.md").read_text()
    assert "| ComPush-v2 | secant |" in table and "python baselines/tier_swap.py --tier reweighted" in table
    # A bound no difference can meet fails the run.
    assert module.run([*argv, "--bound", "-1"]) == 1
