"""Each v2 track's error decomposed by ablation: what an agent could remove by acting better, and what no agent can.

    python baselines/ablate.py --out docs/results/v2/ablation

For every track (``--track``, repeatable; the four scored v2 ids by default) this scores three
pushers on the track's board suite (``--episodes`` from seed ``--seed``; one episode per test
payload on the unseen test ids), first as registered and then with each of the robot's and the
sensing's imperfections turned off in turn, and with all of them off:

- ``binary-search``, the study's search, and ``secant``, the best built-in agent: what acting
  differently changes;
- ``true-line``, a reference, not an agent: it reads the hidden true CoM and the attachment point
  each step and pushes along the line through them from the start. On a uniform floor that line
  does not turn the payload, so what it scores is what the stop rule, the sensing and the robot
  leave when the agent's choice is perfect; where the floor's friction field moves the centre of
  friction off the CoM the line through the CoM turns the payload (if faster than the stop rule
  allows, the phase runs out), and the line that does not turn it misses the CoM: on the
  payload-family tracks the registered row is also split by the payloads' μ-field kind, since
  on a non-uniform field part of every agent's error is that physical offset.

The error an agent could remove is (agent − true-line); the error no agent can remove is the
true-line's. Writes ``ablation.md`` (the tables, the command) and ``ablation.json`` (every
summary) into ``--out``. Every number on docs/fidelity.md's ablation section comes from here.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from compush import ENV_IDS, _core
from compush.bench.agent_specs import load_agent
from compush.bench.suite import EpisodeRecord, run_suite, summarize
from compush.sim.family import payload_draws
from compush.sim.scenario import load_scenario

#: The scored v2 tracks.
TRACKS = ("ComPush-v2", "ComPushLab-v2", "ComPushUnseenTest-v2", "ComPushLabUnseenTest-v2")
#: Episodes per track: the boards' suites (50; one per test payload on the unseen test ids).
EPISODES = {"ComPushUnseenTest-v2": 64, "ComPushLabUnseenTest-v2": 64}
AGENTS = ("binary-search", "secant", "true-line")

#: The imperfections of the lab presets, each as the override that turns it off.
IDEAL_SENSING = {"sensing": {"yaw_noise_deg": 0.0, "position_noise": 0.0, "latency_steps": 0, "occlusion": None}}
NO_SLIP = {"slip": {"rate": 0.0}}
NO_ATTITUDE = {"attitude": {"enabled": False}}
NO_MU_JITTER = {"floor": {"mu_jitter": 0.0}}
IMPERFECTIONS: dict[str, dict[str, Any]] = {
    "motion capture (noise, latency, occlusion)": IDEAL_SENSING,
    "wheel slip": NO_SLIP,
    "attitude correction": NO_ATTITUDE,
    "μ jitter (per episode)": NO_MU_JITTER,
}


class TrueLinePusher:
    """Pushes along the line from the attachment point through the true CoM (hidden state, read
    from the env's scene after every step): the reference for a perfect choice of heading."""

    def __init__(self) -> None:
        self.env: Any = None

    def bind(self, env: Any) -> None:
        """Called by ``run_suite`` after each reset."""
        self.env = env

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> Any:
        # The env's scene is what its renderer draws: the true CoM and the attachment point in
        # the payload frame. No scored agent reads it.
        scene = self.env._episode.scene()
        point = np.asarray(scene.attachment_point)
        normal = np.asarray(scene.attachment_normal)
        to_com = np.asarray(scene.com_true) - point
        heading = math.atan2(normal[0] * to_com[1] - normal[1] * to_com[0], float(normal @ to_com))
        return np.array([heading / (math.pi / 2)], dtype=np.float32), state


def variants(track: str) -> list[tuple[str, dict[str, Any]]]:
    """(label, overrides) of a track: as registered, each imperfection its preset has turned off
    in turn, and all of them off."""
    base = load_scenario(ENV_IDS[track])
    present = {
        name: patch
        for name, patch in IMPERFECTIONS.items()
        if load_scenario(ENV_IDS[track], **patch) != base  # turning it off changes something
    }
    out: list[tuple[str, dict[str, Any]]] = [("as registered", {})]
    out += [(f"without {name}", patch) for name, patch in present.items()]
    if len(present) > 1:
        merged: dict[str, Any] = {}
        for patch in present.values():
            for section, fields in patch.items():
                merged.setdefault(section, {}).update(fields)
        out.append(("ideal robot and sensing", merged))
    return out


def field_kinds(track: str) -> list[str] | None:
    """The μ-field kind of each scenario of a payload-family track (by scenario index), else None:
    on a non-uniform field the centre of friction is off the CoM, and the line the stop rule
    accepts through it misses the CoM by a physical offset no agent controls."""
    scenario = load_scenario(ENV_IDS[track])
    draws = payload_draws(_core.Model(json.dumps(scenario)))
    if draws is None:
        return None
    return [str(draws.info(i)["payload"]["mu_field"]) for i in range(draws.n)]


def score(
    agent_name: str, track: str, overrides: Mapping[str, Any], *, episodes: int, seed: int
) -> list[EpisodeRecord]:
    """One pusher's records on ``track`` with ``overrides``."""
    scenario = load_scenario(ENV_IDS[track], **overrides)
    if agent_name == "true-line":
        pusher = TrueLinePusher()
        return run_suite(pusher, scenario, episodes=episodes, seed=seed, on_reset=pusher.bind)
    agent = load_agent(agent_name, scenario, seed)
    return run_suite(agent, scenario, episodes=episodes, seed=seed)


def row(records: Sequence[EpisodeRecord]) -> dict[str, Any]:
    """The figures of one table cell: IQM and mean error (a failed episode counts as 100 % D),
    phases ended, mean time."""
    s = summarize(records, n_boot=500)
    return {
        "iqm_error_pct": s.iqm_error_pct,
        "iqm_error_pct_ci": s.iqm_error_pct_ci,
        "mean_error_pct": s.mean_error_pct,
        "phases_converged_rate": s.phases_converged_rate,
        "mean_time_s": s.mean_time_s,
        "episodes": s.episodes,
    }


def _cell(r: Mapping[str, Any]) -> str:
    return f"{r['iqm_error_pct']:.2f} ({r['phases_converged_rate'] * 100:.0f} %, {r['mean_time_s']:.1f} s)"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--track", dest="tracks", action="append", metavar="ENV_ID", help=f"default {TRACKS}")
    parser.add_argument("--episodes", type=int, default=None, help="episodes per cell (default: the board's suite)")
    parser.add_argument("--seed", type=int, default=10_000, help="first seed of the suite")
    parser.add_argument("--out", default="docs/results/v2/ablation", help="output directory")
    args = parser.parse_args(argv)
    tracks = args.tracks or list(TRACKS)
    for track in tracks:
        if track not in ENV_IDS:
            parser.error(f"--track {track!r}: not an env id; the registered ids are {', '.join(ENV_IDS)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    command = shlex.join(["python", "baselines/ablate.py", *(argv if argv is not None else sys.argv[1:])])
    results: dict[str, Any] = {"command": command, "seed": args.seed, "tracks": {}}
    lines = [
        "# Error by ablation on the v2 tracks",
        "",
        f"Made by `{command}` (`baselines/ablate.py` says what each row and column is).",
        "Each cell: IQM error % D over the suite (a failed episode counts as 100 % D), then the",
        "fraction of phases the stop rule ended and the mean episode time. `true-line` reads the",
        "hidden true CoM and pushes through it from the start: the reference for a perfect choice of",
        "heading, not an agent. What an agent could remove is its error above `true-line`'s; what",
        "`true-line` scores, no agent removes.",
        "",
    ]
    started = time.perf_counter()
    for track in tracks:
        episodes = args.episodes or EPISODES.get(track, 50)
        table: dict[str, dict[str, Any]] = {}
        lines += [f"## {track} ({episodes} episodes from seed {args.seed})", ""]
        lines += ["| variant | " + " | ".join(AGENTS) + " |", "|---" * (len(AGENTS) + 1) + "|"]
        kinds = field_kinds(track)
        for label, overrides in variants(track):
            cells = {}
            split: dict[str, dict[str, Any]] = {}
            for agent in AGENTS:
                records = score(agent, track, overrides, episodes=episodes, seed=args.seed)
                cells[agent] = row(records)
                print(f"{track} | {label} | {agent}: {_cell(cells[agent])}", file=sys.stderr, flush=True)
                if kinds and not overrides:
                    for name, uniform in (("uniform", True), ("non-uniform", False)):
                        part = [r for r in records if (kinds[r.scenario_index] == "uniform") == uniform]
                        split.setdefault(name, {})[agent] = row(part)
            table[label] = {"overrides": overrides, "agents": cells}
            lines.append(f"| {label} | " + " | ".join(_cell(cells[a]) for a in AGENTS) + " |")
            for name, part_cells in split.items():
                n = part_cells[AGENTS[0]]["episodes"]
                table[f"{label}, {name} μ field"] = {"overrides": overrides, "agents": part_cells}
                lines.append(f"| {label}: the {n} payloads on a {name} μ field | "
                             + " | ".join(_cell(part_cells[a]) for a in AGENTS) + " |")  # fmt: skip
        results["tracks"][track] = {"episodes": episodes, "variants": table}
        lines.append("")
    results["seconds"] = time.perf_counter() - started
    (out / "ablation.json").write_text(json.dumps(results, indent=1, default=float) + "\n")
    (out / "ablation.md").write_text("\n".join(lines))
    print(f"wrote {out / 'ablation.md'} in {results['seconds']:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
