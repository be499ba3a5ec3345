"""Property tests: any action, of any form or value, either steps to a finite observation inside
the observation space or is refused with a TypeError/ValueError that names the argument."""

from __future__ import annotations

import re
from typing import Any

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from compush import ComPushEnv
from compush.env.vector import ComPushVectorEnv

#: Scalars of every kind a caller might pass: finite, NaN, inf, huge, ints beyond int64, bools,
#: None, strings, complex.
SCALARS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-1.5, 1.5),
    st.sampled_from([1e308, -1e308, 3e38, np.float32(np.inf), np.float64(-0.0), 10**30, -(10**400)]),
    st.integers(-(2**70), 2**70),
    st.booleans(),
    st.none(),
    st.text(max_size=3),
    st.complex_numbers(max_magnitude=2.0),
)
DTYPES = st.sampled_from(
    [np.float16, np.float32, np.float64, np.int8, np.int64, np.uint8, np.uint64, np.bool_, np.complex64, "U3", "S2"]
)
#: Deterministic and bounded: the same examples every run, a few seconds in all.
BOUNDED = settings(
    derandomize=True, max_examples=60, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow]
)


def any_action(shapes: st.SearchStrategy[tuple[int, ...]], n: int) -> st.SearchStrategy[Any]:
    """Actions of any form: scalars, arrays of any dtype and of the given shapes, lists (of
    ``n`` entries more often than not), nested lists and object arrays of scalars."""
    return st.one_of(
        SCALARS,
        hnp.arrays(DTYPES, shapes),
        st.lists(SCALARS, min_size=n, max_size=n),
        st.lists(SCALARS, max_size=n + 1),
        st.lists(st.lists(SCALARS, min_size=1, max_size=2), min_size=n, max_size=n),
        st.lists(SCALARS, min_size=n, max_size=n).map(lambda v: np.array(v, dtype=object)),
    )


def assert_finite_in_space(env: Any, obs: Any) -> None:
    assert np.all(np.isfinite(obs)), obs
    assert env.observation_space.contains(obs), obs


def assert_names(error: Exception, name: str) -> None:
    assert re.search(rf"\b{name}\b", str(error)), f"{type(error).__name__} does not name `{name}`: {error}"
    event(f"refused: {type(error).__name__}")


@BOUNDED
@given(st.lists(any_action(st.sampled_from([(), (1,), (1,), (1,), (2,), (1, 1), (0,)]), 1), min_size=1, max_size=12))
def test_single_env_any_action_steps_or_is_refused_naming_it(actions: list[Any]) -> None:
    env = ComPushEnv(time_limit_s=0.1)  # truncated every 6 steps: resets are exercised too
    obs, _ = env.reset(seed=0)
    assert_finite_in_space(env, obs)
    for action in actions:
        try:
            obs, _, term, trunc, _ = env.step(action)
        except (TypeError, ValueError) as e:
            assert_names(e, "action")
            continue
        event("stepped")
        assert_finite_in_space(env, obs)
        if term or trunc:
            obs, _ = env.reset()
            assert_finite_in_space(env, obs)


@BOUNDED
@given(st.lists(any_action(st.sampled_from([(3, 1), (3, 1), (3,), (3,), (3, 2), (1, 3), (), (2, 1)]), 3), max_size=12))
def test_vector_env_any_actions_step_or_are_refused_naming_them(actions: list[Any]) -> None:
    # Sub-env 1 is truncated every 6 steps: the autoresets are exercised too.
    vec = ComPushVectorEnv(3, time_limit_s=[60.0, 0.1, 60.0])
    obs, _ = vec.reset(seed=0)
    assert_finite_in_space(vec, obs)
    for a in actions:
        try:
            obs, rewards, *_ = vec.step(a)
        except (TypeError, ValueError) as e:
            assert_names(e, "actions")
            continue
        event("stepped")
        assert_finite_in_space(vec, obs)
        assert np.all(np.isfinite(rewards))
