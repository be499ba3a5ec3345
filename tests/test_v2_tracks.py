"""The v2 ids: registered beside the v1 ids (which stay as they were), the v2 stop rule, the
lab-unseen track's split, and the ablation's true-line reference."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import compush
from compush import _core
from compush.agents import BinarySearchAgent
from compush.bench import ablation, tracks
from compush.bench.suite import run_suite
from compush.sim.family import payload_draws
from compush.sim.scenario import load_scenario

V2_IDS = [env_id for env_id in compush.ENV_IDS if env_id.endswith("-v2")]
SCORED_V2 = ("ComPush-v2", "ComPushLab-v2", "ComPushUnseenTest-v2", "ComPushLabUnseenTest-v2")


def test_every_v2_id_is_registered_and_decides_every_0_02_s() -> None:
    assert set(SCORED_V2) | {"ComPushUnseen-v2", "ComPushLabUnseen-v2"} == set(V2_IDS)
    for env_id in V2_IDS:
        scenario = load_scenario(compush.ENV_IDS[env_id])
        assert scenario["timing"]["dt_control"] == 0.02, env_id
        assert scenario["task"]["stop_rule"] == "spread", env_id
        assert env_id in gym.registry


def test_the_v1_ids_keep_the_v1_rule() -> None:
    for env_id in ("ComPush-v1", "ComPushLab-v1", "ComPushUnseenTest-v1"):
        assert load_scenario(compush.ENV_IDS[env_id])["task"]["stop_rule"] == "hold", env_id


@pytest.mark.parametrize("env_id", SCORED_V2)
def test_the_v2_ids_pass_gymnasiums_checker(env_id: str) -> None:
    check_env(gym.make(env_id).unwrapped, skip_render_check=True)


def test_the_lab_v2_floor_has_no_fitted_map() -> None:
    # v1's lab error came from a floor map fitted to the study's error; v2's floor varies per
    # episode by the spread read off the real pushes (half-IQR ~13 % -> log-sd 0.13/0.674).
    lab = load_scenario("paper-lab-v2")
    assert lab["floor"]["mu_map"] is None
    assert lab["floor"]["mu_jitter"] == pytest.approx(0.13 / 0.6745, abs=0.005)


def test_lab_unseen_runs_the_unseen_payloads_under_the_lab_robot() -> None:
    train = load_scenario(compush.ENV_IDS["ComPushLabUnseen-v2"])
    test = load_scenario(compush.ENV_IDS["ComPushLabUnseenTest-v2"])
    lab = load_scenario("paper-lab-v2")
    for scenario, split in ((train, "train"), (test, "test")):
        assert scenario["task"]["payload_family"] == {"name": "unseen-v1", "split": split}
        for section in ("sensing", "slip", "attitude", "pusher", "timing"):
            assert scenario[section] == lab[section], section
    draws = payload_draws(_core.Model(json.dumps(test)))
    noise_free = payload_draws(_core.Model(json.dumps(load_scenario(compush.ENV_IDS["ComPushUnseenTest-v1"]))))
    # The same held-out payloads as the noise-free unseen track.
    assert draws.n == noise_free.n == 64
    assert tracks.track_episodes("ComPushLabUnseenTest-v2") == 64


def test_same_seed_same_trajectory_on_the_lab_v2_ids() -> None:
    for env_id in ("ComPushLab-v2", "ComPushLabUnseenTest-v2"):
        runs = []
        for _ in range(2):
            env = gym.make(env_id)
            obs, _ = env.reset(seed=3)
            trace = [obs]
            for k in range(400):
                obs, *_ = env.step(np.array([0.3 * math.sin(0.05 * k)], dtype=np.float32))
                trace.append(obs)
            runs.append(np.array(trace))
        assert np.array_equal(runs[0], runs[1]), env_id


@pytest.mark.parametrize("track", ["ComPushLab-v2", "ComPushLabUnseenTest-v2"])
def test_the_binary_search_scores_on_lab_v2_as_under_the_v1_rule(track: str) -> None:
    # The scripted agents hold their headings; the v2 rule judges them as the v1 rule did: the
    # same lines up to the measured rotation's noise. The search bisects in ever smaller steps
    # there, which the v2 rule, taking the tolerance about the window's middle, may accept a
    # little earlier, and it records the middle of the span instead of the last command.
    v2 = load_scenario(compush.ENV_IDS[track])
    v1_rule = load_scenario(compush.ENV_IDS[track], task={"stop_rule": "hold"})
    a = run_suite(BinarySearchAgent(), v2, episodes=12, seed=10_000)
    b = run_suite(BinarySearchAgent(), v1_rule, episodes=12, seed=10_000)
    # Never fewer phases ended (a phase the v1 rule let run out may end under v2).
    assert all(x.phases_converged >= y.phases_converged for x, y in zip(a, b, strict=True))
    both = np.array([[x.error_mm, y.error_mm] for x, y in zip(a, b, strict=True) if y.phases_converged == 2])
    assert len(both) >= 8 and not np.isnan(both).any()
    assert abs(both[:, 0].mean() - both[:, 1].mean()) < 0.3
    for x, y in zip(a, b, strict=True):
        assert x.time_s <= y.time_s + 1e-9  # never later: the v2 rule accepts what v1 accepts


def test_the_true_line_reference_pushes_through_the_hidden_com() -> None:
    # On the ideal simulation the line through the CoM does not turn the payload: the reference
    # ends each phase at the stop rule's floor with no error, which is what the ablation says a
    # perfect choice of heading reaches.
    records = ablation.score("true-line", "ComPush-v2", {}, episodes=3, seed=10_000)
    for r in records:
        assert r.phases_converged == 2
        assert r.error_mm < 0.05
        assert max(r.phase_times_s) < 3.2


def test_the_ablation_variants_turn_off_what_the_preset_has() -> None:
    sim = [label for label, _ in ablation.variants("ComPush-v2")]
    lab = [label for label, _ in ablation.variants("ComPushLab-v2")]
    assert sim == ["as registered"]  # the ideal simulation has none of the lab's imperfections
    assert lab[0] == "as registered" and lab[-1] == "ideal robot and sensing"
    assert len(lab) == 2 + len(ablation.IMPERFECTIONS)
