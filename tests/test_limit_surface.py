"""The Python limit surface and point pusher: shapes kept, loads and twists inverse to each other,
bad input named, and the environments run on feet."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import compush
from compush import ConfigError, LimitSurface, PointPusher

#: Zhou et al.'s triangle (legs 150 mm, vertices from the CoM = centroid) on three feet.
TRIANGLE = {"kind": "polygon", "vertices": [[-0.05, -0.05], [-0.05, 0.10], [0.10, -0.05]]}
FEET = [[-0.04, -0.04], [0.04, -0.02], [-0.04, 0.08]]


def on_feet(tier: str, feet: list[list[float]] = FEET) -> dict[str, object]:
    return {
        "payload": {"shape": TRIANGLE, "mass": 1.518},
        "floor": {"mu": 0.3, "tier": tier, "support": {"kind": "points", "points": feet}},
    }


@pytest.mark.parametrize("tier", ["grid", "cubature", "ellipsoid", "decoupled"])
def test_shapes_are_kept_and_pure_translation_needs_mu_w(tier: str) -> None:
    surface = LimitSurface(on_feet(tier))
    assert surface.max_force == pytest.approx(0.3 * 1.518 * 9.81, rel=1e-12)
    assert surface.wrench([0.01, 0.0, 0.0]).shape == (3,)
    assert surface.wrench(np.zeros((2, 4, 3))).shape == (2, 4, 3)
    np.testing.assert_allclose(surface.wrench([0.0, -0.02, 0.0]), [0.0, -surface.max_force, 0.0], atol=1e-9)
    motion = surface.twist(np.ones((5, 3)))
    assert motion.twist.shape == (5, 3) and motion.load_factor.shape == (5,)
    assert motion.sticks.dtype == np.bool_ and motion.pivots.dtype == np.bool_
    assert surface.dissipation([0.0, 0.0, 1.0]) == pytest.approx(surface.max_moment, rel=1e-12)


@pytest.mark.parametrize("tier", ["grid", "cubature", "ellipsoid"])
def test_wrench_of_twist_is_the_load_scaled_onto_the_surface(tier: str) -> None:
    surface = LimitSurface(on_feet(tier))
    rng = np.random.default_rng(0)
    loads = rng.normal(size=(50, 3)) * [1.0, 1.0, surface.length]
    motion = surface.twist(loads)
    smooth = ~motion.pivots
    back = surface.wrench(motion.twist[smooth])
    np.testing.assert_allclose(back, loads[smooth] / motion.load_factor[smooth, None], atol=1e-6)
    # Inside the surface a load sticks, outside it slides.
    assert surface.twist(loads * (0.99 / motion.load_factor[:, None])).sticks.all()
    assert not surface.twist(loads * (1.01 / motion.load_factor[:, None])).sticks.any()


def test_bad_arrays_and_bad_feet_are_named() -> None:
    surface = LimitSurface(on_feet("grid"))
    with pytest.raises(ValueError, match="twist"):
        surface.wrench([1.0, 2.0])
    with pytest.raises(ValueError, match="wrench"):
        surface.twist(np.zeros((3, 2)))
    with pytest.raises(ConfigError, match=r"floor\.support\.points\[1\]"):
        LimitSurface(on_feet("grid", [[-0.04, -0.04], [0.09, 0.0], [-0.04, 0.08]]))
    with pytest.raises(ConfigError, match="tip"):
        LimitSurface(on_feet("grid", [[-0.04, -0.04], [0.0, -0.04], [-0.04, 0.0]]))
    with pytest.raises(ConfigError, match=r"pusher\.contact_mu"):
        PointPusher(pusher={"contact_mu": -1.0})
    with pytest.raises(ValueError, match="path"):
        PointPusher().replay((0.0, 0.0, 0.0), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="finite"):
        PointPusher().replay((0.0, 0.0, 0.0), [[0.0, 0.0], [np.nan, 0.0]])


def test_a_pin_pushing_through_the_com_translates_the_payload() -> None:
    pusher = PointPusher(payload={"shape": {"kind": "rectangle", "width": 0.1, "height": 0.1}})
    path = np.stack([np.linspace(-0.052, -0.04, 25), np.zeros(25)], axis=1)
    replay = pusher.replay((0.0, 0.0, 0.0), path)
    assert replay.poses.shape == (25, 3) and replay.modes.shape == (25,)
    np.testing.assert_allclose(replay.poses[-1], [0.01, 0.0, 0.0], atol=1e-7)
    assert compush.sim.limit_surface.CONTACT_MODES[replay.modes[1]] == "free"
    assert compush.sim.limit_surface.CONTACT_MODES[replay.modes[-1]] == "sticking"


def test_a_signal_stops_a_long_replay(alarm: Any) -> None:
    # Regression (issue 10): a replay of up to 1e7 steps ran to its end whatever signal came.
    # Now it asks for pending signals every 4096 steps and raises the handler's exception.
    pusher = PointPusher(payload={"shape": {"kind": "rectangle", "width": 0.1, "height": 0.1}})
    path = [[-0.052, 0.0], [900.0, 0.0]]  # 9e6 steps of 0.1 mm: minutes of work

    with alarm(0.2):
        pusher.replay((0.0, 0.0, 0.0), path)


@pytest.mark.parametrize("tier", ["cubature", "grid", "decoupled"])
def test_an_episode_runs_on_feet_and_repeats_bit_for_bit(tier: str) -> None:
    scenario = on_feet(tier)
    scenario["floor"]["mu"] = 0.02  # type: ignore[index]  # light enough for the 0.4 N robot
    scenario["attachments_deg"] = [200.0, 290.0]
    scenario["task"] = {"phase_time_limit": 20.0}

    def run() -> list[float]:
        env = gym.make("ComPush-v1", scenario=scenario)
        obs, _ = env.reset(seed=3)
        trace = [float(x) for x in obs]
        for _ in range(100):
            obs, _, terminated, truncated, _ = env.step(np.array([0.1], dtype=np.float32))
            trace += [float(x) for x in obs]
            if terminated or truncated:
                break
        return trace

    first = run()
    assert first == run()
    steps = {tuple(first[k : k + 8]) for k in range(8, len(first), 8)}
    assert len(steps) > 1, "the observation never changed"
    if tier != "decoupled":  # the decoupled tier does not turn below its spin friction
        assert max(abs(x) for x in first[8::8]) > 0.0, "the payload turned"


def test_a_path_that_starts_inside_the_payload_is_refused_naming_it() -> None:
    # Regression: replay((0, 0, 0), [[0, 0], [0.01, 0]]) started the pin at the CoM, inside the
    # disk, and moved the payload 8.6 cm the wrong way; a pin inside pushes on no edge.
    with pytest.raises(ValueError, match=r"path\[0\].s depth inside the payload.*start the path outside"):
        PointPusher("paper-sim").replay((0.0, 0.0, 0.0), [[0.0, 0.0], [0.01, 0.0]])
    replay = PointPusher("paper-sim").replay((0.0, 0.0, 0.0), [[-0.0861, 0.0], [-0.0761, 0.0]])
    assert replay.poses[-1][0] > 0.0  # from outside the edge it pushes along +x
