"""The v1 protocol (docs/protocol.md) as the code holds it: one decision period per id, public
values only for the built-in agents, the suites compare.py scores."""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from typing import Any

import pytest

import compush
from compush import _core
from compush.agents import AGENTS
from compush.bench import tracks
from compush.bench.agent_specs import load_agent
from compush.sim.args import UsageError
from compush.sim.family import PayloadDraws, payload_draws
from compush.sim.scenario import load_scenario

V1_IDS = [env_id for env_id in compush.ENV_IDS if env_id.endswith("-v1")]
#: What the protocol says an agent may read from the scenario (docs/protocol.md, section 2).
PUBLIC = {
    "attachments_deg",  # the attachment points are public (multipoint checks it has three)
    "timing.dt_control",
    "task.t_check",
    "task.theta_min_deg",
    "task.theta_max_deg",
    "task.heading_tol_deg",
    "task.phase_time_limit",
}


class _Recording(Mapping[str, Any]):
    """A scenario that records the dotted path of every value read from it."""

    def __init__(self, data: Mapping[str, Any], read: set[str], prefix: str = "") -> None:
        self._data, self._read, self._prefix = data, read, prefix

    def __getitem__(self, key: str) -> Any:
        value = self._data[key]
        path = self._prefix + key
        if isinstance(value, Mapping):
            return _Recording(value, self._read, path + ".")
        self._read.add(path)
        return value

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)


def test_every_v1_id_decides_every_0_02_s() -> None:
    # The decision period is part of the id, the same on every v1 board.
    assert {"ComPush-v1", "ComPushLab-v1", "ComPushUnseen-v1", "ComPushUnseenTest-v1"} <= set(V1_IDS)
    for env_id in V1_IDS:
        assert load_scenario(compush.ENV_IDS[env_id])["timing"]["dt_control"] == 0.02, env_id


@pytest.mark.parametrize("agent", sorted(AGENTS))
@pytest.mark.parametrize(
    "env_id",
    ["ComPush-v1", "ComPushLab-v1", "ComPushUnseenTest-v1", "ComPushLab-v2", "ComPushLabUnseenTest-v2"],
)
def test_the_built_in_agents_read_only_public_scenario_values(agent: str, env_id: str) -> None:
    read: set[str] = set()
    scenario = load_scenario(compush.ENV_IDS[env_id])
    if agent == "multipoint" and len(scenario["attachments_deg"]) < 3:
        with pytest.raises(UsageError, match="three or more"):
            load_agent(agent, _Recording(scenario, read))
    else:
        load_agent(agent, _Recording(scenario, read))
    assert read, "the recording scenario saw no read at all"
    assert read <= PUBLIC, f"{agent} reads hidden values: {sorted(read - PUBLIC)}"


def test_the_recording_scenario_notices_a_hidden_read() -> None:
    read: set[str] = set()
    scenario = _Recording(load_scenario(compush.ENV_IDS["ComPush-v1"]), read)
    _ = scenario["pusher"]["speed"]
    assert read == {"pusher.speed"} and not read <= PUBLIC


def test_compare_scores_the_three_tracks_and_the_whole_test_split() -> None:
    assert tracks.TRACKS == ("ComPush-v1", "ComPushLab-v1", "ComPushUnseenTest-v1")
    draws = payload_draws(_core.Model(json.dumps(load_scenario(compush.ENV_IDS["ComPushUnseenTest-v1"]))))
    assert isinstance(draws, PayloadDraws) and draws.split == "test"
    # One episode per held-out payload: seeds 10000 .. 10000 + n - 1 run each test scenario once.
    assert tracks.track_episodes("ComPushUnseenTest-v1") == draws.n == 64
