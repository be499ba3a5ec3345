"""The leaderboards' tracks: the env ids that get a board, each suite's episode count, the agents scored on every one.

``baselines/compare.py`` scores these; docs/protocol.md says why each suite is as long as it is.
"""

from __future__ import annotations

#: The built-in agents every track scores by default.
BUILT_IN = ("random", "binary-search", "rest", "secant")
#: The default tracks: the study's simulation, its experiment (sim-to-lab), and the unseen
#: payloads' held-out test split.
TRACKS = ("ComPush-v1", "ComPushLab-v1", "ComPushUnseenTest-v1")
#: Episodes per track when ``--episodes`` is not given: 50, and on the unseen test split one
#: per test payload (64: seeds s..s+63 run each test scenario once; docs/protocol.md).
DEFAULT_EPISODES = 50
TRACK_EPISODES = {"ComPushUnseenTest-v1": 64, "ComPushUnseenTest-v2": 64, "ComPushLabUnseenTest-v2": 64}
#: The three-attachment preset of each suite's version, for the multipoint agent.
#: (The lab presets have none, so a lab track has no multipoint board.)
THREE_POINT = {"paper-sim": "paper-sim-3pt", "fast-push": "fast-push-3pt"}


def track_episodes(track: str) -> int:
    """The episodes of ``track``'s board suite: :data:`TRACK_EPISODES`, else :data:`DEFAULT_EPISODES`."""
    return TRACK_EPISODES.get(track, DEFAULT_EPISODES)
