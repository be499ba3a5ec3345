"""`compush.bench.episode.run_episode`: the episode `compush render` draws is the suite's episode."""

from __future__ import annotations

import math

import numpy as np
import pytest

from compush.bench.agent_specs import load_agent
from compush.bench.episode import payload_outline, reset_for_com, run_episode
from compush.bench.suite import run_suite
from compush.sim.scenario import load_scenario

COM = (0.02268, -0.01512)


@pytest.mark.parametrize(("preset", "agent"), [("paper-sim", "binary-search"), ("paper-lab", "binary-search")])
def test_an_episode_is_the_suites_episode_for_the_same_seed_and_com(preset: str, agent: str) -> None:
    scenario = load_scenario(preset)
    trace = run_episode(load_agent(agent, scenario, 4), scenario, com=COM, seed=4)
    (record,) = run_suite(load_agent(agent, scenario, 4), scenario, positions=[COM], episodes=1, seed=4)
    info = trace.info
    # The true CoM is the one asked for, point mass or not (paper-lab places its weight).
    np.testing.assert_allclose(info["com_true"], COM, atol=1e-12)
    assert info["error_mm"] == record.error_mm and info["elapsed_s"] == record.time_s
    assert [line["duration"] for line in info["lines"]] == record.phase_times_s


def test_frames_bounds_and_rate() -> None:
    scenario = load_scenario({"preset": "paper-sim", "timing": {"dt_control": 0.1}})
    agent = load_agent("binary-search", scenario, 0)
    trace = run_episode(agent, scenario, com=(0.01, 0.005), seed=0, frame_step=3)
    assert trace.fps == pytest.approx(10.0)
    assert len(trace.frames) == trace.steps // 3 + 1
    assert trace.frames[-1].shape == (400, 400, 3) and trace.frames[-1].dtype == np.uint8
    # One list of heading bounds per phase, each narrowing as the search goes on.
    assert len(trace.bounds) == len(trace.info["lines"])
    for phase in trace.bounds:
        widths = [hi - lo for lo, hi in phase]
        assert widths and widths == sorted(widths, reverse=True)
    only_last = run_episode(load_agent("binary-search", scenario, 0), scenario, com=(0.01, 0.005), seed=0)
    assert len(only_last.frames) == 1 and np.array_equal(only_last.frames[0], trace.frames[-1])


def test_reset_for_com_sets_the_body_com_or_places_the_weight() -> None:
    plain = load_scenario("paper-sim")
    spec, options = reset_for_com(plain, (0.01, 0.02))
    assert options == {"com": (0.01, 0.02)} and spec == plain
    assert reset_for_com(plain, None) == (plain, None)
    lab = load_scenario("paper-lab")
    spec, options = reset_for_com(lab, (0.01, 0.02))
    assert options is None and spec["task"]["com_sampling"] is None
    p = spec["payload"]
    total = p["mass"] + sum(m["mass"] for m in p["point_masses"])
    composite = p["mass"] * np.asarray(p["com"]) + sum(m["mass"] * np.asarray(m["position"]) for m in p["point_masses"])
    np.testing.assert_allclose(composite / total, (0.01, 0.02), atol=1e-15)


def test_payload_outline_is_the_cores_for_any_shape() -> None:
    disk, d = payload_outline(load_scenario("paper-sim"))
    assert d == pytest.approx(0.172) and np.allclose(
        np.linalg.norm(disk, axis=1), 0.086, rtol=1e-4
    )  # an area-true 256-gon
    rect, d = payload_outline(
        load_scenario({"preset": "paper-sim", "payload": {"shape": {"kind": "rectangle", "width": 0.2, "height": 0.1}}})
    )
    assert sorted(map(tuple, np.round(rect, 12).tolist())) == [(-0.1, -0.05), (-0.1, 0.05), (0.1, -0.05), (0.1, 0.05)]
    assert d == pytest.approx(math.hypot(0.2, 0.1))
