"""Leaderboards from run files: a board per env id scored on, a row per agent, with the protocol's statistics.

`compush compare` reads `compush eval --json` files and ``train_sb3.py``'s ``eval.json`` (and
``baselines/evaluate_runs.py``'s ``eval-<ENV_ID>.json``) and groups them twice:

- **Boards**, by where the runs were scored: the file's ``scenario`` (an env id, such as
  ``ComPush-v1``, or the label ``compush eval`` gave a preset), and its ``env_kwargs`` when they
  change anything the registered env sets (a decision period other than the env's own, say).
  So every agent on a board ran under the same id, with the same settings.
- **Rows**, by agent: a built-in or other agent by its ``agent`` name; a trained run by its
  training, ``(algo, training env id, total timesteps)``, read from the file's ``training``
  field or, for files written before it, from the ``args.json`` beside it. A row's runs are the
  training seeds of one recipe (three seeds of PPO are one row with runs = 3); on the sim-to-lab
  board a row trained on ``ComPush-v1`` and one trained on ``ComPushLab-v1`` stay apart.

Every run on a board must have been scored on the same episode seeds (episode m is then the
same episode for every agent), and a row's runs must have distinct training seeds: anything
else is refused with a UsageError naming the files. The statistics are
:mod:`compush.bench.statistics`'.
"""

from __future__ import annotations

import json
import os
import re
import shlex
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from compush.bench import statistics
from compush.bench.leaderboard import read_run
from compush.bench.statistics import Estimates, Interval
from compush.sim.args import UsageError
from compush.sim.scenario import ENV_IDS, load_scenario, quote, read_json_object

__all__ = [
    "DEFAULT_BASELINE",
    "Board",
    "Row",
    "RunFile",
    "ScoredRow",
    "Training",
    "board_markdown",
    "board_name",
    "check_baseline",
    "compare_command",
    "group_boards",
    "markdown_cell",
    "profile_file_name",
    "read_runs",
    "relative_to",
    "score_board",
    "training_of",
]

#: The agent every other is compared with (the study's search).
DEFAULT_BASELINE = "binary-search"
#: What a table prints for a figure that does not exist (no coverage, no baseline on the board).
NONE = "—"


#: Training fields that are part of a recipe beyond its algorithm and budget, in the order a
#: row's label names them: how it names them, and the default (``train_sb3.py``'s) at which the
#: label leaves a field out, so that a recipe's label says only where it differs.
RECIPE_FIELDS: dict[str, tuple[str, Any]] = {
    "frame_stack": ("{} stacked observations", 1),
    "heading_increment_deg": ("heading increments of {:g} deg", 0.0),
    "heading_deadband": ("a dead band of {:g}", 0.0),
    "sde_sample_freq": ("gSDE noise redrawn every {} steps", -1),
    "log_std_init": ("initial log std {:g}", -5.0),
    "rotation_penalty": ("rotation penalty {:g}", 0.1),
    "rotation_signal": ("penalty on the {} rate", "step"),
    "heading_change_penalty": ("heading-change penalty {:g}", 0.0),
    "heading_progress": ("heading progress {:g}", 0.0),
    "net_arch": ("hidden layers {}", ""),
    "line_bonus": ("line bonus {:g}", 0.0),
    "line_bonus_tolerance": ("bonus tolerance {:g} D", 0.1),
    "train_tier": ("trained on the {} tier", ""),
    "keep_best": ("the curve's best checkpoint", False),
}


def recipe_parts(fields: Mapping[str, Any]) -> list[str]:
    """The label's words for each recipe field of ``fields`` that differs from its default."""
    return [RECIPE_FIELDS[k][0].format(v) for k, v in recipe_of(fields)]


def recipe_of(fields: Mapping[str, Any]) -> tuple[tuple[str, Any], ...]:
    """The recipe fields of ``fields`` that differ from their defaults, as ``(name, value)``."""
    return tuple(
        (key, fields[key]) for key, (_, default) in RECIPE_FIELDS.items()
        if fields.get(key) is not None and fields[key] != default
    )  # fmt: skip


@dataclass(frozen=True)
class Training:
    """How a learned agent was trained: what groups its seeds into one row."""

    algo: str
    env_id: str
    total_timesteps: int
    seed: int
    #: The recipe's other fields (:data:`RECIPE_FIELDS`) as ``(name, value)`` pairs, in that order.
    recipe: tuple[tuple[str, Any], ...] = ()

    @property
    def label(self) -> str:
        """The row's name: the algorithm, the budget and the rest of the recipe."""
        parts = [f"{self.total_timesteps} steps"] + [RECIPE_FIELDS[k][0].format(v) for k, v in self.recipe]
        return f"{self.algo} ({', '.join(parts)})"


@dataclass(frozen=True)
class RunFile:
    """A run file, read and checked, with the training it came from (``None`` for an agent that
    was not trained: a built-in one, a factory)."""

    path: str
    doc: dict[str, Any]
    training: Training | None


def training_of(doc: Mapping[str, Any], path: str) -> Training | None:
    """The training of the run in ``doc`` (read from ``path``): its ``training`` field
    (``train_sb3.py`` and ``evaluate_runs.py`` write one), else the ``args.json`` beside the file
    (run directories written before the field), else ``None``."""
    where = f"run file {path!r}"
    fields = doc.get("training")
    if fields is None:
        beside = Path(path).parent / "args.json"
        if not beside.is_file():
            return None
        where = f"{str(beside)!r} (beside run file {path!r})"
        fields = read_json_object(beside, where)
    if not isinstance(fields, Mapping):
        raise UsageError(f"{where}: `training` must be an object, got {type(fields).__name__}")
    for key, kind, what in (
        ("algo", str, "string"),
        ("env_id", str, "string"),
        ("total_timesteps", int, "whole number"),
        ("seed", int, "whole number"),
    ):
        if key not in fields:
            raise UsageError(f"{where}: `{key}` is missing (what a trained run's row is grouped by)")
        value = fields[key]
        if not isinstance(value, kind) or isinstance(value, bool):
            raise UsageError(f"{where}: `{key}` must be a {what}, got {quote(json.dumps(value), 40)}")
    # A recipe field the `training` field lacks (written before train_sb3.py recorded it) is read
    # from the args.json beside the file, which has every one.
    beside = Path(path).parent / "args.json"
    if doc.get("training") is not None and beside.is_file() and any(k not in fields for k in RECIPE_FIELDS):
        fields = {**read_json_object(beside, f"{str(beside)!r} (beside run file {path!r})"), **fields}
    recipe = recipe_of(fields)
    return Training(
        str(fields["algo"]), str(fields["env_id"]), int(fields["total_timesteps"]), int(fields["seed"]), recipe
    )


def read_runs(paths: Sequence[str]) -> list[RunFile]:
    """Every run file read and checked (with its records) and its training found, before any
    figure is computed; a UsageError naming the first file that is not a run."""
    runs = []
    seen: dict[Path, str] = {}
    for path in paths:
        # The same file twice would count its episodes twice, as two runs of the agent.
        resolved = Path(path).resolve()
        if resolved in seen:
            raise UsageError(f"run file {path!r} is given twice (also as {seen[resolved]!r}): each run counts once")
        seen[resolved] = path
        doc = read_run(path, records=True)
        runs.append(RunFile(path, doc, training_of(doc, path)))
    return runs


def check_baseline(grouped: Sequence[Board], baseline: str) -> None:
    """A UsageError when no board has a built-in row named ``baseline`` (its P(improvement)
    column would be dashes on every board), naming the rows there are."""
    rows = {r.label for b in grouped for r in b.rows if r.trained_on is None}
    if baseline not in rows:
        raise UsageError(
            f"--baseline {baseline!r}: no board has a row of that name; rows: {', '.join(sorted(rows)) or 'none'}"
        )


def markdown_cell(text: str) -> str:
    """``text`` as one markdown table cell: ``|`` escaped, line breaks and other control
    characters as spaces, so an agent's label cannot break its board's table."""
    flat = "".join(" " if ord(c) < 32 or ord(c) == 127 else c for c in text)
    return flat.replace("|", "\\|")


@dataclass
class Row:
    """One agent on one board: its runs' score matrices, runs × episodes."""

    label: str
    trained_on: str | None
    files: list[str] = field(default_factory=list)
    training_seeds: list[int] = field(default_factory=list)
    error_pct: list[list[float]] = field(default_factory=list)
    time_s: list[list[float]] = field(default_factory=list)
    success: list[list[float]] = field(default_factory=list)
    #: Each record's ``covered`` (None where a record has no key: then the row has no coverage).
    covered: list[list[bool | None]] | None = field(default_factory=list)

    @property
    def display(self) -> str:
        """The row's label with where it was trained (for legends, where there is no column)."""
        return self.label if self.trained_on is None else f"{self.label}, trained on {self.trained_on}"

    def coverage(self) -> Coverage | None:
        """How often the 95 % CoM region contains the true CoM, over the episodes that have a
        region (an episode without an estimate states none, so it claims nothing to cover);
        ``None`` when the records carry no ``covered`` or no episode had a region."""
        if not self.covered:
            return None
        flat = [c for run in self.covered for c in run]
        stated = [c for c in flat if c is not None]
        if not stated:
            return None
        return Coverage(sum(stated) / len(stated), len(stated), len(flat))


@dataclass(frozen=True)
class Coverage:
    """The coverage of a row's 95 % regions."""

    #: Fraction of the regions that hold the true CoM.
    fraction: float
    #: Episodes with a region.
    regions: int
    #: Episodes in all.
    episodes: int

    def __str__(self) -> str:
        text = f"{self.fraction:.2f}"
        return text if self.regions == self.episodes else f"{text} ({self.regions}/{self.episodes} with a region)"


@dataclass
class Board:
    """The rows of every agent scored under one env id (and settings) on one set of episodes."""

    name: str
    seeds: tuple[int, ...]
    rows: list[Row]

    @property
    def files(self) -> list[str]:
        """The run files on the board, in the order given."""
        return [f for row in self.rows for f in row.files]


def _registered(scenario: str) -> dict[str, Any] | None:
    return load_scenario(ENV_IDS[scenario]) if scenario in ENV_IDS else None


def _changed(overrides: Any, base: Any) -> Any:
    """The part of ``overrides`` (a scenario's sections) that differs from ``base``."""
    if isinstance(overrides, Mapping) and isinstance(base, Mapping):
        out = {}
        for key, value in overrides.items():
            diff = _changed(value, base.get(key)) if key in base else value
            if diff != {}:
                out[key] = diff
        return out
    return {} if overrides == base else overrides


def board_name(doc: Mapping[str, Any]) -> str:
    """Where a run was scored: its ``scenario``, and the ``env_kwargs`` that change the
    registered env (e.g. ``ComPush-v1 with {"timing": {"dt_control": 0.25}}``)."""
    scenario = str(doc["scenario"])
    overrides = doc.get("env_kwargs") or {}
    base = _registered(scenario)
    if base is not None:
        overrides = _changed(overrides, base)
    return f"{scenario} with {json.dumps(overrides, sort_keys=True)}" if overrides else scenario


def _seeds(doc: Mapping[str, Any]) -> tuple[int, ...]:
    return tuple(int(r["seed"]) for r in doc["records"])


def _describe(seeds: Sequence[int]) -> str:
    """``50 episodes (seeds 10000–10049)``."""
    n = len(seeds)
    if n and list(seeds) == list(range(seeds[0], seeds[0] + n)):
        span = f"seed {seeds[0]}" if n == 1 else f"seeds {seeds[0]}–{seeds[-1]}"
    else:
        shown = ", ".join(str(s) for s in seeds[:5])
        span = f"seeds {shown}{', ...' if n > 5 else ''}"
    return f"{n} episode{'s' if n != 1 else ''} ({span})"


def group_boards(runs: Sequence[RunFile]) -> list[Board]:
    """The boards of ``runs`` (in the order their first files were given), each with its rows
    (in the order their first files were given); a UsageError naming the files when two runs on
    a board were scored on different episodes or a row holds one training seed twice."""
    boards: dict[str, Board] = {}
    first: dict[str, str] = {}
    for run in runs:
        name = board_name(run.doc)
        seeds = _seeds(run.doc)
        if name not in boards:
            boards[name] = Board(name, seeds, [])
            first[name] = run.path
        board = boards[name]
        if seeds != board.seeds:
            raise UsageError(
                f"board {name}: run file {run.path!r} was scored on {_describe(seeds)}, but run file "
                f"{first[name]!r} on {_describe(board.seeds)}; every run on a board must be scored on the "
                "same episodes (the same --seed and --episodes) so that episode m is the same for every agent"
            )
        label, trained_on = (run.training.label, run.training.env_id) if run.training else (str(run.doc["agent"]), None)
        row = next((r for r in board.rows if (r.label, r.trained_on) == (label, trained_on)), None)
        if row is None:
            row = Row(label, trained_on)
            board.rows.append(row)
        if run.training is not None:
            if run.training.seed in row.training_seeds:
                other = row.files[row.training_seeds.index(run.training.seed)]
                raise UsageError(
                    f"board {name}: run files {other!r} and {run.path!r} are both {label} trained on "
                    f"{trained_on} with seed {run.training.seed}; a row's runs are independent training "
                    "seeds, so give each run once"
                )
            row.training_seeds.append(run.training.seed)
        recs = run.doc["records"]
        row.files.append(run.path)
        row.error_pct.append(
            [statistics.DEGENERATE_ERROR_PCT if r["error_pct"] is None else float(r["error_pct"]) for r in recs]
        )
        row.time_s.append([float(r["time_s"]) for r in recs])
        row.success.append([1.0 if r["success"] else 0.0 for r in recs])
        if row.covered is not None:
            has = all("covered" in r for r in recs)
            row.covered = [*row.covered, [r["covered"] for r in recs]] if has else None
    return list(boards.values())


@dataclass(frozen=True)
class ScoredRow:
    """A row with its figures: the estimates, the probability of improvement over the baseline
    (``None`` where the baseline is not on the board), the coverage (``None`` where there is
    none), and whether it is the baseline."""

    row: Row
    estimates: Estimates
    improvement: Interval | None
    coverage: Coverage | None
    is_baseline: bool
    profile: tuple[np.ndarray, np.ndarray, np.ndarray]


def score_board(
    board: Board, *, baseline: str = DEFAULT_BASELINE, reps: int = statistics.DEFAULT_REPS, seed: int = 0
) -> list[ScoredRow]:
    """Every row's figures (each bootstrap seeded with ``seed``), best IQM error first."""
    base = next((r for r in board.rows if r.label == baseline and r.trained_on is None), None)
    scored = []
    for row in board.rows:
        est = statistics.estimates(row.error_pct, row.time_s, row.success, reps=reps, seed=seed)
        improvement = (
            None
            if base is None
            else statistics.probability_of_improvement(row.error_pct, base.error_pct, reps=reps, seed=seed)
        )
        profile = statistics.performance_profile(row.error_pct, reps=reps, seed=seed)
        scored.append(ScoredRow(row, est, improvement, row.coverage(), row is base, profile))
    return sorted(scored, key=lambda s: (s.estimates.iqm_error_pct.value, s.row.label, s.row.trained_on or ""))


def profile_file_name(board: Board, taken: Sequence[str] = ()) -> str:
    """``profile-<board>.png``, the board's name reduced to letters, digits, ``.``, ``_``, ``-``
    (and numbered when ``taken`` already holds it)."""
    slug = re.sub(r"[^A-Za-z0-9._-]+", "_", board.name).strip("_") or "board"
    name, k = f"profile-{slug}.png", 1
    while name in taken:
        k += 1
        name = f"profile-{slug}-{k}.png"
    return name


def _ci(i: Interval, fmt: str = ".2f") -> str:
    return f"{i.value:{fmt}} [{i.lo:{fmt}}, {i.hi:{fmt}}]"


def compare_command(board: Board, *, baseline: str, reps: int, seed: int, per_run: bool = False) -> str:
    """The `compush compare` command that makes ``board`` alone from its run files."""
    flags = ["--per-run"] if per_run else []
    if baseline != DEFAULT_BASELINE:
        flags += ["--baseline", baseline]
    if reps != statistics.DEFAULT_REPS:
        flags += ["--reps", str(reps)]
    if seed != 0:
        flags += ["--seed", str(seed)]
    return shlex.join(["compush", "compare", *board.files, *flags])


def board_markdown(
    board: Board,
    scored: Sequence[ScoredRow],
    *,
    baseline: str = DEFAULT_BASELINE,
    reps: int = statistics.DEFAULT_REPS,
    seed: int = 0,
    profile: str | None = None,
    per_run: bool = False,
) -> str:
    """The board as a markdown section: its name, the command that makes it, what the figures
    are, the table, with ``per_run`` each trained run's own figures (:func:`per_run_markdown`),
    and the performance-profile figure at ``profile`` (a path relative to the markdown file)
    when given."""
    poi = f"P(improvement over {baseline})"
    lines = [
        f"## {board.name}",
        "",
        f"`{compare_command(board, baseline=baseline, reps=reps, seed=seed, per_run=per_run)}`",
        "",
        f"Every run scored on the same {_describe(board.seeds)}. IQM error, mean time and {poi} with 95 % "
        f"stratified-bootstrap CIs over runs and episodes (rliable, {reps} resamples, seed {seed}); a degenerate "
        "episode scores 100 % D; coverage: the fraction of the episodes' 95 % CoM regions that hold the true "
        "CoM (an episode without an estimate has none).",
        "",
        f"| agent | trained on | runs | episodes | IQM error (% D) | mean error (% D) | success | mean time (s) | "
        f"{poi} | coverage |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in scored:
        e = s.estimates
        if s.is_baseline:
            improvement = "(baseline)"
        elif s.improvement is None:
            improvement = NONE
        else:
            improvement = _ci(s.improvement)
        coverage = NONE if s.coverage is None else str(s.coverage)
        lines.append(
            f"| {markdown_cell(s.row.label)} | {markdown_cell(s.row.trained_on or NONE)} | {e.runs} | {e.episodes} | "
            f"{_ci(e.iqm_error_pct)} | "
            f"{e.mean_error_pct.value:.2f} | {e.success_rate.value:.2f} | {_ci(e.mean_time_s, '.1f')} | "
            f"{improvement} | {coverage} |"
        )
    if per_run:
        lines += ["", per_run_markdown(scored)]
    if profile is not None:
        lines += ["", f'<img src="{profile}" width="60%" alt="performance profiles on {board.name}">']
    return "\n".join(lines)


def per_run_markdown(scored: Sequence[ScoredRow]) -> str:
    """Each trained run of the board's rows (in the board's order, then by training seed) with
    its own IQM error, success rate and mean time over the board's episodes: how the seeds that
    a row pools spread (a recipe that learns on half its seeds shows as such, not only as a wide
    CI)."""
    lines = [
        "Per training seed (each run's own figures over the same episodes):",
        "",
        "| agent | trained on | seed | IQM error (% D) | mean error (% D) | success | mean time (s) | run file |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in scored:
        row = s.row
        if not row.training_seeds:
            continue  # a built-in agent: no training seeds to tell apart
        runs = zip(row.training_seeds, row.files, row.error_pct, row.success, row.time_s, strict=True)
        for training_seed, path, error, success, time in sorted(runs):
            lines.append(
                f"| {markdown_cell(row.label)} | {markdown_cell(row.trained_on or NONE)} | {training_seed} | "
                f"{statistics.iqm(error):.2f} | {np.mean(error):.2f} | {np.mean(success):.2f} | "
                f"{np.mean(time):.1f} | {markdown_cell(path)} |"
            )
    return "\n".join(lines)


def relative_to(path: Path, start: Path) -> str:
    """``path`` as seen from the directory ``start`` (for a figure a markdown file links)."""
    return Path(os.path.relpath(path.resolve(), start.resolve())).as_posix()
