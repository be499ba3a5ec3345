"""The native vector env: N ComPush episodes stepped in one Rust call (``gymnasium.make_vec``).

:class:`ComPushVectorEnv` holds one ``compush._core.Batch`` and preallocated, contiguous
buffers; each :meth:`~ComPushVectorEnv.step` is one call into the core, which steps every
episode with the GIL released (on a thread pool above 64 episodes) and writes each one's
observation, rewards, flags and clock (time, phase, step count) into them. Python touches
single episodes only where one ended (to read its result).

The contract: with the same seeds and actions, sub-env ``i`` follows the trajectory of a
:class:`compush.ComPushEnv` reset with seed ``seed + i``, bit for bit: observations, rewards,
terminations, truncations and infos, across autoresets. Each sub-env owns a NumPy generator,
seeded as the single env's ``np_random`` is, from which every reset draws the core's seed.
"""

from __future__ import annotations

import copy
import json
import math
import threading
from collections.abc import Mapping, Sequence
from typing import Any, cast

import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from compush import _core
from compush.env.single import HEADING_SCALE, RESET_OPTIONS, ResetNeeded, default_time_limit, final_info
from compush.sim.args import com_option, describe, integer, is_real, numeric_array, real, seed_value
from compush.sim.family import PayloadDraws, payload_draws
from compush.sim.scenario import ScenarioLike, load_model

__all__ = ["ComPushVectorEnv"]

ObsArray = npt.NDArray[np.float32]
ActArray = npt.NDArray[np.float32]
Frame = npt.NDArray[np.uint8]

#: The reset options of the vector env: the single env's, plus Gymnasium's ``reset_mask``.
VECTOR_RESET_OPTIONS = RESET_OPTIONS | {"reset_mask"}


def _autoreset_mode(mode: AutoresetMode | str) -> AutoresetMode:
    if isinstance(mode, AutoresetMode):
        return mode
    for m in AutoresetMode:
        if isinstance(mode, str) and mode in (m.value, m.name, m.name.lower()):
            return m
    known = [m.value for m in AutoresetMode]
    raise ValueError(f"autoreset_mode must be an AutoresetMode or one of {known}, got {mode!r}")


class _Kind:
    """What the vector env needs of one scenario, read once from its model."""

    def __init__(self, model: _core.Model) -> None:
        self.model = model
        self.scenario: dict[str, Any] = json.loads(model.scenario_json)
        self.n_phases = model.n_phases
        self.dt_control = model.dt_control
        self.observation_bounds = model.observation_bounds()
        self.default_time_limit = default_time_limit(self.scenario, self.n_phases)
        self.draws = payload_draws(model)


class ComPushVectorEnv(VectorEnv[ObsArray, ActArray, npt.NDArray[Any]]):
    """N ComPush episodes in one batch; see :class:`compush.ComPushEnv` for the task.

    Spaces: ``single_action_space`` is ``Box(-1, 1, (1,), float32)`` and ``action_space``
    ``Box(-1, 1, (N, 1), float32)`` (actions of shape ``(N,)`` are accepted too);
    ``observation_space`` is float32 ``(N, 8)``.

    Args:
        num_envs: number of sub-environments N.
        scenario: as for :class:`compush.ComPushEnv`, or a sequence of N of them (one per
            sub-env: scenario parameters may differ; the spaces do not).
        render_mode: ``None`` or ``"rgb_array"``: :meth:`render` returns one frame per sub-env.
        time_limit_s: simulated time [s] after which an episode is truncated; a number, or a
            sequence of N. Default per sub-env the single env's default
            (:func:`compush.env.single.default_time_limit`): ``n_phases · task.phase_time_limit
            + (n_phases − 1) · task.settle_time_limit`` plus one control step, so that an
            episode the core ends always terminates before it is truncated.
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (default: the step after an episode ended
            returns the reset observation, zero reward, and ignores its action),
            ``AutoresetMode.SAME_STEP`` (the ending step returns the reset observation and puts
            the last one in ``info["final_obs"]``, its info in ``info["final_info"]``) or
            ``AutoresetMode.DISABLED`` (reset ended sub-envs with
            ``reset(options={"reset_mask": mask})``); the enum or its string value.
        max_episode_steps: also truncate after this many steps, as ``gymnasium.make``'s
            ``TimeLimit`` would (``make_vec`` passes it when the spec has one); None: no limit.
        copy: as Gymnasium's ``SyncVectorEnv(copy=...)``: True (default) returns fresh arrays
            from ``reset`` and ``step``; False returns the env's own observation, reward and
            terminated buffers, which the core writes in place and the next call overwrites (no
            per-step allocation of them: copy what you keep).
        **overrides: top-level scenario sections deep-merged over every scenario, as for the
            single env.

    Infos are Gymnasium's vector form: every key of the single env's info as an array over the
    sub-envs with a boolean mask ``_key``. Every step has ``phase``, ``phase_ended``,
    ``time_s`` and ``reward_terms`` (``error``, ``time``); the sub-envs whose episode ended add
    ``com_true``, ``com_estimate``, ``error_mm``, ``error_pct``, ``elapsed_s``, ``lines``,
    ``is_success`` (in ``final_info`` with SAME_STEP).

    Seeding: ``reset(seed=s)`` seeds sub-env i with ``s + i``; ``reset(seed=[s0, s1, ...])``
    seeds each (None leaves one's generator as it is); seeds are integers >= 0 (NumPy ints too,
    not bools). ``reset(options={"com": c})`` fixes the CoM [m, payload frame]: one ``(x, y)``
    for all sub-envs, or N of them (None for a sub-env leaves its CoM drawn as usual).
    ``reset(options={"reset_mask": m})`` resets only where ``m``, a bool array ``(N,)``, holds.

    Actions are real numbers: a NumPy int or float array (or nested list) of shape ``(N, 1)``
    or ``(N,)``; strings, None, bools, complex numbers and object arrays holding anything but
    numbers raise ``TypeError`` naming ``actions``.

    Threads and copies: the calls are serialised (one lock; each ``reset``, ``step``,
    ``render`` and snapshot runs whole, one at a time), and every returned array is a fresh
    copy that no later call overwrites (as Gymnasium's ``SyncVectorEnv(copy=True)``). Stepping
    before the first reset raises ``compush.env.single.ResetNeeded``. The env pickles and deep-copies
    mid-episode; the copy continues bit for bit, autoresets and unseeded resets included.
    """

    metadata: dict[str, Any] = {  # noqa: RUF012  (VectorEnv declares it a plain attribute)
        "render_modes": ["rgb_array"],
        "render_fps": 50,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        scenario: ScenarioLike | Sequence[ScenarioLike] = None,
        render_mode: str | None = None,
        time_limit_s: float | Sequence[float] | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        copy: bool = True,
        **overrides: Any,
    ) -> None:
        n = integer(num_envs, "num_envs", 1)
        if not isinstance(copy, bool | np.bool_):
            raise TypeError(f"copy must be a bool, got {describe(copy)}")
        #: Whether reset and step return copies of the env's buffers (see ``copy``).
        self.copy = bool(copy)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        if max_episode_steps is not None:
            max_episode_steps = integer(max_episode_steps, "max_episode_steps", 1)
        self.num_envs = n
        self.render_mode = render_mode
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self.max_episode_steps = max_episode_steps

        # One scenario per sub-env; a list is per-env only when it is not itself a scenario.
        if isinstance(scenario, list | tuple):
            if len(scenario) != n:
                raise ValueError(f"scenario: a sequence of scenarios needs one per sub-env ({n}), got {len(scenario)}")
            per_env: list[ScenarioLike] = list(scenario)
        else:
            per_env = [cast("ScenarioLike", scenario)] * n
        # One model per distinct scenario, validated once: identical objects (the common case:
        # one scenario for all) are resolved once, and equal scenarios share the first model.
        by_object: dict[int, _Kind] = {}
        by_text: dict[str, _Kind] = {}
        env_kinds: list[_Kind] = []
        for s in per_env:
            key = id(s)
            if key not in by_object:
                model = load_model(s, **overrides)
                text = model.scenario_json
                if text not in by_text:
                    by_text[text] = _Kind(model)
                by_object[key] = by_text[text]
            env_kinds.append(by_object[key])
        #: The validated scenario of each sub-env, every default filled in.
        self.scenarios: list[dict[str, Any]] = [k.scenario for k in env_kinds]
        #: Per sub-env, the payload family split its resets run (``task.payload_family``; see
        #: :class:`compush.ComPushEnv`), or None.
        self.payload_draws: list[PayloadDraws | None] = [k.draws for k in env_kinds]
        #: Per sub-env, the index of the split's scenario its episode runs (-1: none yet, or no
        #: family).
        self.scenario_index = np.full(n, -1, dtype=np.int64)
        self._n_phases = np.array([k.n_phases for k in env_kinds], dtype=np.int64)
        self._dt = np.array([k.dt_control for k in env_kinds], dtype=np.float64)

        limits: list[float]
        if time_limit_s is None:
            limits = [k.default_time_limit for k in env_kinds]
        elif is_real(time_limit_s):
            limits = [real(time_limit_s, "time_limit_s")] * n
        elif isinstance(time_limit_s, Sequence | np.ndarray) and not isinstance(time_limit_s, str | bytes):
            # (A string is a sequence too: "555" must not become three limits of 5 s.)
            limits = [real(limit, f"time_limit_s[{i}]") for i, limit in enumerate(time_limit_s)]
            if len(limits) != n:
                raise ValueError(f"time_limit_s: a sequence needs one limit per sub-env ({n}), got {len(limits)}")
        else:
            raise TypeError(f"time_limit_s must be a number, a sequence of {n} or None, got {describe(time_limit_s)}")
        for limit in limits:
            if not (math.isfinite(limit) and limit > 0):
                raise ValueError(f"time_limit_s must be a finite number of seconds > 0, got {limit!r}")
        #: Simulated time [s] after which each sub-env's episode is truncated.
        self.time_limit_s = np.array(limits, dtype=np.float64)

        # The batch shares the models by identity: nothing is validated again.
        self._batch = _core.Batch([k.model for k in env_kinds], list(range(n)))
        self.single_action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        # Sub-envs share one space: the union of their scenarios' bounds.
        low = np.minimum.reduce([k.observation_bounds[0] for k in env_kinds])
        high = np.maximum.reduce([k.observation_bounds[1] for k in env_kinds])
        self.single_observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        fps = 1.0 / float(self._dt[0])
        self.metadata = {
            **self.metadata,
            "render_fps": round(fps) if abs(fps - round(fps)) < 1e-9 else fps,
            "autoreset_mode": self.autoreset_mode,
        }
        #: Per sub-env, the agent's heading bounds [rad from the inward normal] that
        #: :meth:`render` draws, or None.
        self.agent_bounds: list[tuple[float, float] | None] = [None] * n

        # The buffers the core writes into, reused every step.
        self._obs = np.zeros((n, _core.OBS_LOW.shape[0]), dtype=np.float32)
        self._headings = np.zeros(n, dtype=np.float64)
        self._rewards = np.zeros(n, dtype=np.float64)
        self._reward_error = np.zeros(n, dtype=np.float64)
        self._reward_time = np.zeros(n, dtype=np.float64)
        self._terminated = np.zeros(n, dtype=np.bool_)
        self._phase_ended = np.zeros(n, dtype=np.bool_)
        # Each episode's clock, phase and step count, written by the core on every step and
        # reset (Python keeps no copy of the episodes' state).
        self._time = np.zeros(n, dtype=np.float64)
        self._phase = np.zeros(n, dtype=np.int64)
        self._steps = np.zeros(n, dtype=np.int64)
        # Which sub-envs ended on the last step (NEXT_STEP resets them on this one).
        self._ended = np.zeros(n, dtype=np.bool_)
        self._all = np.ones(n, dtype=np.bool_)
        self._env_rngs: list[np.random.Generator | None] = [None] * n
        self._has_reset = False
        # One call at a time. The core steps with the GIL released, and every call reads and
        # writes the buffers above: unserialised, a second thread's step would hit PyO3's
        # "Already borrowed" or overwrite the first's observations before they are copied
        # out. Calls are serialised rather than refused (threads sharing an env take turns);
        # one acquire per call, not per sub-env. Not re-entrant: helpers called with it held
        # use self._batch directly.
        self._lock = threading.Lock()

    # -- seeding and resets ------------------------------------------------------------------

    def _rng(self, i: int) -> np.random.Generator:
        rng = self._env_rngs[i]
        if rng is None:
            rng, _ = seeding.np_random()
            self._env_rngs[i] = rng
        return rng

    def _reset_lanes(
        self,
        lanes: Sequence[int],
        coms: Sequence[tuple[float, float] | None] | None = None,
        seeds: Sequence[int | None] | None = None,
    ) -> None:
        """Resets the sub-envs ``lanes`` in one core call (in parallel, the GIL released), each
        as ComPushEnv.reset does: on a payload family the scenario is drawn before the core's
        seed, both from the sub-env's own generator (``seeds``: each reset's seed, None for an
        unseeded one). The generators are per sub-env, so drawing every lane's values first and
        resetting after gives the values the lane-by-lane resets drew."""
        if not lanes:
            return
        core_seeds: list[int] = []
        models: list[_core.Model | None] = []
        drawn: list[tuple[int, int]] = []
        for k, i in enumerate(lanes):
            draws = self.payload_draws[i]
            if draws is None:
                models.append(None)
            else:
                index = draws.index(None if seeds is None else seeds[k], self._rng(i))
                models.append(draws.model(index))
                drawn.append((i, index))
            # As ComPushEnv.reset: one draw from the sub-env's generator seeds every core stream.
            core_seeds.append(int(self._rng(i).integers(2**63)))
        self._batch.reset_lanes(
            list(lanes),
            core_seeds,
            self._obs,
            coms,
            models if drawn else None,
            time=self._time,
            phase=self._phase,
            steps=self._steps,
        )
        for i, index in drawn:
            self.scenario_index[i] = index

    def _add_draw_info(self, infos: dict[str, Any], i: int) -> dict[str, Any]:
        """Adds sub-env i's draw (``scenario_index``, ``split``, ``payload``) to ``infos``, as
        ComPushEnv puts it in its reset and final infos; nothing without a family."""
        draws = self.payload_draws[i]
        if draws is None or self.scenario_index[i] < 0:
            return infos
        return self._add_info(infos, draws.info(int(self.scenario_index[i])), i)

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[ObsArray, dict[str, Any]]:
        """Resets the sub-envs (all, or those of ``options["reset_mask"]``).

        Returns the observations, float32 ``(N, 8)``, and the reset infos (``phase``,
        ``phase_ended``, ``time_s`` with their masks).
        """
        n = self.num_envs
        # Every argument is checked before anything changes: a refused reset leaves the env as
        # it was.
        base_seed: int | None = None
        seeds: list[int | None]
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, Sequence | np.ndarray) and not isinstance(seed, str | bytes):
            # (A string is a sequence too: "abc" must not become three seeds.)
            seeds = [seed_value(s, f"seed[{i}]") for i, s in enumerate(seed)]
            if len(seeds) != n:
                raise ValueError(f"seed: a sequence needs one seed per sub-env ({n}), got {len(seeds)}")
        else:
            base_seed = integer(seed, "seed", 0)
            seeds = [base_seed + i for i in range(n)]
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(f"options must be a dict or None, got {describe(options)}")
        options = dict(options or {})
        unknown = set(options) - VECTOR_RESET_OPTIONS
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; known: {sorted(VECTOR_RESET_OPTIONS)}")
        mask = self._all
        if options.get("reset_mask") is not None:
            mask = self._reset_mask(options["reset_mask"])
        coms = self._com_per_env(options.get("com"))

        with self._lock:
            if base_seed is not None:
                super().reset(seed=base_seed)
            lanes = [int(i) for i in np.flatnonzero(mask)]
            for i in lanes:
                if seeds[i] is not None:
                    self._env_rngs[i], _ = seeding.np_random(seeds[i])
            self._reset_lanes(lanes, [coms[i] for i in lanes], [seeds[i] for i in lanes])
            self._ended[mask] = False
            self._has_reset = True
            info = {
                "phase": np.where(mask, self._phase, 0),
                "_phase": mask.copy(),
                "phase_ended": np.zeros(n, dtype=np.bool_),
                "_phase_ended": mask.copy(),
                "time_s": np.where(mask, self._time, 0.0),
                "_time_s": mask.copy(),
            }
            for i in lanes:
                info = self._add_draw_info(info, i)
            return (self._obs.copy() if self.copy else self._obs), info

    def _reset_mask(self, raw: Any) -> npt.NDArray[np.bool_]:
        """The ``reset_mask`` option as a fresh bool array ``(N,)``; anything but bools (ints,
        strings: ``["no"]`` would be truthy) is a TypeError."""
        n = self.num_envs
        try:
            mask = np.array(raw)
        except (TypeError, ValueError) as e:  # ragged
            raise ValueError(f"reset_mask must be a bool array of shape ({n},), got {describe(raw)}") from e
        if mask.dtype != np.bool_:
            raise TypeError(f"reset_mask must be a bool array of shape ({n},), got dtype {mask.dtype}: {describe(raw)}")
        if mask.shape != (n,):
            raise ValueError(f"reset_mask must be a bool array of shape ({n},), got shape {mask.shape}")
        return mask

    def _com_per_env(self, com: Any) -> list[tuple[float, float] | None]:
        n = self.num_envs
        if com is None:
            return [None] * n
        expected = f"reset option `com` must be one (x, y) or one per sub-env (shape ({n}, 2), entries may be None)"
        if isinstance(com, np.ndarray):
            if com.shape == (2,):
                return [com_option(com)] * n
            if com.shape == (n, 2):
                return [com_option(row, f"reset option `com[{i}]`") for i, row in enumerate(com)]
            raise ValueError(f"{expected}, got an array of shape {com.shape}")
        if isinstance(com, list | tuple):
            # One (x, y) is two numbers; per-env entries are pairs or None (so N = 2 is not
            # ambiguous).
            if len(com) == 2 and all(is_real(v) for v in com):
                return [com_option(com)] * n
            if len(com) == n:
                return [com_option(c, f"reset option `com[{i}]`") for i, c in enumerate(com)]
            raise ValueError(f"{expected}, got {len(com)} entries: {describe(com)}")
        raise TypeError(f"{expected} as a tuple, a list or an array, got {describe(com)}")

    # -- stepping ----------------------------------------------------------------------------

    def step(
        self, actions: ActArray
    ) -> tuple[ObsArray, npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_], dict[str, Any]]:
        """Steps every sub-env with its action in one call into the core.

        Raises:
            ResetNeeded: before the first reset, or (``AutoresetMode.DISABLED``) while a
                sub-env that ended has not been reset.
            TypeError: ``actions`` is not numeric (strings, None, bools, objects).
            ValueError: ``actions`` has the wrong shape, or a value is not finite.
        """
        n = self.num_envs
        raw: npt.NDArray[Any] = (
            actions
            if isinstance(actions, np.ndarray) and actions.dtype.kind in "fiu"
            else numeric_array(actions, "actions")  # lists, object arrays of numbers; else raises
        )
        if raw.shape not in ((n, 1), (n,)):
            raise ValueError(f"actions must have shape ({n}, 1) or ({n},), got shape {raw.shape}")
        a = raw.reshape(n).astype(np.float64, copy=False)
        finite = np.isfinite(a)
        if not finite.all():
            bad = int(np.flatnonzero(~finite)[0])
            raise ValueError(f"actions must be finite numbers in [-1, 1], got {a[bad]} for sub-env {bad}")
        with self._lock:
            return self._step(a)

    def _step(
        self, a: npt.NDArray[np.float64]
    ) -> tuple[ObsArray, npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_], dict[str, Any]]:
        """`step` with the lock held, its actions checked: float64 ``(N,)``, finite."""
        if not self._has_reset:
            raise ResetNeeded("ComPushVectorEnv.step() was called before reset(): call reset() first")
        n = self.num_envs
        # As ComPushEnv.step: clip, then scale to a heading [rad].
        np.clip(a, -1.0, 1.0, out=self._headings)
        self._headings *= HEADING_SCALE

        mode = self.autoreset_mode
        resetting = np.zeros(0, dtype=np.intp)
        if self._ended.any():
            if mode == AutoresetMode.NEXT_STEP:
                resetting = np.flatnonzero(self._ended)
            elif mode == AutoresetMode.DISABLED:
                raise ResetNeeded(
                    f"sub-env(s) {np.flatnonzero(self._ended).tolist()} ended and autoreset_mode is DISABLED: "
                    "reset them with reset(options={'reset_mask': mask}) before stepping"
                )
        self._batch.step(
            self._headings,
            self._obs,
            self._rewards,
            self._reward_error,
            self._reward_time,
            self._terminated,
            self._phase_ended,
            # NEXT_STEP: the sub-envs being reset are not stepped (their action is ignored).
            ~self._ended if resetting.size else None,
            time=self._time,
            phase=self._phase,
            steps=self._steps,
        )
        term, pe = self._terminated, self._phase_ended
        if resetting.size:
            # NEXT_STEP: this step is the reset; the episodes start afresh.
            self._reset_lanes(resetting.tolist())
            self._rewards[resetting] = self._reward_error[resetting] = self._reward_time[resetting] = 0.0
            term[resetting] = pe[resetting] = False

        truncated = ~term & (self._time > self.time_limit_s)
        if self.max_episode_steps is not None:
            truncated |= self._steps >= self.max_episode_steps
        ended = term | truncated

        terms_mask = np.ones(n, dtype=np.bool_)
        terms_mask[resetting] = False
        infos: dict[str, Any] = self._step_info(terms_mask)
        for i in resetting:
            # The reset info of a sub-env reset on this step, as ComPushEnv.reset gives it.
            infos = self._add_draw_info(infos, int(i))
        observations = self._obs.copy() if self.copy else self._obs
        any_ended = bool(ended.any())
        if mode == AutoresetMode.SAME_STEP and any_ended:
            final_info = self._step_info(ended, zero_masked=True)
            final_obs = np.full(n, None, dtype=object)
            lanes = np.flatnonzero(ended)
            for i in lanes:
                final_obs[i] = observations[i].copy()
                final_info = self._add_info(final_info, self._final_info(int(i)), int(i))
            self._reset_lanes(lanes.tolist())
            observations[lanes] = self._obs[lanes]
            # The top-level entries of the reset sub-envs are their reset infos.
            infos = self._step_info(~ended, reset_mask=ended)
            for i in np.flatnonzero(ended):
                infos = self._add_draw_info(infos, int(i))
            infos["final_obs"], infos["_final_obs"] = final_obs, ended.copy()
            infos["final_info"], infos["_final_info"] = final_info, ended.copy()
            self._ended[:] = False
        else:
            for i in np.flatnonzero(ended):
                infos = self._add_info(infos, self._final_info(int(i)), int(i))
            self._ended = ended
        if not self.copy:
            return observations, self._rewards, term, truncated, infos
        return observations, self._rewards.copy(), term.copy(), truncated, infos

    def _step_info(
        self, mask: npt.NDArray[np.bool_], *, zero_masked: bool = False, reset_mask: npt.NDArray[np.bool_] | None = None
    ) -> dict[str, Any]:
        """The per-step entries in vector form; ``reward_terms`` only where ``mask`` holds.

        ``zero_masked`` zeroes every entry outside ``mask`` (for ``final_info``);
        ``reset_mask`` marks sub-envs just reset, whose entries are the reset info's.
        """
        if zero_masked:
            keep = mask
            phase = np.where(keep, self._phase, 0)
            pe = self._phase_ended & keep
            time_s = np.where(keep, self._time, 0.0)
            shown = mask
        else:
            phase, pe, time_s = self._phase.copy(), self._phase_ended.copy(), self._time.copy()
            shown = self._all
            if reset_mask is not None:
                phase[reset_mask] = 0
                pe[reset_mask] = False
                time_s[reset_mask] = 0.0
        info: dict[str, Any] = {
            "phase": phase,
            "_phase": shown.copy(),
            "phase_ended": pe,
            "_phase_ended": shown.copy(),
            "time_s": time_s,
            "_time_s": shown.copy(),
        }
        if mask.any():
            info["reward_terms"] = {
                "error": np.where(mask, self._reward_error, 0.0),
                "_error": mask.copy(),
                "time": np.where(mask, self._reward_time, 0.0),
                "_time": mask.copy(),
            }
            info["_reward_terms"] = mask.copy()
        return info

    def _final_info(self, i: int) -> dict[str, Any]:
        """Sub-env i's end-of-episode info entries, as ``ComPushEnv`` gives them (its draw's
        included, on a payload family)."""
        info = dict(final_info(self._batch.result(i), lambda: self._batch.scene(i), float(self._time[i])))
        draws = self.payload_draws[i]
        if draws is not None and self.scenario_index[i] >= 0:
            info.update(draws.info(int(self.scenario_index[i])))
        return info

    # -- rendering and introspection ---------------------------------------------------------

    # See ComPushEnv.render: some Gymnasium releases type the frame as an unbound TypeVar.
    def render(self) -> tuple[Frame, ...] | None:  # type: ignore[override, unused-ignore]
        """One frame per sub-env (``render_mode="rgb_array"``), as Gymnasium's vector
        wrappers expect; :meth:`render_env` draws a single one, which is cheaper."""
        if self.render_mode is None:
            from gymnasium import logger

            logger.warn("render() was called without a render_mode; make the env with render_mode='rgb_array'")
            return None
        from compush.env.render import render_scene

        with self._lock:  # every frame from the same step
            scenes = [self._batch.scene(i) for i in range(self.num_envs)]
        return tuple(render_scene(scene, bounds=self.agent_bounds[i]) for i, scene in enumerate(scenes))

    def render_env(self, index: int = 0) -> Frame:
        """The frame of sub-env ``index``: a ``(400, 400, 3)`` uint8 array."""
        from compush.env.render import render_scene

        return render_scene(self.scene(index), bounds=self.agent_bounds[index])

    def scene(self, index: int) -> _core.Scene:
        """Sub-env ``index``'s scene (see ``compush._core.Episode.scene``)."""
        with self._lock:
            return self._batch.scene(index)

    def snapshot(self, index: int) -> str:
        """Sub-env ``index``'s core snapshot; ``compush._core.Episode.restore`` continues it."""
        with self._lock:
            return self._batch.snapshot(index)

    # -- pickling ----------------------------------------------------------------------------

    def __getstate__(self) -> dict[str, Any]:
        with self._lock:
            # The batch travels as its episodes' snapshots (scenario, state and RNG streams);
            # everything else (buffers, clocks, autoreset bookkeeping, the generators) is
            # copied under the lock, so that a step in another thread cannot change it while
            # pickle writes it. The lock does not travel.
            rest = {k: v for k, v in self.__dict__.items() if k not in ("_batch", "_lock")}
            state = copy.deepcopy(rest)
            state["_batch"] = [self._batch.snapshot(i) for i in range(self.num_envs)]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = dict(state)
        state["_batch"] = _core.Batch.restore(state["_batch"])
        state["_lock"] = threading.Lock()
        # A pickle that holds no `copy` setting returns copies, the default.
        state.setdefault("copy", True)
        self.__dict__.update(state)

    def __repr__(self) -> str:
        name = self.spec.id if self.spec is not None else "ComPush"
        return f"ComPushVectorEnv({name}, num_envs={self.num_envs}, autoreset_mode={self.autoreset_mode.name})"
