"""The compush command: run the benchmark, score agents, print the tables, draw the pictures.

Units at this edge are the study's: CoM positions and errors in mm, errors also in % of the
payload's diameter, times in s. Run ``compush <command> --help`` for each command's flags.

A user error (a bad flag, an unwritable output path, a malformed scenario or run file) is one
line on stderr and exit status 2, found before any episode runs: every output path is checked
up front, so a job never runs for minutes and then fails to write its result.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import struct
import sys
import zlib
from collections.abc import Collection, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from compush.agents.loading import load_agent
from compush.agents.scripted import AGENTS, Agent
from compush.bench.leaderboard import (
    baseline_table,
    leaderboard,
    plot_runs,
    pyplot,
    read_run,
    summary_table,
)
from compush.bench.suite import (
    PAPER_POSITIONS_MM,
    EpisodeRecord,
    random_positions,
    run_suite,
    summarize,
    text_progress,
)
from compush.sim.args import UsageError
from compush.sim.scenario import ENV_IDS, load_scenario, load_scenario_spec, parse_json_object, quote

__all__ = ["main"]

#: Scenario an agent runs on when --scenario is not given.
_DEFAULT_SCENARIO = {"multipoint": "paper-sim-3pt"}


def resolve_scenario(spec: str | None, agent: str, *, sampled: bool) -> dict[str, Any]:
    """``--scenario``: a registered env id (its scenario), a preset name, a JSON path or inline
    JSON (:func:`compush.sim.scenario.load_scenario_spec`).

    Without one, the agent's default preset; ``sampled`` adds the registered ids' per-episode
    CoM draw (uniform in R/3), which ``eval`` wants and ``baseline`` (fixed positions) does not.
    """
    if spec is not None:
        return load_scenario_spec(spec)
    preset = _DEFAULT_SCENARIO.get(agent, "paper-sim")
    if sampled:
        return load_scenario({"preset": preset, "task": ENV_IDS["ComPush-v1"]["task"]})
    return load_scenario(preset)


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


class CliError(UsageError):
    """A user error of the command line: printed without a traceback, exit status 2."""


#: Seeds are below 2**63: the core takes u64 seeds, and episode k of a run is reset with
#: seed + k, which must stay below 2**64 for any number of episodes a run could have.
SEED_LIMIT = 2**63

#: What `compush render --out` can write, by suffix.
RENDER_SUFFIXES = (".png", ".gif", ".mp4")


# -- output paths ----------------------------------------------------------------------------
def check_output_file(flag: str, path: str | None, *, suffixes: Collection[str] | None = None) -> Path | None:
    """``path`` (given as ``flag``) as a file this process can write, checked before any work:
    not a directory, in an existing writable directory, with one of ``suffixes`` when given."""
    if path is None:
        return None
    out = Path(path)
    what = f"{flag} {path!r}"
    if not path:
        raise CliError(f"{flag}: the path is empty")
    if out.is_dir():
        raise CliError(f"{what}: is a directory; give a file path")
    if suffixes is not None and out.suffix.lower() not in suffixes:
        raise CliError(f"{what}: must end in {', '.join(sorted(suffixes))}, got {out.suffix or 'no suffix'!r}")
    parent = out.parent
    if not parent.exists():
        raise CliError(f"{what}: directory {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise CliError(f"{what}: {str(parent)!r} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise CliError(f"{what}: directory {str(parent)!r} is not writable")
    if out.exists() and not os.access(out, os.W_OK):
        raise CliError(f"{what}: the file exists and is not writable")
    return out


def check_plot_file(flag: str, path: str | None) -> Path | None:
    """``path`` as a figure matplotlib can save (its suffix names the format), and matplotlib
    importable: both checked before the work, not after it."""
    if path is None:
        return None
    pyplot()
    from matplotlib.backend_bases import FigureCanvasBase

    formats = {f".{ext}" for ext in FigureCanvasBase.get_supported_filetypes()}
    return check_output_file(flag, path, suffixes=formats)


def check_output_dir(flag: str, path: str, *, force: bool) -> Path:
    """``path`` as the directory a sweep writes: a directory or nothing yet (made, parents
    too), where this process can write; one that already holds a sweep only with ``force``."""
    out = Path(path)
    what = f"{flag} {path!r}"
    if not path:
        raise CliError(f"{flag}: the path is empty")
    if out.exists() and not out.is_dir():
        raise CliError(f"{what}: is a file; give a directory (it is made when missing)")
    if (out / "sweep.json").exists() and not force:
        raise CliError(f"{what}: already holds a sweep (sweep.json); pass --force to overwrite it")
    existing = out
    while not existing.exists() and existing.parent != existing:
        existing = existing.parent
    if not existing.is_dir():
        raise CliError(f"{what}: {str(existing)!r} is a file, so the directory cannot be made")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise CliError(f"{what}: directory {str(existing)!r} is not writable")
    return out


@contextmanager
def writing(flag: str, path: Path) -> Iterator[None]:
    """An OSError while writing ``path`` (the disk filled, the directory went since the check)
    as a CliError naming the flag."""
    try:
        yield
    except OSError as e:
        raise CliError(f"{flag} {str(path)!r}: cannot write it: {e.strerror or e}") from e


def _positions(spec: str, scenario: dict[str, Any], seed: int) -> list[tuple[float, float]]:
    if spec == "paper":
        return [(x / 1e3, y / 1e3) for x, y in PAPER_POSITIONS_MM]
    if spec.startswith("random:"):
        try:
            n = int(spec.split(":", 1)[1])
        except ValueError as e:
            raise CliError(f"--positions random:N needs a whole number N, got {spec!r}") from e
        if n <= 0:
            raise CliError(f"--positions random:N needs N > 0, got {n}")
        shape = scenario["payload"]["shape"]
        radius = float(shape.get("radius", 0.086)) / 3 if shape["kind"] == "disk" else 0.01
        return random_positions(n, radius, seed)
    raise CliError(f"--positions must be 'paper' or 'random:N', got {spec!r}")


# -- pictures --------------------------------------------------------------------------------
def write_png(path: Path, rgb: np.ndarray) -> None:
    """Writes an (H, W, 3) uint8 image as PNG with the standard library only."""
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[y].astype(np.uint8).tobytes() for y in range(h))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    path.write_bytes(png)


def plot_baseline(records: Sequence[EpisodeRecord], scenario: dict[str, Any], path: Path) -> None:
    """True CoM and estimate per episode on the payload, with the LoA error."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 5))
    _draw_outline(ax, scenario)
    for r in records:
        ax.plot(*r.com_true_mm, "o", color="tab:green", ms=6)
        ax.plot(*r.com_estimate_mm, "x", color="tab:red", ms=7)
        ax.plot([r.com_true_mm[0], r.com_estimate_mm[0]], [r.com_true_mm[1], r.com_estimate_mm[1]], "-", color="0.5")
    ax.plot([], [], "o", color="tab:green", label="true CoM")
    ax.plot([], [], "x", color="tab:red", label="estimate")
    ax.set(xlabel="x (mm)", ylabel="y (mm)", title=f"{scenario.get('name', '')}: CoM estimates", aspect="equal")
    ax.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _draw_outline(ax: Any, scenario: dict[str, Any]) -> None:
    import matplotlib.patches as mpatches

    shape = scenario["payload"]["shape"]
    if shape["kind"] == "disk":
        ax.add_patch(mpatches.Circle((0, 0), shape["radius"] * 1e3, fill=False, color="k"))
        lim = shape["radius"] * 1e3 * 1.15
    elif shape["kind"] == "rectangle":
        w, h = shape["width"] * 1e3, shape["height"] * 1e3
        ax.add_patch(mpatches.Rectangle((-w / 2, -h / 2), w, h, fill=False, color="k"))
        lim = max(w, h) * 0.6
    else:
        v = np.asarray(shape["vertices"]) * 1e3
        v = v - v.mean(axis=0)
        ax.add_patch(mpatches.Polygon(v, closed=True, fill=False, color="k"))
        lim = float(np.abs(v).max()) * 1.15
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)


# -- commands --------------------------------------------------------------------------------
def cmd_baseline(args: argparse.Namespace) -> int:
    json_out = check_output_file("--json", args.json)
    plot_out = check_plot_file("--plot", args.plot)
    scenario = resolve_scenario(args.scenario, args.agent, sampled=False)
    positions = _positions(args.positions, scenario, args.seed)
    agent = load_agent(args.agent, scenario, args.seed)
    records = run_suite(
        agent,
        scenario,
        positions=positions,
        episodes=len(positions) * args.seeds,
        seed=args.seed,
        progress=text_progress(f"{args.agent} on {scenario['name']}"),
    )
    records.sort(key=lambda r: (r.position, r.seed))
    print(f"{args.agent} on {scenario['name']} ({len(positions)} CoM positions x {args.seeds} seeds)")
    print(baseline_table(records))
    if json_out is not None:
        rows = [r.as_dict() for r in records]
        with writing("--json", json_out):
            json_out.write_text(
                json.dumps({"agent": args.agent, "scenario": scenario["name"], "rows": rows}, indent=2) + "\n"
            )
    if plot_out is not None:
        with writing("--plot", plot_out):
            plot_baseline(records, scenario, plot_out)
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    json_out = check_output_file("--json", args.json)
    scenario = resolve_scenario(args.scenario, args.agent, sampled=True)
    if args.overrides:
        scenario = load_scenario(scenario, **_overrides(args.overrides))
    agent = load_agent(args.agent, scenario, args.seed)
    positions = _positions(args.positions, scenario, args.seed) if args.positions else None
    records = run_suite(
        agent,
        scenario,
        positions=positions,
        episodes=args.episodes,
        seed=args.seed,
        progress=text_progress(f"eval {args.agent}"),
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
            "summary": summary.as_dict(),
            "records": [r.as_dict() for r in records],
        }
        with writing("--json", json_out):
            json_out.write_text(json.dumps(doc, indent=2) + "\n")
    return 0


def _overrides(text: str) -> dict[str, Any]:
    """``--overrides``: scenario sections as a JSON object."""
    return parse_json_object(text, f"--overrides {quote(text)}")


def cmd_compare(args: argparse.Namespace) -> int:
    markdown_out = check_output_file("--markdown", args.markdown)
    plot_out = check_plot_file("--plot", args.plot)
    # Every file read and checked before anything is printed or written.
    runs = [read_run(p, records=plot_out is not None) for p in args.runs]
    table = leaderboard(runs)
    print(table)
    if markdown_out is not None:
        with writing("--markdown", markdown_out):
            markdown_out.write_text(table + "\n")
    if plot_out is not None:
        with writing("--plot", plot_out):
            plot_runs(runs, plot_out)
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """agents × scenarios × seed blocks on a process pool or Ray; see :mod:`compush.bench.sweep`."""
    from compush.bench import sweep

    out = check_output_dir("--out", args.out, force=args.force)
    positions = None
    if args.positions:
        first = sweep.resolve_sweep_scenario(args.scenarios[0])
        positions = _positions(args.positions, first, args.seed)
    tasks = sweep.make_tasks(
        args.agents, args.scenarios, seeds=args.seeds, episodes=args.episodes, seed=args.seed, positions=positions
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


def _run_episode(
    agent: Agent, scenario: dict[str, Any], com: tuple[float, float] | None, seed: int, frame_step: int = 0
) -> Any:
    """One episode; keeps every ``frame_step``-th frame (none when 0) and always the last one."""
    from compush.bench.suite import _scenario_for_position
    from compush.env.single import ComPushEnv

    spec, reset_com = _scenario_for_position(scenario, com)
    env = ComPushEnv(scenario=spec, render_mode="rgb_array")
    obs, _ = env.reset(seed=seed, options={"com": reset_com} if reset_com is not None else None)
    frames = []
    steps = 0
    bounds_history: list[list[tuple[float, float]]] = [[]]
    phase = 0
    while True:
        action, _ = agent.predict(obs)
        env.agent_bounds = getattr(agent, "bounds", None)
        obs, _, terminated, truncated, info = env.step(action)
        if env.agent_bounds is not None and (not bounds_history[-1] or bounds_history[-1][-1] != env.agent_bounds):
            bounds_history[-1].append(env.agent_bounds)
        if info["phase"] != phase and not terminated:
            phase = info["phase"]
            bounds_history.append([])
        steps += 1
        if frame_step and steps % frame_step == 0:
            frames.append(env.render())
        if terminated or truncated:
            break
    frames.append(env.render())
    env.close()
    return info, frames, bounds_history


def _image_sequence_clip() -> Any:
    try:
        from moviepy import ImageSequenceClip
    except ImportError:
        try:
            from moviepy.editor import ImageSequenceClip
        except ImportError as e:
            raise CliError("videos need moviepy: pip install 'compush[render]'") from e
    return ImageSequenceClip


def cmd_render(args: argparse.Namespace) -> int:
    out = check_output_file("--out", args.out, suffixes=RENDER_SUFFIXES)
    assert out is not None  # --out is required
    video = out.suffix.lower() in (".mp4", ".gif")
    # What each output needs, checked before the episode runs.
    if args.trials > 1 and video:
        raise CliError(f"--out {args.out!r}: --trials {args.trials} draws one figure, so it must end in .png")
    clip_class = _image_sequence_clip() if video else None
    if args.trials > 1 or (not video and args.style == "figure"):
        pyplot()
    scenario = resolve_scenario(args.scenario, args.agent, sampled=False)
    com = (args.com[0] / 1e3, args.com[1] / 1e3)
    if args.trials > 1:
        return _render_trials(args, scenario, com, out)
    agent = load_agent(args.agent, scenario, args.seed)
    info, frames, bounds = _run_episode(agent, scenario, com, args.seed, frame_step=args.frame_step if video else 0)
    with writing("--out", out):
        if clip_class is not None:
            clip = clip_class(frames, fps=50 / args.frame_step)
            if out.suffix.lower() == ".gif":
                clip.write_gif(str(out), logger=None)
            else:
                clip.write_videofile(str(out), logger=None)
        elif args.style == "frame":
            write_png(out, frames[-1])
        else:
            _plot_search(info, bounds, scenario, out)
    print(f"wrote {out}: error {info['error_mm']:.2f} mm ({info['error_pct']:.2f} % of the diameter)")
    return 0


def _plot_search(
    info: dict[str, Any], bounds: list[list[tuple[float, float]]], scenario: dict[str, Any], out: Path
) -> None:
    """The study's figure: payload, the bounds after each update, the LoAs, true CoM, estimate."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 5))
    _draw_outline(ax, scenario)
    length = 2.2 * float(scenario["payload"]["shape"].get("radius", 0.1)) * 1e3
    colors = ["tab:blue", "tab:orange", "tab:purple", "tab:brown"]
    for k, line in enumerate(info["lines"]):
        p = np.asarray(line["point"]) * 1e3
        n = -p / max(float(np.linalg.norm(p)), 1e-12)  # inward normal on a disk
        c = colors[k % len(colors)]
        for j, (lo, hi) in enumerate(bounds[k] if k < len(bounds) else []):
            alpha = 0.15 + 0.6 * (j + 1) / max(1, len(bounds[k]))
            for h in (lo, hi):
                rot = np.array([[math.cos(h), -math.sin(h)], [math.sin(h), math.cos(h)]]) @ n
                ax.plot(
                    [p[0], p[0] + 0.5 * length * rot[0]],
                    [p[1], p[1] + 0.5 * length * rot[1]],
                    "-",
                    color=c,
                    alpha=alpha,
                    lw=0.8,
                )
        label = f"LoA {k + 1} ({'converged' if line['converged'] else 'time limit'})"
        _plot_line(ax, line, length, color=c, lw=2, label=label)
        ax.plot(*p, "s", color=c)
    ax.plot(*(np.asarray(info["com_true"]) * 1e3), "o", color="tab:green", ms=8, label="true CoM")
    if not math.isnan(info["error_mm"]):
        ax.plot(*(np.asarray(info["com_estimate"]) * 1e3), "x", color="tab:red", ms=9, mew=2, label="estimate")
    _save_scene_plot(
        fig, ax, f"error {info['error_mm']:.2f} mm ({info['error_pct']:.2f} % D), {info['elapsed_s']:.1f} s", out
    )


def _plot_line(ax: Any, line: dict[str, Any], length: float, **style: Any) -> None:
    """A line of action from its attachment point, ``length`` mm long (plot units: mm)."""
    p = np.asarray(line["point"]) * 1e3
    d = np.asarray(line["direction"])
    ax.plot([p[0], p[0] + length * d[0]], [p[1], p[1] + length * d[1]], "-", **style)


def _save_scene_plot(fig: Any, ax: Any, title: str, out: Path) -> None:
    """Axes in mm, the legend, and the PNG written to ``out``."""
    ax.set(xlabel="x (mm)", ylabel="y (mm)", aspect="equal", title=title)
    ax.legend(loc="lower left", fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    pyplot().close(fig)


def _render_trials(args: argparse.Namespace, scenario: dict[str, Any], com: tuple[float, float], out: Path) -> int:
    """Several trials of one CoM position: the LoA pairs, like the study's experimental figure."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 5))
    _draw_outline(ax, scenario)
    length = 2.2 * float(scenario["payload"]["shape"].get("radius", 0.1)) * 1e3
    errors = []
    for trial in range(args.trials):
        agent = load_agent(args.agent, scenario, args.seed + trial)
        info, _, _ = _run_episode(agent, scenario, com, args.seed + trial)
        for k, line in enumerate(info["lines"]):
            _plot_line(ax, line, length, lw=0.8, alpha=0.6, color=["tab:blue", "tab:orange", "tab:purple"][k % 3])
        if not math.isnan(info["error_mm"]):
            ax.plot(*(np.asarray(info["com_estimate"]) * 1e3), "x", color="tab:red", ms=5)
            errors.append(info["error_mm"])
    ax.plot(com[0] * 1e3, com[1] * 1e3, "o", color="tab:green", ms=8, label="true CoM")
    with writing("--out", out):
        _save_scene_plot(fig, ax, f"{scenario['name']}: {args.trials} trials, mean error {np.mean(errors):.2f} mm", out)
    print(f"wrote {out}: {args.trials} trials, mean error {np.mean(errors):.2f} mm")
    return 0


# -- entry point -----------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for the docs and the tests)."""
    p = argparse.ArgumentParser(prog="compush", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    agents = ", ".join(f"{k} ({v})" for k, v in AGENTS.items())

    b = sub.add_parser("baseline", help="run an agent over the study's CoM positions and print the study's table")
    b.add_argument(
        "--scenario",
        help="env id, preset name, JSON file or inline JSON (default paper-sim; paper-sim-3pt for multipoint)",
    )
    b.add_argument("--positions", default="paper", help="'paper' (the study's five) or 'random:N' (default: paper)")
    b.add_argument("--agent", default="binary-search", choices=list(AGENTS), help=f"built-in agent: {agents}")
    b.add_argument("--seeds", type=_positive_int, default=1, help="episodes per position, seeds seed..seed+K-1")
    b.add_argument("--seed", type=_seed, default=0, help="first seed, 0 <= seed < 2**63 (default 0)")
    b.add_argument("--json", help="write the rows as JSON to this path (its directory must exist)")
    b.add_argument(
        "--plot", help="write a figure of true CoMs and estimates, .png (or .pdf, .svg, ...; needs matplotlib)"
    )
    b.set_defaults(func=cmd_baseline)

    e = sub.add_parser("eval", help="score an agent on a fixed seed suite, with bootstrap CIs")
    e.add_argument("--agent", required=True, help=f"built-in name ({', '.join(AGENTS)}) or an SB3 .zip")
    e.add_argument(
        "--scenario",
        help="env id, preset name, JSON file or inline JSON (default: ComPush-v1's, the CoM drawn in R/3)",
    )
    e.add_argument(
        "--overrides",
        help="scenario sections as JSON, merged over --scenario; a trained run's env_kwargs (its eval.json), "
        """e.g. '{"timing": {"dt_control": 0.25}}' for the decision period train_sb3.py trains at""",
    )
    e.add_argument("--episodes", type=_positive_int, default=50, help="episodes (default 50)")
    e.add_argument(
        "--seed", type=_seed, default=0, help="episode k is reset with seed + k, 0 <= seed < 2**63 (default 0)"
    )
    e.add_argument("--positions", help="'paper' or 'random:N' to fix the CoM positions (default: drawn per episode)")
    e.add_argument("--json", help="write summary and records as JSON to this path (its directory must exist)")
    e.add_argument("--name", help="the agent's label in tables and the leaderboard (default: --agent)")
    e.set_defaults(func=cmd_eval)

    c = sub.add_parser("compare", help="leaderboard of `compush eval --json` runs")
    c.add_argument("runs", nargs="+", help="JSON files written by compush eval --json")
    c.add_argument("--markdown", help="also write the table to this file")
    c.add_argument("--plot", help="write error against time budget, .png (or .pdf, .svg, ...; needs matplotlib)")
    c.set_defaults(func=cmd_compare)

    w = sub.add_parser(
        "sweep",
        help="agents x scenarios x seed blocks on a local process pool or a Ray cluster, into one table",
    )
    w.add_argument(
        "--backend", choices=["local", "ray"], default="local", help="process pool or Ray tasks (default local)"
    )
    w.add_argument(
        "--agents",
        nargs="+",
        required=True,
        help="built-in names, SB3 .zip files, rllib:CHECKPOINT_DIR or module:factory(scenario=, seed=)",
    )
    w.add_argument(
        "--scenarios",
        nargs="+",
        default=["ComPush-v1"],
        help='env ids, preset names, JSON files or inline JSON like \'{"preset": "paper-sim", '
        '"floor": {"mu": 0.2}}\' (default ComPush-v1)',
    )
    w.add_argument("--seeds", type=_positive_int, default=1, help="seed blocks per agent and scenario (default 1)")
    w.add_argument("--episodes", type=_positive_int, default=10, help="episodes per seed block (default 10)")
    w.add_argument(
        "--seed",
        type=_seed,
        default=0,
        help="block j runs seeds seed + j*episodes onwards, 0 <= seed < 2**63 (default 0)",
    )
    w.add_argument("--positions", help="'paper' or 'random:N' to fix the CoM positions (default: drawn per episode)")
    w.add_argument(
        "--out",
        required=True,
        help="directory for sweep.json, sweep.csv, leaderboard.md, runs/, plot (made when missing; "
        "one that already holds a sweep.json needs --force)",
    )
    w.add_argument(
        "--force",
        action="store_true",
        help="overwrite the sweep already in --out (its sweep.json, tables, runs/ and plot are replaced)",
    )
    w.add_argument(
        "--workers", type=_positive_int, help="processes (local) or tasks in flight (ray); default: all CPUs"
    )
    w.add_argument("--address", help="Ray cluster address (default $RAY_ADDRESS, else start a local cluster)")
    w.add_argument("--no-plot", action="store_true", help="skip the error-against-time-budget plot")
    w.set_defaults(func=cmd_sweep)

    r = sub.add_parser("render", help="a picture or video of one episode, or a multi-trial LoA plot")
    r.add_argument("--agent", default="binary-search", help="built-in name or an SB3 .zip")
    r.add_argument("--scenario", help="env id, preset name, JSON file or inline JSON (default paper-sim)")
    r.add_argument(
        "--com",
        nargs=2,
        type=float,
        metavar=("X_MM", "Y_MM"),
        default=(22.68, -15.12),
        help="true CoM [mm from the centroid] (default: the study's second position)",
    )
    r.add_argument("--seed", type=_seed, default=0, help="the episode's seed (trial i: seed + i), 0 <= seed < 2**63")
    r.add_argument("--out", required=True, help=".png (figure, or --style frame), .gif or .mp4 (needs moviepy)")
    r.add_argument(
        "--style",
        choices=["figure", "frame"],
        default="figure",
        help="PNG style: the study-style figure (matplotlib) or the env's last rgb frame (no deps)",
    )
    r.add_argument("--trials", type=_positive_int, default=1, help="N > 1: overlay the LoAs of N seeded trials")
    r.add_argument("--frame-step", type=_positive_int, default=5, help="video: keep every k-th frame (default 5)")
    r.set_defaults(func=cmd_render)
    return p


def _whole_number(text: str) -> int:
    # Bounded before int(): a 5000-digit argument would raise Python's int-string limit error.
    if len(text) > 40:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {quote(text, 20)}")
    try:
        return int(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from e


def _positive_int(text: str) -> int:
    v = _whole_number(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {v}")
    return v


def _seed(text: str) -> int:
    """``--seed``: the core's seeds are u64, and episode indices are added to it (:data:`SEED_LIMIT`)."""
    v = _whole_number(text)
    if not 0 <= v < SEED_LIMIT:
        raise argparse.ArgumentTypeError(f"a seed must be >= 0 and < 2**63, got {v}")
    return v


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``compush`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    from compush._core import ConfigError

    try:
        return int(args.func(args))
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
