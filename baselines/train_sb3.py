"""Train a stable-baselines3 agent on ComPush (CleanRL-style: one seeded, self-contained script).

    python baselines/train_sb3.py --algo ppo --total-timesteps 200000 --seed 0
    python baselines/train_sb3.py --algo recurrent-ppo --env-id ComPushLab-v0

Writes ``runs/{env}__{algo}__{seed}__{time}/`` with ``model.zip``, ``args.json`` and
``eval.json`` (the same format as ``compush eval --json``, so ``compush compare`` ranks it
against the scripted baselines on the same seed suite).
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import sys
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import compush
from compush.evaluate import run_suite, summarize


@dataclass
class Args:
    """Command-line arguments; each field's docstring is its --help text."""

    env_id: str = "ComPush-v0"
    """registered env id (ComPush-v0, ComPushLab-v0)"""
    algo: str = "ppo"
    """ppo, sac, or recurrent-ppo (needs sb3-contrib; the task needs memory)"""
    total_timesteps: int = 200_000
    """environment steps to train for"""
    seed: int = 0
    """seed of the envs, the networks and the evaluation suite"""
    num_envs: int = 8
    """parallel environments (the native vector env)"""
    eval_episodes: int = 50
    """episodes of the final evaluation (seeds seed+10000 ... , disjoint from training)"""
    run_dir: str = "runs"
    """where run directories are created"""
    learning_rate: float = 3e-4
    """optimizer step size"""
    device: str = "cpu"
    """torch device; the policies are small, cpu is usually fastest"""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    """extra env keyword arguments as JSON, e.g. '{"task": {"phase_time_limit": 30}}'"""


def parse_args(argv: list[str] | None = None) -> Args:
    """Args from the command line, one flag per dataclass field (docstrings as help)."""
    doc = _field_docs()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for f in fields(Args):
        flag = "--" + f.name.replace("_", "-")
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
        if f.name == "env_kwargs":
            parser.add_argument(flag, type=json.loads, default=default, help=doc.get(f.name))
        else:
            parser.add_argument(flag, type=type(default), default=default, help=doc.get(f.name))
    return Args(**vars(parser.parse_args(argv)))


def _field_docs() -> dict[str, str]:
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(Args))
    docs: dict[str, str] = {}
    body = tree.body[0].body  # type: ignore[attr-defined]
    for node, nxt in itertools.pairwise(body):
        if isinstance(node, ast.AnnAssign) and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant):
            docs[node.target.id] = str(nxt.value.value)  # type: ignore[union-attr]
    return docs


def make_model(args: Args, venv: Any) -> Any:
    """The SB3 model for ``args.algo``."""
    import stable_baselines3 as sb3

    common = {"seed": args.seed, "device": args.device, "learning_rate": args.learning_rate, "verbose": 0}
    if args.algo == "ppo":
        return sb3.PPO("MlpPolicy", venv, n_steps=256, batch_size=256, **common)
    if args.algo == "sac":
        return sb3.SAC("MlpPolicy", venv, learning_starts=1000, **common)
    if args.algo == "recurrent-ppo":
        try:
            from sb3_contrib import RecurrentPPO
        except ImportError:
            sys.exit("recurrent-ppo needs sb3-contrib: pip install sb3-contrib")
        return RecurrentPPO("MlpLstmPolicy", venv, n_steps=256, batch_size=256, **common)
    sys.exit(f"unknown --algo {args.algo!r}: ppo, sac or recurrent-ppo")


def main(argv: list[str] | None = None) -> Path:
    """Trains, saves and evaluates; returns the run directory."""
    args = parse_args(argv)
    from compush.sb3 import ComPushVecEnv

    stamp = time.strftime("%Y%m%d-%H%M%S")
    run = Path(args.run_dir) / f"{args.env_id}__{args.algo}__{args.seed}__{stamp}"
    run.mkdir(parents=True, exist_ok=False)
    (run / "args.json").write_text(json.dumps(dataclasses.asdict(args), indent=2) + "\n")

    venv = ComPushVecEnv(args.env_id, num_envs=args.num_envs, **args.env_kwargs)
    venv.seed(args.seed)
    model = make_model(args, venv)
    started = time.perf_counter()
    model.learn(total_timesteps=args.total_timesteps)
    train_s = time.perf_counter() - started
    model.save(run / "model.zip")
    venv.close()

    scenario = dict(compush.ENV_IDS[args.env_id])
    records = run_suite(
        model, scenario, episodes=args.eval_episodes, seed=args.seed + 10_000, env_kwargs=args.env_kwargs or None
    )
    summary = summarize(records, seed=args.seed)
    (run / "eval.json").write_text(
        json.dumps(
            {
                "agent": f"{args.algo} ({args.total_timesteps} steps, seed {args.seed})",
                "scenario": args.env_id,
                "seed": args.seed + 10_000,
                "episodes": args.eval_episodes,
                "train_seconds": train_s,
                "summary": summary.as_dict(),
                "records": [r.as_dict() for r in records],
            },
            indent=2,
        )
        + "\n"
    )
    print(
        f"{run}: mean error {summary.mean_error_pct:.2f} % D, success {summary.success_rate:.2f}, "
        f"trained {args.total_timesteps} steps in {train_s:.0f} s"
    )
    return run


if __name__ == "__main__":
    main()
