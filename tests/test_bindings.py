"""The `compush._core` extension: constants, typed errors, episodes, batches, the stub.

Everything here talks to the extension directly, so a failure points at the binding crate
(or the core), not at the Gymnasium layer.
"""

from __future__ import annotations

import json
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from compush import _core
from compush._core import ConfigError, SimulationError
from compush.sim.scenario import scenario_json

# A CoM off the centroid makes a constant heading turn the payload, so episodes run long
# enough to compare; a short phase limit keeps every test well under a second.
SHORT = scenario_json({"task": {"phase_time_limit": 4.0, "com_sampling": {"radius": 0.02}}})


def rollout(episode: _core.Episode, headings: list[float]) -> list[tuple[object, ...]]:
    out = []
    for h in headings:
        if episode.done:
            break
        obs, r_err, r_time, term, phase = episode.step(h)
        out.append((obs.tobytes(), r_err, r_time, term, phase))
    return out


def headings(n: int, seed: int = 0) -> list[float]:
    return list(np.random.default_rng(seed).uniform(-1.6, 1.6, n))


def test_constants() -> None:
    assert _core.PRESETS == [
        "paper-sim", "paper-lab", "paper-sim-v2", "paper-lab-v2",
        "paper-sim-3pt", "fast-push", "fast-push-lab", "fast-push-3pt",
    ]  # fmt: skip
    assert len(_core.OBS_NAMES) == 8
    assert _core.OBS_NAMES[0] == "rotation_since_phase_start"
    for bound in (_core.OBS_LOW, _core.OBS_HIGH):
        assert bound.dtype == np.float32
        assert bound.shape == (8,)
    assert np.all(_core.OBS_LOW < _core.OBS_HIGH)
    # Entry 0 (rotation since the phase began) is unbounded in v1; the others are finite.
    assert _core.OBS_LOW[0] == -np.inf and _core.OBS_HIGH[0] == np.inf
    assert np.all(np.isfinite(_core.OBS_LOW[1:])) and np.all(np.isfinite(_core.OBS_HIGH[1:]))


def test_exception_hierarchy() -> None:
    assert issubclass(ConfigError, ValueError)
    assert issubclass(SimulationError, RuntimeError)
    assert ConfigError.__module__ == "compush._core"


def test_preset_json_and_validation() -> None:
    text = _core.preset_json("paper-lab")
    assert json.loads(text)["name"] == "paper-lab"
    assert json.loads(_core.validate_scenario("{}"))["name"] == "paper-sim"
    with pytest.raises(
        ConfigError, match="known presets: paper-sim, paper-lab, paper-sim-v2, paper-lab-v2, paper-sim-3pt"
    ):
        _core.preset_json("nope")
    with pytest.raises(ConfigError, match=r"`floor\.mu` = 0"):
        _core.validate_scenario('{"floor": {"mu": 0}}')
    with pytest.raises(ConfigError, match="unknown field `bogus`"):
        _core.validate_scenario('{"bogus": 1}')
    with pytest.raises(ConfigError, match="scenario JSON"):
        _core.validate_scenario("not json")


def test_episode_step_types() -> None:
    ep = _core.Episode(SHORT, 3)
    obs = ep.reset()
    assert obs.dtype == np.float32 and obs.shape == (8,)
    obs, r_err, r_time, term, phase = ep.step(0.1)
    assert obs.dtype == np.float32 and obs.shape == (8,)
    assert isinstance(r_err, float) and isinstance(r_time, float)
    assert isinstance(term, bool) and isinstance(phase, bool)
    assert r_time < 0.0 and r_err == 0.0
    assert ep.phase == 0 and ep.n_phases == 2 and not ep.done
    assert ep.time == pytest.approx(ep.dt_control)
    assert ep.diameter == pytest.approx(0.172)
    assert json.loads(ep.scenario_json)["task"]["phase_time_limit"] == 4.0
    assert ep.result() is None


def test_episode_runs_to_a_result() -> None:
    ep = _core.Episode(SHORT, 1)
    steps = rollout(ep, [0.2] * 2000)
    assert ep.done and steps[-1][3]
    result = ep.result()
    assert isinstance(result, _core.EpisodeResult)
    assert len(result.lines) == 2
    line = result.lines[0]
    assert isinstance(line, _core.LineOfAction)
    assert line.point == pytest.approx((0.086, 0.0))
    assert np.hypot(*line.direction) == pytest.approx(1.0)
    assert result.phases_converged == sum(line.converged for line in result.lines)
    assert result.elapsed_s == ep.time
    # The estimate is the intersection of the lines it uses, by the core's one implementation.
    used = [(line.point, line.direction) for line in result.lines if line.in_estimate]
    assert result.com_estimate == (_core.intersect_lines(used) if len(used) >= 2 else None)
    with pytest.raises(AttributeError):
        result.success = True  # type: ignore[misc]  # results are immutable
    with pytest.raises(SimulationError, match="episode has ended"):
        ep.step(0.0)


def test_lines_in_the_estimate_follow_task_estimate_lines() -> None:
    # A heading held at the tangent never converges: the phases run out of time.
    for mode, counted in (("accepted", False), ("all", True)):
        ep = _core.Episode(scenario_json({"task": {"phase_time_limit": 4.0, "estimate_lines": mode}}), 0)
        rollout(ep, [1.5] * 2000)
        result = ep.result()
        assert result is not None
        assert [line.converged for line in result.lines] == [False, False]
        assert [line.in_estimate for line in result.lines] == [counted, counted]
        assert (result.com_estimate is not None) == counted
        assert ep.scene().com_estimate == result.com_estimate


def test_model_is_validated_once_and_shared() -> None:
    model = _core.Model(SHORT)
    assert model.scenario_json == SHORT
    assert model.n_phases == 2 and model.dt_control == 0.02 and model.diameter == pytest.approx(0.172)
    low, high = model.observation_bounds()
    assert low.dtype == np.float32 and np.all(low < high)
    with pytest.raises(ConfigError, match=r"`floor\.mu` = 0"):
        _core.Model('{"floor": {"mu": 0}}')
    with pytest.raises(TypeError, match="Model or scenario JSON text"):
        _core.Episode(3, 0)  # type: ignore[arg-type]
    # What is built on a model runs it, and the same as on its text.
    ep = _core.Episode(model, 4)
    assert rollout(ep, [0.2] * 300) == rollout(_core.Episode(SHORT, 4), [0.2] * 300)
    assert ep.model.scenario_json == SHORT
    batch = _core.Batch([model, SHORT], [0, 1])
    assert batch.model(0).scenario_json == batch.model(1).scenario_json == SHORT
    _core.Simulator(model).push(0.0, 0.05, 0.1)
    assert _core.LimitSurface(model).max_force == _core.LimitSurface(SHORT).max_force
    _core.PointPusher(model)
    restored = pickle.loads(pickle.dumps(model))
    assert restored.scenario_json == model.scenario_json


def test_intersect_lines_is_the_estimate() -> None:
    lines = [((1.0, 0.0), (-1.0, 0.2)), ((0.0, 1.0), (0.1, -1.0))]
    x, y = _core.intersect_lines(lines) or (np.nan, np.nan)
    # The intersection of the two lines, solved by hand.
    t = np.linalg.solve(np.array([[-1.0, -0.1], [0.2, 1.0]]), np.array([-1.0, 1.0]))
    assert (x, y) == pytest.approx((1.0 - t[0], 0.2 * t[0]))
    assert _core.intersect_lines([((1.0, 0.0), (0.0, 1.0)), ((-1.0, 0.0), (0.0, 1.0))]) is None  # parallel
    assert _core.intersect_lines(lines[:1]) is None
    with pytest.raises(ValueError, match="finite"):
        _core.intersect_lines([((np.nan, 0.0), (1.0, 0.0)), ((0.0, 0.0), (0.0, 1.0))])


def test_scenario_for_com_solves_eq_1() -> None:
    lab = _core.preset_json("paper-lab")
    text, reset = _core.scenario_for_com(lab, (0.012, -0.007))
    assert reset is None
    scenario = json.loads(text)
    assert scenario["task"]["com_sampling"] is None
    # Eq. 1 forward, with the weight where the core put it, gives the target.
    payload = scenario["payload"]
    masses = [(payload["mass"], payload["com"])] + [(p["mass"], p["position"]) for p in payload["point_masses"]]
    total = sum(m for m, _ in masses)
    com = sum(np.asarray(p) * m for m, p in masses) / total
    assert com == pytest.approx((0.012, -0.007), abs=1e-15)
    # The episode's true CoM is the composite's.
    ep = _core.Episode(text, 0)
    assert ep.scene().com_true == pytest.approx((0.012, -0.007), abs=1e-12)
    # Without point masses the CoM is the reset's.
    sim = _core.preset_json("paper-sim")
    assert _core.scenario_for_com(sim, (0.01, 0.0)) == (sim, (0.01, 0.0))
    with pytest.raises(ValueError, match="finite"):
        _core.scenario_for_com(lab, (np.inf, 0.0))


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_heading_is_a_value_error_naming_it(bad: float) -> None:
    ep = _core.Episode(SHORT, 0)
    with pytest.raises(ValueError, match=rf"heading must be finite, got {bad}".replace("nan", "NaN")) as e:
        ep.step(bad)
    assert not isinstance(e.value, ConfigError)
    assert ep.time == 0.0  # refused before stepping


def test_reset_com_outside_the_shape() -> None:
    ep = _core.Episode(SHORT, 0)
    with pytest.raises(ConfigError, match=r"`com` = \[0.2, 0\]: the CoM must lie strictly inside"):
        ep.reset(com=(0.2, 0.0))
    with pytest.raises(ConfigError, match="com"):
        ep.reset(com=(float("nan"), 0.0))


def test_same_seed_same_trajectory_and_reset_seed() -> None:
    hs = headings(400)
    a, b = _core.Episode(SHORT, 7), _core.Episode(SHORT, 7)
    assert rollout(a, hs) == rollout(b, hs)
    c = _core.Episode(SHORT, 8)
    assert rollout(c, hs) != rollout(_core.Episode(SHORT, 7), hs)
    a.reset(seed=7)
    assert rollout(a, hs) == rollout(_core.Episode(SHORT, 7), hs)


def test_snapshot_restore_continues_bit_for_bit() -> None:
    hs = headings(600)
    ep = _core.Episode(SHORT, 11)
    rollout(ep, hs[:250])
    copy = _core.Episode.restore(ep.snapshot())
    assert copy.time == ep.time and copy.phase == ep.phase
    assert rollout(copy, hs[250:]) == rollout(ep, hs[250:])
    assert copy.result() == ep.result()


def test_restore_refuses_bad_snapshots() -> None:
    with pytest.raises(SimulationError, match="snapshot does not decode"):
        _core.Episode.restore("{}")
    snap = json.loads(_core.Episode(SHORT, 0).snapshot())
    snap["state"]["phase"] = 5
    with pytest.raises(SimulationError, match="phase index beyond the attachment list"):
        _core.Episode.restore(json.dumps(snap))
    # A scenario in the snapshot that fails validation is the scenario's ConfigError, field and all.
    snap = json.loads(_core.Episode(SHORT, 0).snapshot())
    snap["scenario"]["floor"]["mu"] = -0.5
    with pytest.raises(ConfigError, match=r"snapshot's scenario is invalid: .*`floor\.mu` = -0\.5") as bad:
        _core.Episode.restore(json.dumps(snap))
    assert bad.value.field == "floor.mu"


def test_scene() -> None:
    ep = _core.Episode(SHORT, 2)
    rollout(ep, [0.3] * 50)
    scene = ep.scene()
    assert scene.radius == pytest.approx(0.086)
    assert len(scene.outline) == 256
    assert scene.attachment_point == pytest.approx((0.086, 0.0))
    assert scene.attachment_normal == pytest.approx((-1.0, 0.0))
    assert scene.heading == pytest.approx(0.3)
    assert scene.phase == 0 and scene.n_phases == 2
    assert scene.measured_valid is True
    assert scene.time == ep.time and scene.done is False and scene.com_estimate is None
    assert scene.diameter == pytest.approx(0.172)
    # The payload moved away from the origin, the CoM is the sampled one.
    assert scene.centroid != (0.0, 0.0)
    assert scene.yaw != 0.0
    assert np.hypot(*scene.com_true) <= 0.02
    assert scene == ep.scene() and scene != _core.Episode(SHORT, 2).scene()


def test_scene_of_a_polygon_has_no_radius() -> None:
    text = scenario_json({"payload": {"shape": {"kind": "rectangle", "width": 0.2, "height": 0.1}}})
    scene = _core.Episode(text, 0).scene()
    assert scene.radius is None
    assert len(scene.outline) == 4


class Buffers:
    def __init__(self, n: int) -> None:
        self.obs = np.zeros((n, 8), np.float32)
        self.rew = np.zeros(n)
        self.r_err = np.zeros(n)
        self.r_time = np.zeros(n)
        self.term = np.zeros(n, bool)
        self.phase = np.zeros(n, bool)

    def args(self) -> tuple[np.ndarray, ...]:
        return (self.obs, self.rew, self.r_err, self.r_time, self.term, self.phase)


def test_batch_equals_single_episodes() -> None:
    n = 5
    other = scenario_json({"task": {"phase_time_limit": 4.0}, "floor": {"mu": 0.1}})
    texts = [SHORT, SHORT, other, SHORT, other]
    seeds = [1, 2, 3, 4, 5]
    batch = _core.Batch(texts, seeds)
    singles = [_core.Episode(t, s) for t, s in zip(texts, seeds, strict=True)]
    assert len(batch) == n
    buf = Buffers(n)
    time, phase, steps = np.full(n, -1.0), np.full(n, -1, np.int64), np.full(n, -1, np.int64)
    rng = np.random.default_rng(0)
    # 6 s: past the first phase's 4 s limit and its settling, short of the episode's end.
    for _ in range(300):
        h = rng.uniform(-1.5, 1.5, n)
        batch.step(h, *buf.args(), time=time, phase=phase, steps=steps)
        for i, ep in enumerate(singles):
            obs, r_err, r_time, term, phase_ended = ep.step(h[i])
            assert buf.obs[i].tobytes() == obs.tobytes()
            assert (buf.r_err[i], buf.r_time[i], buf.term[i], buf.phase[i]) == (r_err, r_time, term, phase_ended)
            assert buf.rew[i] == r_err + r_time
            # The clock the core writes is the episode's own, settling included.
            assert (time[i], phase[i], steps[i]) == (ep.time, ep.phase, ep.steps)
    assert np.all(phase == 1)  # every episode reached its second phase
    for i, ep in enumerate(singles):
        assert batch.snapshot(i) == ep.snapshot()
        assert batch.scene(i) == ep.scene()
        assert batch.result(i) == ep.result()


def test_batch_reset_writes_its_row() -> None:
    batch = _core.Batch([SHORT] * 3, [0, 1, 2])
    buf = Buffers(3)
    buf.obs[:] = 9.0
    batch.reset(1, 5, (0.01, 0.0), buf.obs)
    assert np.all(buf.obs[0] == 9.0) and np.all(buf.obs[2] == 9.0)
    assert buf.obs[1].tobytes() == _core.Episode(SHORT, 5).reset(seed=5, com=(0.01, 0.0)).tobytes()
    with pytest.raises(ConfigError, match="com"):
        batch.reset(0, None, (1.0, 1.0), buf.obs)
    with pytest.raises(IndexError, match="index 3 is outside the batch of 3"):
        batch.reset(3, None, None, buf.obs)
    with pytest.raises(IndexError, match="index -1"):
        batch.result(-1)


def test_batch_reset_writes_the_clock_row_and_clocks_go_together() -> None:
    batch = _core.Batch([SHORT] * 2, [0, 1])
    buf = Buffers(2)
    time, phase, steps = np.zeros(2), np.zeros(2, np.int64), np.zeros(2, np.int64)
    for _ in range(3):
        batch.step(np.zeros(2), *buf.args(), time=time, phase=phase, steps=steps)
    assert list(steps) == [3, 3] and time[0] == batch.scene(0).time > 0.0
    batch.reset(1, 5, None, buf.obs, time=time, phase=phase, steps=steps)
    assert (time[1], phase[1], steps[1]) == (0.0, 0, 0) and steps[0] == 3
    with pytest.raises(ValueError, match="time, phase and steps must be given together"):
        batch.step(np.zeros(2), *buf.args(), time=time)
    with pytest.raises(ValueError, match=r"phase must be a C-contiguous, writeable numpy array of dtype int64"):
        batch.step(np.zeros(2), *buf.args(), time=time, phase=np.zeros(2), steps=steps)
    assert steps[0] == 3  # a refused call steps nothing


def test_batch_result_independent_of_parallel_threshold() -> None:
    n = 70
    outs = []
    for threshold in (1, 10_000):
        batch = _core.Batch([SHORT] * n, list(range(n)))
        batch.set_parallel_threshold(threshold)
        buf = Buffers(n)
        rng = np.random.default_rng(1)
        for _ in range(60):
            batch.step(rng.uniform(-1.5, 1.5, n), *buf.args())
        outs.append((buf.obs.tobytes(), [batch.snapshot(i) for i in range(n)]))
    assert outs[0] == outs[1]


@pytest.mark.parametrize(
    ("position", "bad", "message"),
    [
        (0, np.zeros(4, np.float32), "headings must be a C-contiguous numpy array of dtype float64 and shape \\(4,\\)"),
        (0, np.zeros(5), r"headings .* got an array of dtype float64 and shape \(5,\)"),
        (0, [0.0] * 4, "headings .* got a list"),
        (1, np.zeros((4, 8), np.float64), "observations must be .* dtype float32 and shape \\(4, 8\\)"),
        (1, np.zeros((8, 4), np.float32).T, r"observations .* shape \(4, 8\), not C-contiguous"),
        (1, np.zeros((4, 7), np.float32), "observations"),
        (2, np.zeros(4, np.float32), "rewards .* dtype float64"),
        (3, np.zeros(8)[::2], "reward_error"),
        (4, np.zeros(3), "reward_time"),
        (5, np.zeros(4, np.int8), "terminated .* dtype bool"),
        (6, np.zeros(4), "phase_ended .* dtype bool"),
    ],
)
def test_batch_step_names_the_bad_buffer(position: int, bad: object, message: str) -> None:
    batch = _core.Batch([SHORT] * 4, [0, 1, 2, 3])
    buf = Buffers(4)
    args: list[object] = [np.zeros(4), *buf.args()]
    args[position] = bad
    with pytest.raises(ValueError, match=message):
        batch.step(*args)  # type: ignore[arg-type]


def test_batch_step_refuses_read_only_and_shared_buffers() -> None:
    batch = _core.Batch([SHORT] * 2, [0, 1])
    buf = Buffers(2)
    buf.rew.flags.writeable = False
    with pytest.raises(ValueError, match="rewards cannot be written"):
        batch.step(np.zeros(2), *buf.args())
    buf = Buffers(2)
    with pytest.raises(ValueError, match="reward_error cannot be written"):
        batch.step(np.zeros(2), buf.obs, buf.rew, buf.rew, buf.r_time, buf.term, buf.phase)


def test_batch_step_refuses_non_finite_headings_before_stepping() -> None:
    batch = _core.Batch([SHORT] * 3, [0, 1, 2])
    buf = Buffers(3)
    before = [batch.snapshot(i) for i in range(3)]
    with pytest.raises(ValueError, match="heading must be finite, got NaN"):
        batch.step(np.array([0.0, np.nan, 0.0]), *buf.args())
    assert [batch.snapshot(i) for i in range(3)] == before


def test_batch_step_with_an_active_mask_leaves_the_others_alone() -> None:
    # The vector env's NEXT_STEP autoreset relies on it: an ended episode is skipped (not
    # refused), its NaN heading ignored and its output rows untouched.
    batch = _core.Batch([SHORT] * 3, [0, 1, 2])
    single = _core.Episode(SHORT, 0)
    buf = Buffers(3)
    buf.obs[1] = -7.0
    skipped = batch.snapshot(1)
    active = np.array([True, False, True])
    for _ in range(5):
        batch.step(np.array([0.2, np.nan, -0.1]), *buf.args(), active)
        want = single.step(0.2)[0]
        assert buf.obs[0].tobytes() == want.tobytes()
    assert batch.snapshot(1) == skipped and np.all(buf.obs[1] == -7.0)
    for bad in (np.ones(2, bool), np.ones(3, np.int64), [True, False, True]):
        with pytest.raises(
            ValueError, match=r"active must be a C-contiguous numpy array of dtype bool and shape \(3,\)"
        ):
            batch.step(np.zeros(3), *buf.args(), bad)  # type: ignore[arg-type]


def test_batch_construction_errors() -> None:
    # A seed list of the wrong length is a bad argument (ValueError), not a bad scenario field.
    with pytest.raises(ValueError, match="seeds has length 1, expected 2") as caught:
        _core.Batch([SHORT, SHORT], [0])
    assert not isinstance(caught.value, ConfigError)
    with pytest.raises(ConfigError, match=r"floor\.mu"):
        _core.Batch([SHORT, '{"floor": {"mu": -1}}'], [0, 1])
    with pytest.raises(OverflowError):
        _core.Batch([SHORT], [-1])


def test_large_batch_of_one_scenario_is_cheap() -> None:
    # One model for all: 16384 episodes of one scenario text (fixed CoM, so no per-episode
    # body either) build and step in well under a second.
    n = 16384
    fixed = scenario_json({"task": {"phase_time_limit": 4.0}})
    batch = _core.Batch([fixed] * n, list(range(n)))
    buf = Buffers(n)
    batch.step(np.zeros(n), *buf.args())
    assert np.all(buf.r_time < 0)


@pytest.mark.slow
def test_stub_matches_the_extension() -> None:
    """`_core.pyi` is hand-written; stubtest fails when it drifts from the compiled module.
    (Slow: stubtest runs mypy non-incrementally, about 20 s.)"""
    stub_dir = Path(_core.__file__).parent
    assert (stub_dir / "_core.pyi").is_file(), "the installed package must ship _core.pyi"
    assert (stub_dir / "py.typed").is_file()
    proc = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "compush._core"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
