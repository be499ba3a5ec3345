"""The rate-feedback agent: a heading step of gain·ω·dt per decision from the observation, and the phases it ends."""

from __future__ import annotations

import numpy as np
import pytest

from compush import _core
from compush.agents.rate_feedback import RateFeedbackAgent
from compush.agents.registry import make_agent
from compush.bench.suite import run_suite
from compush.sim.scenario import ENV_IDS

RATE = _core.OBS_NAMES.index("rotation_rate")
HEADING = _core.OBS_NAMES.index("heading")
VALID = _core.OBS_NAMES.index("valid")


def _obs(rate: float, heading: float, valid: float = 1.0) -> np.ndarray:
    obs = np.zeros(len(_core.OBS_NAMES), dtype=np.float32)
    obs[[RATE, HEADING, VALID]] = rate, heading, valid
    return obs


def test_each_decision_moves_the_heading_by_gain_times_the_rate_times_the_period() -> None:
    agent = RateFeedbackAgent(gain=1.5, dt_control=0.02, max_step_deg=2.0)
    action, state = agent.predict(_obs(0.3, 0.1))
    assert state is None and action.shape == (1,) and action.dtype == np.float32
    assert action[0] * _core.HEADING_LIMIT == pytest.approx(np.float32(0.1) + 1.5 * np.float32(0.3) * 0.02, rel=1e-6)
    # A large rate is capped at the largest step, either way.
    up, _ = agent.predict(_obs(50.0, 0.0))
    down, _ = agent.predict(_obs(-50.0, 0.0))
    assert up[0] * _core.HEADING_LIMIT == pytest.approx(np.radians(2.0), rel=1e-6)
    assert down[0] == pytest.approx(-up[0])
    # An occluded sample moves nothing; the heading stays inside the env's ±90°.
    held, _ = agent.predict(_obs(0.3, 0.1, valid=0.0))
    assert held[0] * _core.HEADING_LIMIT == pytest.approx(0.1, rel=1e-6)
    edge, _ = agent.predict(_obs(1.0, _core.HEADING_LIMIT))
    assert edge[0] == 1.0


def test_a_batch_acts_row_by_row_like_single_observations() -> None:
    agent = RateFeedbackAgent()
    rows = np.stack([_obs(0.2, -0.4), _obs(-0.1, 0.3, valid=0.0), _obs(3.0, 1.5)])
    batch, _ = agent.predict(rows)
    assert batch.shape == (3, 1)
    singles = np.array([agent.predict(r)[0] for r in rows])
    np.testing.assert_array_equal(batch, singles)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"gain": float("nan")}, "gain"), ({"dt_control": 0.0}, "dt_control"), ({"max_step_deg": -1.0}, "max_step_deg")],
)
def test_bad_settings_are_refused_by_name(kwargs: dict[str, float], name: str) -> None:
    with pytest.raises(ValueError, match=name):
        RateFeedbackAgent(**kwargs)


@pytest.mark.parametrize("env_id", ["ComPush-v2", "ComPushLab-v2"])
def test_it_ends_every_phase_and_finds_the_com_on_the_v2_tracks(env_id: str) -> None:
    """A memoryless policy linear in two observation entries ends the phases under the lab's
    noise, slip and attitude loop (training seeds, not the board's)."""
    records = run_suite(make_agent("rate-feedback"), dict(ENV_IDS[env_id]), episodes=3, seed=0)
    for r in records:
        assert r.error_pct is not None and r.error_pct < 5.0, r
