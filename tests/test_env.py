"""`ComPushEnv` obeys the Gymnasium contract literally (both checkers, zero warnings), is
deterministic per seed (in one process and across two), pickles mid-episode, and answers every
bad input with an error that names it."""

from __future__ import annotations

import copy
import json
import pickle
import re
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import compush
from compush import ComPushEnv, ConfigError
from compush.env.single import ResetNeeded

IDS = ["ComPush-v1", "ComPushLab-v1", "ComPush-v0", "ComPushLab-v0"]
# Short phases keep whole episodes under a second.
SHORT = {"task": {"phase_time_limit": 4.0}}


def actions(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (n, 1)).astype(np.float32)


def rollout(env: gym.Env[Any, Any], seed: int | None, acts: np.ndarray, reset: bool = True) -> list[Any]:
    out: list[Any] = []
    if reset:
        obs, _ = env.reset(seed=seed)
        out.append(obs.tobytes())
    for a in acts:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs.tobytes(), r, term, trunc, info["phase"], info["time_s"]))
        if term or trunc:
            obs, _ = env.reset()
            out.append(obs.tobytes())
    return out


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_without_warnings(env_id: str) -> None:
    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # The render check would also make a `human` env, which needs a display; rendering is
        # covered by the render tests (rgb_array pixels, RecordVideo), so it is skipped here.
        check_env(env.unwrapped, skip_render_check=True)
    assert [str(w.message) for w in caught] == []
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env_without_warnings(env_id: str) -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_checker.check_env(env, warn=True)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", IDS)
def test_registered_ids(env_id: str) -> None:
    spec = gym.spec(env_id)
    assert spec.entry_point == "compush.env.single:ComPushEnv"
    assert spec.vector_entry_point == "compush.env.vector:ComPushVectorEnv"
    env = gym.make(env_id).unwrapped
    assert isinstance(env, ComPushEnv)
    assert env.scenario["task"]["com_sampling"] == {"radius": pytest.approx(0.086 / 3)}
    assert env.time_limit_s == pytest.approx(2 * 120.0 + 5.0 + 0.02)
    assert env.metadata["render_fps"] == 50


def test_registration_is_guarded() -> None:
    import importlib

    importlib.reload(compush)  # must not raise or re-register
    assert "ComPush-v0" in gym.registry


def test_spaces() -> None:
    env = ComPushEnv()
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    assert env.observation_space.dtype == np.float32
    assert env.observation_space.shape == (8,)
    # v1: the rotation since the phase began (entry 0) is bounded far beyond a turn (2π rad/s
    # over a whole phase), and every bound is finite (Gymnasium's checker warns on infinite ones).
    low, high = env.observation_space.low, env.observation_space.high
    assert high[0] == np.float32(2 * np.pi * 120.0) and low[0] == -high[0]
    assert np.all(np.isfinite(low)) and np.all(np.isfinite(high))
    # v0 keeps the clip at ±2π it was published with.
    v0 = gym.make("ComPush-v0").observation_space
    assert isinstance(v0, gym.spaces.Box)
    assert v0.high[0] == np.float32(2 * np.pi) and v0.low[0] == -np.float32(2 * np.pi)


def test_same_seed_same_rollout_different_seed_differs() -> None:
    acts = actions(600)
    a = rollout(gym.make("ComPush-v0", **SHORT), 5, acts)
    b = rollout(gym.make("ComPush-v0", **SHORT), 5, acts)
    c = rollout(gym.make("ComPush-v0", **SHORT), 6, acts)
    assert a == b
    assert a != c


def test_lab_env_is_deterministic_per_seed_despite_noise() -> None:
    acts = actions(300)
    assert rollout(gym.make("ComPushLab-v0"), 1, acts) == rollout(gym.make("ComPushLab-v0"), 1, acts)


def test_seeded_reset_draws_the_com_from_np_random() -> None:
    env = gym.make("ComPush-v0")
    coms = set()
    for seed in range(5):
        env.reset(seed=seed)
        coms.add(env.unwrapped._episode.scene().com_true)  # type: ignore[attr-defined]
    assert len(coms) == 5
    for com in coms:
        assert np.hypot(*com) <= 0.086 / 3


ROLLOUT_SCRIPT = textwrap.dedent(
    """
    import hashlib, gymnasium as gym, numpy as np
    env = gym.make("compush:ComPushLab-v0", task={"phase_time_limit": 4.0})
    rng = np.random.default_rng(0)
    h = hashlib.sha256()
    obs, _ = env.reset(seed=123)
    h.update(obs.tobytes())
    for _ in range(500):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
        h.update(obs.tobytes()); h.update(np.float64(r).tobytes())
        if term or trunc:
            obs, _ = env.reset()
            h.update(obs.tobytes())
    print(h.hexdigest())
    """
)


def test_same_seed_same_rollout_across_processes() -> None:
    digests = {
        subprocess.run(
            [sys.executable, "-c", ROLLOUT_SCRIPT], capture_output=True, text=True, check=True
        ).stdout.strip()
        for _ in range(2)
    }
    assert len(digests) == 1 and len(next(iter(digests))) == 64


def test_make_with_module_prefix_in_a_fresh_process() -> None:
    script = 'import gymnasium as gym; env = gym.make("compush:ComPush-v0"); print(env.reset(seed=0)[0].shape)'
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "(8,)"


def test_import_finds_the_installed_package_not_a_source_copy() -> None:
    """From the repository root, `import compush` must find the installed package (with its
    extension), never a bare `envs/compush` that happens to be importable."""
    root = Path(__file__).resolve().parents[1]
    script = (
        "import json, compush, compush._core as c, importlib.metadata as md; "
        "d = md.distribution('compush'); u = d.read_text('direct_url.json'); "
        "print(json.dumps([compush.__file__, c.__file__, json.loads(u) if u else None]))"
    )
    proc = subprocess.run([sys.executable, "-c", script], cwd=root, capture_output=True, text=True, check=True)
    package_file, core_file, direct_url = json.loads(proc.stdout)
    assert Path(core_file).parent == Path(package_file).parent
    if Path(package_file).is_relative_to(root / "envs"):
        # Only an editable install (maturin develop) may resolve into the source tree.
        assert direct_url is not None and direct_url.get("dir_info", {}).get("editable"), package_file


@pytest.mark.parametrize("deep", [False, True])
def test_pickle_and_deepcopy_mid_episode_continue_identically(deep: bool) -> None:
    env = gym.make("ComPushLab-v0", **SHORT).unwrapped
    acts = actions(700, seed=3)
    rollout(env, 9, acts[:200])
    clone = copy.deepcopy(env) if deep else pickle.loads(pickle.dumps(env))
    assert rollout(clone, None, acts[200:], reset=False) == rollout(env, None, acts[200:], reset=False)
    # And the np_random stream travelled too: the next unseeded resets agree.
    assert clone.reset()[0].tobytes() == env.reset()[0].tobytes()
    assert clone._episode.snapshot() == env._episode.snapshot()  # type: ignore[attr-defined]


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_is_a_value_error_naming_it(bad: float) -> None:
    env = gym.make("ComPush-v0").unwrapped
    env.reset(seed=0)
    # The core refuses it (Rust spells NaN "NaN"), before anything changes.
    with pytest.raises(ValueError, match=f"action must be finite, got {bad}".replace("nan", "NaN")):
        env.step(np.array([bad], np.float32))


def test_wrong_action_shape() -> None:
    env = ComPushEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(1,\), got shape \(2,\)"):
        env.step(np.zeros(2, np.float32))


@pytest.mark.parametrize("form", [lambda v: v, lambda v: [v], lambda v: (v,), np.float32, lambda v: np.array(v)])
def test_one_value_actions_in_any_form_step_like_the_array(form: Any) -> None:
    # The array of the action space takes a fast path; every other one-value form must agree.
    a, b = ComPushEnv(), ComPushEnv()
    a.reset(seed=2)
    b.reset(seed=2)
    for v in (0.3, -0.4, 0.25):
        oa = a.step(np.array([v], np.float32))[0]
        ob = b.step(form(np.float32(v)))[0]
        assert oa.tobytes() == ob.tobytes()


@pytest.mark.parametrize("shape", [(1, 1), (0,), (2, 1)])
def test_actions_of_more_dimensions_are_refused_with_their_shape(shape: tuple[int, ...]) -> None:
    env = ComPushEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=rf"shape \(1,\), got shape {re.escape(str(shape))}"):
        env.step(np.zeros(shape, np.float32))


def test_out_of_range_actions_are_clipped() -> None:
    a, b = ComPushEnv(), ComPushEnv()
    a.reset(seed=1)
    b.reset(seed=1)
    for _ in range(20):
        oa = a.step(np.array([7.0], np.float32))[0]
        ob = b.step(np.array([1.0], np.float32))[0]
        assert oa.tobytes() == ob.tobytes()
    assert oa[3] == pytest.approx(np.pi / 2)


def test_reset_com_option() -> None:
    env = ComPushEnv()
    env.reset(seed=0, options={"com": (0.01, -0.02)})
    assert env._episode.scene().com_true == pytest.approx((0.01, -0.02))
    env.reset(seed=0, options={"com": np.array([0.0, 0.0])})
    assert env._episode.scene().com_true == (0.0, 0.0)


@pytest.mark.parametrize(
    ("options", "error", "message"),
    [
        ({"com": (0.2, 0.0)}, ConfigError, r"`com` = \[0.2, 0\]: the CoM must lie strictly inside the shape"),
        ({"com": (np.nan, 0.0)}, ConfigError, "com"),
        ({"com": (np.inf, 0.0)}, ConfigError, r"`com` must be two finite numbers .*got \(inf, 0.0\)"),
        ({"com": (10**400, 0.0)}, ConfigError, "`com` must be two finite numbers"),
        ({"com": (0.0, 0.0, 0.0)}, ConfigError, "reset option `com` must be two finite numbers .*got 3 values"),
        ({"com": [0.0]}, ConfigError, "reset option `com` must be two finite numbers .*got 1 values"),
        ({"com": np.zeros(3)}, ConfigError, r"`com` must be two finite numbers .*shape \(3,\)"),
        # Not what the signature says: TypeError, naming the option and the value.
        ({"com": "middle"}, TypeError, r"reset option `com` must be two finite numbers .*'middle' \(str\)"),
        ({"com": "ab"}, TypeError, r"`com` .*'ab' \(str\)"),  # two characters are not two numbers
        ({"com": {0.0, 0.01}}, TypeError, r"`com` .*as a tuple, a list or an array, got \{.*\} \(set\)"),
        ({"com": {"x": 0.0, "y": 0.0}}, TypeError, r"`com` .*\(dict\)"),
        ({"com": ("0.01", 0.0)}, TypeError, r"`com` .*the value '0.01' \(str\)"),
        ({"com": (None, 0.0)}, TypeError, r"`com` .*the value None \(NoneType\)"),
        ({"com": (True, 0.0)}, TypeError, r"`com` .*the value True \(bool\)"),
        ({"com": np.array(["0", "0"])}, TypeError, r"`com` .*dtype <U1"),
        ({"com": np.array([True, False])}, TypeError, r"`com` .*dtype bool"),
        ({"com": iter([0.0, 0.0])}, TypeError, r"`com` .*\(list_iterator\)"),
        ({"centre": (0.0, 0.0)}, ValueError, r"unknown reset option\(s\) \['centre'\]"),
    ],
)
def test_bad_reset_options(options: dict[str, Any], error: type[Exception], message: str) -> None:
    env = ComPushEnv()
    with pytest.raises(error, match=message):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize(
    "com",
    [
        (0.01, -0.02),
        [0.01, -0.02],
        np.array([0.01, -0.02]),
        np.array([0.01, -0.02], np.float32),
        (np.float64(0.01), -0.02),
    ],
)
def test_com_option_forms(com: Any) -> None:
    env = ComPushEnv()
    env.reset(seed=0, options={"com": com})
    assert env._episode.scene().com_true == pytest.approx((0.01, -0.02))


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"seed": "abc"}, TypeError, r"seed must be an integer >= 0, got 'abc' \(str\)"),
        ({"seed": 1.0}, TypeError, r"seed must be an integer >= 0, got 1.0 \(float\)"),
        ({"seed": True}, TypeError, r"seed must be an integer >= 0, got True \(bool\)"),
        ({"seed": [1]}, TypeError, "seed must be an integer"),
        ({"seed": -1}, ValueError, "seed must be an integer >= 0, got -1"),
        ({"options": ["com"]}, TypeError, r"options must be a dict or None, got \['com'\] \(list\)"),
    ],
)
def test_bad_reset_arguments(kwargs: dict[str, Any], error: type[Exception], message: str) -> None:
    env = ComPushEnv()
    with pytest.raises(error, match=message):
        env.reset(**kwargs)


def test_numpy_integer_seed_is_the_int_seed() -> None:
    a, b = ComPushEnv(), ComPushEnv()
    assert a.reset(seed=np.int64(5))[0].tobytes() == b.reset(seed=5)[0].tobytes()
    assert a._episode.snapshot() == b._episode.snapshot()


@pytest.mark.parametrize(
    ("action", "error", "message"),
    [
        ("0.5", TypeError, r"action must be a real number or a numeric array \(int or float\), got '0.5' \(str\)"),
        (["0.1"], TypeError, r"action must be a real number .*got \['0.1'\] \(list\)"),
        (None, TypeError, r"action must be a real number .*got None \(NoneType\)"),
        (True, TypeError, r"action must be a real number .*got True \(bool\)"),
        (np.bool_(True), TypeError, r"action must be a real number .*got np.True_ \(bool\)"),
        (np.array([True]), TypeError, "action must be a real number .*got dtype bool"),
        (np.array(["0.5"]), TypeError, "action must be a real number .*got dtype <U3"),
        (np.array([None]), TypeError, "action must be a real number .*got dtype object"),
        (np.array([0.5j]), TypeError, "action must be a real number .*got dtype complex128"),
        (0.5 + 0j, TypeError, r"action must be a real number .*\(complex\)"),
        ([0.1, None], TypeError, r"action must be a real number .*got \[0.1, None\] \(list\)"),
        ({"heading": 0.1}, TypeError, r"action must be a real number .*\(dict\)"),
        ([[0.1], [0.2, 0.3]], ValueError, "action must be a real number or an array of them"),
        (np.zeros(2), ValueError, r"action must hold one value, shape \(1,\), got shape \(2,\)"),
        ([], ValueError, r"action must hold one value, shape \(1,\), got shape \(0,\)"),
        (np.nan, ValueError, r"action must be finite, got NaN"),
        ([-np.inf], ValueError, r"action must be finite, got -inf"),
        (10**400, ValueError, r"action must be finite, got inf"),
        (np.array([np.nan], np.float64), ValueError, r"action must be finite, got NaN"),
    ],
)
def test_bad_actions_are_refused_naming_the_argument(action: Any, error: type[Exception], message: str) -> None:
    env = ComPushEnv()
    env.reset(seed=0)
    with pytest.raises(error, match=message):
        env.step(action)
    # Refused before anything changed: the episode goes on.
    assert env._episode.time == 0.0
    env.step(np.zeros(1, np.float32))


@pytest.mark.parametrize(
    ("action", "value"),
    [
        (0.5, 0.5),
        (np.float32(0.5), 0.5),
        (np.float64(-0.5), -0.5),
        (np.int64(1), 1.0),
        (-3, -1.0),  # clipped
        (10**30, 1.0),  # a Python int beyond int64 (an object array for NumPy), clipped
        ([0.5], 0.5),
        ((0.5,), 0.5),
        (np.array(0.5), 0.5),
        (np.array([1], np.int8), 1.0),
        (np.array([0.5], np.float16), 0.5),
        (np.array([0.5], object), 0.5),
        (np.array([2**64 - 1], np.uint64), 1.0),
        (1e308, 1.0),
    ],
)
def test_real_number_actions_in_any_numeric_form(action: Any, value: float) -> None:
    env = ComPushEnv()
    env.reset(seed=0)
    obs = env.step(action)[0]
    assert obs[3] == np.float32(value * np.pi / 2)


def test_step_before_reset_or_after_the_end_needs_a_reset() -> None:
    # gymnasium.make's OrderEnforcing only guards the first reset; the raw env guards both.
    env = ComPushEnv(time_limit_s=0.1)
    with pytest.raises(ResetNeeded, match=r"step\(\) was called before reset\(\): call reset\(\)"):
        env.step(np.zeros(1, np.float32))
    env.reset(seed=0)
    _, term, trunc, _ = run_to_end(env, 0.5)
    assert trunc and not term
    with pytest.raises(ResetNeeded, match="after the episode was truncated: call reset") as caught:
        env.step(np.zeros(1, np.float32))
    # Gymnasium's error for the order, and compush's (a RuntimeError) for a refused step.
    assert isinstance(caught.value, gym.error.ResetNeeded)
    assert isinstance(caught.value, compush.SimulationError) and isinstance(caught.value, RuntimeError)
    env.reset()
    env.step(np.zeros(1, np.float32))


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"time_limit_s": "555"}, TypeError, r"time_limit_s must be a real number, got '555' \(str\)"),
        ({"time_limit_s": True}, TypeError, r"time_limit_s must be a real number, got True \(bool\)"),
        ({"time_limit_s": [5.0]}, TypeError, "time_limit_s must be a real number"),
        ({"time_limit_s": 0}, ValueError, "time_limit_s must be a finite number of seconds > 0, got 0"),
        ({"time_limit_s": np.nan}, ValueError, "time_limit_s must be a finite number of seconds > 0, got nan"),
        ({"render_mode": "ascii"}, ValueError, "render_mode must be one of"),
    ],
)
def test_bad_constructor_arguments(kwargs: dict[str, Any], error: type[Exception], message: str) -> None:
    with pytest.raises(error, match=message):
        ComPushEnv(**kwargs)


def test_time_limit_accepts_numpy_and_int() -> None:
    assert ComPushEnv(time_limit_s=np.float32(2.5)).time_limit_s == 2.5
    assert ComPushEnv(time_limit_s=np.int64(3)).time_limit_s == 3.0


def test_lab_com_is_the_composites() -> None:
    env = gym.make("ComPushLab-v0").unwrapped
    env.reset(seed=0, options={"com": (0.0, 0.0)})
    # Eq. 1: (m1 p1 + m2 p2) / (m1 + m2) with the 100 g weight at (60, -40) mm on the 165 g disk.
    expected = (0.1 * np.array([0.06, -0.04])) / 0.265
    assert env._episode.scene().com_true == pytest.approx(tuple(expected))  # type: ignore[attr-defined]


def run_to_end(env: gym.Env[Any, Any], action: float, limit: int = 100_000) -> tuple[float, bool, bool, dict[str, Any]]:
    total = 0.0
    for _ in range(limit):
        _, r, term, trunc, info = env.step(np.array([action], np.float32))
        total += float(r)
        assert info["reward_terms"]["error"] + info["reward_terms"]["time"] == r
        assert set(info) >= {"phase", "phase_ended", "time_s", "reward_terms"}
        if term or trunc:
            return total, term, trunc, info
    raise AssertionError("the episode did not end")


def test_termination_and_final_info() -> None:
    # CoM at the centroid: heading 0 passes through it at both attachment points, so both phases
    # converge after t_check and the estimate is exact.
    env = gym.make("ComPush-v0")
    env.reset(seed=0, options={"com": (0.0, 0.0)})
    total, term, trunc, info = run_to_end(env, 0.0)
    assert term and not trunc
    assert info["is_success"] is True
    assert info["com_true"].dtype == np.float64 and info["com_true"].shape == (2,)
    assert info["error_mm"] < 1.0 and info["error_pct"] < 1.0
    assert np.linalg.norm(info["com_estimate"] - info["com_true"]) * 1000 == pytest.approx(info["error_mm"])
    assert len(info["lines"]) == 2 and all(line["converged"] for line in info["lines"])
    assert info["lines"][1]["point"] == pytest.approx([0.0, 0.086])
    assert info["elapsed_s"] == pytest.approx(info["time_s"])
    assert info["elapsed_s"] < 10.0
    assert -0.1 < total < 0.0


def test_degenerate_estimate_is_nan() -> None:
    # Two attachment points 180 deg apart with the CoM at the centroid give the same line twice.
    env = ComPushEnv(attachments_deg=[0.0, 180.0])
    env.reset(seed=0, options={"com": (0.0, 0.0)})
    _, term, _, info = run_to_end(env, 0.0)
    assert term
    assert np.all(np.isnan(info["com_estimate"]))
    assert np.isnan(info["error_mm"]) and np.isnan(info["error_pct"])
    assert info["is_success"] is False
    assert info["reward_terms"]["error"] == -1.0


def test_truncation_by_the_env_time_limit() -> None:
    env = gym.make("ComPush-v0", time_limit_s=1.0)
    env.reset(seed=0)
    _, term, trunc, info = run_to_end(env, 0.7)
    assert trunc and not term
    assert info["time_s"] > 1.0 and info["time_s"] < 1.1
    assert info["is_success"] is False and np.all(np.isnan(info["com_estimate"]))
    assert info["com_true"].shape == (2,)


def test_episode_whose_phases_all_time_out_terminates_and_pays_its_error() -> None:
    """Regression: the default time limit was n_phases·phase_time_limit, which forgot the settling
    between phases, so an agent that never converged was truncated just before its last phase
    ended and never paid the error term (rewarding not converging)."""
    env = gym.make("ComPush-v0", task={"phase_time_limit": 4.0, "t_check": 1.0})
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    while True:
        _, _, term, trunc, info = env.step(rng.uniform(-1, 1, size=1).astype(np.float32))
        if term or trunc:
            break
    assert term and not trunc
    assert [line["converged"] for line in info["lines"]] == [False, False]
    assert info["reward_terms"]["error"] < 0.0


def test_bad_time_limit() -> None:
    with pytest.raises(ValueError, match="time_limit_s must be a finite number of seconds > 0, got -1"):
        ComPushEnv(time_limit_s=-1)


def test_scenario_argument_forms(tmp_path: Path) -> None:
    assert gym.make("ComPush-v0", scenario="paper-sim-3pt").unwrapped.scenario["name"] == "paper-sim-3pt"
    env = gym.make("ComPush-v0", scenario={"floor": {"mu": 0.2}}).unwrapped
    assert env.scenario["floor"]["mu"] == 0.2
    assert env.scenario["task"]["com_sampling"] is None  # `scenario` replaces the id's scenario
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"preset": "paper-lab", "task": {"phase_time_limit": 9.0}}))
    env = gym.make("ComPush-v0", scenario=str(path)).unwrapped
    assert env.scenario["name"] == "paper-lab" and env.time_limit_s == pytest.approx(2 * 9.0 + 5.0 + 0.02)
    # Overrides merge over the id's scenario and keep its CoM sampling.
    env = gym.make("ComPush-v0", floor={"mu": 0.2}).unwrapped
    assert env.scenario["floor"]["mu"] == 0.2 and env.scenario["task"]["com_sampling"] is not None


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"floor": {"mu": -0.1}}, r"floor\.mu"),
        ({"floor": {"muu": 0.1}}, r"`floor\.muu`: unknown field"),
        ({"scenario": "paper-moon"}, "unknown scenario preset"),
        ({"scenario": "missing/file.json"}, "cannot be read"),
    ],
)
def test_bad_scenarios_through_make(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        gym.make("ComPush-v0", **kwargs)


def test_bad_render_mode() -> None:
    with pytest.raises(ValueError, match="render_mode must be one of"):
        ComPushEnv(render_mode="ascii")


def test_rgb_array_render() -> None:
    pytest.importorskip("compush.env.render")
    env = gym.make("ComPush-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.array([0.3], np.float32))
    env.unwrapped.agent_bounds = (-0.5, 0.5)  # type: ignore[attr-defined]
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3


def test_render_without_mode_warns_and_returns_none() -> None:
    env = ComPushEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="without specifying any render mode"):
        assert env.render() is None


def test_step_after_termination_is_a_simulation_error() -> None:
    env = ComPushEnv()
    env.reset(seed=0, options={"com": (0.0, 0.0)})
    run_to_end(env, 0.0)
    with pytest.raises(compush.SimulationError, match="call reset"):
        env.step(np.zeros(1, np.float32))


def test_public_api() -> None:
    for name in ("ComPushEnv", "Simulator", "ConfigError", "SimulationError", "load_scenario", "PRESETS"):
        assert hasattr(compush, name)
    assert isinstance(compush.__version__, str) and compush.__version__[0].isdigit()


@pytest.mark.parametrize("env_id", ["ComPush-v0", "ComPush-v1"])
def test_env_step_in_the_core_equals_clip_scale_and_step(env_id: str) -> None:
    """The env's step runs in the core (``Episode.env_step``): action check, clip, scaling to a
    heading, time limit and per-step info. It must give what clipping and scaling in Python and
    stepping by heading gave, bit for bit, for in-range, out-of-range, float32, float64 and
    Python-float actions."""
    env = ComPushEnv(scenario=compush.ENV_IDS[env_id])
    twin = ComPushEnv(scenario=compush.ENV_IDS[env_id])
    env.reset(seed=3)
    twin.reset(seed=3)
    rng = np.random.default_rng(0)
    episode, limit = twin._episode, twin.time_limit_s
    for k in range(300):
        value = float(rng.uniform(-1.5, 1.5))
        action: Any = [np.array([value], np.float32), np.array([value]), value][k % 3]
        obs, reward, terminated, truncated, info = env.step(action)
        a = float(np.asarray(action, np.float64).reshape(-1)[0])
        o, r_error, r_time, term, phase_ended = episode.step(min(max(a, -1.0), 1.0) * compush.env.single.HEADING_SCALE)
        assert obs.tobytes() == o.tobytes()
        assert obs.dtype == np.float32 and obs.shape == (8,)
        assert reward == r_error + r_time and terminated == term
        assert truncated == (not term and episode.time > limit)
        assert info["reward_terms"] == {"error": r_error, "time": r_time}
        assert (info["phase"], info["phase_ended"], info["time_s"]) == (episode.phase, phase_ended, episode.time)
        if terminated or truncated:
            assert "error_mm" in info
            break
        assert "error_mm" not in info


def test_float_actions_of_any_width_and_byte_order_step_as_float32() -> None:
    """The core takes native float32/float64 arrays of shape (1,) directly; other float arrays
    (big-endian, float16) go through numpy's conversion. All step like the float32 action."""
    value = 0.3
    forms = [np.array([value], ">f4"), np.array([value], np.float16), np.array([value], ">f8"), value]
    for form in forms:
        env = ComPushEnv()
        env.reset(seed=2)
        want = float(np.asarray(form).astype(np.float64)[0]) if isinstance(form, np.ndarray) else value
        got = env.step(form)[0]
        twin = ComPushEnv()
        twin.reset(seed=2)
        assert got.tobytes() == twin.step(np.array([want]))[0].tobytes(), form
    env = ComPushEnv()
    env.reset(seed=2)
    with pytest.raises(ValueError, match=r"shape \(1,\), got shape \(1, 1\)"):
        env.step(np.array([[value]], ">f8"))
