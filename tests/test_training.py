"""Smoke runs of the training programs: train_sb3.py (PPO, SAC, RecurrentPPO) and the RL Zoo command.

Tiny budgets on short phases: they prove the programs run end to end, write their run
directory and an evaluation that `compush compare` reads; they say nothing about learning.
"""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import compush
from compush.bench import training
from compush.bench.runs import evaluate_run

ROOT = Path(__file__).resolve().parents[1]
SHORT = '{"task": {"phase_time_limit": 6.0, "t_check": 1.0}}'

pytestmark = pytest.mark.slow


def _train(argv: list[str]) -> Path:
    """Trains as ``python baselines/train_sb3.py ARGV`` does; returns the run directory."""
    return training.train(training.parse_args(argv))


def test_runs_started_in_the_same_second_get_their_own_directories(tmp_path: Path) -> None:
    # Regression: two runs started together (PPO at two decision periods) named their directory
    # env__algo__seed__time alike; the second died with FileExistsError before training.
    first = training.make_run_dir(tmp_path, "ComPush-v1__ppo__0__20261217-081710")
    second = training.make_run_dir(tmp_path, "ComPush-v1__ppo__0__20261217-081710")
    assert first != second and first.is_dir() and second.is_dir()
    assert second.name == "ComPush-v1__ppo__0__20261217-081710-2"


@pytest.mark.parametrize("algo", ["ppo", "sac", "recurrent-ppo"])
def test_train_sb3_smoke(algo: str, tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    if algo == "recurrent-ppo":
        pytest.importorskip("sb3_contrib")
    run = _train([
        "--algo", algo, "--total-timesteps", "300", "--num-envs", "2", "--eval-episodes", "2",
        "--run-dir", str(tmp_path), "--env-kwargs", SHORT,
    ])  # fmt: skip
    assert run.name.startswith(f"ComPush-v1__{algo}__0__")
    assert (run / "model.zip").is_file()
    args = json.loads((run / "args.json").read_text())
    assert args["algo"] == algo and args["total_timesteps"] == 300
    evaluation = json.loads((run / "eval.json").read_text())
    assert evaluation["summary"]["episodes"] == 2 and len(evaluation["records"]) == 2
    # The trained model is an agent the CLI can score and compare: `compush eval` with the run's
    # env_kwargs as --overrides scores it exactly as the script did.
    # One row per recipe: the label names no seed, the training fields say it.
    assert evaluation["agent"] == f"{algo} (300 steps)"
    assert evaluation["training"] == {"algo": algo, "env_id": "ComPush-v1", "total_timesteps": 300, "seed": 0}
    from compush.cli.commands import main

    if importlib.util.find_spec("rliable"):  # compare's statistics (compush[stats])
        assert main(["compare", str(run / "eval.json"), "--reps", "100"]) == 0
    again = tmp_path / "again.json"
    # The env id the run trained on, as its args.json records it.
    env_id = json.loads((run / "args.json").read_text())["env_id"]
    argv = ["eval", "--agent", str(run / "model.zip"), "--scenario", env_id,
            "--overrides", json.dumps(evaluation["env_kwargs"]),
            "--episodes", "2", "--seed", str(evaluation["seed"]), "--json", str(again)]  # fmt: skip
    assert main(argv) == 0
    assert json.loads(again.read_text())["records"] == evaluation["records"]


#: The training ids of the v1 and v2 tracks (docs/protocol.md, sections 1 and 10).
TRAINING_IDS = ("ComPush-v1", "ComPushLab-v1", "ComPushUnseen-v1", "ComPush-v2", "ComPushLab-v2",
                "ComPushUnseen-v2", "ComPushLabUnseen-v2")  # fmt: skip
#: RL Zoo's --algo name of each hyperparameter file.
ZOO_FILES = {"ppo.yml": "ppo", "sac.yml": "sac", "recurrentppo.yml": "ppo_lstm", "ppo-framestack.yml": "ppo"}
#: The reward wrappers a zoo entry may list before the rotation penalty (train_sb3.py's order).
REWARD_WRAPPERS = ("HeadingProgress",)
WRAPPERS = "compush.integrations.sb3_wrappers."


def _zoo_file(name: str) -> dict:  # type: ignore[type-arg]
    yaml = pytest.importorskip("yaml")
    return yaml.safe_load((ROOT / "baselines" / "hyperparams" / name).read_text())  # type: ignore[no-any-return]


def _zoo_recipe(entry: dict) -> dict[str, object]:  # type: ignore[type-arg]
    """The train_sb3.py fields an RL Zoo entry sets (those a board's recipe row names)."""
    wrappers = {name: kw for w in entry["vec_env_wrapper"] for name, kw in w.items()}
    policy_kwargs = re.fullmatch(
        r"dict\(log_std_init=(-?[0-9.]+)(?:, net_arch=\[([0-9, ]+)\])?\)", entry["policy_kwargs"]
    )
    assert policy_kwargs is not None, entry["policy_kwargs"]
    return {
        "num_envs": entry.get("n_envs", 1),
        "total_timesteps": int(entry["n_timesteps"]),
        "gamma": entry["gamma"],
        "batch_size": entry["batch_size"],
        "use_sde": entry["use_sde"],
        "sde_sample_freq": entry["sde_sample_freq"],
        "log_std_init": float(policy_kwargs[1]),
        "net_arch": (policy_kwargs[2] or "").replace(" ", ""),
        "learning_rate": float(str(entry["learning_rate"]).removeprefix("lin_")),
        "anneal_lr": str(entry["learning_rate"]).startswith("lin_"),
        "rotation_penalty": wrappers[WRAPPERS + "RotationPenalty"]["weight"],
        "heading_progress": wrappers.get(WRAPPERS + "HeadingProgress", {}).get("weight", 0.0),
        "heading_increment_deg": wrappers.get(WRAPPERS + "HeadingIncrements", {}).get("increment_deg", 0.0),
        "train_tier": entry.get("env_kwargs", {}).get("floor", {}).get("tier", ""),
        "frame_stack": entry.get("frame_stack", 1),
        **({k: entry[k] for k in ("n_steps", "n_epochs", "gae_lambda", "ent_coef")} if "n_steps" in entry else {}),
    }


def test_rl_zoo_files_name_every_training_id() -> None:
    # `rl_zoo3.train --env ComPush-v1` found nothing when the files named only the v0 ids.
    for name in ZOO_FILES:
        entries = _zoo_file(name)
        assert set(TRAINING_IDS) <= set(entries), (name, sorted(set(TRAINING_IDS) - set(entries)))
        for env_id in TRAINING_IDS:
            # The env as registered, or its friction tier only; the rotation penalty innermost but
            # for the reward wrappers train_sb3.py puts inside it.
            assert set(entries[env_id].get("env_kwargs", {})) <= {"floor"}, (name, env_id)
            listed = [next(iter(w)) for w in entries[env_id]["vec_env_wrapper"]]
            rewards = [w for w in listed if w.removeprefix(WRAPPERS) in REWARD_WRAPPERS]
            assert listed[: len(rewards)] == rewards, (name, env_id, listed)
            assert entries[env_id]["vec_env_wrapper"][len(rewards)] == {WRAPPERS + "RotationPenalty": {"weight": 0.1}}


@pytest.mark.parametrize(
    ("name", "glob"),
    [("ppo.yml", "v1/runs/*__ppo__*"), ("ppo.yml", "v2/heading-progress/*__ppo__*"),
     ("ppo-framestack.yml", "v2/heading-progress/*__ppo__*"), ("sac.yml", "v2/heading-progress/*__sac__*")],
)  # fmt: skip
def test_rl_zoo_entries_are_the_recipes_of_the_published_runs(name: str, glob: str) -> None:
    # "The settings that produced the boards": every committed run of the published grids with
    # the file's algorithm and stacking (v1's PPO runs, the v2 heading-progress grid) was trained
    # with the recipe its id's entry gives, field for field.
    entries = _zoo_file(name)
    checked = set()
    for run in (ROOT / "docs/results").glob(glob):
        recorded = training.read_args(run)  # a field the run predates takes today's default
        recipe = _zoo_recipe(entries[recorded.env_id])
        if recorded.frame_stack != recipe["frame_stack"]:
            continue  # the other file's
        assert {k: getattr(recorded, k) for k in recipe} == recipe, run.name
        checked.add(recorded.env_id)
    assert checked, glob  # the glob finds what the boards were made from


def _zoo_ids(name: str) -> list[str]:
    """The ids a hyperparameter file has entries for (its top-level keys; read without yaml, at
    collection, where a missing yaml must not skip the module)."""
    text = (ROOT / "baselines" / "hyperparams" / name).read_text()
    return re.findall(r"^(ComPush[A-Za-z]*-v[0-9]+):", text, flags=re.MULTILINE)


@pytest.mark.parametrize(
    ("name", "env_id"),
    [(name, env_id) for name in ZOO_FILES for env_id in ("ComPush-v0", *TRAINING_IDS) if env_id in _zoo_ids(name)],
)
def test_rl_zoo_command_trains_on_compush(tmp_path: Path, name: str, env_id: str) -> None:
    # A few hundred steps from each file and id (rollouts shortened), as a user runs it.
    pytest.importorskip("rl_zoo3")
    algo = ZOO_FILES[name]
    if algo == "ppo_lstm":
        pytest.importorskip("sb3_contrib")
    short = ["n_envs:2", "n_steps:32", "batch_size:32"] if algo != "sac" else ["learning_starts:64", "batch_size:32"]
    cmd = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", algo, "--env", env_id, "--gym-packages", "compush",
        "-conf", str(ROOT / "baselines" / "hyperparams" / name), "-n", "128", "--log-folder",
        str(tmp_path), "--eval-freq", "-1", "--seed", "0", "-params", *short,
    ]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    assert list((tmp_path / algo).glob(f"{env_id}_*/{env_id}.zip")), done.stdout[-2000:]


def test_the_zoo_wrapper_charges_the_penalty_on_zoos_own_vec_env() -> None:
    # RL Zoo wraps a DummyVecEnv of gymnasium.make envs, not ComPushVecEnv: the penalty finds
    # the decision period through each env's `scenario` there.
    pytest.importorskip("rl_zoo3")
    import gymnasium as gym
    import numpy as np
    from rl_zoo3.utils import get_wrapper_class
    from stable_baselines3.common.vec_env import DummyVecEnv

    wrap = get_wrapper_class(_zoo_file("ppo.yml")["ComPushLab-v1"], "vec_env_wrapper")  # the penalty alone
    assert wrap is not None
    plain = DummyVecEnv([lambda: gym.make("ComPushLab-v2")])
    penalised = wrap(DummyVecEnv([lambda: gym.make("ComPushLab-v2")]))
    plain.seed(2)
    penalised.seed(2)
    plain.reset()
    penalised.reset()
    largest_rate = 0.0
    for _ in range(20):
        actions = np.full((1, 1), 0.5, dtype=np.float32)
        obs, reward, _, _ = plain.step(actions)
        _, reward_p, _, _ = penalised.step(actions)
        np.testing.assert_allclose(reward_p, reward - 0.1 * 0.02 * np.abs(obs[:, 2]), rtol=1e-5, atol=1e-8)
        largest_rate = max(largest_rate, float(np.abs(obs[0, 2])))
    # Some step was charged. (This asserted on the 20th step alone, which the lab's occlusion
    # hides on this seed: an occluded sample reports a rate of 0 and costs nothing.)
    assert largest_rate > 0.0


def test_decision_period_reaches_training_and_evaluation(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """--dt-control sets timing.dt_control of the training envs and of the evaluation suite, and
    the evaluation normalises observations with the statistics saved beside the model."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    import compush.integrations.sb3

    seen: dict[str, object] = {}

    class SpyVecEnv(compush.integrations.sb3.ComPushVecEnv):  # type: ignore[misc]
        def __init__(self, *a: object, **kw: object) -> None:
            super().__init__(*a, **kw)
            seen["train_dt"] = self.get_attr("scenarios", [0])[0]["timing"]["dt_control"]

    real_suite = training.run_suite

    def spy_suite(agent, scenario, **kw):  # type: ignore[no-untyped-def]
        seen["eval_kwargs"] = kw["env_kwargs"]
        seen["agent"] = agent
        return real_suite(agent, scenario, **kw)

    monkeypatch.setattr(compush.integrations.sb3, "ComPushVecEnv", SpyVecEnv)
    monkeypatch.setattr(training, "run_suite", spy_suite)
    run = _train([
        "--total-timesteps", "256", "--num-envs", "2", "--n-steps", "64", "--batch-size", "64", "--eval-episodes", "2",
        "--run-dir", str(tmp_path), "--env-kwargs", SHORT, "--dt-control", "0.5", "--norm-obs", "true", "--seed", "3",
    ])  # fmt: skip
    assert seen["train_dt"] == 0.5
    eval_kwargs = seen["eval_kwargs"]
    assert eval_kwargs["timing"]["dt_control"] == 0.5 and eval_kwargs["task"]["t_check"] == 1.0  # type: ignore[index]
    args = json.loads((run / "args.json").read_text())
    assert args["dt_control"] == 0.5 and args["norm_obs"] is True
    evaluation = json.loads((run / "eval.json").read_text())
    assert evaluation["env_kwargs"]["timing"]["dt_control"] == 0.5
    assert "0.5 s" in evaluation["agent"]
    # Every training seed is scored on the leaderboard's suite, seeds 10000, 10001, ...
    assert run.name.startswith("ComPush-v1__ppo__3__") and evaluation["seed"] == 10_000
    # The evaluated agent is the model behind the saved (frozen) observation statistics.
    assert isinstance(seen["agent"], training.NormalizedAgent)
    stats = VecNormalize.load(
        str(run / "vecnormalize.pkl"), compush.integrations.sb3.ComPushVecEnv("ComPush-v1", **eval_kwargs)
    )
    agent = training.NormalizedAgent(PPO.load(run / "model.zip", device="cpu"), stats)

    again = real_suite(agent, dict(compush.ENV_IDS["ComPush-v1"]), episodes=2, seed=10_000, env_kwargs=eval_kwargs)
    assert [r.as_dict() for r in again] == evaluation["records"]


def test_dt_control_zero_keeps_env_kwargs_and_booleans_parse() -> None:
    args = training.parse_args(
        ["--dt-control", "0", "--env-kwargs", '{"timing": {"dt_control": 0.1}}', "--use-sde", "false"]
    )
    assert training.env_kwargs_of(args) == {"timing": {"dt_control": 0.1}}
    assert args.use_sde is False and training.parse_args(["--norm-reward", "no"]).norm_reward is False
    # By default the agent trains and is scored on the env as registered: no hidden override.
    assert training.env_kwargs_of(training.parse_args([])) == {}
    with pytest.raises(SystemExit):
        training.parse_args(["--use-sde", "maybe"])


def test_penalties_charge_each_steps_rotation_and_heading_change() -> None:
    pytest.importorskip("stable_baselines3")
    import numpy as np

    from compush.integrations.sb3 import ComPushVecEnv
    from compush.integrations.sb3_wrappers import RotationPenalty

    plain = ComPushVecEnv("ComPush-v0", num_envs=2, timing={"dt_control": 0.5})
    penalised = RotationPenalty(ComPushVecEnv("ComPush-v0", num_envs=2, timing={"dt_control": 0.5}), 0.3, 0.7)
    plain.seed(3)
    penalised.seed(3)
    plain.reset()
    penalised.reset()
    previous = None
    for action in (0.6, 0.6, 1.4, 0.2):  # 1.4 is clipped to 1
        actions = np.full((2, 1), action, dtype=np.float32)
        obs, reward, _, _ = plain.step(actions)
        obs_p, reward_p, _, infos = penalised.step(actions)
        np.testing.assert_array_equal(obs, obs_p)
        assert np.all(np.abs(obs[:, 2]) > 0.01)  # an off-line push turns the payload
        turn = 0.0 if previous is None else abs(min(action, 1.0) - previous) * np.pi / 2
        previous = min(action, 1.0)
        expected = reward - 0.3 * 0.5 * np.abs(obs[:, 2]) - 0.7 * turn
        np.testing.assert_allclose(reward_p, expected, rtol=1e-5, atol=1e-6)
        assert [i["env_reward"] for i in infos] == pytest.approx(list(reward))


def test_the_window_signal_charges_the_windows_mean_rate() -> None:
    # --rotation-signal window charges the measured rotation over the stop rule's window over
    # its length (observation entry 1 / t_check) instead of the step's rate, whose noise in the
    # lab swamps a slow turn.
    pytest.importorskip("stable_baselines3")
    import numpy as np

    from compush.integrations.sb3 import ComPushVecEnv
    from compush.integrations.sb3_wrappers import RotationPenalty

    plain = ComPushVecEnv("ComPushLab-v2", num_envs=2)
    penalised = RotationPenalty(ComPushVecEnv("ComPushLab-v2", num_envs=2), 0.3, 0.0, "window")
    plain.seed(5)
    penalised.seed(5)
    plain.reset()
    penalised.reset()
    t_check = plain.get_attr("scenarios", [0])[0]["task"]["t_check"]
    for _ in range(60):
        actions = np.full((2, 1), 0.4, dtype=np.float32)
        obs, reward, _, _ = plain.step(actions)
        _, reward_p, _, _ = penalised.step(actions)
        expected = reward - 0.3 * 0.02 * np.abs(obs[:, 1]) / t_check
        np.testing.assert_allclose(reward_p, expected, rtol=1e-5, atol=1e-7)
    assert np.all(np.abs(obs[:, 1]) > 0.01)  # the off-line push turned the payload
    with pytest.raises(ValueError, match="'step' or 'window'"):
        RotationPenalty(ComPushVecEnv("ComPush-v0", num_envs=1), 0.3, 0.0, "rate")


def test_a_run_is_scored_on_another_track_with_its_training_fields(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Sim-to-lab: a model trained on ComPush-v1, scored on ComPushLab-v1 beside its eval.json.
    pytest.importorskip("stable_baselines3")
    run = _train([
        "--total-timesteps", "256", "--num-envs", "2", "--n-steps", "64", "--batch-size", "64", "--eval-episodes", "2",
        "--run-dir", str(tmp_path), "--env-kwargs", SHORT, "--seed", "4",
    ])  # fmt: skip
    # The command line scores it and says where the score went.
    script = ROOT / "baselines" / "evaluate_runs.py"
    done = subprocess.run([sys.executable, str(script), "--track", "ComPushLab-v1", "--episodes", "2", str(run)],
                          capture_output=True, text=True, timeout=600, cwd=ROOT)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f"{run / 'eval-ComPushLab-v1.json'}: IQM error ")
    lab = json.loads((run / "eval-ComPushLab-v1.json").read_text())
    trained = json.loads((run / "eval.json").read_text())
    assert lab["scenario"] == "ComPushLab-v1" and lab["training"] == trained["training"]
    assert lab["training"] == {"algo": "ppo", "env_id": "ComPush-v1", "total_timesteps": 256, "seed": 4}
    assert lab["env_kwargs"] == trained["env_kwargs"] and lab["agent"] == "ppo (256 steps)"
    assert [r["seed"] for r in lab["records"]] == [10_000, 10_001]
    # Scored as `compush eval --agent RUN/model.zip` scores it, episode for episode.
    from compush.cli.commands import main

    again = tmp_path / "again.json"
    argv = ["eval", "--agent", str(run / "model.zip"), "--scenario", "ComPushLab-v1", "--overrides",
            json.dumps(lab["env_kwargs"]), "--episodes", "2", "--seed", "10000", "--json", str(again)]  # fmt: skip
    assert main(argv) == 0
    assert json.loads(again.read_text())["records"] == lab["records"]
    # A file on the same suite is kept; --force scores again.
    (run / "eval-ComPushLab-v1.json").write_text(json.dumps({**lab, "marker": 1}))
    evaluate_run(run, "ComPushLab-v1", episodes=2, seed=10_000)
    assert json.loads((run / "eval-ComPushLab-v1.json").read_text())["marker"] == 1
    evaluate_run(run, "ComPushLab-v1", episodes=2, seed=10_000, force=True)
    assert "marker" not in json.loads((run / "eval-ComPushLab-v1.json").read_text())
    if importlib.util.find_spec("rliable"):
        capsys.readouterr()
        files = [str(run / "eval.json"), str(run / "eval-ComPushLab-v1.json")]
        assert main(["compare", *files, "--reps", "100"]) == 0
        boards = [line for line in capsys.readouterr().out.splitlines() if line.startswith(("## ", "| ppo"))]
        assert len(boards) == 4 and boards[0].startswith("## ComPush-v1 with ") and "ComPushLab-v1 with" in boards[2]
        assert boards[3].startswith("| ppo (256 steps) | ComPush-v1 | 1 | 2 |"), "trained on v1, scored on the lab"


def test_the_evaluation_stacks_observations_as_vecframestack_did_in_training() -> None:
    # A frame-stacked policy trains on VecFrameStack's stacks (zeros before an episode's first
    # observation, newest last); run_suite steps a raw env, so StackedAgent must rebuild the
    # same stack, across an episode boundary too.
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    import numpy as np
    from stable_baselines3.common.vec_env.stacked_observations import StackedObservations

    space = gym.spaces.Box(-10.0, 10.0, (3,), np.float32)
    reference = StackedObservations(1, 4, space)
    seen: list[np.ndarray] = []

    class Recorder:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):  # type: ignore[no-untyped-def]
            seen.append(np.array(observation))
            return np.zeros(1, np.float32), state

    agent = training.StackedAgent(Recorder(), 4)
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(1, 3)).astype(np.float32)
    expected = [reference.reset(obs)[0]]
    agent.predict(obs[0], episode_start=np.array([True]))
    for k in range(1, 12):
        obs = rng.normal(size=(1, 3)).astype(np.float32)
        done = np.array([k == 6])  # the step that ends episode one returns episode two's first obs
        stacked, _ = reference.update(obs, done, [{"terminal_observation": obs[0]}])
        expected.append(stacked[0])
        agent.predict(obs[0], episode_start=done)
    assert len(seen) == len(expected)
    for k, (got, want) in enumerate(zip(seen, expected, strict=True)):
        assert np.array_equal(got, want), f"step {k}: {got} != {want}"
    assert training.agent_label("ppo", 1000, {}, 4) == "ppo (1000 steps, 4 stacked observations)"


def test_train_tier_trains_on_the_tier_and_scores_on_the_env_as_registered(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """--train-tier fast sets floor.tier of the training envs only: the evaluation suite runs the
    registered env's own tier, and the run's label and training fields say how it was trained."""
    pytest.importorskip("stable_baselines3")
    import compush.integrations.sb3

    seen: dict[str, object] = {}

    class SpyVecEnv(compush.integrations.sb3.ComPushVecEnv):  # type: ignore[misc]
        def __init__(self, *a: object, **kw: object) -> None:
            super().__init__(*a, **kw)
            seen["train_tier"] = self.get_attr("scenarios", [0])[0]["floor"]["tier"]

    real_suite = training.run_suite

    def spy_suite(agent, scenario, **kw):  # type: ignore[no-untyped-def]
        seen["eval_kwargs"] = kw["env_kwargs"]
        return real_suite(agent, scenario, **kw)

    monkeypatch.setattr(compush.integrations.sb3, "ComPushVecEnv", SpyVecEnv)
    monkeypatch.setattr(training, "run_suite", spy_suite)
    run = _train([
        "--total-timesteps", "128", "--num-envs", "2", "--n-steps", "64", "--batch-size", "64", "--eval-episodes", "1",
        "--run-dir", str(tmp_path), "--env-kwargs", SHORT, "--train-tier", "fast",
    ])  # fmt: skip
    assert seen["train_tier"] == "fast"
    eval_kwargs = seen["eval_kwargs"]
    assert eval_kwargs is None or "floor" not in eval_kwargs  # type: ignore[operator]
    evaluation = json.loads((run / "eval.json").read_text())
    assert "floor" not in evaluation["env_kwargs"]
    assert evaluation["training"]["train_tier"] == "fast"
    assert evaluation["agent"].endswith(", trained on the fast tier)")
    # The env's own tier is what the board's runs record: no train_tier key, no suffix.
    assert "train_tier" not in training.training_fields(training.parse_args([]))
    assert training.agent_label("ppo", 10, {}) == "ppo (10 steps)"


def test_a_misspelt_train_tier_is_refused_by_name_before_a_run_directory_exists(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    with pytest.raises(compush.ConfigError, match=r"floor\.tier"):
        training.train(training.parse_args(["--run-dir", str(tmp_path / "runs"), "--train-tier", "fastest"]))
    assert not (tmp_path / "runs").exists()


def test_heading_increments_move_the_heading_in_force_by_the_action_times_the_increment() -> None:
    """--heading-increment-deg: the env gets heading-in-force + a * increment (clipped), the
    heading read from the raw observation, so it restarts from 0 with each phase and episode."""
    pytest.importorskip("stable_baselines3")
    import numpy as np

    from compush.integrations.sb3 import ComPushVecEnv
    from compush.integrations.sb3_wrappers import HeadingIncrements

    venv = HeadingIncrements(ComPushVecEnv("ComPush-v1", num_envs=2), 10.0)
    venv.seed(1)
    obs = venv.reset()
    assert np.all(obs[:, training.HEADING] == 0.0)
    expected = np.zeros(2)
    for a in ([1.0, -0.5], [1.0, -0.5], [3.0, 0.0], [-0.25, 0.0]):  # 3.0 is clipped to 1
        obs, _, dones, _ = venv.step(np.array(a, dtype=np.float32).reshape(2, 1))
        assert not dones.any()
        expected = expected + np.radians(10.0) * np.clip(a, -1.0, 1.0)
        np.testing.assert_allclose(obs[:, training.HEADING], expected, atol=1e-6)
    # The heading saturates at the env's ±90 degrees however long the policy pushes one way.
    for _ in range(12):
        obs, *_ = venv.step(np.ones((2, 1), dtype=np.float32))
    np.testing.assert_allclose(obs[:, training.HEADING], np.pi / 2, atol=1e-6)


def test_the_increment_agent_gives_the_env_the_heading_the_training_wrapper_gave() -> None:
    pytest.importorskip("stable_baselines3")
    import numpy as np

    class Constant:
        def __init__(self, a: float) -> None:
            self.a = a

        def predict(self, observation, state=None, episode_start=None, deterministic=True):  # type: ignore[no-untyped-def]
            return np.full((*np.shape(observation)[:-1], 1), self.a, dtype=np.float32), state

    obs = np.zeros((2, 8), dtype=np.float32)
    obs[:, training.HEADING] = [0.1, 1.55]
    action, _ = training.IncrementAgent(Constant(0.5), 4.0).predict(obs)
    scale = np.pi / 2
    np.testing.assert_allclose(action[:, 0], [(0.1 + np.radians(2.0)) / scale, 1.0], rtol=1e-6)
    single, _ = training.IncrementAgent(Constant(-2.0), 4.0).predict(obs[0])  # one env, clipped action
    assert single.shape == (1,)
    np.testing.assert_allclose(single, [(0.1 - np.radians(4.0)) / scale], rtol=1e-6)


def test_inside_the_dead_band_the_heading_holds_and_outside_it_the_increment_grows_to_the_full_one() -> None:
    pytest.importorskip("stable_baselines3")
    import numpy as np
    from stable_baselines3.common.vec_env import VecEnv

    from compush.integrations.sb3_wrappers import HeadingIncrements, incremented_heading

    obs = np.zeros((5, 8), dtype=np.float32)
    obs[:, training.HEADING] = 0.2
    a = np.array([[0.0], [0.09], [-0.1], [0.55], [-1.0]])
    step = np.radians(0.5) / (np.pi / 2)
    expected = 0.2 / (np.pi / 2) + step * np.array([0.0, 0.0, 0.0, 0.5, -1.0])
    np.testing.assert_allclose(incremented_heading(obs, a, step, 0.1)[:, 0], expected, rtol=1e-6)
    np.testing.assert_allclose(incremented_heading(obs, a, step)[:, 0], 0.2 / (np.pi / 2) + step * a[:, 0], rtol=1e-6)

    # The training wrapper and the evaluation agent act through the same band.
    class Recorder(VecEnv):  # type: ignore[misc]
        def __init__(self) -> None:
            import gymnasium as gym

            box = gym.spaces.Box(-np.inf, np.inf, (8,), np.float32)
            super().__init__(5, box, gym.spaces.Box(-1.0, 1.0, (1,), np.float32))

        def reset(self):  # type: ignore[no-untyped-def]
            return obs

        def step_async(self, actions):  # type: ignore[no-untyped-def]
            self.sent = actions

        def step_wait(self):  # type: ignore[no-untyped-def]
            return obs, np.zeros(5), np.zeros(5, dtype=bool), [{}] * 5

        def close(self) -> None: ...
        def get_attr(self, *_):  # type: ignore[no-untyped-def]
            return [None] * 5

        def set_attr(self, *_): ...  # type: ignore[no-untyped-def]
        def env_method(self, *_, **__): ...  # type: ignore[no-untyped-def]
        def env_is_wrapped(self, *_): ...  # type: ignore[no-untyped-def]

    recorder = Recorder()
    wrapped = HeadingIncrements(recorder, 0.5, deadband=0.1)
    wrapped.reset()
    wrapped.step(a.astype(np.float32))

    class Constant:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):  # type: ignore[no-untyped-def]
            return a.astype(np.float32), state

    agent_action, _ = training.IncrementAgent(Constant(), 0.5, 0.1).predict(obs)
    np.testing.assert_array_equal(agent_action, recorder.sent)
    with pytest.raises(ValueError, match="deadband"):
        HeadingIncrements(recorder, 0.5, deadband=1.0)


@pytest.mark.parametrize("argv", [["--heading-deadband", "1"], ["--heading-deadband", "-0.1"],
                                  ["--heading-deadband", "nan"], ["--heading-deadband", "0.1"]])  # fmt: skip
def test_a_bad_dead_band_is_refused_by_name(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    # The last: a dead band without increments (there is nothing for it to hold).
    with pytest.raises(SystemExit):
        training.parse_args(argv)
    assert "--heading-deadband" in capsys.readouterr().err


def test_the_dead_band_reaches_the_label_and_the_rescoring(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    run = _train([
        "--total-timesteps", "64", "--num-envs", "2", "--n-steps", "32", "--batch-size", "32", "--eval-episodes", "1",
        "--run-dir", str(tmp_path), "--env-kwargs", SHORT, "--heading-increment-deg", "0.5",
        "--heading-deadband", "0.1",
    ])  # fmt: skip
    evaluation = json.loads((run / "eval.json").read_text())
    assert evaluation["agent"] == "ppo (64 steps, heading increments of 0.5 deg, a dead band of 0.1)"
    assert evaluation["training"]["heading_deadband"] == 0.1
    rescored = json.loads(evaluate_run(run, "ComPush-v1", episodes=1, seed=evaluation["seed"], force=True).read_text())
    assert rescored["records"] == evaluation["records"][:1]


def test_heading_increments_reach_the_label_the_training_fields_and_the_rescoring(
    tmp_path: Path,
) -> None:
    pytest.importorskip("stable_baselines3")
    run = _train([
        "--total-timesteps", "128", "--num-envs", "2", "--n-steps", "64", "--batch-size", "64", "--eval-episodes", "1",
        "--run-dir", str(tmp_path), "--env-kwargs", SHORT, "--heading-increment-deg", "2",
    ])  # fmt: skip
    evaluation = json.loads((run / "eval.json").read_text())
    assert evaluation["agent"] == "ppo (128 steps, heading increments of 2 deg)"
    assert evaluation["training"]["heading_increment_deg"] == 2.0
    rescored = json.loads(evaluate_run(run, "ComPush-v1", episodes=1, seed=evaluation["seed"]).read_text())
    assert rescored["agent"] == "ppo (128 steps, heading increments of 2 deg)"
    assert rescored["training"]["heading_increment_deg"] == 2.0
    assert "heading_increment_deg" not in training.training_fields(training.parse_args([]))


@pytest.mark.parametrize("bad", ["-1", "nan", "inf"])
def test_a_bad_heading_increment_is_refused_by_name(bad: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        training.parse_args(["--heading-increment-deg", bad])
    assert "--heading-increment-deg" in capsys.readouterr().err


def test_a_run_trains_on_the_torch_threads_it_is_given(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Regression: without OMP_NUM_THREADS=1 torch took a thread per core, and two runs sharing
    the machine's 2 cores spun on each other's (1850 s instead of ~220 s each); a run now sets
    its threads itself (default 1)."""
    pytest.importorskip("stable_baselines3")
    import torch

    seen: list[int] = []
    monkeypatch.setattr(torch, "set_num_threads", seen.append)
    _train([
        "--total-timesteps", "64", "--num-envs", "2", "--n-steps", "32", "--batch-size", "32", "--eval-episodes", "1",
        "--run-dir", str(tmp_path), "--env-kwargs", SHORT,
    ])  # fmt: skip
    assert seen == [1]
    assert training.parse_args(["--torch-threads", "2"]).torch_threads == 2
    with pytest.raises(SystemExit):
        training.parse_args(["--torch-threads", "0"])


def _run_then_resume(tmp_path: Path, algo: str, total: int, every: int) -> tuple[Path, Path]:
    """A short run with one checkpoint, and a copy of it resumed from that checkpoint (its
    final model and scores removed, as a run killed after the checkpoint leaves it)."""
    import shutil

    run = _train([
        "--algo", algo, "--num-envs", "2", "--n-steps", "32", "--batch-size", "32", "--eval-episodes", "2",
        "--env-kwargs", SHORT, "--run-dir", str(tmp_path), "--seed", "4", "--total-timesteps", str(total),
        "--checkpoint-every", str(every), "--curve-episodes", "2", "--norm-obs", "true", "--frame-stack", "2",
        "--heading-increment-deg", "1", "--rotation-penalty", "0.3", "--line-bonus", "0.5",
        "--heading-progress", "0.5",
    ])  # fmt: skip
    copy = tmp_path / "resumed"
    shutil.copytree(run, copy)
    for name in ("model.zip", "eval.json", "vecnormalize.pkl"):
        (copy / name).unlink()
    assert _train(["--resume", str(copy)]) == copy
    return run, copy


@pytest.mark.parametrize(
    ("algo", "total", "every"),
    [
        # PPO: the checkpoint at 192 steps leaves two rollouts of 64, the first with a learning
        # rate above 0 (the last update of an annealed run has rate 0 and would hide a difference).
        ("ppo", 320, 192),
        # SAC learns from step 1000 on: the checkpoint at 1000 leaves 100 steps of updates.
        ("sac", 1100, 500),
        ("recurrent-ppo", 320, 192),
    ],
)
def test_a_resumed_run_makes_the_updates_of_a_run_never_stopped(
    tmp_path: Path, algo: str, total: int, every: int
) -> None:
    # --resume continues from the checkpoint (model, optimisers, replay buffer, the env's
    # episodes and statistics, the random generators, gSDE's noise, RecurrentPPO's LSTM
    # states): the networks, the observation statistics, the learning curve and the scores
    # are those of the uninterrupted run, bit for bit. Each piece was needed: without the
    # episodes the run reset its envs, without the LSTM states RecurrentPPO's log_std moved.
    pytest.importorskip("stable_baselines3")
    if algo == "recurrent-ppo":
        pytest.importorskip("sb3_contrib")
    import pickle

    import torch
    from stable_baselines3.common.save_util import load_from_zip_file

    run, copy = _run_then_resume(tmp_path, algo, total, every)
    assert pickle.loads((copy / "checkpoint" / "state.pkl").read_bytes())["num_timesteps"] < total
    params, again = load_from_zip_file(run / "model.zip")[1], load_from_zip_file(copy / "model.zip")[1]
    assert params is not None and again is not None
    for name, tensor in params["policy"].items():
        assert torch.equal(tensor, again["policy"][name]), name
    stats = [pickle.loads((r / "vecnormalize.pkl").read_bytes()).obs_rms for r in (run, copy)]
    assert stats[0].count == stats[1].count
    assert (stats[0].mean == stats[1].mean).all() and (stats[0].var == stats[1].var).all()
    scores = [json.loads((r / "eval.json").read_text()) for r in (run, copy)]
    assert scores[0]["records"] == scores[1]["records"]
    curves = [json.loads((r / "curve.json").read_text())["points"] for r in (run, copy)]
    assert [p["steps"] for p in curves[0]] == [*range(0, total, every), total]
    strip = [[{k: v for k, v in p.items() if k != "eval_seconds"} for p in c] for c in curves]
    assert strip[0] == strip[1]


def test_curve_points_score_the_curve_suite(tmp_path: Path) -> None:
    # Each point of curve.json is the policy at that step on the curve's own suite: its
    # episodes' errors, and the IQM and success of exactly those errors.
    pytest.importorskip("stable_baselines3")
    from compush.bench.suite import interquartile_mean

    run = _train([
        "--num-envs", "2", "--n-steps", "32", "--batch-size", "32", "--eval-episodes", "1", "--env-kwargs", SHORT,
        "--run-dir", str(tmp_path), "--total-timesteps", "128", "--checkpoint-every", "64", "--curve-episodes", "3",
        "--curve-seed", "777",
    ])  # fmt: skip
    curve = json.loads((run / "curve.json").read_text())
    assert curve["seed"] == 777 and curve["episodes"] == 3 and curve["scenario"] == "ComPush-v1"
    assert curve["training"]["algo"] == "ppo"
    assert [p["steps"] for p in curve["points"]] == [0, 64, 128]
    for point in curve["points"]:
        assert len(point["errors_pct"]) == 3
        # As the protocol scores them: an episode without an estimate is 100 % D, not NaN.
        assert all(0.0 <= e <= 100.0 for e in point["errors_pct"]), point["errors_pct"]
        assert point["iqm_error_pct"] == pytest.approx(interquartile_mean(point["errors_pct"]))
        assert point["success_rate"] == pytest.approx(sum(e < 5.0 for e in point["errors_pct"]) / 3)
    assert (run / "checkpoint" / "model.zip").is_file() and (run / "checkpoint" / "state.pkl").is_file()


def test_resume_refuses_other_flags_and_a_run_without_checkpoint(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # --resume takes the recipe from the run's args.json: a flag beside it would be ignored
    # silently, so it is refused by name; a run with no checkpoint says which file is missing.
    with pytest.raises(SystemExit):
        training.parse_args(["--resume", str(tmp_path), "--seed", "3", "--total-timesteps", "10"])
    err = capsys.readouterr().err
    assert "--seed" in err and "--total-timesteps" in err and "args.json" in err
    pytest.importorskip("stable_baselines3")
    (tmp_path / "args.json").write_text(json.dumps({"env_id": "ComPush-v1", "total_timesteps": 64}))
    with pytest.raises(FileNotFoundError, match="no checkpoint to resume from"):
        training.resume(tmp_path)


def test_curves_pool_the_seeds_of_a_recipe_and_draw_the_searchers(tmp_path: Path) -> None:
    # baselines/curves.py: one row per recipe, its IQM at each step pooled over the seeds'
    # episodes (as the boards pool them), the binary search and secant on the same suite.
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("rliable")
    pytest.importorskip("matplotlib")
    from compush.bench.curves import curve_rows, read_curves
    from compush.bench.suite import interquartile_mean

    argv = ["--num-envs", "2", "--n-steps", "32", "--batch-size", "32", "--eval-episodes", "1", "--env-kwargs", SHORT,
            "--run-dir", str(tmp_path), "--total-timesteps", "128", "--checkpoint-every", "64",
            "--curve-episodes", "2"]  # fmt: skip
    runs = [_train([*argv, "--seed", str(seed)]) for seed in (0, 1)]
    (row,) = curve_rows(read_curves(runs), reps=200)
    assert row.runs == 2 and row.steps == [0, 64, 128]
    points = [json.loads((r / "curve.json").read_text())["points"] for r in runs]
    for k in range(3):
        pooled = points[0][k]["errors_pct"] + points[1][k]["errors_pct"]
        assert row.iqm_error_pct[k].value == pytest.approx(interquartile_mean(pooled))
    sys.path.insert(0, str(ROOT / "baselines"))
    try:
        import curves
    finally:
        sys.path.pop(0)
    out = curves.main([*map(str, runs), "--out", str(tmp_path / "curves"), "--reps", "200"])
    text = out.read_text()
    assert "binary-search (scripted)" in text and "secant (scripted)" in text and "ppo (128 steps" in text
    assert (tmp_path / "curves" / "curves-ComPush-v1.png").is_file()


def test_a_curve_point_without_an_estimate_counts_one_hundred_percent() -> None:
    # Regression: the first grid runs wrote NaN (JSON NaN, or None) for a degenerate episode
    # and curves.py refused the matrix; it scores them as the boards do.
    pytest.importorskip("rliable")
    from compush.bench.curves import curve_rows

    point = {"steps": 0, "errors_pct": [float("nan"), None, 2.0, 4.0], "phases_converged_rate": 0.5}
    curve = {"agent": "ppo (1 steps)", "scenario": "ComPush-v2", "seed": 20000, "episodes": 4, "points": [point]}
    (row,) = curve_rows([curve], reps=100)
    assert row.iqm_error_pct[0].value == pytest.approx((4.0 + 100.0) / 2)


def test_a_curve_is_labelled_by_its_runs_recipe_of_record(tmp_path: Path) -> None:
    # Regression: two grid runs' curve.json stored the label of the code that started them,
    # which did not yet name gSDE's redraw interval; curves.py drew them as another recipe than
    # the boards (which label from args.json) and pooled them with the wrong seeds.
    import dataclasses

    from compush.bench.curves import read_curves

    args = training.Args(env_id="ComPushLab-v2", sde_sample_freq=1, log_std_init=-4.0)
    (tmp_path / "args.json").write_text(json.dumps(dataclasses.asdict(args)))
    point = {"steps": 0, "errors_pct": [1.0], "phases_converged_rate": 1.0}
    stale = {"agent": "ppo (1000000 steps)", "scenario": "ComPushLab-v2", "seed": 20000, "episodes": 1,
             "env_kwargs": {}, "points": [point]}  # fmt: skip
    (tmp_path / "curve.json").write_text(json.dumps(stale))
    (curve,) = read_curves([tmp_path])
    assert curve["agent"] == training.run_label(args)
    assert "gSDE noise redrawn every 1 steps" in curve["agent"]


def test_keep_best_makes_the_curves_best_checkpoint_the_runs_model(tmp_path: Path) -> None:
    # --keep-best: model.zip is the model of the curve's best point (re-scored on the curve suite,
    # it gives that point's episodes), the last one is last-model.zip, and curve.json says which.
    pytest.importorskip("stable_baselines3")
    from compush.bench.checkpoints import best_point
    from compush.bench.suite import scored_error

    run = _train([
        "--total-timesteps", "192", "--num-envs", "2", "--n-steps", "32", "--batch-size", "32", "--eval-episodes", "1",
        "--run-dir", str(tmp_path), "--env-kwargs", SHORT, "--checkpoint-every", "64", "--curve-episodes", "2",
        "--keep-best", "true", "--learning-rate", "0.01", "--frame-stack", "2",
    ])  # fmt: skip
    curve = json.loads((run / "curve.json").read_text())
    kept = best_point(curve["points"])
    assert curve["kept_steps"] == kept["steps"]
    assert (run / "last-model.zip").is_file() and not (run / "best").exists()
    again = json.loads(evaluate_run(run, "ComPush-v1", episodes=2, seed=curve["seed"], force=True).read_text())
    assert [scored_error(r["error_pct"]) for r in again["records"]] == kept["errors_pct"]
    assert "the curve's best checkpoint" in json.loads((run / "eval.json").read_text())["agent"]
    # The last model re-scores as the curve's last point (regression: `compush eval --agent
    # RUN/last-model.zip` loaded it bare, without the run's stack, and refused its observations).
    from compush.cli.commands import main

    last = tmp_path / "last.json"
    argv = ["eval", "--agent", str(run / "last-model.zip"), "--scenario", "ComPush-v1", "--overrides", SHORT,
            "--episodes", "2", "--seed", str(curve["seed"]), "--json", str(last)]  # fmt: skip
    assert main(argv) == 0
    final = curve["points"][-1]
    assert final["steps"] == 192
    assert [scored_error(r["error_pct"]) for r in json.loads(last.read_text())["records"]] == final["errors_pct"]


@pytest.mark.parametrize(
    "argv", [["--keep-best", "true", "--curve-episodes", "0"],
             ["--keep-best", "true", "--env-id", "ComPushUnseen-v2", "--curve-env-id", "ComPushUnseenTest-v2"]],
)  # fmt: skip
def test_keep_best_selects_on_the_training_id_only(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    # Selecting a model on the id it is scored on (an unseen track's test split) is refused.
    with pytest.raises(SystemExit):
        training.parse_args(argv)
    assert "--keep-best" in capsys.readouterr().err


def test_a_scripted_reference_line_scores_a_degenerate_episode_one_hundred_percent(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Regression: the binary search ended an episode of ComPushLabUnseen-v2's curve suite
    # without an estimate, and curves.py refused the whole figure (a NaN in the error matrix);
    # the reference lines score it as the curves and the boards do.
    pytest.importorskip("rliable")
    from types import SimpleNamespace

    from compush.bench import curves

    fake = [SimpleNamespace(error_pct=e, time_s=1.0, success=e is not None) for e in (2.0, None, 4.0, float("nan"))]
    monkeypatch.setattr(curves, "run_suite", lambda *a, **kw: fake)
    curve = {"scenario": "ComPush-v2", "seed": 20000, "episodes": 4, "env_kwargs": {}}
    (line,) = curves.reference_lines(curve, ["binary-search"]).values()
    assert line.value == pytest.approx((4.0 + 100.0) / 2)


def test_the_line_bonus_credits_each_accepted_line_once_by_its_offset_from_the_true_com() -> None:
    """--line-bonus: an episode's bonus (reward minus the env's) is the sum of line_bonus over its
    accepted lines, read back from the final info's lines and true CoM: each line once, at its
    phase's end, timed-out phases nothing."""
    pytest.importorskip("stable_baselines3")
    import numpy as np

    from compush.integrations.sb3 import ComPushVecEnv
    from compush.integrations.sb3_wrappers import LineBonus, line_bonus

    venv = LineBonus(ComPushVecEnv("ComPushLab-v2", num_envs=2, floor={"tier": "fast"}), 2.0, 0.2)
    venv.seed(3)
    venv.reset()
    diameter = venv.env_method("scene", indices=[0])[0].diameter
    bonus, credits, episodes = np.zeros(2), [0, 0], 0
    while episodes < 6:
        _, rewards, dones, infos = venv.step(np.zeros((2, 1), dtype=np.float32))
        for i, info in enumerate(infos):
            extra = float(rewards[i]) - info["env_reward"]
            bonus[i] += extra
            credits[i] += abs(extra) > 1e-6
            if dones[i]:
                expected = sum(line_bonus(line["point"], line["direction"], info["com_true"], diameter, 2.0, 0.2)
                               for line in info["lines"] if line["converged"])  # fmt: skip
                assert bonus[i] == pytest.approx(expected, abs=1e-5)
                assert credits[i] <= sum(line["converged"] for line in info["lines"])
                bonus[i], credits[i], episodes = 0.0, 0, episodes + 1


def test_the_line_bonus_is_full_through_the_com_and_nothing_beyond_its_tolerance() -> None:
    pytest.importorskip("stable_baselines3")
    from compush.integrations.sb3_wrappers import line_bonus

    assert line_bonus((0.0, -0.1), (0.0, 1.0), (0.0, 0.02), 0.2, 1.5, 0.1) == 1.5
    assert line_bonus((0.0, -0.1), (0.0, 1.0), (0.01, 0.02), 0.2, 1.0, 0.1) == pytest.approx(0.5)
    assert line_bonus((0.0, -0.1), (0.0, 1.0), (-0.03, 0.0), 0.2, 1.0, 0.1) == 0.0


@pytest.mark.parametrize(("flag", "value"), [("--line-bonus", "-1"), ("--line-bonus", "nan"),
                                             ("--line-bonus-tolerance", "0")])  # fmt: skip
def test_a_bad_line_bonus_is_refused_by_name(flag: str, value: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        training.parse_args([flag, value])
    assert flag in capsys.readouterr().err


def test_the_line_heading_is_the_heading_that_ends_each_phase_on_the_true_com() -> None:
    """line_heading: holding it (noise-free sim) ends every phase at the stop rule's floor, with
    the estimate on the true CoM: the target HeadingProgress rewards is the right one, sign included."""
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    import numpy as np

    from compush.env.single import HEADING_SCALE
    from compush.integrations.sb3_wrappers import line_heading

    env = gym.make("ComPush-v2")
    env.reset(seed=5)
    for _ in range(2000):
        target = line_heading(env.unwrapped.scene())  # type: ignore[attr-defined]
        _, _, terminated, truncated, info = env.step(np.array([target / HEADING_SCALE], dtype=np.float32))
        if terminated or truncated:
            break
    assert terminated and all(line["converged"] for line in info["lines"])
    assert info["error_pct"] < 0.01


def test_heading_progress_pays_each_phase_its_heading_gain_towards_the_line() -> None:
    """--heading-progress: a phase's extra reward is weight * (|h*| - |h - h*|) for the heading h
    it reached, summed step by step (the phase-ending step pays nothing), and the target follows
    the phases and the autoreset."""
    pytest.importorskip("stable_baselines3")
    import numpy as np

    from compush.integrations.sb3 import ComPushVecEnv
    from compush.integrations.sb3_wrappers import HEADING, PHASE, HeadingIncrements, HeadingProgress, line_heading

    progress = HeadingProgress(ComPushVecEnv("ComPush-v2", num_envs=2), 2.0)
    venv = HeadingIncrements(progress, 0.5)
    venv.seed(7)
    obs = venv.reset()
    for i in range(2):
        assert progress.target[i] == line_heading(progress.env_method("scene", indices=[i])[0])
    paid, phase_start_target = np.zeros(2), progress.target.copy()
    checked = 0
    for _ in range(3000):
        target, before = progress.target.copy(), obs.copy()
        # Half-way to the line and stay: the phase's pay is known in closed form.
        aim = target / 2
        obs, rewards, dones, infos = venv.step(np.clip((aim - obs[:, HEADING]) / np.radians(0.5), -1, 1).reshape(2, 1))
        extra = rewards - np.array([info["env_reward"] for info in infos])
        ended = dones | (obs[:, PHASE] > before[:, PHASE])
        for i in np.flatnonzero(ended):
            assert extra[i] == 0.0
            expected = 2.0 * (abs(phase_start_target[i]) - abs(before[i, HEADING] - phase_start_target[i]))
            assert paid[i] == pytest.approx(expected, abs=1e-4)
            checked += 1
            paid[i] = 0.0
        paid[~ended] += extra[~ended]
        phase_start_target = progress.target.copy()
        if checked >= 3:
            break
    assert checked >= 3


def test_net_arch_sets_the_hidden_layers_and_a_bad_one_is_refused_by_name(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("stable_baselines3")
    from compush.integrations.sb3 import ComPushVecEnv

    args = training.parse_args(["--algo", "sac", "--net-arch", "32,16"])
    model = training.make_model(args, ComPushVecEnv("ComPush-v1", num_envs=1))
    widths = [layer.out_features for layer in model.actor.latent_pi if hasattr(layer, "out_features")]
    assert widths == [32, 16]
    assert "hidden layers 32,16" in training.run_label(args)
    for bad in ("64,x", "0", ","):
        with pytest.raises(SystemExit):
            training.parse_args(["--net-arch", bad])
        assert "--net-arch" in capsys.readouterr().err
