"""Threads sharing one env or simulator: calls are serialised, PyO3's "Already borrowed" never
escapes, and every caller gets its own data (its own action's heading back, arrays no later call
overwrites), pickles included."""

from __future__ import annotations

import pickle
import sys
import threading
from collections.abc import Callable, Iterator

import gymnasium as gym
import numpy as np
import pytest

import compush
from compush import ComPushEnv, Simulator
from compush._core import OBS_NAMES
from compush.env.single import HEADING_SCALE
from compush.env.vector import ComPushVectorEnv

N_THREADS = 8
#: Steps per thread. The CoM sits at the centroid and every heading is off the line through it,
#: so no phase can end by the stop rule; all threads together stay below the 120 s phase limit
#: (6000 steps), so every returned heading must be the caller's own.
STEPS = 400
HEADING = OBS_NAMES.index("heading")


@pytest.fixture(autouse=True)
def switch_threads_often() -> Iterator[None]:
    # The interpreter then switches threads every few bytecodes rather than every 5 ms, so that
    # a race shows up within a short run (unserialised, 8 threads x 1000 steps raised "Already
    # borrowed" 7000 times and returned another thread's heading ~1 % of the time).
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    yield
    sys.setswitchinterval(interval)


def run_threads(work: Callable[[int], None], n: int = N_THREADS) -> None:
    """Runs ``work(k)`` for k < n on n threads started together; re-raises the first failure."""
    barrier = threading.Barrier(n)
    errors: list[BaseException] = []

    def run(k: int) -> None:
        try:
            barrier.wait()
            work(k)
        except BaseException as e:  # every failure is re-raised below
            errors.append(e)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    assert not any(t.is_alive() for t in threads), "a thread hung (a deadlock?)"
    if errors:
        raise errors[0]


def heading(actions: np.ndarray) -> np.ndarray:
    """The heading observation the env reports for ``actions``: clipped, scaled, float32."""
    return (np.clip(actions.astype(np.float64), -1.0, 1.0) * HEADING_SCALE).astype(np.float32)


def thread_actions(k: int, n: int) -> np.ndarray:
    """Thread k's actions, float32 ``(n, 1)``: distinct across threads and sub-envs, none 0 (the
    heading of a reset observation); the last thread's are out of range (clipped to -1)."""
    if k == N_THREADS - 1:
        return np.full((n, 1), -3.0, np.float32)
    return (0.2 + 0.02 * (k * n + np.arange(n, dtype=np.float32))).reshape(n, 1)


def test_threads_stepping_one_vector_env_each_get_their_own_observations() -> None:
    n = 4
    vec = gym.make_vec("ComPush-v1", num_envs=n)
    vec.reset(seed=0, options={"com": (0.0, 0.0)})
    kept: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}

    def work(k: int) -> None:
        actions = thread_actions(k, n)
        expected = heading(actions[:, 0])
        mine = kept.setdefault(k, [])
        for _ in range(STEPS):
            obs, rewards, terminated, truncated, info = vec.step(actions)
            assert not (terminated | truncated | info["phase_ended"]).any()
            np.testing.assert_array_equal(obs[:, HEADING], expected)
            mine.append((obs, rewards))

    run_threads(work)
    # Every call's arrays are still what it returned: no later call (of any thread) wrote into them.
    for k, outputs in kept.items():
        expected = heading(thread_actions(k, n)[:, 0])
        assert len(outputs) == STEPS
        for obs, rewards in outputs:
            np.testing.assert_array_equal(obs[:, HEADING], expected)
            assert np.all(np.isfinite(rewards))
    assert vec.unwrapped.scene(0).time == pytest.approx(N_THREADS * STEPS * 0.02)  # type: ignore[attr-defined]


def test_threads_stepping_resetting_rendering_and_pickling_one_vector_env() -> None:
    n = 4
    vec = ComPushVectorEnv(n, render_mode="rgb_array")
    vec.reset(seed=0, options={"com": (0.0, 0.0)})
    steppers = N_THREADS - 2
    copies: list[ComPushVectorEnv] = []

    def work(k: int) -> None:
        if k < steppers:
            actions = thread_actions(k, n)
            expected = heading(actions[:, 0])
            for _ in range(STEPS // 2):
                obs, *_ = vec.step(actions)
                np.testing.assert_array_equal(obs[:, HEADING], expected)
        elif k == steppers:
            rng = np.random.default_rng(k)
            for j in range(40):
                mask = rng.random(n) < 0.5
                obs, info = vec.reset(seed=[j if m else None for m in mask], options={"reset_mask": mask})
                assert (obs[mask, HEADING] == 0.0).all()
                assert (info["time_s"][mask] == 0.0).all()
        else:
            for _ in range(15):
                clone = pickle.loads(pickle.dumps(vec))
                copies.append(clone)
                frames = vec.render()
                assert frames is not None and len(frames) == n
                vec.snapshot(1)

    run_threads(work)
    # Each copy is one whole state: its clocks mirror its episodes' exactly, and it steps on.
    assert len(copies) == 15
    for clone in copies:
        for i in range(n):
            assert clone._time[i] == clone.scene(i).time
        clone.step(np.zeros(n, np.float32))


def test_threads_stepping_one_single_env_each_get_their_own_observation() -> None:
    env = ComPushEnv(time_limit_s=1e4)
    env.reset(seed=0, options={"com": (0.0, 0.0)})

    def work(k: int) -> None:
        action = thread_actions(k, 1)[0]
        expected = heading(action)[0]
        for _ in range(STEPS):
            obs, _, terminated, truncated, info = env.step(action)
            assert not (terminated or truncated or info["phase_ended"])
            assert obs[HEADING] == expected

    run_threads(work)
    # No step was lost or doubled.
    assert env._episode.time == pytest.approx(N_THREADS * STEPS * 0.02)


def test_threads_resetting_and_pickling_one_single_env() -> None:
    env = ComPushEnv(time_limit_s=1.0)  # truncated every 50 steps
    env.reset(seed=0)

    def work(k: int) -> None:
        if k % 2:
            for _ in range(20):
                clone = pickle.loads(pickle.dumps(env))
                # A consistent copy steps, or refuses to with ResetNeeded when it ended.
                try:
                    clone.step(np.zeros(1, np.float32))
                except compush.SimulationError:
                    clone.reset()
            return
        for j in range(100):
            try:
                _, _, terminated, truncated, _ = env.step(np.full(1, 0.3, np.float32))
            except compush.SimulationError:  # another thread's step ended the episode
                terminated = truncated = True
            if terminated or truncated or j % 30 == 0:
                env.reset(seed=j)

    run_threads(work)


def test_threads_sharing_one_simulator() -> None:
    sim = Simulator()
    pushes = 100

    def work(k: int) -> None:
        for j in range(pushes):
            sim.push(0.1 * (k - 3.5), 0.4, 0.02)
            state = sim.state()
            assert state["t"] > 0.0
            if j % 25 == 0:
                clone = pickle.loads(pickle.dumps(sim))
                assert clone.state()["t"] > 0.0

    run_threads(work)
    # Serialised: every push advanced the clock once, as the same pushes in a row would.
    serial = Simulator()
    for _ in range(N_THREADS * pushes):
        serial.push(0.0, 0.4, 0.02)
    assert sim.state()["t"] == serial.state()["t"]
