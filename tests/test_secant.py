"""The secant searcher: exact and within 10 % of the stop rule's time floor on the ideal tracks,
robust to what the lab adds (noise, slip, the attitude lag, payloads that stick), and the same
per row in a batch as alone."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import compush  # noqa: F401  (registers the ids)
from compush._core import OBS_NAMES
from compush.agents import BinarySearchAgent, make_agent
from compush.agents.secant import SecantSearchAgent, _t_critical

#: The stop rule's floor on the v1 presets: one window (151 samples at 0.02 s) per phase.
WINDOW_S = 3.02


def episode(env_id: str, agent: Any, seed: int, headings: list[float] | None = None) -> dict[str, Any]:
    env = gym.make(env_id)
    obs, _ = env.reset(seed=seed)
    while True:
        action, _ = agent.predict(obs)
        if headings is not None:
            headings.append(math.degrees(float(action[0]) * math.pi / 2))
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            env.close()
            return dict(info)


def toy(rate_deg: Callable[[float, float], float], steps: int, agent: SecantSearchAgent | None = None) -> np.ndarray:
    """Headings [deg] the agent sets against a payload whose rate [deg/s] is
    ``rate_deg(heading, time)``, sensed exactly; one phase."""
    agent = agent or SecantSearchAgent()
    obs = np.zeros(len(OBS_NAMES))
    obs[OBS_NAMES.index("valid")] = 1.0
    rotation = OBS_NAMES.index("rotation_since_phase_start")
    yaw, headings, state = 0.0, [], None
    for k in range(steps):
        action, state = agent.predict(obs, state)
        heading = math.degrees(float(action[0]) * math.pi / 2)
        headings.append(heading)
        yaw += math.radians(rate_deg(heading, (k + 1) * 0.02)) * 0.02
        obs = obs.copy()
        obs[rotation] = yaw
    return np.array(headings)


def test_on_the_ideal_track_it_finds_the_com_exactly_within_ten_per_cent_of_the_time_floor() -> None:
    # Two phases, each at least one t_check window: ~6.06 s is the floor of any agent, 6.67 s
    # 10 % over it. The binary search needs ~28 s and errs by ~4 % of D here.
    for seed in range(4):
        info = episode("ComPush-v1", SecantSearchAgent(), seed)
        assert info["is_success"] and all(line["converged"] for line in info["lines"])
        assert info["error_pct"] < 0.01, (seed, info["error_pct"])
        assert info["elapsed_s"] < 6.67, (seed, info["elapsed_s"])


def test_on_the_fast_push_track_it_stays_exact_and_fast() -> None:
    for seed in range(4):
        info = episode("ComPush-v0", SecantSearchAgent(), seed)
        assert info["error_pct"] < 0.01, (seed, info["error_pct"])
        assert info["elapsed_s"] < 7.1, (seed, info["elapsed_s"])


def test_from_rest_it_steps_by_the_rate_carried_forward_not_in_fixed_steps() -> None:
    # ComPush-v1, seed 10000: the payload accelerates for most of a second, so the rates at 0, 2,
    # 4, 6° grew with the speed (0.24 → 0.85 °/s) instead of falling towards the zero at 14.4°,
    # and the agent marched in fixed 2° steps and overshot to 23°: it held from 0.56 s on.
    headings: list[float] = []
    info = episode("ComPush-v1", SecantSearchAgent(), 10000, headings)
    line = math.degrees(info["lines"][0]["heading"])
    phase = headings[: round(info["lines"][0]["duration"] / 0.02)]
    near = [k for k, h in enumerate(phase) if abs(h - line) <= 0.5]
    assert near and near[0] * 0.02 <= 0.3, near[:1]
    before = phase[: near[0]]
    assert len(set(before)) <= 3, sorted(set(before))
    assert max(before) < line + 0.5 * abs(line), before  # no overshoot past the line


def test_a_rate_growing_with_the_speed_still_gives_the_slope() -> None:
    # A payload getting up to speed (time constant 0.25 s) whose rate crosses zero at 14°: the
    # heading is within 0.25° of it in under 0.3 s, after a first step of 10° (not 2° steps).
    headings = toy(lambda h, t: (1 - math.exp(-t / 0.25)) * 0.14 * (14.0 - h), 40)
    steps = np.flatnonzero(np.diff(headings))
    assert abs(headings[steps[0] + 1] - headings[steps[0]]) >= 5.0
    assert np.flatnonzero(np.abs(headings - 14.0) < 0.25)[0] * 0.02 < 0.3
    assert abs(headings[-1] - 14.0) < 0.01


def test_a_payload_stuck_over_a_band_of_headings_is_pushed_in_the_bands_middle() -> None:
    # At rest for headings in [-25°, 15°] (the pusher cannot slide it), pivoting at 4 °/s beyond:
    # the study's search, and this agent before, held the first heading, 0°; the band's middle,
    # -5°, is where a symmetric payload's line lies.
    headings = toy(lambda h, t: 0.0 if -25 <= h <= 15 else math.copysign(4.0, -h), 1000)
    assert abs(headings[-1] - (-5.0)) <= 1.0, headings[-1]
    assert np.ptp(headings[-150:]) <= 0.5  # held long enough for the stop rule's window


def test_on_the_lab_track_it_no_longer_freezes_while_the_payload_turns() -> None:
    # ComPushLab-v1, seed 10026: secants between headings a hair apart, whose rates differed by
    # the attitude lag's drift and the noise, made the slope huge and the steps vanish: the
    # heading froze while the payload turned at several °/s, and phase 1 ran out its 120 s.
    info = episode("ComPushLab-v1", SecantSearchAgent(), 10026)
    assert all(line["converged"] for line in info["lines"]), [line["duration"] for line in info["lines"]]
    assert info["error_pct"] < 10


def test_on_the_lab_track_it_is_faster_than_the_binary_search() -> None:
    # On these seeds the payload slides freely everywhere: both searches are held to the floor
    # map's centre-of-friction offset (~4 mm a line, whichever agent), and the secant takes
    # about half the time.
    seeds = range(6)
    secant = [episode("ComPushLab-v1", SecantSearchAgent(), s) for s in seeds]
    binary = [episode("ComPushLab-v1", BinarySearchAgent(), s) for s in seeds]
    assert all(i["error_pct"] < 10 for i in secant), [i["error_pct"] for i in secant]
    time_s = np.mean([i["elapsed_s"] for i in secant])
    time_b = np.mean([i["elapsed_s"] for i in binary])
    assert time_s < 0.75 * time_b, (time_s, time_b)


def test_on_the_lab_track_payloads_that_stick_are_pushed_in_the_middle_of_their_band() -> None:
    # ComPushLab-v1 seeds whose payload the pusher cannot slide at its first attachment: every
    # heading over a wide band leaves it at rest, and the stop rule accepts whatever heading is
    # held first. The binary search holds 0° (10 % of D on these seeds); the band's middle is
    # nearer the line.
    seeds = (10005, 10006, 10007, 10012, 10017, 10024)
    err_s = np.mean([episode("ComPushLab-v1", SecantSearchAgent(), s)["error_pct"] for s in seeds])
    err_b = np.mean([episode("ComPushLab-v1", BinarySearchAgent(), s)["error_pct"] for s in seeds])
    assert err_s < 0.5 * err_b, (err_s, err_b)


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


def test_the_significance_threshold_is_students_t() -> None:
    # Two-sided 99.73 % quantiles (z = 3, scipy.stats.t): exact for 1 and 2 degrees of freedom,
    # within 8 % above, tending to z.
    for dof, t in ((1, 235.80), (2, 19.207), (3, 9.219), (5, 5.507), (10, 3.957), (30, 3.270)):
        assert _t_critical(3.0, dof) == pytest.approx(t, rel=0.08), dof
    assert _t_critical(3.0, 1e6) == pytest.approx(3.0, rel=1e-4)
    assert _t_critical(3.0, 0) == math.inf


def test_the_stop_rules_public_values_reach_the_agent() -> None:
    agent = make_agent("secant", dt_control=0.02, theta_min_deg=6.0, t_check=2.0)
    assert isinstance(agent, SecantSearchAgent)
    assert agent.accept_rate == pytest.approx(math.radians(3.0) * 0.02)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"dt_control": 0.0},
        {"settle_s": -1.0},
        {"hold_band": 1.0},
        {"z": float("nan")},
        {"min_samples": 3},
        {"slope_trust": 1.0},
        {"t_check": 0.0},
    ],
)
def test_bad_parameters_are_value_errors(kwargs: dict[str, float]) -> None:
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        SecantSearchAgent(**kwargs)  # type: ignore[arg-type]
