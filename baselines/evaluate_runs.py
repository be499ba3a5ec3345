"""Score train_sb3.py runs on another env id (sim-to-lab, unseen payloads): RUN/model.zip into RUN/eval-<ENV_ID>.json.

    python baselines/evaluate_runs.py --track ComPushLab-v1 docs/results/v1/runs/*/ --episodes 50 --seed 10000

For each run directory ``train_sb3.py`` wrote, loads ``model.zip`` as ``compush eval --agent
RUN/model.zip`` does (:func:`compush.bench.agent_specs.load_agent`; behind the saved observation
statistics, ``vecnormalize.pkl``, when the run normalised its observations) and scores it on the
env id ``--track`` with ``compush eval``'s suite (episode k reset with ``--seed`` + k, the CoM
drawn per episode) and the run's own env kwargs (its decision period: ``env_kwargs`` of its
``eval.json``, as ``compush eval --overrides`` takes them). Writes ``RUN/eval-<ENV_ID>.json``, the
``compush eval --json`` format with the run's ``training`` fields (algo, env id, total timesteps,
seed, from ``args.json``), so ``compush compare`` puts it on the track's board, in the row of its
recipe, marked with the env it was trained on. A file already there with the same seed and
episodes is kept unless ``--force``. ``baselines/compare.py --evaluate`` calls this for every run
a track lacks.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

from compush import ENV_IDS
from compush.bench.agent_specs import load_agent
from compush.bench.suite import run_suite, summarize
from compush.sim.scenario import load_scenario


def _train_module() -> ModuleType:
    """``train_sb3.py`` beside this file, imported by path (``baselines/`` is not a package)."""
    if "train_sb3" in sys.modules:
        return sys.modules["train_sb3"]
    spec = importlib.util.spec_from_file_location("train_sb3", Path(__file__).with_name("train_sb3.py"))
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["train_sb3"] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def eval_file(run: Path, track: str) -> Path:
    """Where the score of ``run`` on ``track`` goes."""
    return run / f"eval-{track}.json"


def evaluate_run(run: Path, track: str, *, episodes: int, seed: int, force: bool = False) -> Path:
    """Scores ``run``'s model on ``track`` and writes (and returns) ``run/eval-<track>.json``;
    keeps the file when it already holds ``episodes`` episodes from ``seed`` (unless ``force``)."""
    out = eval_file(run, track)
    if out.is_file() and not force:
        doc = json.loads(out.read_text())
        if doc.get("seed") == seed and doc.get("episodes") == episodes:
            return out
    if track not in ENV_IDS:
        raise SystemExit(f"--track {track!r}: not an env id; the registered ids are {', '.join(ENV_IDS)}")
    config = json.loads((run / "args.json").read_text())
    trained = json.loads((run / "eval.json").read_text()) if (run / "eval.json").is_file() else {}
    train = _train_module()
    env_kwargs: dict[str, Any] = trained.get("env_kwargs")
    if env_kwargs is None:
        # A run without an eval.json: its env kwargs as train_sb3.py makes them from its args.
        env_kwargs = train.env_kwargs_of(train.Args(**config))
    scenario = dict(ENV_IDS[track])
    agent: Any = load_agent(str(run / "model.zip"), load_scenario(scenario, **env_kwargs), seed)
    if config.get("norm_obs"):
        from stable_baselines3.common.vec_env import VecNormalize

        from compush.integrations.sb3 import ComPushVecEnv

        venv: Any = ComPushVecEnv(track, num_envs=1, **env_kwargs)
        stack = int(config.get("frame_stack", 1))
        if stack > 1:
            from stable_baselines3.common.vec_env import VecFrameStack

            venv = VecFrameStack(venv, n_stack=stack)
        stats = VecNormalize.load(str(run / "vecnormalize.pkl"), venv)
        stats.training = False
        agent = train.NormalizedAgent(agent, stats)
    if int(config.get("frame_stack", 1)) > 1:
        # Stacked as in training: the normalisation (if any) applies to the stack.
        agent = train.StackedAgent(agent, int(config["frame_stack"]))
    records = run_suite(agent, scenario, episodes=episodes, seed=seed, env_kwargs=env_kwargs or None)
    training = {key: config[key] for key in ("algo", "env_id", "total_timesteps", "seed")}
    doc = {
        "agent": train.agent_label(
            config["algo"], config["total_timesteps"], env_kwargs, int(config.get("frame_stack", 1))
        ),
        "scenario": track,
        "seed": seed,
        "episodes": episodes,
        "env_kwargs": env_kwargs,
        "training": training,
        "model": str(run / "model.zip"),
        "summary": summarize(records, seed=int(config["seed"])).as_dict(),
        "records": [r.as_dict() for r in records],
    }
    out.write_text(json.dumps(doc, indent=2) + "\n")
    return out


def run(argv: list[str] | None = None) -> int:
    """Scores every run given; returns 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", metavar="RUN_DIR", help="train_sb3.py run directories (with model.zip)")
    parser.add_argument("--track", required=True, help="env id to score on, e.g. ComPushLab-v1")
    parser.add_argument("--episodes", type=int, default=50, help="episodes (default 50)")
    parser.add_argument("--seed", type=int, default=10_000, help="first seed of the suite (default 10000)")
    parser.add_argument("--force", action="store_true", help="score again even where the file is already there")
    args = parser.parse_args(argv)
    for run_dir in args.runs:
        out = evaluate_run(Path(run_dir), args.track, episodes=args.episodes, seed=args.seed, force=args.force)
        s = json.loads(out.read_text())["summary"]
        print(f"{out}: IQM error {s['iqm_error_pct']:.2f} % D, success {s['success_rate']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(run())
