"""What a reset costs on the unseen-payloads ids against ``ComPush-v1``, single env and vector env.

    python benchmarks/bench_reset.py            # the figures docs/environments.md quotes (its Cost bullet)
    python benchmarks/bench_reset.py --quick    # a smoke run

A reset of ``ComPush-v1`` draws the CoM and solves the body's maximum-entropy density for it;
a reset of ``ComPushUnseen-v1`` picks a scenario of the train split, whose CoM is part of its
draw, so the body is the model's own and the reset only rebuilds the episode on it. The first
reset of each scenario in a process builds its model (draw and ``Model::new``); later ones
reuse it. Reported: microseconds per reset, seeded resets with seeds ``0..n-1`` (the best of
``--repeats`` passes), for the single env and per sub-env of the native vector env, and the
cold pass (every model built) separately.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym

import compush  # noqa: F401  (registers the ids)
from compush.sim import family

IDS = ("ComPush-v1", "ComPushUnseen-v1", "ComPushUnseenTest-v1")


def single(env_id: str, n: int, repeats: int) -> tuple[float, float]:
    """(cold, warm) µs per seeded reset of the single env: the first pass in a fresh model cache,
    then the best of ``repeats`` passes."""
    family._FAMILIES.clear()
    env = gym.make(env_id)
    start = time.perf_counter()
    for seed in range(n):
        env.reset(seed=seed)
    cold = (time.perf_counter() - start) / n
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for seed in range(n):
            env.reset(seed=seed)
        best = min(best, (time.perf_counter() - start) / n)
    return 1e6 * cold, 1e6 * best


def vector(env_id: str, num_envs: int, repeats: int) -> float:
    """µs per sub-env of a seeded reset of the whole native vector env (models built)."""
    env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    best = float("inf")
    for r in range(repeats):
        start = time.perf_counter()
        env.reset(seed=r * num_envs)
        best = min(best, (time.perf_counter() - start) / num_envs)
    env.reset(seed=0)
    return 1e6 * best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--resets", type=int, default=256, help="seeded resets per pass (default 256: the train split)")
    parser.add_argument("--num-envs", type=int, default=64, help="sub-envs of the vector env (default 64)")
    parser.add_argument("--repeats", type=int, default=5, help="passes; the best is reported (default 5)")
    parser.add_argument("--quick", action="store_true", help="a smoke run: 16 resets, 8 sub-envs, 1 pass")
    args = parser.parse_args()
    if args.quick:
        args.resets, args.num_envs, args.repeats = 16, 8, 1
    print(f"{'id':<22} {'single, cold (µs)':>18} {'single (µs)':>12} {'vector, per env (µs)':>21}")
    for env_id in IDS:
        cold, warm = single(env_id, args.resets, args.repeats)
        per_env = vector(env_id, args.num_envs, args.repeats)
        print(f"{env_id:<22} {cold:>18.0f} {warm:>12.1f} {per_env:>21.1f}")


if __name__ == "__main__":
    main()
