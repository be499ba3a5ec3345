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

from compush import ENV_IDS
from compush.bench.runs import reusable, run_file
from compush.bench.tracks import BUILT_IN, DEFAULT_EPISODES, THREE_POINT, TRACK_EPISODES, TRACKS, track_episodes
from compush.cli.commands import main as compush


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
        help=f"env id of a board, repeatable (default {' and '.join(TRACKS)}; --scenario is the same flag)",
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
        episodes = args.episodes if args.episodes is not None else track_episodes(track)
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
