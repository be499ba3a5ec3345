"""The secant searcher: exact and near the stop rule's time floor on the ideal track, faster than
the binary search at a comparable error on the lab track, and the same per row in a batch as alone."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import compush  # noqa: F401  (registers the ids)
from compush.agents.scripted import BinarySearchAgent
from compush.agents.secant import SecantSearchAgent


def episode(env_id: str, agent: Any, seed: int) -> dict[str, Any]:
    env = gym.make(env_id)
    obs, _ = env.reset(seed=seed)
    while True:
        action, _ = agent.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            env.close()
            return dict(info)


def test_on_the_ideal_track_it_finds_the_com_exactly_near_the_time_floor() -> None:
    # Two phases, each at least a t_check = 3 s hold: ~6.1 s is the floor of any agent. The
    # binary search needs ~28 s and errs by ~4 % of D here.
    for seed in range(4):
        info = episode("ComPush-v1", SecantSearchAgent(), seed)
        assert info["is_success"] and all(line["converged"] for line in info["lines"])
        assert info["error_pct"] < 0.01, (seed, info["error_pct"])
        assert info["elapsed_s"] < 7.5, (seed, info["elapsed_s"])


def test_on_the_lab_track_it_is_faster_than_the_binary_search_at_a_comparable_error() -> None:
    # Not better yet: on 20 seeds its mean error is ~1.3x the binary search's (README). This
    # guards that it stays within reach of it while taking less time.
    seeds = range(6)
    secant = [episode("ComPushLab-v1", SecantSearchAgent(), s) for s in seeds]
    binary = [episode("ComPushLab-v1", BinarySearchAgent(), s) for s in seeds]
    err_s = np.nanmean([i["error_pct"] for i in secant])
    err_b = np.nanmean([i["error_pct"] for i in binary])
    time_s = np.mean([i["elapsed_s"] for i in secant])
    time_b = np.mean([i["elapsed_s"] for i in binary])
    assert err_s <= 1.25 * err_b, (err_s, err_b)
    assert time_s < time_b, (time_s, time_b)


def test_a_batch_acts_row_by_row_as_single_agents_do() -> None:
    envs = [gym.make("ComPushLab-v1") for _ in range(3)]
    obs = np.stack([e.reset(seed=s)[0] for s, e in enumerate(envs)])
    batch = SecantSearchAgent()
    singles = [SecantSearchAgent() for _ in envs]
    state = None
    for _ in range(200):
        actions, state = batch.predict(obs, state)
        for i, single in enumerate(singles):
            alone, _ = single.predict(obs[i])
            assert np.array_equal(alone, actions[i])
        obs = np.stack([env.step(actions[i])[0] for i, env in enumerate(envs)])


@pytest.mark.parametrize("kwargs", [{"dt_control": 0.0}, {"settle_s": -1.0}, {"hold_band": 1.0}, {"z": float("nan")}])
def test_bad_parameters_are_value_errors(kwargs: dict[str, float]) -> None:
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        SecantSearchAgent(**kwargs)
