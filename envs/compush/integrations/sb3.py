"""A stable-baselines3 ``VecEnv`` over the native vector env (needs ``pip install compush[sb3]``).

:class:`ComPushVecEnv` runs :class:`compush.env.vector.ComPushVectorEnv` in same-step autoreset,
the semantics SB3 expects: the step on which an episode ends returns ``done = True`` and the
*next* episode's first observation, with the last one in ``infos[i]["terminal_observation"]``
and ``infos[i]["TimeLimit.truncated"]`` true when the episode was cut by the time limit rather
than ended by the task. Nothing is stepped in Python per sub-env: SB3's list of info dicts is
the only per-env work.

Importing :mod:`compush` does not import this module (nor SB3, nor torch).

Example::

    from stable_baselines3 import PPO
    from compush.integrations.sb3 import ComPushVecEnv

    venv = ComPushVecEnv("ComPush-v0", num_envs=16)
    PPO("MlpPolicy", venv, seed=0).learn(10_000)
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium.vector import AutoresetMode

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn
except ImportError as e:  # the one optional dependency of this module
    raise ImportError(
        f"compush's SB3 adapter needs stable-baselines3: pip install 'compush[sb3]' ({e})", name=e.name
    ) from e

from compush.env.vector import ComPushVectorEnv

__all__ = ["ComPushVecEnv"]

#: Attributes of the vector env that hold one value per sub-env (the others are shared).
_PER_ENV_ATTRS = frozenset({"agent_bounds", "scenarios", "time_limit_s"})
#: Methods called per sub-env, by the vector env's method that takes the sub-env's index.
_PER_ENV_METHODS = {"render": "render_env", "scene": "scene", "snapshot": "snapshot"}


class ComPushVecEnv(VecEnv):
    """SB3's ``VecEnv`` API over a :class:`~compush.env.vector.ComPushVectorEnv`.

    Args:
        env: an environment id (made with ``gymnasium.make_vec(env, num_envs=num_envs,
            autoreset_mode=SAME_STEP, **kwargs)``) or a ``ComPushVectorEnv`` made with
            ``autoreset_mode=AutoresetMode.SAME_STEP``.
        num_envs: number of sub-envs when ``env`` is an id (default 1).
        **kwargs: environment arguments when ``env`` is an id (``scenario``,
            ``time_limit_s``, ``render_mode``, scenario sections).

    ``get_attr``/``set_attr`` reach the vector env's attributes: ``agent_bounds``,
    ``scenarios`` and ``time_limit_s`` per sub-env, the rest shared by all (setting a shared
    one needs all indices). ``env_method("render" | "scene" | "snapshot")`` runs per sub-env;
    other methods run once on the vector env when called for all sub-envs.
    """

    def __init__(self, env: str | ComPushVectorEnv = "ComPush-v0", num_envs: int | None = None, **kwargs: Any) -> None:
        if isinstance(env, str):
            made = gym.make_vec(env, num_envs=num_envs or 1, autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
            venv = made.unwrapped
            if not isinstance(venv, ComPushVectorEnv):
                raise TypeError(f"{env!r} is not a ComPush environment id (made a {type(venv).__name__})")
        elif isinstance(env, ComPushVectorEnv):
            if num_envs is not None and num_envs != env.num_envs:
                raise ValueError(f"num_envs={num_envs} differs from the env's {env.num_envs}")
            if kwargs:
                raise ValueError(f"environment arguments {sorted(kwargs)} need an env id, not a made env")
            venv = env
        else:
            raise TypeError(f"env must be an environment id or a ComPushVectorEnv, got {type(env).__name__}")
        if venv.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ValueError(
                "stable-baselines3 expects same-step autoreset: make the env with "
                f"autoreset_mode=AutoresetMode.SAME_STEP (got {venv.autoreset_mode})"
            )
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: npt.NDArray[np.float32] | None = None

    # -- reset and step ----------------------------------------------------------------------

    def reset(self) -> VecEnvObs:
        seeds: list[int | None] | None = None if all(s is None for s in self._seeds) else list(self._seeds)
        options: dict[str, Any] = {}
        if any(self._options):
            keys = set().union(*(o.keys() for o in self._options))
            for key in keys:
                options[key] = [o.get(key) for o in self._options]
        obs, info = self.venv.reset(seed=seeds, options=options or None)
        self.reset_infos = _unbatch(info, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32)

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        actions, self._actions = self._actions, None
        obs, rewards, terminated, truncated, info = self.venv.step(actions)
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [{"TimeLimit.truncated": False} for _ in range(self.num_envs)]
        if dones.any():
            final_obs = info["final_obs"]
            finals = _unbatch(info["final_info"], self.num_envs, np.flatnonzero(dones))
            for i in np.flatnonzero(dones):
                d = finals[i]
                d["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                d["terminal_observation"] = final_obs[i]
                infos[i] = d
                self.reset_infos[i] = {"phase": 0, "phase_ended": False, "time_s": 0.0}
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    # -- attributes and methods --------------------------------------------------------------

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        return [int(i) for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        idx = self._indices(indices)
        value = getattr(self.venv, attr_name)
        if attr_name in _PER_ENV_ATTRS:
            return [value[i] for i in idx]
        return [value for _ in idx]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        idx = self._indices(indices)
        if attr_name in _PER_ENV_ATTRS:
            target = getattr(self.venv, attr_name)
            for i in idx:
                target[i] = value
        elif sorted(idx) == list(range(self.num_envs)):
            setattr(self.venv, attr_name, value)
        else:
            raise ValueError(f"{attr_name!r} is shared by all sub-envs: set it for all indices, not {idx}")

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        idx = self._indices(indices)
        if method_name in _PER_ENV_METHODS:
            method = getattr(self.venv, _PER_ENV_METHODS[method_name])
            return [method(i, *method_args, **method_kwargs) for i in idx]
        if sorted(idx) != list(range(self.num_envs)):
            raise ValueError(
                f"{method_name!r} acts on the whole vector env: call it for all indices, or use one of "
                f"{sorted(_PER_ENV_METHODS)}"
            )
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in idx]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper[Any, Any, Any, Any]], indices: VecEnvIndices = None
    ) -> list[bool]:
        # The sub-envs are episodes of one batch: no Gymnasium wrapper sits on any of them.
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        if self.render_mode != "rgb_array":
            return [None] * self.num_envs
        return [self.venv.render_env(i) for i in range(self.num_envs)]


def _unbatch(info: dict[str, Any], n: int, only: Iterable[int] | None = None) -> list[dict[str, Any]]:
    """Gymnasium's vector info (arrays with ``_key`` masks) as one dict per sub-env."""
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    rows = range(n) if only is None else [int(i) for i in only]
    for key, value in info.items():
        if key.startswith("_"):
            continue
        mask = info.get(f"_{key}")
        if isinstance(value, dict):
            sub = _unbatch(value, n, rows)
            for i in rows:
                if mask is None or mask[i]:
                    out[i][key] = sub[i]
            continue
        for i in rows:
            if mask is None or mask[i]:
                item = value[i]
                out[i][key] = item.item() if isinstance(item, np.generic) else item
    return out
