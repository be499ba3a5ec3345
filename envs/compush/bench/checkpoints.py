"""Checkpoints a stable-baselines3 run resumes from bit for bit, and the learning curve measured at each.

A checkpoint is taken where SB3 starts collecting a rollout (``on_rollout_start``), the one
moment between updates that every algorithm passes through with nothing half done. It holds
what the next update depends on, so that a run continued from it in another process makes the
same updates as one never stopped:

- the model (``model.zip``: the networks, the optimisers' moments, the step count, the last
  observations, the schedules; RecurrentPPO's LSTM states beside it) and, for an off-policy
  algorithm, its replay buffer;
- every layer of the training env, down to the core's episodes (their snapshots, random
  streams included), the sub-envs' seed generators and VecNormalize's running statistics;
- the random generators torch, numpy, Python and the action space draw from, and gSDE's
  exploration matrices, drawn just before the checkpoint.

It is exact on the CPU with one torch thread (the protocol's setting): more intra-op threads, or
a GPU, may reduce in another order and give other last digits, resumed or not.

Importing this module imports stable-baselines3 (``pip install compush[sb3]``).
"""

from __future__ import annotations

import copy
import json
import pickle
import random
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from compush.bench.run_files import CURVE

__all__ = ["BEST", "CHECKPOINT", "CURVE", "Checkpoints", "best_point", "load_state", "read_curve", "restore_env",
           "restore_model"]  # fmt: skip

#: The run directory's checkpoint folder (the latest checkpoint only).
CHECKPOINT = "checkpoint"
#: Where a run with ``keep_best`` holds the curve's best model until the run ends.
BEST = "best"
#: Attributes of an SB3 VecEnvWrapper that are not its state (the wrapped env; the class's
#: attribute table, which VecNormalize's own pickling drops too).
_NOT_STATE = frozenset({"venv", "class_attributes"})
#: Attributes of a model that its own save() leaves out but the next update reads
#: (RecurrentPPO's LSTM states at the last observation).
_MODEL_STATE = ("_last_lstm_states",)
#: Attributes of gSDE's noise distribution that ``reset_noise`` draws.
_NOISE = ("exploration_mat", "exploration_matrices")

Evaluate = Callable[[BaseAlgorithm], dict[str, Any]]


def env_layers(venv: VecEnv) -> list[VecEnv]:
    """The wrappers of ``venv``, outermost first, down to the env they wrap."""
    layers = [venv]
    while isinstance(layers[-1], VecEnvWrapper):
        layers.append(layers[-1].venv)
    return layers


def env_state(venv: VecEnv) -> list[tuple[str, dict[str, Any]]]:
    """Each layer's class name and state: a wrapper's attributes but the env it wraps; all of
    the innermost env's (ComPushVecEnv's own ``venv`` is the native vector env, its episodes)."""
    return [
        (
            type(layer).__name__,
            {k: v for k, v in vars(layer).items() if not (isinstance(layer, VecEnvWrapper) and k in _NOT_STATE)},
        )
        for layer in env_layers(venv)
    ]


def restore_env(venv: VecEnv, state: list[tuple[str, dict[str, Any]]]) -> None:
    """Puts :func:`env_state`'s ``state`` back into ``venv``, a stack built the same way;
    refuses a stack of other layers, naming both."""
    layers = env_layers(venv)
    names = [type(layer).__name__ for layer in layers]
    saved = [name for name, _ in state]
    if names != saved:
        raise ValueError(f"the checkpoint's env layers {saved} differ from the run's {names}")
    for layer, (_, attrs) in zip(layers, state, strict=True):
        vars(layer).update(attrs)


def restore_model(model: BaseAlgorithm, state: dict[str, Any]) -> None:
    """Puts back what the model's own save() left out (``state["model"]``), after its load()."""
    for k, value in state.get("model", {}).items():
        setattr(model, k, value)


def _noise_of(model: BaseAlgorithm) -> Any:
    """The policy's gSDE noise distribution, or None without gSDE."""
    if not getattr(model, "use_sde", False):
        return None
    owner = getattr(model, "actor", None) or model.policy  # SAC's actor draws; PPO's policy does
    return getattr(owner, "action_dist", None)


def _random_state(model: BaseAlgorithm) -> dict[str, Any]:
    dist = _noise_of(model)
    noise = {k: getattr(dist, k).clone() for k in _NOISE if getattr(dist, k, None) is not None} if dist else {}
    return {
        "torch": torch.get_rng_state(),
        # SB3 draws minibatches from numpy's legacy global generator: its state is what matters.
        "numpy": np.random.get_state(),  # noqa: NPY002
        "python": random.getstate(),
        "action_space": model.action_space.np_random.bit_generator.state,
        "noise": noise,
    }


def _set_random_state(model: BaseAlgorithm, state: dict[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])  # noqa: NPY002
    random.setstate(state["python"])
    model.action_space.np_random.bit_generator.state = state["action_space"]
    dist = _noise_of(model)
    for k, value in state["noise"].items():
        setattr(dist, k, value)


def load_state(run: Path) -> dict[str, Any]:
    """The run's checkpoint state (``state.pkl``: step count, env layers, random generators);
    raises FileNotFoundError naming the folder when the run has none."""
    path = run / CHECKPOINT / "state.pkl"
    if not path.is_file():
        raise FileNotFoundError(f"{run}: no checkpoint to resume from ({path} is missing)")
    with path.open("rb") as f:
        state: dict[str, Any] = pickle.load(f)
    return state


def read_curve(run: Path) -> list[dict[str, Any]]:
    """The run's learning-curve points, by step count (empty when it has none)."""
    path = run / CURVE
    if not path.is_file():
        return []
    points: list[dict[str, Any]] = json.loads(path.read_text())["points"]
    return points


def best_point(points: list[dict[str, Any]]) -> dict[str, Any]:
    """The curve's best point: the lowest IQM error, then the most phases ended, then the earliest."""
    return min(points, key=lambda p: (p["iqm_error_pct"], -p["phases_converged_rate"], p["steps"]))


class Checkpoints(BaseCallback):
    """Every ``every`` environment steps (at the first rollout start past each multiple):
    evaluates the model (``evaluate``, when given, appended to ``curve.json`` with the step
    count) and replaces the run's checkpoint. ``resume`` is a :func:`load_state` the run
    continues from: its random generators and gSDE noise are put back at the first rollout
    start, where the checkpoint was taken. With ``keep_best``, the model (and its VecNormalize)
    of the best curve point so far (:func:`best_point`) is kept in ``RUN/best``, and curve.json
    names its step (``kept_steps``). Shows progress on stderr when it is a terminal."""

    def __init__(
        self,
        run: Path,
        every: int,
        total_timesteps: int,
        evaluate: Evaluate | None = None,
        resume: dict[str, Any] | None = None,
        curve_info: dict[str, Any] | None = None,
        train_seconds: float = 0.0,
        keep_best: bool = False,
    ) -> None:
        super().__init__(verbose=0)
        self.keep_best = keep_best
        if every < 0:
            raise ValueError(f"checkpoint interval {every!r}: a number of steps >= 0 (0: none)")
        self.run = run
        self.every = every
        self.total_timesteps = total_timesteps
        self.evaluate = evaluate
        self.curve_info = curve_info or {}
        self._resume = resume
        start = int(resume["num_timesteps"]) if resume else 0
        self._last = start - start % every if every else start
        self._progress = sys.stderr.isatty()
        self._started = time.perf_counter()
        self._before = train_seconds
        self._eval_seconds = 0.0
        self._shown = -1

    def train_seconds(self) -> float:
        """Wall-clock seconds spent training, over every sitting, curve evaluations excluded."""
        return self._before + time.perf_counter() - self._started - self._eval_seconds

    def _on_training_start(self) -> None:
        if self._resume is None:
            self.curve_point()  # the untrained policy

    def _on_rollout_start(self) -> None:
        if self._resume is not None:
            # Where the checkpoint was taken: SB3 has just drawn gSDE's noise again, from the
            # generators load() reseeded; the checkpoint's draw and generators replace them.
            _set_random_state(self.model, self._resume["random"])
            self._resume = None
            return
        if self.every and self.num_timesteps >= self._last + self.every:
            self._last = self.num_timesteps - self.num_timesteps % self.every
            self.curve_point()
            self.save()

    def _on_step(self) -> bool:
        if self._progress:
            percent = int(100 * self.num_timesteps / max(self.total_timesteps, 1))
            if percent != self._shown:
                self._shown = percent
                rate = self.num_timesteps / max(time.perf_counter() - self._started, 1e-9)
                print(f"\r{self.num_timesteps}/{self.total_timesteps} steps ({percent} %), {rate:.0f} steps/s",
                      end="", file=sys.stderr, flush=True)  # fmt: skip
        return True

    def _on_training_end(self) -> None:
        if self._progress:
            print(file=sys.stderr)

    def curve_point(self) -> None:
        """Evaluates the model now and appends the point to ``curve.json`` (no-op without
        ``evaluate``). The evaluation draws from none of the training's generators."""
        if self.evaluate is None:
            return
        started = time.perf_counter()
        saved = _random_state(self.model)
        point = {"steps": int(self.num_timesteps), **self.evaluate(self.model)}
        _set_random_state(self.model, saved)
        self._eval_seconds += time.perf_counter() - started
        points = [p for p in read_curve(self.run) if p["steps"] < point["steps"]] + [point]
        kept = {}
        if self.keep_best:
            best = best_point(points)
            if best is point:
                self._save_model(self.run / BEST)
            kept = {"kept_steps": best["steps"]}
        _write_json(self.run / CURVE, {**self.curve_info, **kept, "points": points})

    def _save_model(self, folder: Path) -> None:
        """The model and its observation statistics (when it normalises) as a run keeps them."""
        folder.mkdir(exist_ok=True)
        self.model.save(folder / "model.zip")
        vecnormalize = self.model.get_vec_normalize_env()
        if vecnormalize is not None:
            vecnormalize.save(str(folder / "vecnormalize.pkl"))

    def save(self) -> None:
        """Replaces the run's checkpoint with the state now (written beside, then renamed)."""
        target = self.run / CHECKPOINT
        partial = self.run / (CHECKPOINT + ".partial")
        shutil.rmtree(partial, ignore_errors=True)
        partial.mkdir()
        self.model.save(partial / "model.zip")
        if isinstance(self.model, OffPolicyAlgorithm):
            self.model.save_replay_buffer(partial / "replay_buffer.pkl")
        assert self.model.env is not None
        state = {
            "num_timesteps": int(self.num_timesteps),
            "train_seconds": self.train_seconds(),
            "env": env_state(self.model.env),
            "model": {k: copy.deepcopy(getattr(self.model, k)) for k in _MODEL_STATE if hasattr(self.model, k)},
            "random": _random_state(self.model),
        }
        with (partial / "state.pkl").open("wb") as f:
            pickle.dump(state, f, protocol=pickle.HIGHEST_PROTOCOL)
        old = self.run / (CHECKPOINT + ".old")
        shutil.rmtree(old, ignore_errors=True)
        if target.exists():
            target.rename(old)
        partial.rename(target)
        shutil.rmtree(old, ignore_errors=True)


def _write_json(path: Path, data: Any) -> None:
    partial = path.with_suffix(".partial")
    partial.write_text(json.dumps(data, indent=2) + "\n")
    partial.replace(path)
