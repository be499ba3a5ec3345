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
import shlex
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from compush import ENV_IDS
from compush.bench.ablation import field_kinds, row, score, variants

#: The scored v2 tracks.
TRACKS = ("ComPush-v2", "ComPushLab-v2", "ComPushUnseenTest-v2", "ComPushLabUnseenTest-v2")
#: Episodes per track: the boards' suites (50; one per test payload on the unseen test ids).
EPISODES = {"ComPushUnseenTest-v2": 64, "ComPushLabUnseenTest-v2": 64}
AGENTS = ("binary-search", "secant", "true-line")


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
