"""The native vector env: Gymnasium's vector contract, and equality with N single envs.

The reference for "N single envs" is Gymnasium's own ``SyncVectorEnv`` over ``ComPushEnv``:
it defines what each autoreset mode means (which observation, reward and info a reset step
returns). The native env must give the same arrays bit for bit, infos included, across
terminations, truncations and autoresets.
"""

from __future__ import annotations

import copy
import math
import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import compush
from compush import ComPushEnv
from compush.env.single import ResetNeeded
from compush.env.vector import ComPushVectorEnv

#: Short phases, so that an episode ends within a few hundred steps; CoM drawn per episode.
SHORT: dict[str, Any] = {
    "preset": "fast-push",
    "task": {"phase_time_limit": 4.0, "t_check": 1.0, "com_sampling": {"radius": 0.0286}},
}
#: The same with another friction coefficient: per-env scenarios.
SHORT_MU: dict[str, Any] = {**SHORT, "floor": {"mu": 0.2}}
#: Per-env time limits: sub-env 1 is truncated before its second phase can end.
LIMITS = [60.0, 5.0, 60.0]


def assert_same(a: Any, b: Any, path: str = "") -> None:
    """Recursive bit-for-bit equality of step outputs and vector infos (NaN equals NaN)."""
    if isinstance(a, dict):
        assert isinstance(b, dict), path
        assert sorted(a) == sorted(b), f"{path}: keys {sorted(a)} != {sorted(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{path}/{k}")
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert isinstance(b, np.ndarray) and b.dtype == object and a.shape == b.shape, path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, list | tuple):
        assert isinstance(b, list | tuple) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray), f"{path}: {type(b)}"
        assert (a.dtype, a.shape) == (b.dtype, b.shape), f"{path}: {a.dtype}{a.shape} != {b.dtype}{b.shape}"
        assert np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"), f"{path}: {a} != {b}"
    elif isinstance(a, float) and math.isnan(a):
        assert isinstance(b, float) and math.isnan(b), path
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def reference(mode: AutoresetMode) -> SyncVectorEnv:
    scenarios = [SHORT, SHORT_MU, SHORT]
    return SyncVectorEnv(
        [lambda s=s, t=t: ComPushEnv(scenario=s, time_limit_s=t) for s, t in zip(scenarios, LIMITS, strict=True)],
        autoreset_mode=mode,
    )


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_equals_single_envs_bit_for_bit_across_autoresets(mode: AutoresetMode) -> None:
    ref = reference(mode)
    vec = ComPushVectorEnv(3, scenario=[SHORT, SHORT_MU, SHORT], time_limit_s=LIMITS, autoreset_mode=mode)
    assert_same(ref.reset(seed=11), vec.reset(seed=11))
    rng = np.random.default_rng(0)
    terminated = truncated = phase_ends = 0
    for t in range(700):
        # Small headings near the CoM line, redrawn now and then, so that phases can converge.
        if t % 60 == 0:
            actions = rng.uniform(-0.1, 0.1, (3, 1)).astype(np.float32)
        expected, got = ref.step(actions), vec.step(actions)
        for name, x, y in zip(("obs", "reward", "terminated", "truncated", "info"), expected, got, strict=True):
            assert_same(x, y, f"step {t} {name}")
        terminated += int(expected[2].sum())
        truncated += int(expected[3].sum())
        info = expected[4].get("final_info", expected[4])
        phase_ends += int(np.sum(info.get("phase_ended", 0)))
    # The run covered what it claims to: both kinds of episode end, and autoresets after them.
    assert terminated >= 2
    assert truncated >= 1
    assert phase_ends >= 2


def test_sub_env_i_follows_a_single_env_seeded_seed_plus_i() -> None:
    n, seed = 4, 123
    vec = ComPushVectorEnv(n, scenario=SHORT)
    singles = [ComPushEnv(scenario=SHORT) for _ in range(n)]
    obs, _ = vec.reset(seed=seed)
    for i, env in enumerate(singles):
        o, _ = env.reset(seed=seed + i)
        np.testing.assert_array_equal(obs[i], o)
    actions = np.linspace(-0.2, 0.2, n, dtype=np.float32).reshape(n, 1)
    for _ in range(150):
        obs, rewards, _, _, _ = vec.step(actions)
        for i, env in enumerate(singles):
            o, r, *_ = env.step(actions[i])
            np.testing.assert_array_equal(obs[i], o)
            assert rewards[i] == r


def test_make_vec_returns_the_native_class_with_batched_spaces() -> None:
    venv = gym.make_vec("ComPush-v0", num_envs=4)
    env = venv.unwrapped
    assert isinstance(env, ComPushVectorEnv)
    assert env.num_envs == 4
    assert env.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert env.single_action_space == gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    assert env.action_space.shape == (4, 1)
    assert env.action_space.dtype == np.float32
    single = gym.make("ComPush-v0")
    assert env.single_observation_space == single.observation_space
    assert env.observation_space.shape == (4, 8)
    assert env.observation_space.dtype == np.float32
    obs, info = venv.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (4, 8) and obs.flags.c_contiguous
    assert env.observation_space.contains(obs)
    assert info["_phase"].all()
    obs, rewards, terminated, truncated, info = venv.step(env.action_space.sample())
    assert env.observation_space.contains(obs)
    assert rewards.dtype == np.float64 and rewards.shape == (4,)
    assert terminated.dtype == np.bool_ and truncated.dtype == np.bool_
    np.testing.assert_array_equal(rewards, info["reward_terms"]["error"] + info["reward_terms"]["time"])
    assert info["_reward_terms"].all()
    # The single env's registration kwargs (the id's scenario) reach the vector env.
    assert env.scenarios[0]["task"]["com_sampling"] == single.unwrapped.scenario["task"]["com_sampling"]


def test_same_step_mode_by_keyword_and_by_string() -> None:
    for mode in (AutoresetMode.SAME_STEP, "SameStep", "same_step"):
        env = gym.make_vec("ComPush-v0", num_envs=2, autoreset_mode=mode)
        assert env.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    with pytest.raises(ValueError, match="autoreset_mode"):
        ComPushVectorEnv(2, autoreset_mode="sometimes")


def test_same_step_gives_final_obs_and_final_info() -> None:
    vec = ComPushVectorEnv(2, scenario=SHORT, autoreset_mode=AutoresetMode.SAME_STEP)
    vec.reset(seed=1)
    for _ in range(2000):
        obs, _, terminated, truncated, info = vec.step(np.zeros((2, 1), np.float32))
        ended = terminated | truncated
        if ended.any():
            break
    else:
        pytest.fail("no episode ended")
    i = int(np.flatnonzero(ended)[0])
    assert info["_final_obs"][i] and info["_final_info"][i]
    assert info["final_obs"][i].shape == (8,)
    final = info["final_info"]
    assert final["_is_success"][i]
    assert final["com_estimate"].shape == (2, 2)
    assert np.isfinite(final["error_mm"][i])
    # The returned observation is the next episode's first one.
    assert info["time_s"][i] == 0.0 and info["phase"][i] == 0
    assert obs[i, 5] == 0.0  # phase_fraction


def test_nan_action_raises_naming_it() -> None:
    vec = ComPushVectorEnv(3)
    vec.reset(seed=0)
    actions = np.zeros((3, 1), np.float32)
    actions[1] = np.nan
    with pytest.raises(ValueError, match="nan"):
        vec.step(actions)
    actions[1] = np.inf
    with pytest.raises(ValueError, match="inf"):
        vec.step(actions)
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((2, 1), np.float32))


def test_step_before_reset_raises() -> None:
    with pytest.raises(ResetNeeded, match=r"step\(\) was called before reset\(\)") as caught:
        ComPushVectorEnv(2).step(np.zeros((2, 1), np.float32))
    assert isinstance(caught.value, gym.error.ResetNeeded) and isinstance(caught.value, RuntimeError)


def test_out_of_range_actions_are_clipped() -> None:
    vec = ComPushVectorEnv(2)
    vec.reset(seed=0)
    obs, *_ = vec.step(np.array([[5.0], [-5.0]], np.float32))
    np.testing.assert_allclose(obs[:, 3], [math.pi / 2, -math.pi / 2], rtol=1e-6)


def test_reset_com_option_single_and_per_env() -> None:
    vec = ComPushVectorEnv(3)
    vec.reset(seed=0, options={"com": (0.01, -0.02)})
    for i in range(3):
        assert vec.scene(i).com_true == pytest.approx((0.01, -0.02))
    coms = [(0.0, 0.01), None, (-0.015, 0.0)]
    vec.reset(seed=0, options={"com": coms})
    assert vec.scene(0).com_true == pytest.approx(coms[0])
    assert vec.scene(2).com_true == pytest.approx(coms[2])
    vec.reset(seed=0, options={"com": np.array([[0.0, 0.0], [0.01, 0.0], [0.0, 0.01]])})
    assert vec.scene(1).com_true == pytest.approx((0.01, 0.0))
    with pytest.raises(ValueError, match="com"):
        vec.reset(options={"com": [(0.0, 0.0)] * 2})
    with pytest.raises(compush.ConfigError):
        vec.reset(options={"com": (1.0, 1.0)})  # outside the disk
    with pytest.raises(ValueError, match="unknown reset option"):
        vec.reset(options={"colour": "red"})


def test_seed_list_and_seed_int_agree() -> None:
    a, b = ComPushVectorEnv(3), ComPushVectorEnv(3)
    obs_a, _ = a.reset(seed=7)
    obs_b, _ = b.reset(seed=[7, 8, 9])
    np.testing.assert_array_equal(obs_a, obs_b)
    for i in range(3):
        assert a.scene(i).com_true == b.scene(i).com_true
    with pytest.raises(ValueError, match="one seed per sub-env"):
        a.reset(seed=[1, 2])


def test_per_env_scenarios() -> None:
    vec = ComPushVectorEnv(2, scenario=["paper-sim", "paper-sim-3pt"])
    assert [len(s["attachments_deg"]) for s in vec.scenarios] == [2, 3]
    np.testing.assert_allclose(vec.time_limit_s, [2 * 120 + 5 + 0.02, 3 * 120 + 2 * 5 + 0.02])
    with pytest.raises(ValueError, match="one per sub-env"):
        ComPushVectorEnv(3, scenario=["paper-sim", "paper-sim"])


def test_disabled_mode_needs_reset_mask() -> None:
    vec = ComPushVectorEnv(2, scenario=SHORT, time_limit_s=[0.1, 60.0], autoreset_mode=AutoresetMode.DISABLED)
    vec.reset(seed=0)
    actions = np.zeros((2, 1), np.float32)
    for _ in range(20):
        _, _, _, truncated, _ = vec.step(actions)
        if truncated[0]:
            break
    assert truncated[0] and not truncated[1]
    with pytest.raises(RuntimeError, match="reset_mask"):
        vec.step(actions)
    _, info = vec.reset(options={"reset_mask": np.array([True, False])})
    assert info["_phase"].tolist() == [True, False]
    vec.step(actions)


def test_render_gives_one_frame_per_sub_env() -> None:
    vec = ComPushVectorEnv(2, render_mode="rgb_array")
    vec.reset(seed=0)
    frames = vec.render()
    assert frames is not None and len(frames) == 2
    assert all(f.shape == (400, 400, 3) and f.dtype == np.uint8 for f in frames)
    np.testing.assert_array_equal(frames[1], vec.render_env(1))


def test_works_under_gymnasium_vector_wrappers() -> None:
    from gymnasium.wrappers.vector import NormalizeObservation, RecordEpisodeStatistics

    venv = RecordEpisodeStatistics(NormalizeObservation(gym.make_vec("ComPush-v0", num_envs=2, task=SHORT["task"])))
    venv.reset(seed=0)
    returns = np.zeros(2)
    for _ in range(2000):
        _, rewards, terminated, truncated, info = venv.step(np.zeros((2, 1), np.float32))
        returns += rewards
        if "episode" in info:
            ended = info["_episode"]
            assert (terminated | truncated)[ended].all()
            np.testing.assert_allclose(info["episode"]["r"][ended], returns[ended], rtol=1e-6)
            return
    pytest.fail("no episode ended")


# -- arguments: what is not what the signature says is refused, naming it ------------------------


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"num_envs": True}, TypeError, r"num_envs must be an integer >= 1, got True \(bool\)"),
        ({"num_envs": 2.0}, TypeError, r"num_envs must be an integer >= 1, got 2.0 \(float\)"),
        ({"num_envs": "2"}, TypeError, r"num_envs must be an integer >= 1, got '2' \(str\)"),
        ({"num_envs": 0}, ValueError, "num_envs must be an integer >= 1, got 0"),
        ({"max_episode_steps": True}, TypeError, r"max_episode_steps must be an integer >= 1, got True \(bool\)"),
        ({"max_episode_steps": 5.0}, TypeError, r"max_episode_steps must be an integer >= 1, got 5.0 \(float\)"),
        ({"max_episode_steps": 0}, ValueError, "max_episode_steps must be an integer >= 1, got 0"),
        ({"time_limit_s": "555"}, TypeError, r"time_limit_s must be a number, a sequence of 3 or None, got '555'"),
        ({"time_limit_s": b"555"}, TypeError, "time_limit_s must be a number, a sequence of 3 or None"),
        ({"time_limit_s": {5.0, 6.0, 7.0}}, TypeError, r"time_limit_s must be .*\(set\)"),
        ({"time_limit_s": True}, TypeError, r"time_limit_s must be .*got True \(bool\)"),
        ({"time_limit_s": ["5", 5, 5]}, TypeError, r"time_limit_s\[0\] must be a real number, got '5' \(str\)"),
        ({"time_limit_s": [5.0, None, 5.0]}, TypeError, r"time_limit_s\[1\] must be a real number, got None"),
        (
            {"time_limit_s": [5.0, 5.0]},
            ValueError,
            r"time_limit_s: a sequence needs one limit per sub-env \(3\), got 2",
        ),
        ({"time_limit_s": [5.0, -1.0, 5.0]}, ValueError, "time_limit_s must be a finite number of seconds > 0, got -1"),
        ({"autoreset_mode": 1}, ValueError, "autoreset_mode must be an AutoresetMode or one of"),
    ],
)
def test_bad_constructor_arguments(kwargs: dict[str, Any], error: type[Exception], message: str) -> None:
    with pytest.raises(error, match=message):
        ComPushVectorEnv(**{"num_envs": 3, **kwargs})


def test_integer_arguments_accept_numpy_integers() -> None:
    vec = ComPushVectorEnv(np.int64(3), max_episode_steps=np.int64(5), time_limit_s=np.array([5.0, 6, 7]))
    assert (vec.num_envs, vec.max_episode_steps) == (3, 5)
    assert type(vec.num_envs) is int and type(vec.max_episode_steps) is int
    np.testing.assert_array_equal(vec.time_limit_s, [5.0, 6.0, 7.0])
    vec.reset(seed=0)
    for _ in range(5):
        truncated = vec.step(np.zeros(3))[3]
    assert truncated.all()
    # Through make_vec too, which passes max_episode_steps on.
    venv = gym.make_vec("ComPush-v0", num_envs=np.int64(2), max_episode_steps=np.int64(4))
    assert venv.unwrapped.max_episode_steps == 4  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"seed": "abc"}, TypeError, r"seed must be an integer >= 0, got 'abc' \(str\)"),
        ({"seed": b"abc"}, TypeError, "seed must be an integer >= 0"),
        ({"seed": 1.5}, TypeError, r"seed must be an integer >= 0, got 1.5 \(float\)"),
        ({"seed": True}, TypeError, r"seed must be an integer >= 0, got True \(bool\)"),
        ({"seed": -1}, ValueError, "seed must be an integer >= 0, got -1"),
        ({"seed": {1, 2, 3}}, TypeError, r"seed must be an integer >= 0, got \{1, 2, 3\} \(set\)"),
        ({"seed": [1, "2", 3]}, TypeError, r"seed\[1\] must be an integer >= 0, got '2' \(str\)"),
        ({"seed": [True, 1, 2]}, TypeError, r"seed\[0\] must be an integer >= 0, got True \(bool\)"),
        ({"seed": [1, 2.0, 3]}, TypeError, r"seed\[1\] must be an integer >= 0, got 2.0 \(float\)"),
        ({"seed": np.array([1.0, 2.0, 3.0])}, TypeError, r"seed\[0\] must be an integer >= 0, got np.float64\(1.0\)"),
        ({"seed": [1, 2]}, ValueError, r"seed: a sequence needs one seed per sub-env \(3\), got 2"),
        ({"options": [("com", None)]}, TypeError, r"options must be a dict or None, got .* \(list\)"),
        (
            {"options": {"reset_mask": ["no"] * 3}},
            TypeError,
            r"reset_mask must be a bool array of shape \(3,\), got dtype <U2",
        ),
        ({"options": {"reset_mask": [1, 0, 1]}}, TypeError, r"reset_mask must be a bool array .*got dtype int64"),
        (
            {"options": {"reset_mask": np.ones(3, np.uint8)}},
            TypeError,
            "reset_mask must be a bool array .*got dtype uint8",
        ),
        (
            {"options": {"reset_mask": [True, None, False]}},
            TypeError,
            "reset_mask must be a bool array .*got dtype object",
        ),
        (
            {"options": {"reset_mask": np.ones(2, bool)}},
            ValueError,
            r"reset_mask must be a bool array of shape \(3,\), got shape \(2,\)",
        ),
        (
            {"options": {"reset_mask": True}},
            ValueError,
            r"reset_mask must be a bool array of shape \(3,\), got shape \(\)",
        ),
        (
            {"options": {"reset_mask": [[True], [False, True]]}},
            ValueError,
            r"reset_mask must be a bool array of shape \(3,\)",
        ),
        ({"options": {"com": {0.0, 0.01}}}, TypeError, r"`com` must be one \(x, y\) or one per sub-env .*\(set\)"),
        ({"options": {"com": {"x": 0.0, "y": 0.0}}}, TypeError, r"`com` must be one \(x, y\) .*\(dict\)"),
        ({"options": {"com": "ab"}}, TypeError, r"`com` must be one \(x, y\) .*'ab' \(str\)"),
        ({"options": {"com": [(0.0, 0.0)] * 2}}, ValueError, r"`com` must be one \(x, y\) .*got 2 entries"),
        ({"options": {"com": [(0.0, 0.0), {0.0, 0.01}, None]}}, TypeError, r"`com\[1\]` must be two finite numbers"),
        ({"options": {"com": [(0.0, 0.0), ("0", 0.0), None]}}, TypeError, r"`com\[1\]` .*the value '0' \(str\)"),
        ({"options": {"com": np.zeros((3, 3))}}, ValueError, r"`com` must be one \(x, y\) .*shape \(3, 3\)"),
        ({"options": {"com": np.array([np.nan, 0.0])}}, compush.ConfigError, "`com` must be two finite numbers"),
    ],
)
def test_bad_reset_arguments(kwargs: dict[str, Any], error: type[Exception], message: str) -> None:
    vec = ComPushVectorEnv(3, scenario=SHORT)
    vec.reset(seed=4)
    snapshots = [vec.snapshot(i) for i in range(3)]
    with pytest.raises(error, match=message):
        vec.reset(**kwargs)
    # Refused before anything changed.
    assert [vec.snapshot(i) for i in range(3)] == snapshots


def test_seed_forms_agree() -> None:
    ref = ComPushVectorEnv(3).reset(seed=7)[0]
    for seed in (np.int64(7), [7, 8, 9], (7, np.int32(8), np.uint64(9)), np.array([7, 8, 9]), range(7, 10)):
        np.testing.assert_array_equal(ComPushVectorEnv(3).reset(seed=seed)[0], ref)  # type: ignore[arg-type]


def test_reset_mask_forms() -> None:
    vec = ComPushVectorEnv(3, scenario=SHORT)
    vec.reset(seed=0)
    for _ in range(5):
        vec.step(np.zeros(3))
    for mask in ([True, False, True], (np.True_, np.False_, np.True_), np.array([True, False, True])):
        _, info = vec.reset(options={"reset_mask": mask})
        assert info["_phase"].tolist() == [True, False, True]
        assert vec.scene(1).time > 0.0 and vec.scene(0).time == 0.0


@pytest.mark.parametrize(
    ("actions", "error", "message"),
    [
        (
            np.full((3, 1), "0.5"),
            TypeError,
            r"actions must be a real number or a numeric array \(int or float\), got dtype <U3",
        ),
        ([["0.1"]] * 3, TypeError, r"actions must be a real number .*got \[\['0.1'\], \['0.1'\], \['0.1'\]\] \(list\)"),
        (None, TypeError, r"actions must be a real number .*got None \(NoneType\)"),
        ([None] * 3, TypeError, r"actions must be a real number .*got \[None, None, None\] \(list\)"),
        (np.ones((3, 1), bool), TypeError, "actions must be a real number .*got dtype bool"),
        ([True, False, True], TypeError, r"actions must be a real number .*\(list\)"),
        (np.zeros((3, 1), complex), TypeError, "actions must be a real number .*got dtype complex128"),
        (np.array([0.1, "x", 0.2], dtype=object), TypeError, "actions must be a real number .*got dtype object"),
        ([[0.1], [0.2, 0.3], [0.4]], ValueError, "actions must be a real number or an array of them"),
        (np.zeros((2, 1)), ValueError, r"actions must have shape \(3, 1\) or \(3,\), got shape \(2, 1\)"),
        (0.5, ValueError, r"actions must have shape \(3, 1\) or \(3,\), got shape \(\)"),
        ([0.1, np.nan, 0.2], ValueError, r"actions must be finite numbers in \[-1, 1\], got nan for sub-env 1"),
        ([0.1, 0.2, 10**400], ValueError, r"actions must be finite numbers in \[-1, 1\], got inf for sub-env 2"),
    ],
)
def test_bad_actions_are_refused_naming_the_argument(actions: Any, error: type[Exception], message: str) -> None:
    vec = ComPushVectorEnv(3)
    vec.reset(seed=0)
    with pytest.raises(error, match=message):
        vec.step(actions)
    assert vec.scene(0).time == 0.0  # nothing was stepped
    vec.step(np.zeros((3, 1), np.float32))


@pytest.mark.parametrize(
    "actions",
    [
        np.array([[0.5], [-0.25], [1.0]], np.float32),
        [0.5, -0.25, 1.0],
        [[0.5], [-0.25], [1.0]],
        np.array([0.5, -0.25, 1.0], np.float16),
        np.array([0.5, -0.25, 1], object),
        [0.5, -0.25, 10**30],  # clipped
        np.array([0.5, -0.25, 3.0]),  # clipped
    ],
)
def test_numeric_actions_in_any_form(actions: Any) -> None:
    vec = ComPushVectorEnv(3)
    vec.reset(seed=0)
    obs = vec.step(actions)[0]
    np.testing.assert_array_equal(obs[:, 3], (np.array([0.5, -0.25, 1.0]) * np.pi / 2).astype(np.float32))


def test_integer_actions() -> None:
    vec = ComPushVectorEnv(3)
    vec.reset(seed=0)
    obs = vec.step(np.array([[1], [0], [-1]], np.int64))[0]
    np.testing.assert_array_equal(obs[:, 3], np.float32([np.pi / 2, 0.0, -np.pi / 2]))


def test_returned_arrays_are_not_overwritten_by_later_calls() -> None:
    # As SyncVectorEnv(copy=True): every array a call returns is the caller's to keep.
    vec = ComPushVectorEnv(2, scenario=SHORT, autoreset_mode=AutoresetMode.SAME_STEP)
    first = vec.reset(seed=0)
    kept = copy.deepcopy(first)
    out = vec.step(np.full(2, 0.3))
    kept_step = copy.deepcopy(out)
    for _ in range(3):
        vec.step(np.full(2, -0.6))
    vec.reset(seed=1)
    assert_same(first, kept)
    assert_same(out, kept_step)


# -- pickling: a copy continues bit for bit ------------------------------------------------------


@pytest.mark.parametrize("deep", [False, True])
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED])
def test_pickle_and_deepcopy_mid_episode_continue_bit_for_bit(mode: AutoresetMode, deep: bool) -> None:
    def make() -> ComPushVectorEnv:
        return ComPushVectorEnv(
            3, scenario=[SHORT, SHORT_MU, SHORT], time_limit_s=LIMITS, autoreset_mode=mode, max_episode_steps=320
        )

    env = make()
    env.reset(seed=3)
    rng = np.random.default_rng(5)
    actions = rng.uniform(-0.1, 0.1, (700, 3, 1)).astype(np.float32)
    ended_before = 0

    def step(e: ComPushVectorEnv, a: np.ndarray) -> tuple[Any, Any]:
        """The step's outputs, and in DISABLED mode those of the reset of the sub-envs that ended."""
        out = e.step(a)
        ended = out[2] | out[3]
        if mode == AutoresetMode.DISABLED and ended.any():
            # Unseeded: each sub-env's generator draws the next episode's seed.
            return out, e.reset(options={"reset_mask": ended})
        return out, None

    for a in actions[:260]:
        out, _ = step(env, a)
        ended_before += int((out[2] | out[3]).sum())
    clone = copy.deepcopy(env) if deep else pickle.loads(pickle.dumps(env))
    assert isinstance(clone, ComPushVectorEnv) and clone is not env
    ends = 0
    for t, a in enumerate(actions[260:]):
        expected, got = step(env, a), step(clone, a)
        assert_same(expected, got, f"step {t}")
        ends += int((expected[0][2] | expected[0][3]).sum())
    assert ended_before >= 1 and ends >= 2, "no autoreset after the copy: lengthen the run"
    # The generators travelled too: the next unseeded resets agree, and so do the snapshots.
    assert_same(env.reset(), clone.reset())
    assert [env.snapshot(i) for i in range(3)] == [clone.snapshot(i) for i in range(3)]
    # And the copy is independent: stepping it leaves the original alone.
    before = [env.snapshot(i) for i in range(3)]
    clone.step(np.zeros(3))
    assert [env.snapshot(i) for i in range(3)] == before


def test_pickle_before_reset_and_through_make_vec() -> None:
    fresh = pickle.loads(pickle.dumps(ComPushVectorEnv(2)))
    with pytest.raises(ResetNeeded):
        fresh.step(np.zeros(2))
    venv = gym.make_vec("ComPush-v0", num_envs=2, task=SHORT["task"])
    venv.reset(seed=1)
    venv.step(np.full((2, 1), 0.2, np.float32))
    clone = copy.deepcopy(venv)
    a = np.full((2, 1), -0.1, np.float32)
    assert_same(venv.step(a), clone.step(a))


def test_each_distinct_scenario_is_validated_once(monkeypatch: pytest.MonkeyPatch) -> None:
    from compush import _core
    from compush.sim import scenario as scenario_module

    built: list[str] = []
    real_model = _core.Model

    def counting_model(text: str) -> _core.Model:
        built.append(text)
        return real_model(text)

    def refuse(*_: object) -> str:
        raise AssertionError("validate_scenario was called: the scenario was validated twice")

    monkeypatch.setattr(scenario_module._core, "Model", counting_model)
    monkeypatch.setattr(scenario_module._core, "validate_scenario", refuse)
    one = {"task": {"phase_time_limit": 4.0}}
    vec = ComPushVectorEnv(6, scenario=one)
    assert len(built) == 1  # one model for six sub-envs, shared by the batch
    built.clear()
    other = {"floor": {"mu": 0.2}}
    mixed = ComPushVectorEnv(3, scenario=[one, other, one])
    assert len(built) == 2
    assert [s["floor"]["mu"] for s in mixed.scenarios] == [
        vec.scenarios[0]["floor"]["mu"],
        0.2,
        vec.scenarios[0]["floor"]["mu"],
    ]
    built.clear()
    ComPushEnv(scenario=one)
    assert len(built) == 1


def test_default_time_limit_is_the_single_envs() -> None:
    # The docstring's default: every phase limit, the settling between phases, one control step.
    scenario = {"task": {"phase_time_limit": 4.0, "settle_time_limit": 2.5}}
    vec = ComPushVectorEnv(2, scenario=scenario)
    single = ComPushEnv(scenario=scenario)
    assert list(vec.time_limit_s) == [single.time_limit_s] * 2 == [2 * 4.0 + 2.5 + 0.02] * 2


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_copy_false_returns_the_envs_own_buffers_with_the_same_values(mode: AutoresetMode) -> None:
    """``copy=False`` (as Gymnasium's ``SyncVectorEnv``) hands out the buffers the core writes in
    place, no per-step allocation of them, and changes no value: the same run with copies agrees
    bit for bit, across autoresets."""
    fresh = ComPushVectorEnv(3, scenario=SHORT, time_limit_s=0.3, autoreset_mode=mode)
    shared = ComPushVectorEnv(3, scenario=SHORT, time_limit_s=0.3, autoreset_mode=mode, copy=False)
    obs_a, _ = fresh.reset(seed=5)
    obs_b, _ = shared.reset(seed=5)
    assert_same(obs_a, obs_b)
    buffers = None
    ended = 0
    rng = np.random.default_rng(1)
    for t in range(40):
        actions = rng.uniform(-1, 1, (3, 1)).astype(np.float32)
        a, b = fresh.step(actions), shared.step(actions)
        for name, x, y in zip(("obs", "reward", "terminated", "truncated", "info"), a, b, strict=True):
            assert_same(x, y, f"step {t} {name}")
        if buffers is None:
            buffers = b[:3]
        # The same objects every step: nothing was allocated for them.
        assert all(x is y for x, y in zip(b[:3], buffers, strict=True))
        ended += int(a[2].sum() + a[3].sum())
    assert ended >= 3, "the run covered autoresets"
    with pytest.raises(TypeError, match="copy must be a bool"):
        ComPushVectorEnv(2, copy="no")
