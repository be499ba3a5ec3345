"""The rate-feedback agent's one constant, chosen on the training ids only: a gain sweep with its selection rule.

    python baselines/select_gain.py --out docs/results/v2/rate-feedback-gain

Scores :class:`compush.agents.rate_feedback.RateFeedbackAgent` at each ``--gains`` value on
``--episodes`` episodes from seed ``--seed`` (0: training seeds, never the boards' 10000 on)
of each training id (``--train-id``, repeatable; by default the four v2 ids an agent may tune
on) and picks the gain by the rule in :mod:`compush.bench.gain_selection`. Writes ``gain.md``
(the table, the choice, the command) and ``gain.json`` into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from compush.bench.gain_selection import STABLE, TRAIN_IDS, choose, sweep


def main(argv: list[str] | None = None) -> float:
    """Runs the sweep, writes the table; returns the chosen gain."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train-id", dest="ids", action="append", metavar="ENV_ID", help=f"default {TRAIN_IDS}")
    parser.add_argument("--gains", nargs="+", type=float, default=[0.5, 1.0, 1.5, 2.0, 2.5, 3.0])
    parser.add_argument("--episodes", type=int, default=32)
    parser.add_argument("--seed", type=int, default=0, help="first training seed (the boards start at 10000)")
    parser.add_argument("--out", default="docs/results/v2/rate-feedback-gain")
    args = parser.parse_args(argv)
    ids = list(dict.fromkeys(args.ids or TRAIN_IDS))
    gains = sorted(set(args.gains))
    try:
        results = sweep(ids, gains, episodes=args.episodes, seed=args.seed)
    except ValueError as e:
        parser.error(str(e))
    chosen = choose(gains, {g: [results[i][str(g)]["phases_converged_rate"] for i in ids] for g in gains})
    made = shlex.join(["python", "baselines/select_gain.py", *(argv if argv is not None else sys.argv[1:])])
    lines = [
        "# The rate-feedback agent's gain, chosen on the training ids",
        "",
        f"Made by `{made}`: {args.episodes} episodes from seed {args.seed} per id and gain. Each cell: IQM error"
        " (% D), the fraction of phases ended, the mean episode time.",
        "",
        "| gain | " + " | ".join(ids) + " |",
        "|---|" + "---|" * len(ids),
    ]
    for g in gains:
        cells = [results[i][str(g)] for i in ids]
        row = [
            f"{c['iqm_error_pct']:.2f} ({100 * c['phases_converged_rate']:.0f} %, {c['mean_time_s']:.1f} s)"
            for c in cells
        ]
        lines.append(f"| {g:g} | " + " | ".join(row) + " |")
    lines += [
        "",
        f"Chosen: **{chosen:g}** (stable: every id ends at least {100 * STABLE:.0f} % of its phases; the largest"
        " stable gain one grid step below the first unstable one).",
    ]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "gain.md").write_text("\n".join(lines) + "\n")
    (out / "gain.json").write_text(json.dumps({"command": made, "chosen": chosen, "results": results}, indent=1) + "\n")
    print(f"chosen gain {chosen:g}; wrote {out / 'gain.md'}", file=sys.stderr)
    return chosen


if __name__ == "__main__":
    main()
