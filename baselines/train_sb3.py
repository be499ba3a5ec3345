"""Train a stable-baselines3 agent on ComPush (CleanRL-style: one seeded, self-contained script).

    python baselines/train_sb3.py --algo ppo --total-timesteps 1000000 --seed 0
    python baselines/train_sb3.py --algo recurrent-ppo --env-id ComPushLab-v0
    python baselines/train_sb3.py --resume runs/ComPush-v1__ppo__0__20261222-070000   # continue a stopped run

Writes ``runs/{env}__{algo}__{seed}__{time}/`` with ``model.zip``, ``vecnormalize.pkl`` (the
normalisation statistics, when on), ``args.json`` and ``eval.json`` (the same format as
``compush eval --json``, so ``compush compare`` ranks it against the scripted baselines on the
same seed suite, plus ``training``: algo, env_id, total_timesteps and seed, by which compare
puts the seeds of one recipe in one row). ``baselines/evaluate_runs.py`` scores the saved model
on another env id (sim-to-lab) into ``eval-<ENV_ID>.json`` beside it.

The agent decides every ``--dt-control`` seconds (by default the registered env's own period,
0.02 s on ComPush-v1; the physics step stays 0.01 s) and the evaluation runs at the same
period, with the same env kwargs (``env_kwargs`` in eval.json).
``compush eval --agent RUN/model.zip --overrides '<env_kwargs>' --seed 10000`` scores a saved
model the same way (without ``--norm-obs``; with it, only this script applies the saved
observation statistics).
Training, and only training, adds a penalty per radian the payload turns to the env's reward
(``--rotation-penalty``); the evaluation scores the env's own error, time and reward.
"""

from __future__ import annotations

from pathlib import Path

from compush.bench.training import parse_args, train


def main(argv: list[str] | None = None) -> Path:
    """Trains, saves and evaluates (:func:`compush.bench.training.train`); returns the run directory."""
    return train(parse_args(argv, description=__doc__))


if __name__ == "__main__":
    main()
