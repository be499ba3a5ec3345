"""The unseen-payloads track: ``ComPushUnseen-v1`` (train split) and ``ComPushUnseenTest-v1`` (test split).

Each reset runs one scenario of the ``unseen-v1`` family's split (a drawn payload and floor on
the study's simulation); a seed fixes the scenario and the episode bit for bit; the native vector
env draws per sub-env, reports the draw in ``info``, and equals single envs seeded alike; the
test id never runs a train scenario, nor the train id a test one; the evaluator and the scripted
searchers run on it.
"""

from __future__ import annotations

import copy
import json
import math
import pickle
import re
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import compush
from compush import ComPushEnv, ConfigError, _core
from compush.agents.secant import SecantSearchAgent
from compush.baselines import BinarySearchAgent
from compush.bench.agent_specs import load_agent
from compush.cli.commands import main
from compush.env.vector import ComPushVectorEnv
from compush.sim.args import UsageError
from compush.sim.scenario import load_model, load_scenario

TRAIN, TEST = "ComPushUnseen-v1", "ComPushUnseenTest-v1"


def unseen(split: str, **task: Any) -> dict[str, Any]:
    """The unseen ids' scenario with some task fields changed (short phases keep tests quick)."""
    return {"preset": "paper-sim", "task": {"payload_family": {"name": "unseen-v1", "split": split}, **task}}


#: Short phases, so that episodes end within a few hundred steps.
SHORT_TRAIN = unseen("train", phase_time_limit=4.0, t_check=1.0)
SHORT_TEST = unseen("test", phase_time_limit=4.0, t_check=1.0)


def family(split_env: str) -> _core.PayloadFamily:
    """The core's family over the id's base scenario, made apart from the env's."""
    model = load_model(compush.ENV_IDS[split_env])
    return _core.PayloadFamily(_core.family_json("unseen-v1"), model)


def episode_scenario(env: gym.Env[Any, Any]) -> dict[str, Any]:
    """The scenario the env's core episode runs now."""
    return json.loads(env.unwrapped._episode.scenario_json)  # type: ignore[attr-defined]


def play(env: gym.Env[Any, Any], seed: int, agent: Any) -> tuple[list[Any], dict[str, Any], dict[str, Any]]:
    """One episode of ``agent``: every step's output (observations as bytes), and the reset's and
    the final step's infos."""
    obs, reset_info = env.reset(seed=seed)
    trace: list[Any] = [obs.tobytes()]
    state: Any = None
    start = np.ones(1, dtype=bool)
    while True:
        action, state = agent.predict(obs, state=state, episode_start=start)
        start = np.zeros(1, dtype=bool)
        obs, reward, terminated, truncated, info = env.step(action)
        trace.append((obs.tobytes(), reward, terminated, truncated))
        if terminated or truncated:
            return trace, reset_info, info


def assert_same(a: Any, b: Any, path: str = "") -> None:
    """Bit-for-bit equality of step outputs and (vector) infos; NaN equals NaN (as test_vector's)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and sorted(a) == sorted(b), f"{path}: keys {sorted(a)} != {sorted(b)}"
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
        assert isinstance(b, np.ndarray) and (a.dtype, a.shape) == (b.dtype, b.shape), f"{path}: {a!r} {b!r}"
        assert np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"), f"{path}: {a} != {b}"
    elif isinstance(a, float) and math.isnan(a):
        assert isinstance(b, float) and math.isnan(b), path
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


def test_a_seed_fixes_the_scenario_and_the_episode_bit_for_bit() -> None:
    first, second = gym.make(TRAIN), gym.make(TRAIN)
    a = play(first, 7, SecantSearchAgent())
    b = play(second, 7, SecantSearchAgent())
    assert_same(a, b)
    trace, reset_info, final = a
    # The draw is in the reset info and, the same, in the final step's.
    assert reset_info["split"] == final["split"] == "train"
    assert reset_info["scenario_index"] == final["scenario_index"]
    assert reset_info["payload"] == final["payload"]
    # Another seed, another scenario (and another trajectory).
    other = play(first, 8, SecantSearchAgent())
    assert other[1]["scenario_index"] != reset_info["scenario_index"]
    assert other[0] != trace
    # The same seed again on a used env: the same episode.
    assert_same(play(first, 7, SecantSearchAgent()), a)


def test_the_draw_in_info_describes_the_scenario_the_episode_runs() -> None:
    env = gym.make(TEST)
    trace, info, final = play(env, 3, SecantSearchAgent())
    scenario = episode_scenario(env)
    payload = info["payload"]
    assert payload["shape"] == scenario["payload"]["shape"]["kind"]
    assert payload["mass_kg"] == scenario["payload"]["mass"] and payload["mu"] == scenario["floor"]["mu"]
    assert payload["mu_field"] == scenario["floor"]["mu_field"]["kind"]
    assert payload["support"] == scenario["floor"]["support"]["kind"]
    scene = env.unwrapped._episode.scene()  # type: ignore[attr-defined]
    assert payload["diameter_m"] == scene.diameter
    # The error is a percentage of this payload's own diameter.
    assert final["error_pct"] == pytest.approx(100 * final["error_mm"] / 1000 / payload["diameter_m"], rel=1e-12)
    # The true CoM is the drawn one; the observation is still 8 floats.
    np.testing.assert_allclose(final["com_true"], scenario["payload"]["com"], atol=1e-12)
    assert np.frombuffer(trace[0], dtype=np.float32).shape == (8,)
    assert env.observation_space == gym.make("ComPush-v1").observation_space


def test_the_test_id_runs_only_test_scenarios_and_the_train_id_only_train_ones() -> None:
    train_family, test_family = family(TRAIN), family(TEST)

    def key(text: str) -> str:
        s = json.loads(text)
        return json.dumps([s["payload"], s["floor"]], sort_keys=True)

    train = {key(train_family.model("train", i).scenario_json): i for i in range(train_family.n_train)}
    test = {key(test_family.model("test", i).scenario_json): i for i in range(test_family.n_test)}
    assert len(train) == 256 and len(test) == 64 and not set(train) & set(test)
    for env_id, split, known in ((TRAIN, "train", train), (TEST, "test", test)):
        env = gym.make(env_id)
        seen = set()
        for seed in range(0, 400, 7):
            _, info = env.reset(seed=seed)
            here = key(json.dumps(episode_scenario(env)))
            assert info["split"] == split
            assert known.get(here) == info["scenario_index"], f"{env_id} seed {seed} ran a scenario not of {split}"
            seen.add(info["scenario_index"])
        # Unseeded resets (autoresets) stay in the split too.
        for _ in range(5):
            _, info = env.reset()
            assert known.get(key(json.dumps(episode_scenario(env)))) == info["scenario_index"]
        assert len(seen) > 20


def test_a_test_suite_of_n_test_seeds_runs_every_test_scenario_once() -> None:
    env = gym.make(TEST)
    indices = [env.reset(seed=1000 + k)[1]["scenario_index"] for k in range(64)]
    assert sorted(indices) == list(range(64))
    assert indices[0] == 1000 % 64
    # The vector env's sub-envs, seeded s + i, do the same in one reset.
    venv = gym.make_vec(TEST, num_envs=64, vectorization_mode="vector_entry_point")
    _, info = venv.reset(seed=1000)
    np.testing.assert_array_equal(info["scenario_index"], indices)
    assert info["_scenario_index"].all()


def test_vector_sub_envs_draw_their_own_scenarios_and_report_them() -> None:
    venv = gym.make_vec(TRAIN, num_envs=6, vectorization_mode="vector_entry_point")
    env = venv.unwrapped
    assert isinstance(env, ComPushVectorEnv)
    obs, info = venv.reset(seed=0)
    assert obs.shape == (6, 8)
    indices = info["scenario_index"]
    assert info["_scenario_index"].all() and len(set(indices.tolist())) > 1
    assert list(info["split"]) == ["train"] * 6
    for i in range(6):
        scene = env.scene(i)
        assert info["payload"]["diameter_m"][i] == scene.diameter
        single = ComPushEnv(scenario=compush.ENV_IDS[TRAIN])
        _, single_info = single.reset(seed=i)
        assert single_info["scenario_index"] == indices[i]
        assert single._episode.scene().outline == scene.outline
    shapes = {tuple(env.scene(i).outline[0]) for i in range(6)}
    assert len(shapes) > 1, "the sub-envs run different payloads"


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_env_equals_single_envs_across_autoresets(mode: AutoresetMode) -> None:
    scenarios = [SHORT_TRAIN, SHORT_TEST, SHORT_TRAIN]
    ref = SyncVectorEnv([lambda s=s: ComPushEnv(scenario=s) for s in scenarios], autoreset_mode=mode)
    vec = ComPushVectorEnv(3, scenario=scenarios, autoreset_mode=mode)
    assert_same(ref.reset(seed=21), vec.reset(seed=21))
    rng = np.random.default_rng(1)
    ended = 0
    draws: set[tuple[int, int]] = set()
    for t in range(900):
        if t % 50 == 0:
            actions = rng.uniform(-0.1, 0.1, (3, 1)).astype(np.float32)
        expected, got = ref.step(actions), vec.step(actions)
        for name, x, y in zip(("obs", "reward", "terminated", "truncated", "info"), expected, got, strict=True):
            assert_same(x, y, f"step {t} {name}")
        ended += int((expected[2] | expected[3]).sum())
        info = expected[4]
        if "scenario_index" in info:
            for i in np.flatnonzero(info["_scenario_index"]):
                draws.add((int(i), int(info["scenario_index"][i])))
    assert ended >= 3, "the run must cover episode ends and the autoresets after them"
    assert len(draws) >= 5, draws


def test_the_env_checker_passes_and_an_env_pickles_mid_episode() -> None:
    for env_id in (TRAIN, TEST):
        check_env(gym.make(env_id).unwrapped, skip_render_check=True)
    env = ComPushEnv(scenario=SHORT_TRAIN)
    env.reset(seed=4)
    for _ in range(30):
        env.step(np.array([0.05], np.float32))
    # Step the original and both copies alike, and reset them alike afterwards.
    twins = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    for k in range(400):
        a = np.array([0.05 * math.sin(k / 30)], np.float32)
        out = env.step(a)
        for twin in twins:
            assert_same(twin.step(a), out, f"step {k}")
        if out[2] or out[3]:
            break
    else:
        pytest.fail("the episode did not end")
    # An unseeded reset draws the next scenario from the copied generator.
    expected = env.reset()
    for twin in twins:
        assert_same(twin.reset(), expected)


def test_the_scripted_searchers_find_the_com_of_non_disk_payloads() -> None:
    env = gym.make(TEST)
    test_family = family(TEST)
    kinds = [json.loads(test_family.model("test", i).scenario_json)["payload"]["shape"]["kind"] for i in range(64)]
    for kind in ("rectangle", "polygon"):
        index = kinds.index(kind)
        for agent in (BinarySearchAgent(), SecantSearchAgent()):
            _, info, final = play(env, index, agent)
            assert info["payload"]["shape"] == kind
            assert all(line["converged"] for line in final["lines"]), f"{kind}, {type(agent).__name__}"
            assert final["error_pct"] < 10.0, f"{kind}, {type(agent).__name__}: {final['error_pct']}"


def test_compush_eval_scores_the_test_split(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    env = gym.make(TEST)
    for agent in ("secant", "binary-search"):
        out = tmp_path / f"{agent}.json"
        assert main(["eval", "--agent", agent, "--scenario", TEST, "--episodes", "3", "--json", str(out)]) == 0
        doc = json.loads(out.read_text())
        assert doc["scenario"] == TEST and len(doc["records"]) == 3
        for record in doc["records"]:
            # Episode k is test scenario k: its true CoM is that scenario's.
            env.reset(seed=record["seed"])
            com = episode_scenario(env)["payload"]["com"]
            assert record["com_true_mm"] == pytest.approx([1000 * c for c in com], abs=1e-9)
            assert record["phases_converged"] == 2
    assert "mean error" in capsys.readouterr().out


def test_a_scenario_naming_an_unknown_family_or_split_is_refused() -> None:
    with pytest.raises(compush.ConfigError) as caught:
        ComPushEnv(scenario=unseen("train") | {"task": {"payload_family": {"name": "unseen-v9", "split": "train"}}})
    assert caught.value.field == "task.payload_family.name"
    with pytest.raises(compush.ConfigError) as caught:
        ComPushEnv(scenario={"task": {"payload_family": {"name": "unseen-v1", "split": "validation"}}})
    assert caught.value.field == "task.payload_family.split"
    with pytest.raises(ValueError, match="split"):
        family(TRAIN).model("dev", 0)
    with pytest.raises(IndexError):
        family(TRAIN).model("test", 64)
    assert _core.FAMILIES == ["unseen-v1"]
    spec = json.loads(_core.family_json("unseen-v1"))
    assert (spec["n_train"], spec["n_test"]) == (256, 64)


@pytest.mark.parametrize("env_id", ["ComPushUnseenTest-v1", "ComPushLabUnseenTest-v2"])
@pytest.mark.parametrize(
    ("override", "field"),
    [
        ({"floor": {"mu": 0.2}}, "floor.mu"),
        ({"floor": {"mu_field": {"kind": "linear", "gradient": [0.5, 0.0]}}}, "floor.mu_field"),
        ({"floor": {"support": {"kind": "plate_and_point_masses"}}}, "floor.support"),
        ({"payload": {"mass": 0.3}}, "payload.mass"),
        ({"task": {"com_sampling": {"radius": 0.01}}}, "task.com_sampling"),
    ],
)
def test_an_override_the_family_would_overwrite_is_refused_naming_it(
    env_id: str, override: dict[str, Any], field: str
) -> None:
    # Regression: these were dropped silently, since the family draws them at every reset.
    with pytest.raises(ConfigError, match=re.escape(f"`{field}`")) as caught:
        gym.make(env_id, **override)
    assert caught.value.field == field


def test_what_the_family_leaves_alone_still_overrides_and_an_envs_scenario_loads_again() -> None:
    env = gym.make(TEST, floor={"tier": "grid"}, task={"phase_time_limit": 30.0})
    scenario = env.unwrapped.scenario
    assert scenario["floor"]["tier"] == "grid"
    ComPushEnv(scenario=scenario).close()  # the preset's own values of the drawn fields pass


def test_render_and_baseline_show_the_drawn_payload_and_name_the_id(tmp_path: Path) -> None:
    # Regression: `compush render --scenario ComPushUnseenTest-v1 --seed 1` drew the 86 mm disk
    # of paper-sim while the run was a 237 mm rectangle, and `compush baseline` labelled it
    # "on paper-sim".
    from compush.bench.episode import run_episode

    env = gym.make(TEST)
    _, info = env.reset(seed=1)
    trace = run_episode(BinarySearchAgent(), compush.ENV_IDS[TEST], seed=1)
    assert trace.diameter == pytest.approx(info["payload"]["diameter_m"])
    assert trace.scenario["name"].startswith("unseen-v1:")
    out = tmp_path / "b.json"
    assert main(["baseline", "--scenario", TEST, "--seeds", "1", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["scenario"] == f"{TEST} (payloads of unseen-v1, test split)"


def test_multipoint_on_two_attachment_points_is_refused() -> None:
    # Regression: it ran the binary search under another name.
    with pytest.raises(UsageError, match="three or more lines"):
        load_agent("multipoint", load_scenario("paper-sim"))
    load_agent("multipoint", load_scenario("paper-sim-3pt"))
