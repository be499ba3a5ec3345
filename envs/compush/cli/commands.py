"""The ``compush`` commands, one ``cmd_*`` function each, and :func:`main`.

Each command checks everything it will write (paths, formats, optional dependencies) first,
then runs the episodes (:mod:`compush.bench`), then prints its table on stdout and says on
stderr what it wrote. The flags are in :mod:`compush.cli.parser`, the checks in
:mod:`compush.cli.files`, the figures in :mod:`compush.cli.figures`.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from compush.bench import boards
from compush.bench.agent_specs import load_agent
from compush.bench.episode import payload_outline, run_episode
from compush.bench.leaderboard import baseline_table, plot_runs, pyplot, summary_table
from compush.bench.statistics import plot_profiles, require_rliable
from compush.bench.suite import run_suite, summarize
from compush.cli import figures
from compush.cli.files import (
    IMAGE_SUFFIXES,
    RENDER_SUFFIXES,
    VIDEO_SUFFIXES,
    CliError,
    check_output_dir,
    check_output_file,
    check_plot_file,
    image_sequence_clip,
    writing,
)
from compush.cli.inputs import overrides, positions, resolve_scenario, scenario_label
from compush.cli.parser import SEED_LIMIT, build_parser
from compush.cli.progress import Progress
from compush.sim.args import UsageError
from compush.sim.scenario import load_scenario

__all__ = [
    "BASELINE_KEYS",
    "SEED_LIMIT",
    "CliError",
    "build_parser",
    "cmd_baseline",
    "cmd_compare",
    "cmd_eval",
    "cmd_render",
    "cmd_sweep",
    "main",
    "writing",
]

#: Keys of every `compush baseline --json` row (documented in README).
BASELINE_KEYS = (
    "position",
    "seed",
    "com_true_mm",
    "com_estimate_mm",
    "error_mm",
    "error_pct",
    "time_s",
    "phases_converged",
    "phases",
    "success",
    "phase_times_s",
    "episode_return",
)


def _wrote(command: str, path: Path, what: str) -> None:
    """Says on stderr what a command wrote (stdout holds its table)."""
    print(f"compush {command}: wrote {path} ({what})", file=sys.stderr)


def cmd_baseline(args: argparse.Namespace) -> int:
    json_out = check_output_file("--json", args.json)
    plot_out = check_plot_file("--plot", args.plot)
    scenario = resolve_scenario(args.scenario, args.agent, sampled=False)
    label = scenario_label(args.scenario, scenario)
    where = positions(args.positions, scenario, args.seed)
    agent = load_agent(args.agent, scenario, args.seed)
    records = run_suite(
        agent,
        scenario,
        positions=where,
        episodes=len(where) * args.seeds,
        seed=args.seed,
        progress=Progress(f"baseline {args.agent} on {label}"),
    )
    records.sort(key=lambda r: (r.position, r.seed))
    print(f"{args.agent} on {label} ({len(where)} CoM positions x {args.seeds} seeds)")
    print(baseline_table(records))
    if json_out is not None:
        rows = [r.as_dict() for r in records]
        with writing("--json", json_out):
            json_out.write_text(json.dumps({"agent": args.agent, "scenario": label, "rows": rows}, indent=2) + "\n")
        _wrote("baseline", json_out, f"{len(rows)} rows")
    if plot_out is not None:
        outline, _ = payload_outline(load_scenario(scenario))
        with writing("--plot", plot_out):
            figures.plot_baseline(records, outline, label, plot_out)
        _wrote("baseline", plot_out, "the figure")
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    json_out = check_output_file("--json", args.json)
    scenario = resolve_scenario(args.scenario, args.agent, sampled=True)
    env_kwargs = overrides(args.overrides) if args.overrides else {}
    if env_kwargs:
        scenario = load_scenario(scenario, **env_kwargs)
    agent = load_agent(args.agent, scenario, args.seed)
    where = positions(args.positions, scenario, args.seed) if args.positions else None
    records = run_suite(
        agent,
        scenario,
        positions=where,
        episodes=args.episodes,
        seed=args.seed,
        progress=Progress(f"eval {args.agent}"),
    )
    summary = summarize(records, seed=args.seed)
    name = args.name or args.agent
    # The suite's label: the id or preset asked for; by default ComPush-v1's draw of the CoM.
    if args.scenario:
        label = args.scenario
    else:
        label = "ComPush-v1" if scenario["name"] == "paper-sim" else f"{scenario['name']} (CoM within R/3)"
    print(summary_table(name, summary))
    if json_out is not None:
        # The keys `compush compare` reads are checked by check_run: keep the two in step.
        doc = {
            "agent": name,
            "scenario": label,
            "seed": args.seed,
            "episodes": args.episodes,
            # What --overrides changed: `compush compare` puts the run on its own board unless
            # they leave the scenario as registered.
            "env_kwargs": env_kwargs,
            "summary": summary.as_dict(),
            "records": [r.as_dict() for r in records],
        }
        with writing("--json", json_out):
            json_out.write_text(json.dumps(doc, indent=2) + "\n")
        _wrote("eval", json_out, "the run")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """The boards of :mod:`compush.bench.boards`: one per env id scored on, one row per agent."""
    markdown_out = check_output_file("--markdown", args.markdown)
    plot_out = check_plot_file("--plot", args.plot)
    profile_dir = None
    if args.profile_dir is not None:
        pyplot()
        profile_dir = check_output_dir("--profile-dir", args.profile_dir, force=True)
    # Every file read and checked, the boards grouped and rliable imported before anything is
    # printed or written.
    runs = boards.read_runs(args.runs)
    grouped = boards.group_boards(runs)
    if args.baseline is not None:
        boards.check_baseline(grouped, args.baseline)
    require_rliable()
    options = {"baseline": args.baseline or boards.DEFAULT_BASELINE, "reps": args.reps, "seed": args.seed}
    scored = [boards.score_board(b, **options) for b in grouped]
    shown = {**options, "per_run": args.per_run}
    print("\n\n".join(boards.board_markdown(b, s, **shown) for b, s in zip(grouped, scored, strict=True)))
    profiles: list[Path] = []
    if profile_dir is not None:
        with writing("--profile-dir", profile_dir):
            profile_dir.mkdir(parents=True, exist_ok=True)
            for board, rows in zip(grouped, scored, strict=True):
                path = profile_dir / boards.profile_file_name(board, [p.name for p in profiles])
                plot_profiles(board.name, {s.row.display: s.profile for s in rows}, path)
                profiles.append(path)
        _wrote("compare", profile_dir, f"{len(profiles)} performance-profile figure{'s' if len(profiles) != 1 else ''}")
    if markdown_out is not None:
        # The figures linked as the markdown file sees them.
        links: list[str | None] = [boards.relative_to(f, markdown_out.parent) for f in profiles]
        links = links or [None] * len(grouped)
        sections = [
            boards.board_markdown(b, s, **shown, profile=link)
            for b, s, link in zip(grouped, scored, links, strict=True)
        ]
        with writing("--markdown", markdown_out):
            markdown_out.write_text("\n\n".join(sections) + "\n")
        _wrote("compare", markdown_out, f"{len(grouped)} board{'s' if len(grouped) != 1 else ''}")
    if plot_out is not None:
        with writing("--plot", plot_out):
            plot_runs(_plot_labels(runs, several_boards=len(grouped) > 1), plot_out)
        _wrote("compare", plot_out, "the figure")
    return 0


def _plot_labels(runs: Sequence[boards.RunFile], *, several_boards: bool) -> list[dict[str, Any]]:
    """The run documents with the figure's labels: a trained run's recipe and seed (its label
    names no seed), and where it was scored when the files make several boards."""
    docs = []
    for run in runs:
        label = str(run.doc["agent"])
        if run.training is not None:
            label = f"{run.training.label}, trained on {run.training.env_id}, seed {run.training.seed}"
        if several_boards:
            label = f"{label} on {boards.board_name(run.doc)}"
        docs.append({**run.doc, "agent": label})
    return docs


def cmd_sweep(args: argparse.Namespace) -> int:
    """agents × scenarios × seed blocks on a process pool or Ray; see :mod:`compush.bench.sweep`."""
    from compush.bench import sweep

    out = check_output_dir("--out", args.out, force=args.force)
    if args.backend == "ray" and importlib.util.find_spec("ray") is None:
        raise CliError("--backend ray needs Ray: pip install 'compush[ray]' (or use --backend local)")
    fixed = None
    if args.positions:
        first = sweep.resolve_sweep_scenario(args.scenarios[0])
        fixed = positions(args.positions, first, args.seed)
    tasks = sweep.make_tasks(
        args.agents, args.scenarios, seeds=args.seeds, episodes=args.episodes, seed=args.seed, positions=fixed
    )
    where = args.backend if args.backend == "local" else f"ray ({sweep.ray_address(args.address) or 'local cluster'})"
    print(
        f"sweep: {len(tasks)} tasks ({len(dict.fromkeys(args.agents))} agents x {len(dict.fromkeys(args.scenarios))} "
        f"scenarios x {args.seeds} seed blocks of {args.episodes} episodes) on {where}, "
        f"{args.workers or 'all'} workers",
        file=sys.stderr,
    )

    def progress(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    result = sweep.run_sweep(
        tasks, backend=args.backend, workers=args.workers, address=args.address, out=out, progress=progress
    )
    written = sweep.write_outputs(result, out, plot=not args.no_plot)
    print((out / "leaderboard.md").read_text(), end="")
    rate = result.episodes / result.wall_s if result.wall_s > 0 else math.nan
    cpu = sum(t["cpu_s"] for t in result.task_times.values())
    print(
        f"{len(tasks)} tasks, {result.episodes} episodes in {result.wall_s:.2f} s on {where} with "
        f"{args.workers or 'all'} workers (startup {result.startup_s:.1f} s): {rate:.1f} episodes/s "
        f"({result.episodes / cpu if cpu > 0 else math.nan:.1f} per CPU-second of the tasks); "
        f"{len(result.failed)} failed, "
        f"{result.retried} retried; wrote {', '.join(str(p) for p in written.values())}",
        file=sys.stderr,
    )
    return 1 if result.failed else 0


def cmd_render(args: argparse.Namespace) -> int:
    out = check_output_file("--out", args.out, suffixes=RENDER_SUFFIXES)
    assert out is not None  # --out is required
    suffix = out.suffix.lower()
    video = suffix in VIDEO_SUFFIXES
    # What each output needs, checked before the episode runs.
    if args.trials > 1 and video:
        raise CliError(f"--out {args.out!r}: --trials {args.trials} draws one figure, so it must end in .png")
    clip_class = image_sequence_clip(suffix) if video else None
    if not video:
        check_plot_file("--out", args.out, suffixes=IMAGE_SUFFIXES)
    scenario = resolve_scenario(args.scenario, args.agent, sampled=False)
    com = (args.com[0] / 1e3, args.com[1] / 1e3)
    if args.trials > 1:
        traces = []
        progress = Progress(f"render {args.trials} trials", unit="trials")
        for trial in range(args.trials):
            agent = load_agent(args.agent, scenario, args.seed + trial)
            traces.append(run_episode(agent, scenario, com=com, seed=args.seed + trial))
            progress(trial + 1, args.trials)
        with writing("--out", out):
            mean = figures.plot_trials(traces, com, scenario_label(args.scenario, scenario), out)
        _wrote("render", out, f"{args.trials} trials, mean error {mean:.2f} mm")
        return 0
    agent = load_agent(args.agent, scenario, args.seed)
    trace = run_episode(agent, scenario, com=com, seed=args.seed, frame_step=args.frame_step if video else 0)
    info = trace.info
    with writing("--out", out):
        if clip_class is not None:
            clip = clip_class(trace.frames, fps=video_fps(trace.fps, args.frame_step))
            if suffix == ".gif":
                clip.write_gif(str(out), logger=None)
            else:
                clip.write_videofile(str(out), logger=None)
        elif args.style == "frame":
            figures.write_frame(out, trace.frames[-1])
        else:
            figures.plot_search(trace, out)
    _wrote("render", out, f"error {info['error_mm']:.2f} mm, {info['error_pct']:.2f} % of the diameter")
    return 0


def video_fps(render_fps: float, frame_step: int) -> float:
    """Frames per second of a video that keeps every ``frame_step``-th of the env's frames (one
    per control step, ``render_fps = 1 / dt_control``), so that it plays at the simulated speed."""
    return render_fps / frame_step


def _command(name: str) -> Callable[[argparse.Namespace], int]:
    # Looked up when called, so a test can replace a command.
    return {
        "baseline": cmd_baseline,
        "eval": cmd_eval,
        "compare": cmd_compare,
        "sweep": cmd_sweep,
        "render": cmd_render,
    }[name]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``compush`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    from compush._core import ConfigError

    try:
        return int(_command(args.command)(args))
    except (UsageError, ConfigError) as e:
        message = str(e)
    except json.JSONDecodeError as e:
        message = f"not valid JSON: {e}"
    except OSError as e:
        # A file the user named that cannot be read, a cluster that cannot be reached: not a bug.
        # (The commands name their files themselves; this is the net under them.)
        message = f"{e.filename!r}: {e.strerror}" if e.filename and e.strerror else str(e)
    print(f"compush {args.command}: {message}", file=sys.stderr)
    return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
