"""Run files on a track's suite: a trained run scored on another env id, and which file may stand for an agent.

A trained run is a directory ``baselines/train_sb3.py`` wrote (``model.zip``, ``args.json``,
``eval.json``, ``vecnormalize.pkl`` when it normalised its observations). :func:`evaluate_run`
scores its model on another env id (sim-to-lab, unseen payloads) into ``eval-<ENV_ID>.json``
beside it; :func:`run_file` finds the file that scores a run on a track's suite;
:func:`reusable` says whether a built-in agent's run file may be kept instead of scored again.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from compush.bench.agent_specs import load_agent
from compush.bench.suite import run_suite, summarize
from compush.bench.training import env_kwargs_of, read_args, run_label, training_fields
from compush.sim.args import UsageError
from compush.sim.scenario import ENV_IDS, load_scenario


def eval_file(run: Path, track: str) -> Path:
    """Where the score of ``run`` on ``track`` goes."""
    return run / f"eval-{track}.json"


def on_suite(path: Path, seed: int, episodes: int) -> bool:
    """Whether the run file ``path`` holds ``episodes`` episodes from ``seed``."""
    doc = json.loads(path.read_text())
    return bool(doc.get("seed") == seed and doc.get("episodes") == episodes)


def load_run_agent(run: Path, track: str, env_kwargs: dict[str, Any], seed: int) -> Any:
    """``run``'s model as an agent for ``track``, wrapped as the run trained it
    (:func:`compush.bench.training.run_agent`, which :func:`load_agent` applies to a
    ``model.zip`` with its ``args.json`` beside it)."""
    return load_agent(str(run / "model.zip"), load_scenario(dict(ENV_IDS[track]), **env_kwargs), seed)


def evaluate_run(run: Path, track: str, *, episodes: int, seed: int, force: bool = False) -> Path:
    """Scores ``run``'s model on ``track`` and writes (and returns) ``run/eval-<track>.json``;
    keeps the file when it already holds ``episodes`` episodes from ``seed`` (unless ``force``).

    The file is the ``compush eval --json`` format with the run's ``training`` fields, scored with
    the run's own env kwargs (those of its ``eval.json``, else as its ``args.json`` makes them).

    Raises:
        UsageError: ``track`` is not a registered env id.
    """
    out = eval_file(run, track)
    if out.is_file() and not force and on_suite(out, seed, episodes):
        return out
    if track not in ENV_IDS:
        raise UsageError(f"--track {track!r}: not an env id; the registered ids are {', '.join(ENV_IDS)}")
    args = read_args(run)
    trained = json.loads((run / "eval.json").read_text()) if (run / "eval.json").is_file() else {}
    env_kwargs: dict[str, Any] | None = trained.get("env_kwargs")
    if env_kwargs is None:
        env_kwargs = env_kwargs_of(args)
    agent = load_run_agent(run, track, env_kwargs, seed)
    scenario = dict(ENV_IDS[track])
    records = run_suite(agent, scenario, episodes=episodes, seed=seed, env_kwargs=env_kwargs or None)
    doc = {
        "agent": run_label(args, env_kwargs),
        "scenario": track,
        "seed": seed,
        "episodes": episodes,
        "env_kwargs": env_kwargs,
        "training": training_fields(args),
        "model": str(run / "model.zip"),
        "summary": summarize(records, seed=args.seed).as_dict(),
        "records": [r.as_dict() for r in records],
    }
    out.write_text(json.dumps(doc, indent=2) + "\n")
    return out


def reusable(path: Path, *, agent: str, scenario: str, seed: int, episodes: int) -> str | None:
    """Why the built-in run file ``path`` cannot stand for ``agent`` on ``scenario``'s suite
    (``None`` when it can): a board must never be built from a run of another agent, id, set of
    env overrides, seed or episode count, whatever the file is called."""
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        return f"it cannot be read as a run file ({e})"
    if not isinstance(doc, dict):
        return "it is not a run file (no JSON object)"
    wanted = {"agent": agent, "scenario": scenario, "env_kwargs": {}, "seed": seed, "episodes": episodes}
    for key, value in wanted.items():
        if doc.get(key, {} if key == "env_kwargs" else None) != value:
            return f"its {key} is {doc.get(key)!r}, not {value!r}"
    return None


def run_file(run_dir: Path, track: str, *, seed: int, episodes: int, evaluate: bool) -> Path | None:
    """The file that scores ``run_dir`` on ``track``'s suite: ``eval-<track>.json``, else
    ``eval.json`` when the run was scored on ``track``; scored now with ``evaluate``; else None
    (with a note on stderr)."""
    candidates = [eval_file(run_dir, track)]
    trained = run_dir / "eval.json"
    if trained.is_file() and json.loads(trained.read_text()).get("scenario") == track:
        candidates.append(trained)
    for path in candidates:
        if path.is_file() and on_suite(path, seed, episodes):
            return path
    if evaluate:
        print(f"scoring {run_dir} on {track} ({episodes} episodes from seed {seed})", file=sys.stderr)
        return evaluate_run(run_dir, track, episodes=episodes, seed=seed, force=True)
    print(
        f"note: {run_dir} has no score on {track} for {episodes} episodes from seed {seed}, left off "
        f"(--evaluate, or `python baselines/evaluate_runs.py --track {track} {run_dir}`, scores it)",
        file=sys.stderr,
    )
    return None
