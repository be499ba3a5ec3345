"""Evidence for the benchmark's decision period: each agent scored at 0.02, 0.1 and 0.25 s on one seed suite.

    python baselines/decision_period.py --runs docs/results/v1/runs*/*/ --out docs/results/v1/decision-period

Scores the scripted agents (``binary-search``, ``secant``) with ``compush eval`` on
``--scenario`` at every period of ``--periods`` (``timing.dt_control`` overridden; the physics
step stays the scenario's), ``--episodes`` episodes from seed ``--seed``, and reads the
``eval.json`` of each ``train_sb3.py`` run directory given (each run trained and evaluated at
its own ``--dt-control``, recorded in its ``args.json``). Writes one run file per scripted agent
and period, and ``decision-period.md``: one row per agent and period. Every number in the table
comes from this command.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from compush.cli.commands import main as compush
from compush.sim.scenario import ENV_IDS, load_scenario

SCRIPTED = ("binary-search", "secant")


def _row(agent: str, period: float, doc: dict[str, Any]) -> str:
    s = doc["summary"]

    def ci(key: str, fmt: str = ".2f") -> str:
        lo, hi = s[f"{key}_ci"]
        return f"{s[key]:{fmt}} [{lo:{fmt}}, {hi:{fmt}}]"

    return (
        f"| {agent} | {period:g} | {s['episodes']} | {ci('mean_error_pct')} | {ci('iqm_error_pct')} | "
        f"{ci('success_rate')} | {ci('mean_time_s', '.1f')} |"
    )


def run(argv: list[str] | None = None) -> int:
    """Runs the comparison; returns 0, or the first failing ``compush eval``'s status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="*", default=[], help="train_sb3.py run directories (with eval.json)")
    parser.add_argument("--scenario", default="ComPush-v1", help="env id of the suite")
    parser.add_argument("--periods", nargs="+", type=float, default=[0.02, 0.1, 0.25], help="decision periods [s]")
    parser.add_argument("--episodes", type=int, default=50, help="episodes per scripted agent and period")
    parser.add_argument("--seed", type=int, default=10_000, help="first seed of the suite")
    parser.add_argument("--out", default="docs/results/v1/decision-period", help="output directory")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for agent in SCRIPTED:
        for period in args.periods:
            path = out / f"eval-{agent}-{period:g}s.json"
            code = compush(
                ["eval", "--agent", agent, "--scenario", args.scenario,
                 "--overrides", json.dumps({"timing": {"dt_control": period}}),
                 "--episodes", str(args.episodes), "--seed", str(args.seed), "--json", str(path)]
            )  # fmt: skip
            if code:
                return code
            rows.append((agent, period, json.loads(path.read_text())))
    for run_dir in args.runs:
        config = json.loads((Path(run_dir) / "args.json").read_text())
        doc = json.loads((Path(run_dir) / "eval.json").read_text())
        if (
            config.get("env_id") != args.scenario
            or doc.get("seed") != args.seed
            or doc.get("episodes") != args.episodes
        ):
            print(
                f"note: {run_dir} is {config.get('env_id')} on seed {doc.get('seed')} x {doc.get('episodes')}, skipped"
            )
            continue
        label = f"{config['algo']} ({config['total_timesteps']} steps, seed {config['seed']})"
        # A run that kept the env's own period (--dt-control 0, the default) ran at the scenario's.
        period = float(config["dt_control"]) or float(load_scenario(ENV_IDS[args.scenario])["timing"]["dt_control"])
        rows.append((label, period, doc))
    lines = [
        f"Decision period on `{args.scenario}`, {args.episodes} episodes from seed {args.seed} "
        "(`python baselines/decision_period.py`, see its docstring for the arguments).",
        "",
        "| agent | decision period (s) | episodes | mean error (% D) | IQM error (% D) | success | mean time (s) |",
        "|---|---|---|---|---|---|---|",
        *(_row(agent, period, doc) for agent, period, doc in sorted(rows, key=lambda r: (r[0], r[1]))),
    ]
    table = "\n".join(lines) + "\n"
    (out / "decision-period.md").write_text(table)
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(run())
