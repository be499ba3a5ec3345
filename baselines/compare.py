"""The leaderboard: every built-in agent and every trained run on one seed suite, as markdown and a plot.

    python baselines/compare.py --scenario ComPush-v1 --runs runs/*/ --episodes 50 --seed 10000 --out docs/results/v1

Scores the built-in agents (random, binary-search, rest, multipoint, secant) with ``compush eval`` on
``--episodes`` episodes reset with seeds ``--seed``, ``--seed + 1``, ... (the suite
``train_sb3.py`` evaluates its models on, so trained runs compare on the same CoMs), reads the
``eval.json`` of each run directory given, and writes ``leaderboard.md``, ``leaderboard.png``
and one JSON per built-in agent into ``--out``. Every number comes from this command.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from compush import ENV_IDS
from compush.cli.commands import main as compush

BUILT_IN = ("random", "binary-search", "rest", "multipoint", "secant")
#: The three-attachment preset of each suite's version, for the multipoint agent.
#: (The lab presets have none, so a lab suite's leaderboard has no multipoint row.)
THREE_POINT = {"paper-sim": "paper-sim-3pt", "fast-push": "fast-push-3pt"}


def run(argv: list[str] | None = None) -> int:
    """Runs the comparison; returns the exit status of ``compush compare``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="*", default=[], help="train_sb3.py run directories (with eval.json)")
    parser.add_argument("--episodes", type=int, default=50, help="episodes per built-in agent")
    parser.add_argument("--seed", type=int, default=10_000, help="first seed of the suite")
    parser.add_argument("--scenario", default="ComPush-v1", choices=sorted(ENV_IDS), help="env id of the suite")
    parser.add_argument("--out", default="docs/results", help="output directory")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    suite = ENV_IDS[args.scenario]
    for agent in BUILT_IN:
        path = out / f"eval-{agent}.json"
        scenario = ["--scenario", args.scenario]
        if agent == "multipoint" and str(suite["preset"]) not in THREE_POINT:
            continue
        if agent == "multipoint":
            # Three attachment points: the suite's 3-point preset with the suite's CoM draw.
            three = {"preset": THREE_POINT[str(suite["preset"])], "task": suite["task"]}
            scenario = ["--scenario", json.dumps(three)]
        code = compush(["eval", "--agent", agent, *scenario, "--episodes", str(args.episodes),
                        "--seed", str(args.seed), "--json", str(path)])  # fmt: skip
        if code:
            return code
        if agent == "multipoint":
            # Label the suite as the eval of a preset would, not by the inline JSON that set it.
            doc = json.loads(path.read_text())
            doc["scenario"] = f"{THREE_POINT[str(suite['preset'])]} (CoM within R/3)"
            path.write_text(json.dumps(doc, indent=1) + "\n")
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
