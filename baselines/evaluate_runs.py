"""Score train_sb3.py runs on another env id (sim-to-lab, unseen payloads): RUN/model.zip into RUN/eval-<ENV_ID>.json.

    python baselines/evaluate_runs.py --track ComPushLab-v1 docs/results/v1/runs/*/ --episodes 50 --seed 10000

For each run directory ``train_sb3.py`` wrote, loads ``model.zip`` as ``compush eval --agent
RUN/model.zip`` does (:func:`compush.bench.runs.load_run_agent`; behind the saved observation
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
import json
from pathlib import Path

from compush.bench.runs import evaluate_run
from compush.sim.args import UsageError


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
        try:
            out = evaluate_run(Path(run_dir), args.track, episodes=args.episodes, seed=args.seed, force=args.force)
        except UsageError as e:
            raise SystemExit(str(e)) from None
        s = json.loads(out.read_text())["summary"]
        print(f"{out}: IQM error {s['iqm_error_pct']:.2f} % D, success {s['success_rate']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(run())
