"""The leaderboard: every built-in agent and every trained run on one seed suite, as markdown and a plot.

    python baselines/compare.py --runs runs/*/ --episodes 50 --seed 10000 --out docs/results

Scores the built-in agents (random, binary-search, rest, multipoint) with ``compush eval`` on
``--episodes`` episodes reset with seeds ``--seed``, ``--seed + 1``, ... (the suite
``train_sb3.py`` evaluates its models on, so trained runs compare on the same CoMs), reads the
``eval.json`` of each run directory given, and writes ``leaderboard.md``, ``leaderboard.png``
and one JSON per built-in agent into ``--out``. Every number comes from this command.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from compush.cli import main as compush

BUILT_IN = ("random", "binary-search", "rest", "multipoint")


def run(argv: list[str] | None = None) -> int:
    """Runs the comparison; returns the exit status of ``compush compare``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="*", default=[], help="train_sb3.py run directories (with eval.json)")
    parser.add_argument("--episodes", type=int, default=50, help="episodes per built-in agent")
    parser.add_argument("--seed", type=int, default=10_000, help="first seed of the suite")
    parser.add_argument("--scenario", default="ComPush-v0", help="env id or preset of the suite")
    parser.add_argument("--out", default="docs/results", help="output directory")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for agent in BUILT_IN:
        path = out / f"eval-{agent}.json"
        scenario = [] if agent == "multipoint" else ["--scenario", args.scenario]
        code = compush(["eval", "--agent", agent, *scenario, "--episodes", str(args.episodes),
                        "--seed", str(args.seed), "--json", str(path)])  # fmt: skip
        if code:
            return code
        files.append(str(path))
    for run_dir in args.runs:
        evaluation = Path(run_dir) / "eval.json"
        doc = json.loads(evaluation.read_text())
        if doc.get("seed") != args.seed or doc.get("episodes") != args.episodes:
            print(f"note: {evaluation} was evaluated on seed {doc.get('seed')} x {doc.get('episodes')}, "
                  f"not {args.seed} x {args.episodes}")  # fmt: skip
        files.append(str(evaluation))
    return compush(
        ["compare", *files, "--markdown", str(out / "leaderboard.md"), "--plot", str(out / "leaderboard.png")]
    )


if __name__ == "__main__":
    raise SystemExit(run())
