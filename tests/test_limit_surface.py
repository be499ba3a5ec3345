"""The Python limit surface and point pusher: shapes kept, loads and twists inverse to each other,
bad input named, and the environments run on feet."""

from __future__ import annotations

import re
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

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


@pytest.mark.parametrize("tier", ["grid", "cubature", "ellipsoid"])
def test_a_twists_direction_not_its_magnitude_decides_the_load(tier: str) -> None:
    # Regression: wrench([1e-200, 0, 0]) gave 0 where 1e-10 gave 0.212 N, and twists or loads
    # beyond about 1e±155 went wrong (their squares overflow or vanish). Scaling by a power of
    # two is exact, so the answers must be equal to the bit.
    surface = LimitSurface("paper-sim", com=[0.01, -0.005], floor={"tier": tier})
    twist = np.array([0.003, -0.001, 0.02])
    load = surface.wrench(twist)
    motion = surface.twist(load * 0.7)
    for k in (-700, -200, 200, 700):
        scale = 2.0**k
        np.testing.assert_array_equal(surface.wrench(twist * scale), load)
        assert surface.dissipation(twist * scale) == surface.dissipation(twist) * scale
        scaled = surface.twist(load * 0.7 * scale)
        np.testing.assert_array_equal(scaled.twist, motion.twist)
        assert scaled.load_factor == motion.load_factor * scale
        assert bool(scaled.sticks) == (motion.load_factor * scale < 1.0)
        assert bool(scaled.pivots) == bool(motion.pivots)


def test_a_non_finite_or_non_real_input_is_an_error_naming_it() -> None:
    # Regression: wrench([nan, 0, 0]) returned [0, 0, 0], wrench([inf, 0, 0]) NaN, twist([nan,
    # 0, 0]) "stuck"; strings, bools and complex numbers were read as numbers.
    surface = LimitSurface("paper-sim")
    for bad in ([np.nan, 0.0, 0.0], [np.inf, 0.0, 0.0], [0.0, -np.inf, 1.0]):
        with pytest.raises(ValueError, match="twists must be finite"):
            surface.wrench(bad)
        with pytest.raises(ValueError, match="twists must be finite"):
            surface.dissipation(bad)
        with pytest.raises(ValueError, match="wrenches must be finite"):
            surface.twist(bad)
    for bad in (["1", "0", "0"], [True, False, False], [1j, 0.0, 0.0], [None, 0.0, 0.0]):
        with pytest.raises(TypeError, match="twist must hold real numbers"):
            surface.wrench(bad)
    with pytest.raises(TypeError, match="wrench must hold real numbers"):
        surface.twist(["a", "b", "c"])


def test_the_com_is_any_two_numbers_and_a_bad_one_is_named() -> None:
    # Regression: LimitSurface("paper-sim", com=[0.01, 0.0]) raised a TypeError that did not
    # name `com`; Simulator and env resets take lists.
    as_list = LimitSurface("paper-sim", com=[0.01, 0.0])
    as_tuple = LimitSurface("paper-sim", com=(0.01, 0.0))
    assert as_list.max_moment == as_tuple.max_moment == LimitSurface("paper-sim", com=np.array([0.01, 0.0])).max_moment
    with pytest.raises(ValueError, match=r"com must have shape \(2,\)"):
        LimitSurface("paper-sim", com=[0.01, 0.0, 0.0])
    with pytest.raises(TypeError, match="com must hold real numbers"):
        LimitSurface("paper-sim", com=["0.01", "0"])


def test_a_signal_stops_a_long_limit_surface_call(alarm: Any) -> None:
    # Regression: Ctrl-C and SIGALRM arrived only when the call returned (twist on 400 k rows
    # ran past 150 s); every row is now preceded by a signal check (at most every 20 ms).
    surface = LimitSurface("paper-sim", floor={"tier": "grid", "grid_cells": 32})
    loads = np.tile([[0.2, 0.01, 0.001]], (200_000, 1))
    with alarm(0.2):
        surface.twist(loads)
    with alarm(0.2):
        surface.wrench(loads)


_SURFACES: dict[str, LimitSurface] = {}


def _surface(tier: str) -> LimitSurface:
    if tier not in _SURFACES:
        _SURFACES[tier] = LimitSurface("paper-sim", com=[0.012, -0.02], floor={"tier": tier})
    return _SURFACES[tier]


_finite = st.floats(min_value=-1e300, max_value=1e300, allow_nan=False, allow_infinity=False)


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(["cubature", "ellipsoid", "decoupled"]), st.lists(_finite, min_size=3, max_size=3))
def test_any_finite_input_gives_finite_output(tier: str, values: list[float]) -> None:
    surface = _surface(tier)
    assert np.all(np.isfinite(surface.wrench(values)))
    assert np.isfinite(surface.dissipation(values))
    motion = surface.twist(values)
    assert np.all(np.isfinite(motion.twist)) and np.isfinite(motion.load_factor)


@settings(max_examples=100, deadline=None)
@given(
    st.sampled_from(["cubature", "ellipsoid"]),
    # Components 0 or of magnitude 1e-3 to 1, so that every 2^k multiple stays a normal float
    # (a subnormal drops bits of the input itself).
    st.lists(st.one_of(st.just(0.0), st.floats(1e-3, 1.0), st.floats(-1.0, -1e-3)), min_size=3, max_size=3).filter(any),
    st.integers(min_value=-900, max_value=900),
)
def test_the_twist_for_a_load_does_not_depend_on_its_magnitude(tier: str, load: list[float], k: int) -> None:
    surface = _surface(tier)
    base = np.array(load)
    scaled = surface.twist(base * 2.0**k)
    np.testing.assert_array_equal(scaled.twist, surface.twist(base).twist)
    np.testing.assert_array_equal(surface.wrench(base * 2.0**k), surface.wrench(base))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=2, max_size=8))
def test_a_replay_returns_finite_poses_or_a_named_error(xs: list[float]) -> None:
    # A path from the left of the disk, then anywhere: finite poses, or a ValueError naming the input.
    path = [[-0.09, 0.0]] + [[x, 0.5 * x] for x in xs]
    try:
        replay = PointPusher("paper-sim").replay((0.0, 0.0, 0.0), path)
    except ValueError as e:
        assert re.search(r"path|finite", str(e)), str(e)
        return
    assert np.all(np.isfinite(replay.poses))
