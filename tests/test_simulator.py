"""`compush.Simulator`: the physics without the task obeys what Coulomb friction predicts."""

from __future__ import annotations

import copy
import math
import pickle
from typing import Any

import numpy as np
import pytest

import compush
from compush import ConfigError, Simulator


def test_public_simulator_takes_every_scenario_form() -> None:
    sim = Simulator("paper-lab")
    assert sim.scenario["name"] == "paper-lab"
    assert sim.seed is None
    sim = Simulator({"floor": {"mu": 0.2}}, floor={"gravity": 9.8})
    assert sim.scenario["floor"]["mu"] == 0.2 and sim.scenario["floor"]["gravity"] == 9.8
    assert Simulator().scenario == compush.load_scenario()
    assert sim.state() == {"x": 0.0, "y": 0.0, "theta": 0.0, "vx": 0.0, "vy": 0.0, "omega": 0.0, "t": 0.0}


def test_push_through_the_com_above_breakaway_translates_without_rotation() -> None:
    sim = Simulator()  # uniform disk, CoM at the centroid, attached at 0 deg (the +x edge)
    mu, m, g = 0.12, 0.18, 9.81
    sim.push(0.0, 2.0 * mu * m * g, 1.0)  # twice the breakaway force, along the inward normal (-x)
    s = sim.state()
    assert s["x"] < -0.05  # moved towards -x
    assert s["y"] == pytest.approx(0.0, abs=1e-12)
    assert s["theta"] == pytest.approx(0.0, abs=1e-12)
    assert s["omega"] == pytest.approx(0.0, abs=1e-12)
    # a = F/m - mu g = mu g, so x = -mu g t^2 / 2 (within the discretisation).
    assert s["x"] == pytest.approx(-0.5 * mu * g * 1.0**2, rel=0.02)
    assert s["t"] == pytest.approx(1.0)


def test_push_below_breakaway_does_not_move() -> None:
    sim = Simulator()
    sim.push(0.0, 0.5 * 0.12 * 0.18 * 9.81, 1.0)
    s = sim.state()
    assert (s["x"], s["y"], s["theta"]) == (0.0, 0.0, 0.0)


def test_off_com_push_turns() -> None:
    sim = Simulator()
    sim.push(0.6, 0.4, 1.0)
    assert abs(sim.state()["theta"]) > 1e-3


def test_set_velocity_then_free_comes_to_rest_exactly() -> None:
    sim = Simulator()
    sim.set_velocity(0.1, -0.05, 0.0)
    v = math.hypot(0.1, -0.05)
    sim.free(1.0)  # v / (mu g) is about 0.1 s: long at rest by then
    s = sim.state()
    assert (s["vx"], s["vy"], s["omega"]) == (0.0, 0.0, 0.0)  # exact stick, not a slow decay
    # Pure translation: sliding distance v^2 / (2 mu g), along the velocity, no rotation.
    assert math.hypot(s["x"], s["y"]) == pytest.approx(v * v / (2 * 0.12 * 9.81), rel=0.02)
    assert s["y"] / s["x"] == pytest.approx(-0.5)
    assert s["theta"] == pytest.approx(0.0, abs=1e-12)


def test_spinning_and_sliding_also_stops_exactly() -> None:
    sim = Simulator()
    sim.set_velocity(0.1, -0.05, 0.5)
    sim.free(2.0)
    s = sim.state()
    assert (s["vx"], s["vy"], s["omega"]) == (0.0, 0.0, 0.0)
    assert s["theta"] > 0.0


def test_reset_and_attach() -> None:
    sim = Simulator()
    sim.push(0.0, 0.4, 0.5)
    sim.reset(com=(0.02, 0.0))
    s = sim.state()
    assert (s["x"], s["y"], s["t"]) == pytest.approx((0.02, 0.0, 0.0))
    sim.attach(90.0)
    sim.push(0.0, 0.4, 0.5)  # from +y towards the centroid: off the CoM line, turns
    assert sim.state()["theta"] != 0.0
    with pytest.raises(ConfigError, match=r"`com` = \[0.3, 0\]"):
        sim.reset(com=(0.3, 0.0))


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda s: s.set_velocity(math.nan, 0.0, 0.0), "vx must be finite, got NaN"),
        (lambda s: s.push(math.inf, 0.1, 1.0), "heading must be finite, got inf"),
        (lambda s: s.push(0.0, 0.1, -1.0), r"duration = -1 is outside \[0, 3600\] s"),
        (lambda s: s.free(1e9), "duration"),
        (lambda s: s.attach(math.nan), "angle_deg must be finite"),
    ],
)
def test_bad_arguments_are_value_errors(call: object, message: str) -> None:
    sim = Simulator()
    with pytest.raises(ValueError, match=message):
        call(sim)  # type: ignore[operator]


def test_bad_scenario_names_the_field() -> None:
    with pytest.raises(ConfigError, match=r"pusher\.gain"):
        Simulator({"pusher": {"gain": 0.0}})


def drive(sim: Simulator, steps: int, seed: int) -> list[dict[str, float]]:
    """Pushes, slides and re-attachments drawn from ``seed``; the state after each."""
    rng = np.random.default_rng(seed)
    states = []
    for k in range(steps):
        if k % 7 == 3:
            sim.free(0.05)
        elif k % 11 == 5:
            sim.attach(float(rng.uniform(0.0, 360.0)))
        else:
            sim.push(float(rng.uniform(-1.0, 1.0)), float(rng.uniform(0.2, 0.6)), 0.02)
        states.append(sim.state())
    return states


@pytest.mark.parametrize("deep", [False, True])
def test_pickle_and_deepcopy_continue_bit_for_bit(deep: bool) -> None:
    sim = Simulator("paper-lab", floor={"mu": 0.2})
    sim.reset(com=(0.01, -0.005))
    sim.set_velocity(0.02, 0.0, 0.3)
    drive(sim, 120, seed=1)
    clone = copy.deepcopy(sim) if deep else pickle.loads(pickle.dumps(sim))
    assert clone is not sim and clone.scenario == sim.scenario
    assert clone.state() == sim.state()
    # Exact equality of every state (dicts of floats: == is bit for bit but for -0.0).
    assert drive(clone, 300, seed=2) == drive(sim, 300, seed=2)
    # The copy is independent of the original.
    before = sim.state()
    clone.push(0.5, 0.5, 0.5)
    assert sim.state() == before != clone.state()


@pytest.mark.parametrize(
    ("call", "error", "message"),
    [
        (lambda s: s.push("0.1", 0.1, 1.0), TypeError, r"heading must be a real number, got '0.1' \(str\)"),
        (lambda s: s.push(0.0, None, 1.0), TypeError, r"force must be a real number, got None \(NoneType\)"),
        (lambda s: s.push(0.0, 0.1, True), TypeError, r"duration must be a real number, got True \(bool\)"),
        (lambda s: s.free([1.0]), TypeError, r"duration must be a real number, got \[1.0\] \(list\)"),
        (lambda s: s.set_velocity(0.0, "0", 0.0), TypeError, r"vy must be a real number, got '0' \(str\)"),
        (lambda s: s.attach(np.array(90.0)), TypeError, r"angle_deg must be a real number, got .* \(ndarray\)"),
        (lambda s: s.reset(com={0.0, 0.01}), TypeError, r"com must be two finite numbers .*\(set\)"),
        (lambda s: s.reset(com=(np.nan, 0.0)), ConfigError, "com must be two finite numbers"),
        (lambda s: Simulator(seed="3"), TypeError, r"seed must be an integer, got '3' \(str\)"),
        (lambda s: Simulator(seed=3.0), TypeError, r"seed must be an integer, got 3.0 \(float\)"),
        (lambda s: Simulator(seed=False), TypeError, r"seed must be an integer, got False \(bool\)"),
    ],
)
def test_arguments_of_the_wrong_type_are_type_errors(call: Any, error: type[Exception], message: str) -> None:
    sim = Simulator()
    with pytest.raises(error, match=message):
        call(sim)
    assert sim.state()["t"] == 0.0


def test_seed_is_deprecated_and_changes_nothing() -> None:
    with pytest.warns(DeprecationWarning, match=r"seed=\.\.\.\) is deprecated and ignored"):
        seeded = Simulator(seed=np.int64(2))
    assert seeded.seed == 2 and type(seeded.seed) is int  # kept for callers that read it back
    plain = Simulator()
    for sim in (seeded, plain):
        sim.push(0.3, 0.4, 1.0)
    assert seeded.state() == plain.state()


def test_numpy_numbers_are_numbers() -> None:
    a, b = Simulator(), Simulator()
    a.push(np.float32(0.25), np.float64(0.4), np.int64(1))
    b.push(float(np.float32(0.25)), 0.4, 1.0)
    assert a.state() == b.state()
    a.reset(com=np.array([0.01, 0.0]))
    b.reset(com=[0.01, 0.0])
    assert a.state() == b.state()


def test_a_signal_stops_a_long_push_and_changes_nothing(alarm: Any) -> None:
    # Regression (issue 10): a long push (up to 1e7 physics steps, minutes on the grid tier)
    # held the process and ignored Ctrl-C until it finished. Now the core asks for pending
    # signals every few thousand steps: the handler's exception comes out of the call, and the
    # state is as it was before it. Without the check this push runs ~40 s and then changes
    # the state, and the test fails.
    sim = Simulator(floor={"tier": "grid"}, timing={"dt_physics": 0.001})
    sim.push(0.3, 0.5, 0.2)
    before = sim.state()

    with alarm(0.2):
        sim.push(0.3, 0.5, 3600.0)
    assert sim.state() == before
    sim.push(0.3, 0.5, 0.02)  # and the simulator goes on
    assert sim.state()["t"] > before["t"]
