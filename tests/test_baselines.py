"""The scripted agents: the study's binary search step by step on a scripted fake, and on the real env."""

from __future__ import annotations

import math

import numpy as np
import pytest

from compush.agents import BinarySearchAgent, RandomAgent, RestingBinarySearchAgent, make_agent
from compush.bench.suite import PAPER_POSITIONS_MM, interquartile_mean, run_suite, summarize


class FakePayload:
    """A payload whose rotation sign is known: it turns at ``-gain·(heading − h*)`` rad/s, so a
    heading above the line ``h*`` turns it clockwise (θ < 0) and one below counter-clockwise."""

    def __init__(self, target: float, gain: float = 1.0, dt: float = 0.02) -> None:
        self.target, self.gain, self.dt = target, gain, dt
        self.rotation = 0.0

    def observe(self, phase: float = 0.0) -> np.ndarray:
        obs = np.zeros(8, dtype=np.float32)
        obs[0] = self.rotation
        obs[5] = phase
        return obs

    def step(self, action: np.ndarray) -> None:
        heading = float(action[0]) * math.pi / 2
        self.rotation += -self.gain * (heading - self.target) * self.dt


def run_fake(target: float, steps: int = 20000) -> tuple[BinarySearchAgent, list[float]]:
    agent = BinarySearchAgent(theta_max_deg=10.0)
    fake = FakePayload(target, gain=5.0)
    headings = []
    for _ in range(steps):
        action, _ = agent.predict(fake.observe())
        heading = float(action[0]) * math.pi / 2
        if not headings or heading != headings[-1]:
            headings.append(heading)
        fake.step(action)
    return agent, headings


def test_binary_search_follows_the_bound_sequence_of_the_algorithm() -> None:
    target = 0.3  # rad: between 0 and π/4, then between π/4 ... bisection toward 0.3
    agent, headings = run_fake(target)
    # Tie-break first (bounds ±90° are 180° apart): along −r, the inward normal on a disk.
    assert headings[0] == 0.0
    # Replay the algorithm by hand: heading below the line turns the payload counter-clockwise
    # (θ > 0), so the LOWER bound moves up to the heading; above it, the upper bound comes down.
    lower, upper, heading, expected = -math.pi / 2, math.pi / 2, 0.0, [0.0]
    for _ in range(len(headings) - 1):
        theta_positive = heading < target
        if theta_positive:
            lower = heading
        else:
            upper = heading
        heading = 0.5 * (lower + upper)
        expected.append(heading)
    np.testing.assert_allclose(headings, expected, rtol=0, atol=1e-6)
    assert headings[1] == pytest.approx(math.pi / 4, abs=1e-6), "θ > 0 must raise the lower bound"
    assert headings[2] == pytest.approx(math.pi / 8, abs=1e-6), "θ < 0 must lower the upper bound"
    # Every update logged its sign and the bounds it left.
    signs = [u[0] > 0 for u in agent.updates[0]]
    assert signs[:2] == [True, False]
    assert abs(headings[-1] - target) < 5e-3


def test_sign_rule_mirrors_for_a_line_on_the_other_side() -> None:
    _, headings = run_fake(-0.7)
    assert headings[1] == pytest.approx(-math.pi / 4, abs=1e-6)
    assert headings[2] == pytest.approx(-math.pi / 8, abs=1e-6)  # -π/4 undershoots -0.7: the lower bound rises
    assert abs(headings[-1] + 0.7) < 5e-3


def test_new_phase_resets_the_bounds_and_starts_at_the_tie_break() -> None:
    agent = BinarySearchAgent()
    fake = FakePayload(0.5)
    for _ in range(2000):
        action, _ = agent.predict(fake.observe(phase=0.0))
        fake.step(action)
    assert agent.bounds != (-math.pi / 2, math.pi / 2)
    action, _ = agent.predict(fake.observe(phase=0.5))
    assert float(action[0]) == 0.0
    assert agent.bounds == (-math.pi / 2, math.pi / 2)


def test_batch_predict_equals_single_predicts_and_state_round_trips() -> None:
    fakes = [FakePayload(t) for t in (0.3, -0.2, 0.9)]
    batch_agent, single_agents = BinarySearchAgent(), [BinarySearchAgent() for _ in fakes]
    state = None
    for step in range(3000):
        obs = np.stack([f.observe() for f in fakes])
        actions, state = batch_agent.predict(obs, state=state, episode_start=np.array([step == 0] * 3))
        for i, (f, a) in enumerate(zip(fakes, single_agents, strict=True)):
            single, _ = a.predict(f.observe())
            assert float(single[0]) == float(actions[i, 0])
            f.step(actions[i])
    assert actions.shape == (3, 1) and actions.dtype == np.float32


def test_resting_variant_holds_each_new_heading_before_measuring() -> None:
    agent = RestingBinarySearchAgent(settle_s=0.5, dt_control=0.02)
    fake = FakePayload(0.3, gain=5.0)
    changes = []
    last = None
    for k in range(4000):
        action, _ = agent.predict(fake.observe())
        if last is not None and float(action[0]) != last:
            changes.append(k)
        last = float(action[0])
        fake.step(action)
    gaps = np.diff(changes)
    assert gaps.min() >= 25, f"a heading was replaced within the 0.5 s settle time: {gaps}"


def test_agent_arguments_are_validated() -> None:
    with pytest.raises(ValueError, match="theta_max_deg"):
        BinarySearchAgent(theta_max_deg=float("nan"))
    with pytest.raises(ValueError, match="unknown agent"):
        make_agent("greedy")
    a, _ = RandomAgent(seed=1).predict(np.zeros((4, 8), np.float32))
    b, _ = RandomAgent(seed=1).predict(np.zeros((4, 8), np.float32))
    assert a.shape == (4, 1) and np.array_equal(a, b)


def test_binary_search_with_the_com_at_the_centroid_is_within_one_percent() -> None:
    (record,) = run_suite(BinarySearchAgent(), "paper-sim", positions=[(0.0, 0.0)], seed=0)
    assert record.error_pct < 1.0
    assert record.phases_converged == 2


def test_binary_search_converges_on_all_five_study_positions() -> None:
    positions = [(x / 1e3, y / 1e3) for x, y in PAPER_POSITIONS_MM]
    records = run_suite(BinarySearchAgent(), "paper-sim", positions=positions, seed=0)
    for r in records:
        assert r.phases_converged == r.phases == 2, r
        assert all(math.isfinite(v) for v in (*r.com_estimate_mm, r.error_mm, r.error_pct)), r
        np.testing.assert_allclose(r.com_true_mm, PAPER_POSITIONS_MM[r.position], atol=1e-9)


def test_lab_positions_are_realised_by_placing_the_weight() -> None:
    positions = [(x / 1e3, y / 1e3) for x, y in PAPER_POSITIONS_MM[1:3]]
    records = run_suite(BinarySearchAgent(), "paper-lab", positions=positions, seed=0)
    for r in records:
        np.testing.assert_allclose(r.com_true_mm, PAPER_POSITIONS_MM[r.position + 1], atol=1e-9)


def test_summary_statistics() -> None:
    assert interquartile_mean([1, 2, 3, 4]) == pytest.approx(2.5)
    assert interquartile_mean([0, 0, 0, 0, 100, 100, 100, 100]) == pytest.approx(50.0)
    assert interquartile_mean([5.0, 1.0, 100.0, 2.0, 3.0, 4.0, 6.0, 7.0]) == pytest.approx(4.5)
    records = run_suite(BinarySearchAgent(), "fast-push", positions=[(0.0, 0.0), (0.01, 0.0)], seed=0)
    s = summarize(records)
    assert s.episodes == 2
    assert s.mean_error_pct_ci[0] <= s.mean_error_pct <= s.mean_error_pct_ci[1]
    assert s.success_rate == 1.0
