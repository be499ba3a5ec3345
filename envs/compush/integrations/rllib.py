"""RLlib (new API stack) on ComPush: train PPO on the native vector env, score it like any agent.

``pip install 'compush[ray]'``. Nothing here imports Ray until it is called (``import compush``
never does).

Training (:func:`train_ppo`) uses the env id in its ``compush:`` form, so that every env runner,
local or on another machine, imports the package (which registers the ids) before it makes the
env, and ``gym_env_vectorize_mode="vector_entry_point"``: RLlib's ``SingleAgentEnvRunner.make_env``
calls ``gymnasium.make_vec(id, num_envs=num_envs_per_env_runner, vectorization_mode=...)``, which
builds :class:`compush.env.vector.ComPushVectorEnv` (one Rust batch per env runner) instead of N
single envs. RLlib's sampler expects Gymnasium's default autoreset, ``NEXT_STEP`` (a done
sub-env's next step is its reset, which the runner records as the new episode's first
observation), which is the vector env's default too, so nothing is passed for it.

Scoring (:class:`RLlibAgent`): the trained RLModule behind SB3's ``predict``, deterministic (the
action distribution's mode, clipped to the action space), so :func:`compush.bench.suite.run_suite`,
``compush eval`` and ``compush sweep --agents rllib:CHECKPOINT`` score it exactly like the
scripted baselines and SB3 models.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["RLlibAgent", "ppo_config", "train_ppo"]


def _env_id(env_id: str) -> str:
    """The id in its ``compush:`` form (what a fresh worker process can make)."""
    return env_id if ":" in env_id else f"compush:{env_id}"


def ppo_config(
    env_id: str = "ComPush-v0",
    *,
    num_env_runners: int = 1,
    num_envs_per_env_runner: int = 8,
    seed: int = 0,
    train_batch_size: int = 4000,
    minibatch_size: int = 256,
    num_epochs: int = 10,
    lr: float = 3e-4,
    gamma: float = 0.99,
    hidden: tuple[int, ...] = (64, 64),
    env_config: Mapping[str, Any] | None = None,
) -> Any:
    """The PPO configuration :func:`train_ppo` builds (a ``PPOConfig``, to adjust before
    ``.build_algo()``).

    Args:
        env_id: ``ComPush-v0``, ``ComPushLab-v0`` (the ``compush:`` prefix is added).
        num_env_runners: remote env runner actors (0: sample in the driver process).
        num_envs_per_env_runner: sub-envs of each runner's :class:`~compush.env.vector.ComPushVectorEnv`.
        seed: seeds the env runners' envs and the module's initialisation.
        train_batch_size: env steps per training iteration (per learner).
        minibatch_size, num_epochs, lr, gamma: PPO's.
        hidden: the policy's and value function's hidden layer sizes.
        env_config: keyword arguments of the vector env (``scenario=...``, ``time_limit_s=...``).
    """
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec

    return (
        PPOConfig()
        .environment(_env_id(env_id), env_config=dict(env_config or {}))
        .env_runners(
            num_env_runners=num_env_runners,
            num_envs_per_env_runner=num_envs_per_env_runner,
            gym_env_vectorize_mode="vector_entry_point",
            # Whole batches from each runner: its share of train_batch_size per iteration.
            rollout_fragment_length="auto",
        )
        .training(
            train_batch_size_per_learner=train_batch_size,
            minibatch_size=minibatch_size,
            num_epochs=num_epochs,
            lr=lr,
            gamma=gamma,
        )
        .rl_module(rl_module_spec=RLModuleSpec(model_config={"fcnet_hiddens": list(hidden)}))
        .debugging(seed=seed)
    )


def train_ppo(
    env_id: str = "ComPush-v0",
    *,
    iterations: int = 10,
    num_env_runners: int = 1,
    num_envs_per_env_runner: int = 8,
    seed: int = 0,
    checkpoint_dir: str | Path | None = None,
    progress: bool = False,
    **config: Any,
) -> Any:
    """Trains PPO for ``iterations`` iterations and returns the algorithm (saved to
    ``checkpoint_dir`` first, when given; ``RLlibAgent(checkpoint_dir)`` loads it back).

    Starts a local Ray cluster if none is running (``ray.init()`` reads ``RAY_ADDRESS`` to join
    an existing one). Further keyword arguments go to :func:`ppo_config`. The result of the last
    iteration is in ``algo.last_result``. The caller owns the algorithm: ``algo.stop()`` frees
    its env runner actors.
    """
    import ray

    if iterations < 1:
        raise ValueError(f"iterations must be >= 1, got {iterations}")
    if not ray.is_initialized():
        ray.init(include_dashboard=False)
    cfg = ppo_config(
        env_id, num_env_runners=num_env_runners, num_envs_per_env_runner=num_envs_per_env_runner, seed=seed, **config
    )
    algo = cfg.build_algo()
    result: dict[str, Any] = {}
    for i in range(iterations):
        result = algo.train()
        if progress:
            ret = result.get("env_runners", {}).get("episode_return_mean", float("nan"))
            steps = result.get("num_env_steps_sampled_lifetime", 0)
            print(f"iteration {i + 1}/{iterations}: {steps} env steps, mean episode return {ret:.4f}")
    algo.last_result = result
    if checkpoint_dir is not None:
        algo.save_to_path(str(Path(checkpoint_dir).resolve()))
    return algo


def _module_path(checkpoint: Path) -> Path:
    """The RLModule inside an algorithm checkpoint (or the path itself, if it is one)."""
    from ray.rllib.core import (
        COMPONENT_LEARNER,
        COMPONENT_LEARNER_GROUP,
        COMPONENT_RL_MODULE,
        DEFAULT_MODULE_ID,
    )

    inner = checkpoint / COMPONENT_LEARNER_GROUP / COMPONENT_LEARNER / COMPONENT_RL_MODULE / DEFAULT_MODULE_ID
    return inner if inner.is_dir() else checkpoint


class RLlibAgent:
    """A trained RLlib policy with SB3's ``predict``: observations ``(8,)`` or ``(n, 8)`` in,
    actions ``(1,)`` or ``(n, 1)`` out, through the RLModule's ``forward_inference``.

    Args:
        source: an ``Algorithm`` (its module is copied out), an ``RLModule``, or a path to a
            checkpoint (an algorithm's, from ``algo.save_to_path``, or an RLModule's). Loading a
            checkpoint needs no running Ray cluster.
    """

    def __init__(self, source: Any) -> None:
        import torch

        if isinstance(source, str | Path):
            from ray.rllib.core.rl_module.rl_module import RLModule

            module = RLModule.from_checkpoint(str(_module_path(Path(source).resolve())))
        elif hasattr(source, "get_module"):
            module = source.get_module()
        else:
            module = source
        if module is None:
            raise ValueError(f"no RLModule in {source!r}")
        self.module = module
        self._torch = torch
        self._dist_cls = module.get_inference_action_dist_cls()
        space = getattr(module, "action_space", None)
        self._low = np.asarray(getattr(space, "low", -1.0), dtype=np.float32)
        self._high = np.asarray(getattr(space, "high", 1.0), dtype=np.float32)
        if hasattr(module, "eval"):
            module.eval()

    @property
    def bounds(self) -> tuple[float, float] | None:
        """No bounds to draw."""
        return None

    def predict(
        self,
        observation: npt.NDArray[Any],
        state: Any = None,
        episode_start: npt.NDArray[Any] | None = None,
        deterministic: bool = True,
    ) -> tuple[npt.NDArray[np.float32], Any]:
        """The policy's actions; ``deterministic=False`` samples from its distribution."""
        from ray.rllib.core.columns import Columns

        torch = self._torch
        obs = np.asarray(observation, dtype=np.float32)
        batch = obs[None] if obs.ndim == 1 else obs
        with torch.no_grad():
            out = self.module.forward_inference({Columns.OBS: torch.from_numpy(np.ascontiguousarray(batch))})
            if Columns.ACTIONS in out:
                actions = out[Columns.ACTIONS]
            else:
                dist = self._dist_cls.from_logits(out[Columns.ACTION_DIST_INPUTS])
                actions = (dist.to_deterministic() if deterministic else dist).sample()
        a = np.clip(actions.cpu().numpy().astype(np.float32).reshape(batch.shape[0], -1), self._low, self._high)
        return (a[0] if obs.ndim == 1 else a), state
