"""Steps per second of ComPush against Gymnasium's CartPole, single env and vector env, in one run.

    python benchmarks/bench_env.py            # the figures in docs/performance.md
    python benchmarks/bench_env.py --quick    # a smoke run (a second or two)

Measures, on this machine and in this process:

For each ComPush id of ``--ids`` (default ComPush-v0, the ``ellipsoid`` tier, and ComPush-v1,
the benchmark's ``cubature`` tier):

1. ``gymnasium.make(id).step`` against ``gymnasium.make("CartPole-v1").step``
   (random actions, resetting when an episode ends, as a training loop would);
2. ``gymnasium.make_vec(id, num_envs=N)`` (the native vector env) against
   Gymnasium's ``CartPoleVectorEnv(num_envs=N)``, in env-steps per second;
3. where a ComPush step's time goes: the bare core call (``_core.Episode.step``,
   ``_core.Batch.step``), the Python env around it, and Gymnasium's wrappers.

ComPush's cost per step depends on the physics state (a sliding payload costs more than one
at rest; the step that ends a phase also settles the payload), so every ComPush figure times
the same workload: the same seeds and the same actions (a uniform random heading held for 50
control steps, 1 s, as a searching agent would), resets included, so the layers differ only
by their overhead. Each figure is the best of ``--repeats`` runs of its workload (the least
disturbed by the rest of the machine). The single env is also measured in ``--pairs`` runs,
each right after a CartPole-v1 run, and the median of those pairs' ratios printed: on a
machine whose speed drifts between the peers' measurement and an id's, that ratio sees one
speed. With ``--versus ID`` each id is also paired with ``ID`` under the same tier on the same
actions (``--ids ComPushLab-v1 --versus ComPush-v1``: the lab against its sim track), the
median of those pairs' speed ratios printed beside the ratio of the two ids' best-of figures,
which come from runs minutes apart. Targets from the project's issue: the single env at
least 10x CartPole's steps per second, the vector env at least as many env-steps per second as
``CartPoleVectorEnv``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.classic_control.cartpole import CartPoleVectorEnv

import compush
import compush.sim.scenario
from compush.env.single import HEADING_SCALE
from compush.env.vector import ComPushVectorEnv


@dataclass
class Args:
    """Command-line arguments."""

    quick: bool
    """Smoke run: small workloads."""
    num_envs: int
    """Sub-envs of the vector envs (N)."""
    steps: int
    """Steps of the single-env workloads."""
    vector_steps: int
    """Steps of the vector-env workloads (each steps N sub-envs)."""
    repeats: int
    """Runs per figure; the fastest is reported."""
    seed: int
    """Seed of the environments and the actions."""
    ids: list[str]
    """The ComPush ids measured."""
    tiers: list[str]
    """Friction tiers (``floor.tier``) each id is measured with besides its own; empty: its own only."""
    pairs: int
    """Adjacent (CartPole-v1, ComPush) single-env runs whose ratios give the paired median."""
    versus: str | None = None
    """An id each measured id is also paired with, under the same tier and actions; None: none."""


def parse() -> Args:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="smoke run: small workloads, N = 64")
    p.add_argument("--num-envs", type=int, default=1024, help="sub-envs of the vector envs (default 1024)")
    p.add_argument("--steps", type=int, default=60_000, help="steps of the single-env workloads (default 60000)")
    p.add_argument("--vector-steps", type=int, default=300, help="steps of the vector workloads (default 300)")
    p.add_argument("--repeats", type=int, default=3, help="runs per figure (default 3)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--pairs",
        type=int,
        default=5,
        help="single-env runs each paired with a CartPole-v1 run just before it, for the paired ratio (default 5)",
    )
    p.add_argument(
        "--ids", default="ComPush-v0,ComPush-v1", help="comma-separated ComPush ids (default ComPush-v0,ComPush-v1)"
    )
    p.add_argument(
        "--versus",
        default=None,
        metavar="ID",
        help="a ComPush id each id is also paired with (same tier, same actions), e.g. ComPush-v1 for the lab",
    )
    p.add_argument(
        "--tiers",
        default="",
        help="comma-separated floor.tier values to measure each id with too, in the same run (e.g. fast)",
    )
    a = p.parse_args()
    tiers = [t.strip() for t in a.tiers.split(",") if t.strip()]
    ids = [i.strip() for i in a.ids.split(",") if i.strip()]
    unknown = [i for i in ids if i not in compush.ENV_IDS]
    if unknown or not ids:
        p.error(f"--ids: unknown id(s) {unknown}; known: {sorted(compush.ENV_IDS)}")
    if a.versus is not None and a.versus not in compush.ENV_IDS:
        p.error(f"--versus: unknown id {a.versus!r}; known: {sorted(compush.ENV_IDS)}")
    if a.pairs < 1:
        p.error(f"--pairs must be at least 1, got {a.pairs}")
    if a.quick:
        return Args(True, min(a.num_envs, 64), 2_000, 50, 1, a.seed, ids, tiers, 1, a.versus)
    return Args(False, a.num_envs, a.steps, a.vector_steps, a.repeats, a.seed, ids, tiers, a.pairs, a.versus)


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def load() -> str:
    try:
        return ", ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "unknown"


def machine() -> list[str]:
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return [
        f"CPU: {cpu_model()}, {cores} cores available ({os.cpu_count()} logical)",
        f"OS: {platform.system()} {platform.release()}; load average {load()} (other work slows every figure)",
        f"Python {platform.python_version()}, numpy {np.__version__}, gymnasium {gym.__version__}, "
        f"compush {compush.__version__}",
    ]


def held_actions(rng: np.random.Generator, steps: int, shape: tuple[int, ...], hold: int = 50) -> np.ndarray:
    """Uniform random actions in [-1, 1], each held for `hold` steps: float32 (steps, *shape)."""
    draws = rng.uniform(-1.0, 1.0, (steps // hold + 1, *shape)).astype(np.float32)
    return np.repeat(draws, hold, axis=0)[:steps]


class Timed:
    """Delegates to `inner`, summing the time spent in the calls that reach the core's physics
    (``step``, ``reset``, ``reset_lanes``); every other attribute passes through untimed."""

    TIMED = frozenset({"step", "reset", "reset_lanes"})

    def __init__(self, inner: Any) -> None:
        self._inner = inner
        self.seconds = 0.0

    def __getattr__(self, name: str) -> Any:
        method = getattr(self._inner, name)
        if name not in self.TIMED:
            return method

        def timed(*args: Any, **kwargs: Any) -> Any:
            t = time.perf_counter()
            try:
                return method(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - t

        return timed


def best(run: Callable[[], float], repeats: int) -> float:
    """The shortest of `repeats` runs [s]."""
    return min(run() for _ in range(repeats))


def single_workload(
    make: Callable[[], Any], actions: Sequence[Any] | np.ndarray, seed: int, started: Callable[[], None] = lambda: None
) -> Callable[[], float]:
    """Runs `actions` through a fresh env from `make`, resetting when an episode ends; [s].

    `started` is called after the first reset, when the clock starts."""

    def run() -> float:
        env = make()
        env.reset(seed=seed)
        started()
        step, reset = env.step, env.reset
        t = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = step(a)
            if terminated or truncated:
                reset()
        return time.perf_counter() - t

    return run


def vector_workload(
    make: Callable[[], Any], actions: np.ndarray, seed: int, started: Callable[[], None] = lambda: None
) -> Callable[[], float]:
    def run() -> float:
        env = make()
        env.reset(seed=seed)
        started()
        step = env.step
        t = time.perf_counter()
        for a in actions:
            step(a)
        return time.perf_counter() - t

    return run


def main() -> None:
    args = parse()
    print("ComPush environment benchmark" + (" (--quick: smoke run, not for reporting)" if args.quick else ""))
    for line in machine():
        print("  " + line)
    print(
        f"  single-env workloads {args.steps} steps, vector workloads {args.vector_steps} steps x N = "
        f"{args.num_envs}; best of {args.repeats} runs"
    )
    print()
    rng = np.random.default_rng(args.seed)
    n, w, k = args.num_envs, args.steps, args.vector_steps
    # The peers, measured once in this run: CartPole through gymnasium.make, CartPoleVectorEnv.
    actions_p = [int(a) for a in rng.integers(0, 2, w)]
    measure.peer_actions = actions_p  # type: ignore[attr-defined]
    t_cp = best(single_workload(lambda: gym.make("CartPole-v1"), actions_p, args.seed), args.repeats)
    vactions_p = rng.integers(0, 2, (k, n))
    t_vcp = best(vector_workload(lambda: CartPoleVectorEnv(num_envs=n), vactions_p, args.seed), args.repeats)
    single_cp, vec_cp = w / t_cp, n * k / t_vcp
    print(f"Peers: CartPole-v1 {single_cp:,.0f} steps/s ({1e6 / single_cp:.2f} us/step); ", end="")
    print(f"CartPoleVectorEnv N = {n}: {vec_cp:,.0f} env-steps/s ({1e6 / vec_cp:.3f} us/env-step)")
    print()
    for env_id in args.ids:
        measure(env_id, args, rng, single_cp, vec_cp)
        for tier in args.tiers:
            measure(env_id, args, rng, single_cp, vec_cp, {"floor": {"tier": tier}})
    print(f"load average at the end: {load()}")


def measure(
    env_id: str,
    args: Args,
    rng: np.random.Generator,
    single_cp: float,
    vec_cp: float,
    overrides: dict[str, Any] | None = None,
) -> None:
    """Measures and prints one ComPush id (with scenario ``overrides``) against the peers' figures."""
    n, w, k = args.num_envs, args.steps, args.vector_steps
    over = overrides or {}
    scenario = compush.ENV_IDS[env_id]
    # Each id's workload is drawn once per id, so its tiers run the same actions.
    if not over:
        measure.actions = (held_actions(rng, w, (1,)), held_actions(rng, k, (n, 1)))  # type: ignore[attr-defined]
    actions_c, vactions_c = measure.actions  # type: ignore[attr-defined]

    # 1. Single env through gymnasium.make; 2. the native vector env at N.
    t_make = best(single_workload(lambda: gym.make(env_id, **over), actions_c, args.seed), args.repeats)
    # The same, each run paired with a CartPole-v1 run just before it: this VM's speed drifts by
    # tens of per cent within minutes, which moves a ratio of two best-of figures taken minutes
    # apart; a ratio of adjacent runs sees one speed.
    cartpole_run = single_workload(lambda: gym.make("CartPole-v1"), measure.peer_actions, args.seed)  # type: ignore[attr-defined]
    compush_run = single_workload(lambda: gym.make(env_id, **over), actions_c, args.seed)
    paired = sorted((cartpole_run() / len(measure.peer_actions)) / (compush_run() / w) for _ in range(args.pairs))  # type: ignore[attr-defined]
    # The same again against --versus's id, on this id's actions, each run right after that id's.
    versus: list[float] = []
    t_versus = 0.0
    if args.versus is not None and args.versus != env_id:
        versus_id = args.versus
        versus_run = single_workload(lambda: gym.make(versus_id, **over), actions_c, args.seed)
        t_versus = best(versus_run, args.repeats)
        versus = sorted(versus_run() / compush_run() for _ in range(args.pairs))
    t_vec = best(vector_workload(lambda: gym.make_vec(env_id, num_envs=n, **over), vactions_c, args.seed), args.repeats)
    single, vec = w / t_make, n * k / t_vec

    # 3. Where the time goes: the same workloads, the core's calls timed from outside.
    t_env = best(
        single_workload(lambda: compush.ComPushEnv(scenario=scenario, **over), actions_c, args.seed), args.repeats
    )

    # The core alone: the same episode driven by a bare loop (no env, no wrappers).
    def bare_run() -> float:
        env = compush.ComPushEnv(scenario=scenario, **over)
        env.reset(seed=args.seed)
        episode, limit = env._episode, env.time_limit_s
        headings = [float(a[0]) * HEADING_SCALE for a in actions_c]
        t = time.perf_counter()
        for h in headings:
            if episode.step(h)[3] or episode.time > limit:
                env.reset()
                episode = env._episode
        return time.perf_counter() - t

    t_bare = best(bare_run, args.repeats)

    timed_batch: list[Timed] = []

    def zero() -> None:
        timed_batch[0].seconds = 0.0

    def make_timed_vector(threshold: int | None = None) -> Any:
        env = ComPushVectorEnv(n, scenario=scenario, **over)
        if threshold is not None:
            env._batch.set_parallel_threshold(threshold)
        timed_batch[:] = [Timed(env._batch)]
        env._batch = timed_batch[0]  # type: ignore[assignment]  # a timing proxy in the Batch's place
        return env

    runs = []
    for _ in range(args.repeats):
        total = vector_workload(make_timed_vector, vactions_c, args.seed, zero)()
        runs.append((total, timed_batch[0].seconds))
    t_vproxy, t_batch = min(runs)
    # A reset rebuilds the episode's body (mass properties, friction field) from its CoM.
    probe = compush._core.Episode(compush.sim.scenario.scenario_json(scenario, **over), args.seed)
    resets = 5 if args.quick else 50
    t = time.perf_counter()
    for _ in range(resets):
        probe.reset()
    t_reset = (time.perf_counter() - t) / resets
    # The first reset of a vector env: N resets in one parallel core call.
    venv = ComPushVectorEnv(n, scenario=scenario, **over)
    t = time.perf_counter()
    venv.reset(seed=args.seed)
    t_vreset = time.perf_counter() - t
    t_serial = best(vector_workload(lambda: make_timed_vector(n + 1), vactions_c, args.seed), args.repeats)

    def us(seconds_per_item: float) -> str:
        return f"{1e6 * seconds_per_item:8.2f} us"

    print(f"{env_id}" + (f" with {json.dumps(over)}" if over else ""))
    print(f"  single env, gymnasium.make(id).step   {single:12,.0f} steps/s  {us(1 / single)}/step")
    print(f"    ratio to CartPole-v1: {single / single_cp:.3f}  (target >= 10)")
    print(
        f"    paired with a CartPole-v1 run each: median {statistics.median(paired):.3f}, "
        f"range {paired[0]:.3f}-{paired[-1]:.3f} over {len(paired)} pairs"
    )
    if versus:
        print(
            f"    against {args.versus} (same tier, these actions): best-of ratio {t_versus / t_make:.3f}; "
            f"paired with a {args.versus} run each: median {statistics.median(versus):.3f}, "
            f"range {versus[0]:.3f}-{versus[-1]:.3f} over {len(versus)} pairs"
        )
    print(f"  native vector env, N = {n}           {vec:12,.0f} env-steps/s  {us(1 / vec)}/env-step")
    print(f"    ratio to CartPoleVectorEnv: {vec / vec_cp:.4f}  (target >= 1)")
    print("  where a step's time goes (same workloads)")
    print(f"    gymnasium.make(id).step            {us(t_make / w)}/step")
    print(f"    ComPushEnv.step, no wrappers       {us(t_env / w)}/step")
    print(f"    core Episode.step in a bare loop   {us(t_bare / w)}/step")
    print(
        f"      -> of a gymnasium.make step: core {100 * t_bare / t_make:.0f} %, "
        f"ComPushEnv's Python {100 * (t_env - t_bare) / t_make:.0f} %, "
        f"Gymnasium's wrappers {100 * (t_make - t_env) / t_make:.0f} %"
    )
    print(
        f"    one core Episode.reset           {us(t_reset)} = {t_reset / (t_bare / w):.0f} bare steps (target <= 10)"
    )
    print(f"    vector env reset, N = {n}        {us(t_vreset)}  = {us(t_vreset / n)}/sub-env (parallel)")
    print(f"    vector env step, N = {n}           {us(t_vec / k)}/step  {us(t_vec / (k * n))}/env-step")
    share = 100 * t_batch / t_vproxy
    print(
        f"    timed run: {us(t_vproxy / k)}/step, of which in the core (Batch.step, resets) "
        f"{us(t_batch / k)}/step = {share:.1f} %"
    )
    print(
        f"    vector env step on one thread    {us(t_serial / k)}/step (thread pool speed-up {t_serial / t_vec:.2f}x)"
    )
    print()


if __name__ == "__main__":
    main()
