"""Property-based fuzz of scenarios: every rejected scenario is a ConfigError naming its field,
and every accepted one resets and steps without NaN (hypothesis, derandomised and bounded)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import compush  # noqa: E402

#: Fields a user sets, by section, with values around and past their ranges.
FIELDS: dict[str, list[str]] = {
    "payload": ["mass", "com"],
    "floor": ["mu", "tier", "grid_cells", "integration_cells", "mu_jitter", "gravity", "support"],
    "pusher": ["mode", "max_force", "speed", "gain", "integral_time", "robot_mass", "wheel_mu", "contact_mu"],
    "timing": ["dt_control", "dt_physics"],
    "task": ["t_check", "theta_min_deg", "theta_max_deg", "heading_tol_deg", "phase_time_limit", "com_sampling"],
    "sensing": ["yaw_noise_deg", "position_noise", "latency_steps"],
    "slip": ["rate", "force_loss"],
}

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1e-300, 1e300, 0.01, 0.1, 1.0, 2.0, 8.0, 16.0, 0.0859]),
    st.integers(min_value=-(10**6), max_value=10**6),
)
values = st.one_of(
    numbers,
    st.sampled_from(["grid", "cubature", "ellipsoid", "decoupled", "regulated", "kinematic", "x", ""]),
    st.none(),
    st.booleans(),
    st.lists(numbers, max_size=4),
    st.fixed_dictionaries({"radius": numbers}),
    st.fixed_dictionaries({"kind": st.sampled_from(["points", "max_entropy", "plate_and_point_masses", "feet"])}),
)


@st.composite
def patches(draw: Any) -> dict[str, Any]:
    patch: dict[str, Any] = {}
    for section in draw(st.lists(st.sampled_from(sorted(FIELDS)), min_size=1, max_size=3, unique=True)):
        keys = draw(st.lists(st.sampled_from([*FIELDS[section], "no_such_field"]), min_size=1, max_size=3, unique=True))
        patch[section] = {k: draw(values) for k in keys}
    return patch


@settings(max_examples=200, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(patches())
def test_a_fuzzed_scenario_is_refused_by_name_or_steps_finitely(patch: dict[str, Any]) -> None:
    try:
        env = compush.ComPushEnv(scenario={**patch, "task": {**patch.get("task", {}), "phase_time_limit": 20.0}})
    except compush.ConfigError as e:
        assert e.field, f"no field named for {patch}: {e}"
        assert e.field.split(".")[0].split("[")[0] in str(e) or e.field == "scenario", f"{patch}: {e}"
        return
    obs, _ = env.reset(seed=0)
    assert np.all(np.isfinite(obs))
    for _ in range(25):
        try:
            obs, reward, terminated, truncated, _ = env.step(np.array([0.3], dtype=np.float32))
        except compush.SimulationError as e:
            assert "diverged" in str(e)
            return
        assert np.all(np.isfinite(obs)) and math.isfinite(float(reward)), patch
        assert env.observation_space.contains(obs), patch
        if terminated or truncated:
            break
