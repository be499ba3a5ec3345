"""The CoM estimate's covariance and 95 % region: present, consistent, and true on the sim track."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import compush  # noqa: F401  (registers the ids)
from compush._core import REGION_CHI2_95
from compush.bench.agent_specs import load_agent
from compush.bench.suite import run_suite, summarize
from compush.sim.scenario import ENV_IDS, load_scenario


def _episode(env_id: str, seed: int, **overrides: object) -> dict:
    scenario = load_scenario(ENV_IDS[env_id], **overrides)
    agent = load_agent("binary-search", scenario)
    env = gym.make(env_id, scenario=scenario)
    obs, info = env.reset(seed=seed)
    done = False
    while not done:
        action, _ = agent.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
    return info


@pytest.mark.parametrize("seed", [10_000, 10_001, 10_002])
def test_final_info_carries_a_positive_definite_covariance_consistent_with_the_region(seed: int) -> None:
    info = _episode("ComPush-v1", seed)
    cov = info["com_covariance"]
    assert cov.shape == (2, 2) and np.all(np.isfinite(cov))
    assert cov[0, 1] == cov[1, 0]
    assert np.all(np.linalg.eigvalsh(cov) > 0)
    # The flag is the chi-square test of the true CoM against the region (checked here, not
    # recomputed anywhere in the package).
    e = info["com_true"] - info["com_estimate"]
    assert info["com_in_region"] == bool(e @ np.linalg.solve(cov, e) <= REGION_CHI2_95)
    for line in info["lines"]:
        assert line["speed"] > 0
        assert math.isnan(line["offset_sd"]) != line["converged"]


def test_a_stricter_stop_rule_states_a_smaller_uncertainty() -> None:
    # The band of accepted lines is θ_min·I∥/(T·v): halving θ_min must shrink each line's sd.
    loose = _episode("ComPush-v1", 10_000)
    strict = _episode("ComPush-v1", 10_000, task={"theta_min_deg": 1.0})
    assert all(line["converged"] for line in loose["lines"] + strict["lines"])
    loose_sd = [line["offset_sd"] for line in loose["lines"]]
    strict_sd = [line["offset_sd"] for line in strict["lines"]]
    assert all(s < 0.7 * b for s, b in zip(strict_sd, loose_sd, strict=True)), (strict_sd, loose_sd)


def test_an_episode_without_an_estimate_has_no_region() -> None:
    # A rule no push can meet (under 0.01° in 3 s) within a short phase limit: no line is
    # accepted, so nothing is estimated.
    info = _episode("ComPush-v1", 10_000, task={"phase_time_limit": 4.0, "theta_min_deg": 1e-6})
    assert np.all(np.isnan(info["com_covariance"]))
    assert info["com_in_region"] is None
    assert all(math.isnan(line["offset_sd"]) for line in info["lines"])


def test_the_regions_cover_the_true_com_on_the_sim_track() -> None:
    # The binary search's lines land anywhere in the stop rule's band, so its errors are as
    # large as the region allows: a region that understated the band would miss here.
    scenario = load_scenario(ENV_IDS["ComPush-v1"])
    records = run_suite(load_agent("binary-search", scenario), ENV_IDS["ComPush-v1"], episodes=12, seed=10_000)
    summary = summarize(records)
    assert summary.regions == 12
    assert summary.coverage >= 0.9
    # ...and not by being uselessly wide: the median region is within a few times the errors.
    errors = [r.error_mm for r in records]
    assert summary.median_region_major_mm < 4 * float(np.median(errors))
    assert all(r.covered is not None for r in records)
