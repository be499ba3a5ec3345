"""The leaderboards: every built-in agent and every trained run on each track's seed suite, one board per track.

    python baselines/compare.py --runs docs/results/v1/runs/*/ docs/results/lab/runs/*/ --episodes 50 --seed 10000 \\
        --out docs/results/v1

A *track* is an env id every agent on its board is scored on: by default ``ComPush-v1`` (the
study's simulation), ``ComPushLab-v1`` (sim-to-lab) and ``ComPushUnseenTest-v1`` (unseen
payloads, the family's held-out test split); ``--track`` (repeatable) names others. For each
track this

- scores the built-in agents (``--agents``; random, binary-search, rest, secant by default) with
  ``compush eval --scenario TRACK`` on ``--episodes`` episodes reset with seeds ``--seed``,
  ``--seed + 1``, ... (the suite ``train_sb3.py`` evaluates its models on), into
  ``--out/eval-<TRACK>-<AGENT>.json``. ``multipoint`` pushes from three points, a different env
  (the track's ``-3pt`` preset with its CoM draw): asked for, it gets a board of its own, since
  every agent on a board ran under the same id; the lab presets have no three-point variant.
- takes each trained run directory of ``--runs`` (all tracks share the list) whose score on the
  track is on the same suite: ``RUN/eval-<TRACK>.json`` (written by ``baselines/evaluate_runs.py``:
  a model trained on ``ComPush-v1`` scored on ``ComPushLab-v1``), else ``RUN/eval.json`` when the
  run was scored on the track during training (``train_sb3.py --env-id TRACK``). A run with
  neither is scored now with ``--evaluate`` (``evaluate_runs.py``: minutes per run on the lab),
  else left off with a note.

Then ``compush compare`` makes one board per track (and per other id a run was scored on) from
those files, with the benchmark's statistics, into ``--out/leaderboard.md`` and one
performance-profile figure per board, ``--out/profile-<TRACK>.png``. Every number comes from
this command.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path
from typing import Any

from compush import ENV_IDS
from compush.cli.commands import main as compush

#: The built-in agents every track scores by default.
BUILT_IN = ("random", "binary-search", "rest", "secant")
#: The default tracks: the study's simulation, its experiment (sim-to-lab), and the unseen
#: payloads' held-out test split.
TRACKS = ("ComPush-v1", "ComPushLab-v1", "ComPushUnseenTest-v1")
#: Episodes per track when ``--episodes`` is not given: 50, and on the unseen test split one
#: per test payload (64: seeds s..s+63 run each test scenario once; docs/protocol.md).
DEFAULT_EPISODES = 50
TRACK_EPISODES = {"ComPushUnseenTest-v1": 64, "ComPushUnseenTest-v2": 64, "ComPushLabUnseenTest-v2": 64}
#: The three-attachment preset of each suite's version, for the multipoint agent.
#: (The lab presets have none, so a lab track has no multipoint board.)
THREE_POINT = {"paper-sim": "paper-sim-3pt", "fast-push": "fast-push-3pt"}


def _evaluate_runs() -> Any:
    """``evaluate_runs.py`` beside this file, imported by path (``baselines/`` is not a package)."""
    import importlib.util

    if "evaluate_runs" in sys.modules:
        return sys.modules["evaluate_runs"]
    spec = importlib.util.spec_from_file_location("evaluate_runs", Path(__file__).with_name("evaluate_runs.py"))
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["evaluate_runs"] = module
    spec.loader.exec_module(module)
    return module


def _on_suite(path: Path, seed: int, episodes: int) -> bool:
    doc = json.loads(path.read_text())
    return bool(doc.get("seed") == seed and doc.get("episodes") == episodes)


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
    (with a note)."""
    candidates = [run_dir / f"eval-{track}.json"]
    trained = run_dir / "eval.json"
    if trained.is_file() and json.loads(trained.read_text()).get("scenario") == track:
        candidates.append(trained)
    for path in candidates:
        if path.is_file() and _on_suite(path, seed, episodes):
            return path
    if evaluate:
        print(f"scoring {run_dir} on {track} ({episodes} episodes from seed {seed})", file=sys.stderr)
        return Path(_evaluate_runs().evaluate_run(run_dir, track, episodes=episodes, seed=seed, force=True))
    print(
        f"note: {run_dir} has no score on {track} for {episodes} episodes from seed {seed}, left off "
        f"(--evaluate, or `python baselines/evaluate_runs.py --track {track} {run_dir}`, scores it)",
        file=sys.stderr,
    )
    return None


def run(argv: list[str] | None = None) -> int:
    """Runs the comparison; returns the exit status of ``compush compare``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--track",
        "--scenario",
        dest="tracks",
        action="append",
        metavar="ENV_ID",
        help=f"env id of a board, repeatable (default {' and '.join(TRACKS)}; --scenario is the old name)",
    )
    parser.add_argument("--agents", nargs="+", default=list(BUILT_IN), help="built-in agents scored on every track")
    parser.add_argument("--runs", nargs="*", default=[], help="train_sb3.py run directories (see the docstring)")
    parser.add_argument("--evaluate", action="store_true", help="score a run that lacks a track's file now")
    parser.add_argument(
        "--reuse",
        action="store_true",
        help="keep a built-in agent's eval-<TRACK>-<AGENT>.json already in --out on the same suite instead of "
        "scoring it again (only when nothing the agent or the env runs has changed since)",
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=None,
        help=f"episodes per agent and track (default {DEFAULT_EPISODES}, and one per test payload on the unseen "
        f"test id: {TRACK_EPISODES})",
    )
    parser.add_argument("--seed", type=int, default=10_000, help="first seed of the suite")
    parser.add_argument("--reps", type=int, default=2000, help="bootstrap resamples of compush compare's CIs")
    parser.add_argument("--out", default="docs/results", help="output directory")
    args = parser.parse_args(argv)
    tracks = list(dict.fromkeys(args.tracks or TRACKS))
    for track in tracks:
        if track not in ENV_IDS:
            parser.error(f"--track {track!r}: not an env id; the registered ids are {', '.join(ENV_IDS)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for track in tracks:
        suite = ENV_IDS[track]
        episodes = args.episodes if args.episodes is not None else TRACK_EPISODES.get(track, DEFAULT_EPISODES)
        for agent in args.agents:
            path = out / f"eval-{track}-{agent}.json"
            scenario = ["--scenario", track]
            label = track
            if agent == "multipoint":
                if str(suite["preset"]) not in THREE_POINT:
                    print(f"note: {track} has no three-point preset; no multipoint board for it", file=sys.stderr)
                    continue
                label = f"{THREE_POINT[str(suite['preset'])]} (CoM within R/3)"
            if args.reuse and path.is_file():
                why = reusable(path, agent=agent, scenario=label, seed=args.seed, episodes=episodes)
                if why is None:
                    files.append(str(path))
                    continue
                print(f"note: not reusing {path}: {why}; scoring {agent} on {track} again", file=sys.stderr)
            if agent == "multipoint":
                # Three attachment points: the suite's 3-point preset with the suite's CoM draw.
                scenario = [
                    "--scenario",
                    json.dumps({"preset": THREE_POINT[str(suite["preset"])], "task": suite["task"]}),
                ]
            code = compush(["eval", "--agent", agent, *scenario, "--episodes", str(episodes),
                            "--seed", str(args.seed), "--json", str(path)])  # fmt: skip
            if code:
                return code
            if agent == "multipoint":
                # Label the suite as the eval of a preset would, not by the inline JSON that set it.
                doc = json.loads(path.read_text())
                doc["scenario"] = label
                path.write_text(json.dumps(doc, indent=1) + "\n")
            files.append(str(path))
        for run_dir in args.runs:
            found = run_file(Path(run_dir), track, seed=args.seed, episodes=episodes, evaluate=args.evaluate)
            if found is not None:
                files.append(str(found))
    board = out / "leaderboard.md"
    code = compush(["compare", *files, "--markdown", str(board), "--profile-dir", str(out), "--reps", str(args.reps)])
    if code == 0:
        # --reuse only skips re-scoring what would come out the same; the command is the one without it.
        made = shlex.join(["python", "baselines/compare.py", *(a for a in argv if a != "--reuse")])
        head = (
            f"# Leaderboards\n\nMade by `{made}`: the built-in agents' runs are the `eval-<TRACK>-<AGENT>.json` "
            "beside this file, the trained runs' their run directories'. Each board's `compush compare` line "
            "makes that board again from the run files.\n\n"
        )
        board.write_text(head + board.read_text())
    return code


if __name__ == "__main__":
    raise SystemExit(run())
